"""Heuristics side by side on the paper's instances: gap to the optimum and run time.

Methods, in one process on the same instances: the paper's greedy (``greedy``: reward / new
total time; ``greedy-added``: reward / added time), ``greedy-2opt``, the iterated local
search ``heuristic`` and, if installed, PyVRP 0.14 set up as an orienteering solver
(``/work/shared/PEERS.md``); the last two get the same time, ``--runs`` times per instance
with distinct seeds (one run per instance is too noisy to compare mean gaps of a tenth of a
percent). Gaps are measured against the optimum of the exact solver (SCIP branch-and-cut),
cached in a CSV so reruns are cheap. Instances whose optimum is not proven are measured
against the best score known (the exact solver's tour or any heuristic's) and counted
apart.

``--oplib`` instead runs the OPLib instances of ``../shared/benchmarks/op`` (``--min-nodes``
to ``--max-nodes``, all or ``--sample`` per size band) against their published values:
proven optima, or best known. Beside ``heuristic`` in this process: ``--long-time`` (a
second, longer run), ``--cli`` (the same time through ``python -m cachetraj solve --json``
in a fresh process each run), ``--baseline FOLDER`` (the heuristic of another copy of the
package, e.g. ``git archive main cachetraj``, in a warm worker process), PyVRP (unless
``--no-pyvrp``), ``--workers N`` (the heuristic with N searches in threads, at both times
and through the CLI, labelled ``heuristic-wN``) and, for reference, the EA4OP tours shipped
with OPLib. One table per size band (below 100, 100-199, 200-400 nodes).

``--large`` instead runs 1 000 and 10 000 locations: time, peak memory (tracemalloc, in a
separate run) and score of the candidate-list ``heuristic`` against ``greedy-added`` (which
needs the dense matrix, so it only runs up to ``--greedy-cap`` locations).

Usage::

    python benchmarks/bench_heuristics.py --seeds 5 --time 0.5 --runs 3
    python benchmarks/bench_heuristics.py --oplib --time 1 --runs 1
    python benchmarks/bench_heuristics.py --oplib --time 1 --long-time 5 --cli \\
        --baseline /tmp/main-copy --min-nodes 200 --workers 2
    python benchmarks/bench_heuristics.py --large --time 10
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
from tqdm import tqdm

from cachetraj import Instance, check, check_result
from cachetraj.generate import paper_instance
from cachetraj.io import read_oplib
from cachetraj.methods import solve

RESULTS = Path(__file__).resolve().parent / "results"
OP_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "benchmarks" / "op"
#: PyVRP works in integers: the budget becomes this many distance units, and a mean score
#: this many prize units (PEERS.md: prizes far above distances, below PyVRP's penalty cap;
#: on the paper's instances about x1e4 per minute and x1e6 per score unit).
BUDGET_UNITS = 1e5
PRIZE_UNITS = 5e6


def pyvrp_solve(instance: Instance, time_limit: float, seed: int):
    """PyVRP 0.14 as an orienteering solver; ``None`` if PyVRP is not installed.

    Every location optional with prize = score scaled to :data:`PRIZE_UNITS` per mean
    score; one vehicle with ``max_distance`` = budget; integer distances = times scaled to
    :data:`BUDGET_UNITS` per budget, rounded up (a tour PyVRP finds feasible is feasible in
    real times), at unit cost, small against the prizes. Scaling per instance keeps that
    balance on OPLib's integer distances too. Returns
    ``(score, seconds)`` after re-checking the tour in real times.
    """
    try:
        from pyvrp import Model
        from pyvrp.stop import MaxRuntime
    except ImportError:
        return None
    began = time.perf_counter()
    times = instance.times
    positive = instance.scores[instance.scores > 0]
    time_scale = BUDGET_UNITS / max(instance.budget, 1e-9)
    prize_scale = PRIZE_UNITS / (float(positive.mean()) if len(positive) else 1.0)
    model = Model()
    locations = [model.add_location(x=0, y=0) for _ in range(instance.n)]
    depot = model.add_depot(locations[instance.start])
    end = depot if instance.closed else model.add_depot(locations[instance.end])
    customers = [int(k) for k in instance.customers]
    for k in customers:
        prize = int(round(instance.scores[k] * prize_scale))
        model.add_client(locations[k], prize=prize, required=False)
    model.add_vehicle_type(
        1,
        start_depot=depot,
        end_depot=end,
        max_distance=int(math.floor(instance.budget * time_scale)),
        unit_distance_cost=1,
    )
    scaled = np.ceil(times * time_scale).astype(np.int64)
    for i in range(instance.n):
        for j in range(instance.n):
            if i != j:
                model.add_edge(locations[i], locations[j], distance=int(scaled[i, j]))
    remaining = max(0.01, time_limit - (time.perf_counter() - began))
    result = model.solve(stop=MaxRuntime(remaining), seed=seed, display=False)
    routes = result.best.routes()
    visits = [customers[a.idx] for a in routes[0] if a.is_client()] if routes else []
    tour = [instance.start, *visits, instance.end]
    checked = check(instance, instance.ids_of(tour))
    return checked.score, time.perf_counter() - began


def exact_engine() -> str:
    """The fastest exact engine (SCIP is a required dependency)."""
    return "scip"


def load_optima(path: Path) -> dict[tuple[int, int, float], dict]:
    if not path.exists():
        return {}
    with open(path, newline="") as handle:
        return {
            (int(row["n"]), int(row["seed"]), float(row["budget"])): row
            for row in csv.DictReader(handle)
        }


def optimum(instance: Instance, key, cache: dict, path: Path, time_limit: float) -> dict:
    """The exact solver's result for one instance, from the cache or solved and appended."""
    if key in cache:
        return cache[key]
    engine = exact_engine()
    result = solve(instance, "exact", engine=engine, time_limit=time_limit)
    check_result(instance, result)
    row = {
        "n": key[0],
        "seed": key[1],
        "budget": key[2],
        "status": result.status,
        "score": result.score,
        "bound": result.bound,
        "engine": engine,
        "seconds": round(result.runtime_s, 2),
    }
    new = not path.exists()
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(row))
        if new:
            writer.writeheader()
        writer.writerow(row)
    cache[key] = row
    return row


def warm_up() -> None:
    """Compile the search (numba) before any clock starts: a first run compiles once."""
    instance = paper_instance(12, 2, seed=0)
    solve(instance, "greedy-2opt")
    solve(instance, "heuristic", max_iterations=2)
    solve(instance, "heuristic", max_iterations=2, large=True)


def run_paper(args) -> None:
    warm_up()
    cache_path = args.results / "optima_paper.csv"
    cache = load_optima(cache_path)
    rows = []
    grid = [(n, s, b) for n in args.sizes for s in range(args.seeds) for b in args.budgets]
    for n, seed, budget in tqdm(grid, desc="instances"):
        instance = paper_instance(n, budget, seed=seed)
        _ = instance.times  # built once, outside every method's clock
        best = optimum(instance, (n, seed, float(budget)), cache, cache_path, args.exact_time)
        scores = []  # (method, run, score, seconds)
        for method in ("greedy", "greedy-added", "greedy-2opt"):  # deterministic: one run
            result = solve(instance, method, time_limit=args.time, seed=seed)
            scores.append((method, 0, check_result(instance, result).score, result.runtime_s))
        times = [(args.time, "")]
        if args.long_time:
            times.append((args.long_time, f"@{args.long_time:g}s"))
        for run in range(args.runs):
            run_seed = seed * args.runs + run  # distinct per instance and run
            for limit, tag in times:
                result = solve(instance, "heuristic", time_limit=limit, seed=run_seed)
                score = check_result(instance, result).score
                scores.append(("heuristic" + tag, run, score, result.runtime_s))
                found = pyvrp_solve(instance, limit, run_seed)
                if found is not None:
                    scores.append(("pyvrp" + tag, run, *found))
        proven = best["status"] == "optimal"
        for method, _, score, _ in scores:
            if proven and score > float(best["score"]) + 1e-6:
                raise AssertionError(f"{method} beats the proven optimum on {instance.name}")
        reference = max([float(best["score"])] + [score for _, _, score, _ in scores])
        for method, run, score, seconds in scores:
            gap = 0.0 if reference <= 0 else max(0.0, (reference - score) / reference)
            rows.append(
                {
                    "n": n,
                    "seed": seed,
                    "budget": budget,
                    "method": method,
                    "run": run,
                    "score": round(score, 6),
                    "reference": round(reference, 6),
                    "proven": proven,
                    "gap_pct": round(100 * gap, 4),
                    "seconds": round(seconds, 4),
                }
            )
    suffix = "" if args.long_time is None else f"_long{args.long_time:g}"
    write_csv(rows, args.results / f"heuristics_paper{suffix}.csv")
    print_summary(rows, args)


def print_summary(rows: list[dict], args) -> None:
    methods = list(dict.fromkeys(row["method"] for row in rows))
    print(
        f"\nGap to the optimum, paper instances, seeds 0..{args.seeds - 1}, budgets "
        f"{args.budgets}, time {args.time:g} s for heuristic/pyvrp, {args.runs} run(s) each "
        "(proven optima only; count = runs)"
    )
    print(f"{'n':>4} {'method':<15} {'mean gap %':>10} {'worst %':>8} {'mean s':>8} {'count':>6}")
    for n in args.sizes:
        for method in methods:
            chosen = [r for r in rows if r["n"] == n and r["method"] == method and r["proven"]]
            if not chosen:
                continue
            gaps = [r["gap_pct"] for r in chosen]
            seconds = [r["seconds"] for r in chosen]
            print(
                f"{n:>4} {method:<15} {np.mean(gaps):>10.3f} {np.max(gaps):>8.3f} "
                f"{np.mean(seconds):>8.4f} {len(chosen):>6}"
            )
        unproven = {(r["seed"], r["budget"]) for r in rows if r["n"] == n and not r["proven"]}
        if unproven:
            print(f"     ({len(unproven)} instances without a proven optimum left out)")


def run_large(args) -> None:
    warm_up()
    rows = []
    for n in args.large_sizes:
        for budget in args.large_budgets:
            instance = paper_instance(n, budget, seed=0)
            result = solve(instance, "heuristic", time_limit=args.time, large=True)
            score = check_result(instance, result).score
            dense = instance.metric._matrix is not None
            # memory in a second run: tracemalloc slows Python allocations down
            tracemalloc.start()
            solve(paper_instance(n, budget, seed=0), "heuristic", time_limit=args.time, large=True)
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            row = {
                "n": n,
                "budget": budget,
                "heuristic_score": round(score, 3),
                "visited": result.visited,
                "seconds": round(result.runtime_s, 2),
                "peak_mb": round(peak / 1e6, 1),
                "dense_matrix_mb": round(8 * n * n / 1e6, 1),
                "matrix_built": dense,
                "pool": result.stats.get("pool"),
                "greedy_added_score": None,
                "greedy_added_seconds": None,
            }
            if n <= args.greedy_cap:
                greedy = solve(instance, "greedy-added")
                row["greedy_added_score"] = round(check_result(instance, greedy).score, 3)
                row["greedy_added_seconds"] = round(greedy.runtime_s, 2)
            rows.append(row)
            print(row, flush=True)
    write_csv(rows, args.results / "heuristics_large.csv")
    print(f"\nLarge instances, heuristic with time limit {args.time:g} s")
    header = ("n", "D_max", "score", "greedy-add", "s", "peak MB", "n^2 MB")
    print("{:>6} {:>5} {:>9} {:>10} {:>6} {:>8} {:>7}".format(*header))
    for row in rows:
        greedy = "-" if row["greedy_added_score"] is None else f"{row['greedy_added_score']:.1f}"
        print(
            f"{row['n']:>6} {row['budget']:>5} {row['heuristic_score']:>9.1f} {greedy:>10} "
            f"{row['seconds']:>6.2f} {row['peak_mb']:>8.1f} {row['dense_matrix_mb']:>7.0f}"
        )
    print(f"(greedy-added needs the dense matrix: run only up to {args.greedy_cap} locations)")


#: Size bands of the OPLib tables (nodes, start and end included).
BANDS = ((0, 100), (100, 200), (200, 401))


def oplib_rows(args) -> list[dict]:
    """The OPLib rows of ``known_values.csv`` in ``--min-nodes``..``--max-nodes``, at most
    ``--sample`` per size band (a seeded random choice)."""
    with open(args.op_dir / "known_values.csv", newline="") as handle:
        known = [
            row
            for row in csv.DictReader(handle)
            if row["set"].startswith("oplib")
            and args.min_nodes <= int(row["n_nodes"]) <= args.max_nodes
        ]
    if args.sample is None:
        return known
    rng = np.random.default_rng(0)
    chosen = []
    for low, high in BANDS:
        band = [row for row in known if low <= int(row["n_nodes"]) < high]
        picked = rng.choice(len(band), min(args.sample, len(band)), replace=False) if band else []
        chosen += [band[k] for k in sorted(picked)]
    return chosen


def ea4op_scores(op_dir: Path) -> dict[str, float]:
    """Score of the EA4OP tour shipped with OPLib, by instance file name (recomputed);
    without the three tours made for the scores gen3 had before 2020."""
    with open(op_dir / "oplib" / "ea4op_solutions_check.csv", newline="") as handle:
        return {
            Path(row["instance"]).name: float(row["route_score_recomputed"])
            for row in csv.DictReader(handle)
            if row["header_consistent_with_current_instance"] == "yes"
        }


def cli_solve(
    path: Path, time_limit: float, seed: int, workers: int = 1
) -> tuple[float, float, dict]:
    """``python -m cachetraj solve PATH --method heuristic --json`` in a fresh process:
    ``(score, process seconds, stats)``. The process imports the package this script runs
    (``PYTHONPATH`` as given)."""
    command = [sys.executable, "-m", "cachetraj", "solve", str(path), "--method", "heuristic"]
    command += ["--time-limit", f"{time_limit:g}", "--seed", str(seed), "--json"]
    if workers > 1:
        command += ["--workers", str(workers)]
    began = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, check=True)
    record = json.loads(done.stdout)
    return float(record["score"]), time.perf_counter() - began, record["stats"]


class Baseline:
    """The ``heuristic`` of another copy of the package (``--baseline FOLDER``, e.g. a
    ``git archive`` of main), in one worker process that this script starts on itself
    with ``--worker``: warm, so its runs are in-process runs beside this one's."""

    def __init__(self, folder: Path) -> None:
        env = {**os.environ, "PYTHONPATH": str(folder)}
        command = [sys.executable, str(Path(__file__).resolve()), "--worker"]
        self.process = subprocess.Popen(
            command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env
        )

    def solve(self, path: Path, time_limit: float, seed: int) -> tuple[float, float]:
        """``(score, seconds)`` of the baseline's heuristic on an OPLib file."""
        self.process.stdin.write(json.dumps([str(path), time_limit, seed]) + "\n")
        self.process.stdin.flush()
        answer = json.loads(self.process.stdout.readline())
        return answer["score"], answer["seconds"]

    def close(self) -> None:
        self.process.stdin.close()
        self.process.wait()


def serve_worker() -> None:
    """The ``--worker`` loop: one ``[path, time limit, seed]`` JSON line in, one result out."""
    warm_up()
    print(json.dumps({"ready": True}), flush=True)
    for line in sys.stdin:
        path, time_limit, seed = json.loads(line)
        instance = read_oplib(Path(path))
        _ = instance.times
        result = solve(instance, "heuristic", time_limit=time_limit, seed=seed)
        score = check_result(instance, result).score
        print(json.dumps({"score": score, "seconds": result.runtime_s}), flush=True)


def oplib_entries(args, path: Path, instance: Instance, run: int, baseline) -> list[tuple]:
    """``(method, score, seconds)`` of every method run on one instance, for one seed."""
    result = solve(instance, "heuristic", time_limit=args.time, seed=run)
    entries = [("heuristic", check_result(instance, result).score, result.runtime_s)]
    if args.long_time:
        result = solve(instance, "heuristic", time_limit=args.long_time, seed=run)
        score = check_result(instance, result).score
        entries.append((f"heuristic@{args.long_time:g}s", score, result.runtime_s))
    if args.cli:
        score, seconds, _ = cli_solve(path, args.time, run)
        entries.append(("heuristic-cli", score, seconds))
    if baseline is not None:
        entries.append(("baseline", *baseline.solve(path, args.time, run)))
    if args.workers:
        label = f"heuristic-w{args.workers}"
        for seconds in (args.time, args.long_time):
            if seconds:
                result = solve(
                    instance, "heuristic", time_limit=seconds, seed=run, workers=args.workers
                )
                score = check_result(instance, result).score
                suffix = "" if seconds == args.time else f"@{seconds:g}s"
                entries.append((label + suffix, score, result.runtime_s))
        if args.cli:
            score, seconds, _ = cli_solve(path, args.time, run, args.workers)
            entries.append((f"{label}-cli", score, seconds))
    if not args.no_pyvrp:
        found = pyvrp_solve(instance, args.time, run)
        if found is not None:
            entries.append(("pyvrp", *found))
    return entries


def run_oplib(args) -> None:
    warm_up()
    ea4op = ea4op_scores(args.op_dir)
    baseline = None
    if args.baseline is not None:
        baseline = Baseline(args.baseline)
        baseline.process.stdout.readline()  # compiled and warm
    rows = []
    for row in tqdm(oplib_rows(args), desc="OPLib instances"):
        path = args.op_dir / row["instance"]
        instance = read_oplib(path)
        _ = instance.times  # built once, outside every method's clock
        best, proven = float(row["best_known"]), row["proven_optimal"] == "true"
        name = Path(row["instance"]).name
        for run in range(args.runs):
            entries = oplib_entries(args, path, instance, run, baseline)
            if run == 0 and name in ea4op:
                entries.append(("ea4op-shipped", ea4op[name], float("nan")))
            for method, score, seconds in entries:
                if proven and score > best + 1e-6:
                    raise AssertionError(f"{method} beats the proven optimum of {name}")
                rows.append(
                    {
                        "instance": name,
                        "generation": row["set"].removeprefix("oplib_"),
                        "nodes": instance.n,
                        "method": method,
                        "run": run,
                        "score": score,
                        "best_known": best,
                        "proven": proven,
                        "gap_pct": round(100 * max(0.0, best - score) / best, 4),
                        "seconds": round(seconds, 4),
                    }
                )
    if baseline is not None:
        baseline.close()
    write_csv(rows, args.results / f"heuristics_oplib{args.tag}.csv")
    print_oplib_summary(rows, args)


def print_oplib_summary(rows: list[dict], args) -> None:
    """Mean and worst gap to the published value per size band and method."""
    print(
        f"\nGap to the published value, OPLib, {args.min_nodes}-{args.max_nodes} nodes, "
        f"{args.time:g} s per run, {args.runs} run(s) each (heuristic-cli: a fresh process, "
        "seconds = the whole process; ea4op-shipped: the tours shipped with OPLib)"
    )
    header = f"{'nodes':>9} {'method':<16} {'mean gap %':>10} {'worst %':>8} {'mean s':>7}"
    print(f"{header} {'count':>6} {'proven':>7}")
    for low, high in BANDS:
        for method in dict.fromkeys(r["method"] for r in rows):
            chosen = [r for r in rows if r["method"] == method and low <= r["nodes"] < high]
            if chosen:
                gaps = [r["gap_pct"] for r in chosen]
                proven = sum(r["proven"] for r in chosen)
                seconds = np.mean([r["seconds"] for r in chosen])
                print(
                    f"{f'{low}-{high - 1}':>9} {method:<16} {np.mean(gaps):>10.3f} "
                    f"{np.max(gaps):>8.3f} {seconds:>7.2f} {len(chosen):>6} {proven:>7}"
                )


def write_csv(rows: list[dict], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {path}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[50, 80])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--budgets", type=float, nargs="+", default=[2, 4, 6, 8, 10, 12, 14, 16])
    parser.add_argument("--time", type=float, default=None, help="seconds per heuristic run")
    parser.add_argument(
        "--runs", type=int, default=1, help="runs (seeds) of heuristic and PyVRP per instance"
    )
    parser.add_argument("--exact-time", type=float, default=120.0)
    parser.add_argument(
        "--long-time", type=float, default=None, help="also run heuristic and PyVRP this long"
    )
    parser.add_argument("--oplib", action="store_true")
    parser.add_argument("--op-dir", type=Path, default=OP_DIR, help="the OP benchmark folder")
    parser.add_argument("--min-nodes", type=int, default=0, help="smallest OPLib instance run")
    parser.add_argument("--max-nodes", type=int, default=400, help="largest OPLib instance run")
    parser.add_argument("--sample", type=int, default=None, help="OPLib instances per band")
    parser.add_argument("--cli", action="store_true", help="OPLib: also through the CLI")
    parser.add_argument(
        "--baseline", type=Path, default=None, help="OPLib: also this copy of the package"
    )
    parser.add_argument("--no-pyvrp", action="store_true", help="OPLib: leave PyVRP out")
    parser.add_argument(
        "--workers", type=int, help="OPLib: also the heuristic with this many workers"
    )
    parser.add_argument("--tag", default="", help="OPLib: suffix of the CSV name")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument(
        "--summary", type=Path, default=None, help="OPLib: print the tables of this CSV only"
    )
    parser.add_argument("--large", action="store_true")
    parser.add_argument("--large-sizes", type=int, nargs="+", default=[1000, 10000])
    parser.add_argument("--large-budgets", type=float, nargs="+", default=[4, 8, 16])
    parser.add_argument("--greedy-cap", type=int, default=2000)
    parser.add_argument("--results", type=Path, default=RESULTS, help="folder for the CSVs")
    args = parser.parse_args()
    if args.worker:
        serve_worker()
    elif args.large:
        args.time = 10.0 if args.time is None else args.time
        run_large(args)
    elif args.oplib and args.summary is not None:
        args.time = 1.0 if args.time is None else args.time
        with open(args.summary, newline="") as handle:
            rows = [
                {
                    **row,
                    "nodes": int(row["nodes"]),
                    "gap_pct": float(row["gap_pct"]),
                    "seconds": float(row["seconds"]),
                    "proven": row["proven"] == "True",
                }
                for row in csv.DictReader(handle)
            ]
        print_oplib_summary(rows, args)
    elif args.oplib:
        args.time = 1.0 if args.time is None else args.time
        run_oplib(args)
    else:
        args.time = 0.5 if args.time is None else args.time
        run_paper(args)


if __name__ == "__main__":
    main()
