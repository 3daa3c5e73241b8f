"""Fleets on Chao's Team Orienteering instances: the exact engine, the fleet heuristic, PyVRP.

Sub-commands (each writes CSV under ``benchmarks/results/``, appending one row per instance as
it finishes, so an interrupted run keeps what it did and a re-run skips what is there):

    python benchmarks/bench_fleet.py exact --sets 2 1 3 --cap 60        # fleet_exact.csv
    python benchmarks/bench_fleet.py optima                             # top_optima.csv
    python benchmarks/bench_fleet.py heuristic --sets 1 2 3 --time 2 --pyvrp
    python benchmarks/bench_fleet.py heuristic --sets 4 5 6 7 --proven --pyvrp \
        --out fleet_heuristic_sets4to7_proven.csv      # gaps to proven optima only
    python benchmarks/bench_fleet.py codesign                           # fleet_codesign.csv

``exact``: :func:`cachetraj.fleet.exact.solve_fleet_exact` with a cap per instance (the
fleet heuristic's start included in it; the compiled code is loaded before the clock starts);
``--columns 0`` runs it without the column-generation bound (branch-and-cut only).
``optima``: the proven values of ``fleet_exact*.csv`` as ``top_optima.csv`` (instance, value,
proof time), the project's own reference values. ``heuristic``: the fleet heuristic and, with
``--pyvrp``, PyVRP (several vehicles, optional clients with prizes, max duration; the setup of
``../shared/PEERS.md``) with the same time on each instance, side by side in one run; gaps to
the proven optimum, or to the best value found where none is proven (column ``reference``).
``codesign``: the reward of distinct per-UAV caches against one shared most-popular cache
on every UAV, across capacities and localities: exact for both on tiny instances (8
locations, 20 files), the co-design heuristic against the shared cache with the fleet
search on 40 locations (60 files).
Timings come from a machine shared with other jobs: they are indicative.
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path

import numpy as np

from cachetraj.fleet import check_fleet, check_fleet_result
from cachetraj.io import read_top

TOP = Path(__file__).resolve().parents[1].parent / "shared" / "benchmarks" / "top"
RESULTS = Path(__file__).resolve().parent / "results"


def instances(sets: list[int]) -> list[Path]:
    def key(path: Path):
        _, m, letter = path.name.removesuffix(".txt").split(".")
        return int(m), letter

    return [p for s in sets for p in sorted(TOP.glob(f"p{s}.*.txt"), key=key)]


def _done(path: Path) -> set[str]:
    if not path.exists():
        return set()
    with path.open() as handle:
        return {row["instance"] for row in csv.DictReader(handle)}


def _append(path: Path, row: dict) -> None:
    new = not path.exists()
    with path.open("a", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(row))
        if new:
            writer.writeheader()
        writer.writerow(row)


def run_exact(args) -> None:
    from cachetraj.fleet.exact import solve_fleet_exact
    from cachetraj.heuristics.ils import warm_up

    warm_up()
    out = RESULTS / args.out
    done = _done(out)
    for path in instances(args.sets):
        name = path.name.removesuffix(".txt")
        if name in done or (args.only and name not in args.only):
            continue
        instance, fleet = read_top(path)
        began = time.perf_counter()
        result = solve_fleet_exact(
            instance, fleet, time_limit=args.cap, seed=args.seed, columns=args.columns
        )
        elapsed = time.perf_counter() - began
        check_fleet_result(instance, fleet, result)
        row = {
            "instance": name,
            "set": name.split(".")[0],
            "n": instance.n,
            "m": fleet.size,
            "tmax": instance.budget,
            "status": result.status,
            "score": result.score,
            "bound": result.bound,
            "gap": result.gap,
            "time_s": round(elapsed, 3),
            "nodes": result.stats.get("nodes", 0),
            "trivial": result.stats.get("trivial", False),
            "cap_s": args.cap,
            "columns": args.columns,
            "columns_bound": result.stats.get("columns_bound", math.nan),
            "columns_s": result.stats.get("columns_s", math.nan),
        }
        _append(out, row)
        bound = "-" if result.bound is None else f"{result.bound:.2f}"  # none if infeasible
        print(
            f"{name:10s} {result.status:10s} {result.score:7g} bound {bound:>9s} "
            f"{elapsed:6.1f} s nodes {row['nodes']}",
            flush=True,
        )


def read_rows(pattern: str) -> list[dict]:
    rows = []
    for path in sorted(RESULTS.glob(pattern)):
        with path.open() as handle:
            rows.extend(csv.DictReader(handle))
    return rows


def run_optima(args) -> None:
    best: dict[str, dict] = {}
    for row in read_rows("fleet_exact*.csv"):
        if row["status"] != "optimal":
            continue
        old = best.get(row["instance"])
        if old is None or float(row["time_s"]) < float(old["time_s"]):
            best[row["instance"]] = row
    out = RESULTS / "top_optima.csv"
    with out.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["instance", "value", "proof_time_s", "cap_s"])
        for name in sorted(best, key=_order):
            row = best[name]
            writer.writerow([name, f"{float(row['score']):g}", row["time_s"], row["cap_s"]])
    print(f"{len(best)} proven optima -> {out}")
    summarise_exact()


def _order(name: str):
    s, m, letter = name.split(".")
    return int(s[1:]), int(m), letter


def summarise_exact() -> None:
    """Per set: instances, proven (by any run of ``fleet_exact*.csv``), proof times (the
    fastest run's), the mean gap of the unproven."""
    best: dict[str, dict] = {}
    for row in read_rows("fleet_exact*.csv"):
        old = best.get(row["instance"])
        rank = (row["status"] == "optimal", -float(row["time_s"]))
        if old is None or rank > (old["status"] == "optimal", -float(old["time_s"])):
            best[row["instance"]] = row
    by_set: dict[str, list[dict]] = {}
    for row in best.values():
        by_set.setdefault(row["set"], []).append(row)
    print("| set | instances | proven | mean proof time (s) | max proof time (s) | unproven gap |")
    print("|---|---|---|---|---|---|")
    for name in sorted(by_set, key=lambda s: int(s[1:])):
        group = by_set[name]
        times = [float(r["time_s"]) for r in group if r["status"] == "optimal"]
        gaps = [float(r["gap"]) for r in group if r["status"] != "optimal" and r["gap"]]
        print(
            f"| {name} | {len(group)} | {len(times)} | "
            f"{np.mean(times) if times else math.nan:.1f} | {max(times, default=math.nan):.1f} | "
            f"{np.mean(gaps) if gaps else 0:.2%} |"
        )


# -- heuristics ------------------------------------------------------------------------------
def pyvrp_top(instance, fleet, seconds: float, seed: int = 0):
    """PyVRP on a TOP instance, set up as PEERS.md says; tours as instance indices."""
    from pyvrp import Model
    from pyvrp.stop import MaxRuntime

    distance_scale, prize_scale = 1e4, 1e6
    start, end = instance.start, instance.end
    times = instance.times
    model = Model()
    customers = [int(i) for i in instance.customers]
    places = [model.add_location(x=0, y=0) for _ in range(len(customers) + 1)]
    model.add_depot(places[0])
    for place, i in zip(places[1:], customers, strict=True):
        prize = int(round(instance.scores[i] * prize_scale))
        model.add_client(place, prize=prize, required=False)
    model.add_vehicle_type(
        num_available=fleet.size, max_distance=int(math.floor(instance.budget * distance_scale))
    )
    index = [None, *customers]
    for a, u in enumerate(places):
        for b, v in enumerate(places):
            if a == b:
                continue
            i = start if index[a] is None else index[a]
            j = end if index[b] is None else index[b]
            model.add_edge(u, v, distance=int(math.ceil(times[i, j] * distance_scale)))
    result = model.solve(stop=MaxRuntime(seconds), seed=seed, display=False)
    tours = []
    for route in result.best.routes():
        visits = [activity.idx for activity in route if activity.is_client()]
        tour = [start, *(customers[c] for c in visits), end]
        # PyVRP may end on an infeasible best solution (its penalties at their maximum): a
        # route over the budget in real times counts as not flown
        tours.append(tour if instance.fits(tour) else [start, end])
    tours += [[start, end]] * (fleet.size - len(tours))
    return tours


def run_heuristic(args) -> None:
    from cachetraj.fleet.search import fleet_heuristic
    from cachetraj.heuristics.ils import warm_up

    warm_up()
    optima = {}
    optima_path = RESULTS / "top_optima.csv"
    if optima_path.exists():
        with optima_path.open() as handle:
            optima = {row["instance"]: float(row["value"]) for row in csv.DictReader(handle)}
    out = RESULTS / args.out
    done = _done(out)
    for path in instances(args.sets)[:: args.every]:
        name = path.name.removesuffix(".txt")
        if name in done or (args.proven and name not in optima):
            continue
        instance, fleet = read_top(path)
        row = {"instance": name, "set": name.split(".")[0], "m": fleet.size}
        began = time.perf_counter()
        ours = fleet_heuristic(instance, fleet, time_limit=args.time, seed=args.seed)
        row["ours_time_s"] = round(time.perf_counter() - began, 3)
        check_fleet_result(instance, fleet, ours)
        row["ours"] = ours.score
        values = [ours.score]
        if args.pyvrp:
            began = time.perf_counter()
            tours = pyvrp_top(instance, fleet, args.time, seed=args.seed)
            row["pyvrp_time_s"] = round(time.perf_counter() - began, 3)
            if instance.fits([instance.start, instance.end]):
                ids = [instance.ids_of(t) for t in tours]
                row["pyvrp"] = check_fleet(instance, fleet, ids).score
            else:  # no path fits: the instance is infeasible, worth 0 to everyone
                row["pyvrp"] = 0.0
            values.append(row["pyvrp"])
        proven = name in optima
        row["reference"] = optima[name] if proven else max(values)
        row["reference_is"] = "optimum" if proven else "best found"
        for key in ("ours", "pyvrp"):
            if key in row:
                ref = row["reference"]
                row[f"{key}_gap"] = 0.0 if ref <= 0 else max(0.0, (ref - row[key]) / ref)
        _append(out, row)
        print(
            name,
            {k: v for k, v in row.items() if k.endswith(("gap", "ours", "pyvrp"))},
            flush=True,
        )


def summarise_heuristic(args) -> None:
    rows = read_rows(args.out)
    by_set: dict[str, list[dict]] = {}
    for row in rows:
        by_set.setdefault(row["set"], []).append(row)
    print("| set | instances | ours mean gap | ours max gap | PyVRP mean gap | PyVRP max gap |")
    print("|---|---|---|---|---|---|")
    for name in sorted(by_set, key=lambda s: int(s[1:])):
        group = by_set[name]
        cells = []
        for key in ("ours_gap", "pyvrp_gap"):
            values = [float(r[key]) for r in group if r.get(key)]
            cells += [f"{np.mean(values):.3%}", f"{max(values):.3%}"] if values else ["-", "-"]
        print(f"| {name} | {len(group)} | " + " | ".join(cells) + " |")


# -- fleet co-design ------------------------------------------------------------------------
def run_codesign(args) -> None:
    """Distinct per-UAV caches against one shared most-popular cache, across capacities and
    localities: exact on tiny instances (brute force for both), heuristic on larger ones."""
    from cachetraj import paper_instance
    from cachetraj.caching.zipf import zipf_catalogue
    from cachetraj.fleet import Fleet
    from cachetraj.fleet.codesign import (
        codesign_heuristic,
        popular_cache,
        shared_cache,
        solve_codesign_brute_force,
    )
    from cachetraj.fleet.enumerate import solve_fleet_brute_force
    from cachetraj.heuristics.ils import warm_up

    warm_up()
    out = RESULTS / args.out
    if out.exists():
        out.unlink()
    for size, n, budget, files in (("tiny", 8, 3.0, 20), ("n40", 40, 6.0, 60)):
        for capacity in args.capacities:
            for locality in args.localities:
                for seed in args.seeds:
                    instance = paper_instance(n, budget, seed=seed)
                    fleet = Fleet.identical(instance, args.uavs)
                    catalogue = zipf_catalogue(
                        instance,
                        files=files,
                        locality=locality,
                        capacity_fraction=capacity,
                        seed=seed,
                    )
                    if size == "tiny":
                        distinct = solve_codesign_brute_force(instance, fleet, catalogue)
                        cache = popular_cache(catalogue, catalogue.capacity)
                        rewards = np.asarray(catalogue.weights)[:, cache].sum(axis=1)
                        shared = solve_fleet_brute_force(instance.with_scores(rewards), fleet)
                        how = "exact (brute force)"
                    else:
                        distinct = codesign_heuristic(
                            instance, fleet, catalogue, time_limit=args.time, seed=seed
                        )
                        shared = shared_cache(
                            instance, fleet, catalogue, time_limit=args.time, seed=seed
                        )
                        how = f"heuristic, {args.time:g} s each"
                    gain = distinct.score / shared.score - 1 if shared.score > 0 else math.nan
                    row = {
                        "size": size,
                        "n": n,
                        "uavs": fleet.size,
                        "files": files,
                        "capacity_fraction": capacity,
                        "locality": locality,
                        "seed": seed,
                        "distinct": round(distinct.score, 6),
                        "shared": round(shared.score, 6),
                        "gain": round(gain, 6),
                        "how": how,
                    }
                    _append(out, row)
    rows = read_rows(args.out)
    print("| instances | capacity | locality | mean gain of distinct caches | max |")
    print("|---|---|---|---|---|")
    keys = sorted({(r["size"], r["capacity_fraction"], r["locality"]) for r in rows})
    for size, capacity, locality in keys:
        gains = [
            float(r["gain"])
            for r in rows
            if (r["size"], r["capacity_fraction"], r["locality"]) == (size, capacity, locality)
        ]
        print(f"| {size} | {capacity} | {locality} | {np.mean(gains):.2%} | {max(gains):.2%} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    exact = sub.add_parser("exact")
    exact.add_argument("--sets", type=int, nargs="+", default=[2, 1, 3])
    exact.add_argument("--cap", type=float, default=60.0)
    exact.add_argument("--seed", type=int, default=0)
    exact.add_argument("--out", default="fleet_exact.csv")
    exact.add_argument("--only", nargs="*", help="these instances only")
    exact.add_argument(
        "--columns",
        type=float,
        default=0.3,
        help="share of the cap for the column-generation bound first (0: branch-and-cut only)",
    )
    exact.set_defaults(run=run_exact)
    sub.add_parser("optima").set_defaults(run=run_optima)
    heuristic = sub.add_parser("heuristic")
    heuristic.add_argument("--sets", type=int, nargs="+", default=[1, 2, 3])
    heuristic.add_argument("--time", type=float, default=2.0)
    heuristic.add_argument("--seed", type=int, default=0)
    heuristic.add_argument("--pyvrp", action="store_true")
    heuristic.add_argument("--out", default="fleet_heuristic.csv")
    heuristic.add_argument("--every", type=int, default=1, help="every k-th instance only")
    heuristic.add_argument(
        "--proven", action="store_true", help="only instances with a value in top_optima.csv"
    )
    heuristic.set_defaults(run=run_heuristic)
    summary = sub.add_parser("summary")
    summary.add_argument("--out", default="fleet_heuristic.csv")
    summary.set_defaults(run=summarise_heuristic)
    codesign = sub.add_parser("codesign")
    codesign.add_argument("--capacities", type=float, nargs="+", default=[0.05, 0.1, 0.2])
    codesign.add_argument("--localities", type=float, nargs="+", default=[0.0, 0.5, 1.0])
    codesign.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    codesign.add_argument("--uavs", type=int, default=3)
    codesign.add_argument("--time", type=float, default=1.0)
    codesign.add_argument("--out", default="fleet_codesign.csv")
    codesign.set_defaults(run=run_codesign)
    args = parser.parse_args()
    args.run(args)


if __name__ == "__main__":
    main()
