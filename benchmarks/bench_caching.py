"""Caching co-design benchmark: exact joint solves, heuristic gaps, co-design gain.

Instances: the paper's topology (depot at (0, 0), locations N(0, 1) restricted to [-1, 1] km,
scores N(5, 2.5) restricted to [0, 10] used as demand, 70 km/h) with a Zipf catalogue
(equal sizes, exponent 0.8, locality 0.5 / 1.0) and a capacity given as a fraction of the
catalogue. The budget is set so that the paper's greedy, maximising the number of locations
(unit scores), visits a given fraction of them (``--fit``): a third to two thirds.

Per instance: ``exact`` with the location form (reward cuts separated in SCIP, the default)
and, side by side, with the pair form of earlier releases (``--forms``): time, status, gap;
the heuristics ``joint``, ``alternating`` and ``most-popular`` with ``--heuristic-time``
seconds each (in this process, compiled code loaded before any clock), and with ``--cli``
``joint`` through ``cachetraj solve`` in a fresh process as a user runs it; each as a gap to
the best reward found (the proven optimum where there is one); the co-design gain of that
best pair over ``most-popular``. Prints a table and a summary, writes a CSV.

    python benchmarks/bench_caching.py --grid paper --n 30 50 --files 20 100 --seeds 1
    python benchmarks/bench_caching.py --grid large --time-limit 300   # n = 80, F = 500

With ``--optima`` CSVs of earlier runs, the exact solves are skipped and the heuristics are
measured against the optima proven there (the best reward found there or now elsewhere):

    python benchmarks/bench_caching.py --optima benchmarks/results/bench_caching_paper_3seeds.csv
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from cachetraj import paper_instance
from cachetraj.caching import solve_caching, zipf_catalogue
from cachetraj.caching.check import check_caching_result
from cachetraj.check import check_result
from cachetraj.heuristics.greedy import greedy_tour
from cachetraj.heuristics.ils import warm_up

#: heuristics run in process, each with the same time
HEURISTICS = ("joint", "alternating", "most-popular")

#: --grid presets: locations, files
GRIDS = {"paper": ([30, 50], [20, 100]), "large": ([80], [500])}


def budget_for(n: int, seed: int, fit: float) -> float:
    """Budget (minutes) at which the unit-score greedy visits ``fit`` of the locations."""
    target = int(np.ceil(fit * n))
    low, high = 0.0, 60.0
    for _ in range(40):
        budget = 0.5 * (low + high)
        instance = paper_instance(n, budget, seed=seed)
        unit = instance.with_scores(np.ones(instance.n))
        visited = len(set(greedy_tour(unit))) - 1  # the depot does not count
        low, high = (budget, high) if visited < target else (low, budget)
    return high


def grid_problem(n: int, files: int, capacity: float, fit: float, locality: float, seed: int):
    """The instance, its Zipf catalogue and the budget of one grid point."""
    budget = budget_for(n, seed, fit)
    instance = paper_instance(n, budget, seed=seed)
    catalogue = zipf_catalogue(
        instance,
        files=files,
        exponent=0.8,
        locality=locality,
        capacity_fraction=capacity,
        seed=seed,
    )
    return instance, catalogue, budget


def point_row(n: int, files: int, capacity: float, fit: float, locality: float, seed: int):
    """The CSV columns that name a grid point."""
    return {
        "n": n,
        "files": files,
        "capacity": capacity,
        "fit": round(fit, 4),
        "locality": locality,
        "seed": seed,
    }


def run_one(
    n: int,
    files: int,
    capacity: float,
    fit: float,
    locality: float,
    seed: int,
    *,
    time_limit: float,
    forms: list[str],
    heuristic_time: float,
    cli: bool,
    known: dict | None = None,
) -> dict:
    instance, catalogue, budget = grid_problem(n, files, capacity, fit, locality, seed)
    row = point_row(n, files, capacity, fit, locality, seed) | {"budget_min": round(budget, 3)}
    results = {}
    for form in forms:
        results[form] = solve_caching(
            instance, catalogue, time_limit=time_limit, seed=seed, rewards=form
        )
    for method in HEURISTICS:
        results[method] = solve_caching(
            instance, catalogue, method=method, seed=seed, time_limit=heuristic_time
        )
    for result in results.values():
        check_result(instance, result)
        check_caching_result(instance, catalogue, result)
    for form in forms:
        exact = results[form]
        row.update(
            {
                f"{form}_status": exact.status,
                f"{form}_s": round(exact.runtime_s, 2),
                f"{form}_reward": round(exact.score, 4),
                f"{form}_gap_pct": round(100 * exact.gap, 3),
                f"{form}_nodes": exact.stats.get("nodes"),
            }
        )
    proven = [results[form].score for form in forms if results[form].status == "optimal"]
    best = max(result.score for result in results.values())
    if known is not None:  # an earlier run's exact solve of this point
        if known["optimum"] is not None:
            proven.append(known["optimum"])
        best = max(best, known["best"])
    row["optimum"] = round(proven[0], 4) if proven else None
    best = proven[0] if proven else best
    scores = {label: results[label].score for label in HEURISTICS}
    if cli:
        scores["joint-cli"] = _cli_joint(
            n, files, capacity, locality, seed, budget, catalogue, heuristic_time
        )
    for label, score in scores.items():
        row[f"{label}_gap_pct"] = round(100 * (best - score) / best, 3) if best else 0.0
    popular = results["most-popular"].score
    row["gain_pct"] = round(100 * (best - popular) / popular, 2) if popular else None
    return row


def zipf_scenario(name, n, seed, budget, capacity, files, locality, **zipf) -> str:
    """A scenario file that generates ``paper_instance(n, budget, seed)`` (70 km/h) and its
    Zipf catalogue (exponent 0.8; ``zipf``: further keys of the ``zipf`` table, e.g.
    ``requests``), as the benchmarks generate them in process."""
    extra = "".join(f", {key} = {json.dumps(value)}" for key, value in zipf.items())
    return f"""name = "{name}"
[uav]
speed_kmh = 70.0
budget_min = {budget!r}
[locations]
generate = {{ model = "paper", n = {n}, seed = {seed} }}
[caching]
capacity_fraction = {capacity!r}
zipf = {{ files = {files}, exponent = 0.8, locality = {locality!r}, seed = {seed}{extra} }}
"""


def _cli_joint(n, files, capacity, locality, seed, budget, catalogue, time_limit) -> float:
    """``joint`` through the command line in a fresh process, on a scenario file that
    generates the same instance and catalogue (checked)."""
    text = zipf_scenario("bench", n, seed, budget, capacity, files, locality)
    from cachetraj import load_scenario

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "bench.toml"
        path.write_text(text)
        scenario = load_scenario(path)
        same = (
            np.array_equal(np.asarray(scenario.catalogue.weights), np.asarray(catalogue.weights))
            and scenario.catalogue.capacity == catalogue.capacity
        )
        if not same:
            raise RuntimeError("the scenario file does not generate the benchmark's catalogue")
        command = [
            sys.executable,
            "-m",
            "cachetraj.cli",
            "solve",
            str(path),
            "--method",
            "joint",
            "--time-limit",
            str(time_limit),
            "--json",
        ]
        out = subprocess.run(command, capture_output=True, text=True, check=True).stdout
    return float(json.loads(out)["score"])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument(
        "--grid",
        choices=sorted(GRIDS),
        default="paper",
        help="preset locations x files (paper: 30, 50 x 20, 100; large: 80 x 500)",
    )
    parser.add_argument("--n", type=int, nargs="+", help="locations (overrides --grid)")
    parser.add_argument("--files", type=int, nargs="+", help="files (overrides --grid)")
    parser.add_argument("--capacity", type=float, nargs="+", default=[0.05, 0.2, 0.5])
    parser.add_argument("--fit", type=float, nargs="+", default=[1 / 3, 2 / 3])
    parser.add_argument("--locality", type=float, nargs="+", default=[0.5, 1.0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--time-limit", type=float, default=60.0, help="seconds per exact solve")
    parser.add_argument(
        "--forms",
        nargs="+",
        default=["location", "pairs"],
        choices=["location", "pairs"],
        help="reward forms of the exact model",
    )
    parser.add_argument("--heuristic-time", type=float, default=1.0, help="seconds per heuristic")
    parser.add_argument("--cli", action="store_true", help="also run joint through the CLI")
    parser.add_argument(
        "--optima",
        type=Path,
        nargs="+",
        help="CSVs of earlier runs: no exact solves, heuristics against their optima",
    )
    parser.add_argument(
        "--out", type=Path, default=Path(__file__).parent / "results" / "bench_caching.csv"
    )
    args = parser.parse_args(argv)
    known = read_optima(args.optima) if args.optima else None
    forms = [] if known is not None else args.forms
    sizes, catalogues = GRIDS[args.grid]
    grid = list(
        itertools.product(
            args.n or sizes,
            args.files or catalogues,
            args.capacity,
            args.fit,
            args.locality,
            args.seeds,
        )
    )
    print(f"compiled code loaded in {warm_up():.1f} s (before any clock)")
    rows = []
    began = time.perf_counter()
    for point in tqdm(grid, desc="caching instances"):
        if known is not None and _key(*point) not in known:
            continue  # no earlier solve to measure against
        rows.append(
            run_one(
                *point,
                time_limit=args.time_limit,
                forms=forms,
                heuristic_time=args.heuristic_time,
                cli=args.cli,
                known=None if known is None else known[_key(*point)],
            )
        )
        _write(rows, args.out)  # after every instance: a long run keeps what it measured
    print_table(rows, forms)
    print(f"\n{len(rows)} instances in {time.perf_counter() - began:.0f} s; CSV: {args.out}")
    return 0


def _key(n, files, capacity, fit, locality, seed) -> tuple:
    return int(n), int(files), float(capacity), round(float(fit), 4), float(locality), int(seed)


def read_optima(paths: list[Path]) -> dict[tuple, dict]:
    """Per grid point of earlier runs: the proven optimum (``None`` if none proved it) and
    the best reward found by any method."""
    known: dict[tuple, dict] = {}
    for path in paths:
        with open(path, newline="") as handle:
            for row in csv.DictReader(handle):
                point = [row[k] for k in ("n", "files", "capacity", "fit", "locality", "seed")]
                entry = known.setdefault(_key(*point), {"optimum": None, "best": 0.0})
                for key, value in row.items():
                    if key.endswith("_reward") and value:
                        entry["best"] = max(entry["best"], float(value))
                        form = key[: -len("_reward")]
                        if row.get(f"{form}_status") == "optimal":
                            entry["optimum"] = float(value)
    return known


def _write(rows: list[dict], out: Path) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def print_table(rows: list[dict], forms: list[str]) -> None:
    heuristics = [key[: -len("_gap_pct")] for key in rows[0] if key.endswith("_gap_pct")]
    heuristics = [label for label in heuristics if label not in forms]
    columns = [
        ("n", "n"),
        ("files", "F"),
        ("capacity", "cap"),
        ("fit", "fit"),
        ("locality", "loc"),
        ("seed", "seed"),
    ]
    for form in forms:
        columns += [(f"{form}_status", form), (f"{form}_s", "s"), (f"{form}_gap_pct", "gap %")]
    columns += [(f"{label}_gap_pct", f"{label} %") for label in heuristics]
    columns.append(("gain_pct", "gain %"))
    text = [[head for _, head in columns]]
    for row in rows:
        text.append([_cell(row[key]) for key, _ in columns])
    widths = [max(len(line[k]) for line in text) for k in range(len(columns))]
    for line in text:
        print("  ".join(cell.rjust(width) for cell, width in zip(line, widths, strict=True)))
    print()
    for form in forms:
        times = [row[f"{form}_s"] for row in rows if row[f"{form}_status"] == "optimal"]
        gaps = [row[f"{form}_gap_pct"] for row in rows]
        print(
            f"exact ({form}): proven {len(times)} of {len(rows)}"
            + (
                f", time median {np.median(times):.1f} s, max {np.max(times):.1f} s"
                if times
                else ""
            )
            + f"; gap mean {np.mean(gaps):.2f} %, max {np.max(gaps):.2f} %"
        )
    proven = [row for row in rows if row["optimum"] is not None]
    for label in heuristics:
        values = [row[f"{label}_gap_pct"] for row in proven]
        if values:
            print(
                f"{label}: gap to the proven optimum on {len(values)} instances: mean "
                f"{np.mean(values):.3f} %, worst {np.max(values):.3f} %"
            )
    below = [row for row in rows if row["joint_gap_pct"] > row["most-popular_gap_pct"] + 1e-9]
    print(f"joint below most-popular on {len(below)} of {len(rows)} instances")
    gains = [row["gain_pct"] for row in rows if row["gain_pct"] is not None]
    print(f"co-design gain over most-popular: mean {np.mean(gains):.2f} %, max {max(gains):.2f} %")


def _cell(value) -> str:
    if isinstance(value, float):
        return f"{value:.2f}"
    return str(value)


if __name__ == "__main__":
    raise SystemExit(main())
