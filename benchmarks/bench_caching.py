"""Caching co-design benchmark: exact joint solves, heuristic gaps, co-design gain.

Instances: the paper's topology (depot at (0, 0), locations N(0, 1) restricted to [-1, 1] km,
scores N(5, 2.5) restricted to [0, 10] used as demand, 70 km/h) with a Zipf catalogue
(equal sizes, exponent 0.8, locality ``--locality``) and a capacity given as a fraction of the
catalogue. The budget is set so that the paper's greedy, maximising the number of locations
(unit scores), visits a given fraction of them (``--fit``): a third to two thirds.

Per instance: ``exact`` (SCIP branch-and-cut on the joint model) time, status and gap; the
alternating heuristic (ILS tours, and greedy tours) and the two baselines (most popular
files, then an ILS or a greedy tour), each as a gap to the best reward found (the exact one
when proven); the co-design gain of that best pair over the most-popular baseline. Prints
a table, writes a CSV.

    python benchmarks/bench_caching.py                      # the default grid
    python benchmarks/bench_caching.py --n 30 --files 20 --capacity 0.2 --seeds 1 2 3
"""

from __future__ import annotations

import argparse
import csv
import itertools
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from cachetraj import paper_instance
from cachetraj.caching import solve_caching, zipf_catalogue
from cachetraj.caching.check import check_caching_result
from cachetraj.check import check_result
from cachetraj.heuristics.greedy import greedy_tour

#: method label -> (caching method, options)
HEURISTICS = {
    "alternating": ("alternating", {}),
    "alternating-greedy": ("alternating", {"tour_method": "greedy"}),
    "most-popular": ("most-popular", {}),
    "greedy": ("greedy", {}),
}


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


def run_one(
    n: int, files: int, capacity: float, fit: float, locality: float, seed: int, time_limit: float
) -> dict:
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
    row = {
        "n": n,
        "files": files,
        "capacity": capacity,
        "fit": fit,
        "locality": locality,
        "seed": seed,
        "budget_min": round(budget, 3),
    }
    results = {"exact": solve_caching(instance, catalogue, time_limit=time_limit, seed=seed)}
    for label, (method, options) in HEURISTICS.items():
        results[label] = solve_caching(instance, catalogue, method=method, seed=seed, **options)
    for result in results.values():
        check_result(instance, result)
        check_caching_result(instance, catalogue, result)
    exact = results["exact"]
    row.update(
        exact_status=exact.status,
        exact_s=round(exact.runtime_s, 2),
        exact_reward=round(exact.score, 4),
        exact_gap_pct=round(100 * exact.gap, 2),
        nodes=exact.stats.get("nodes"),
        visited=exact.visited - 1,
        cached=len(exact.cache),
    )
    # best known reward: the exact one, unless a time-limited exact solve was beaten
    best = max(result.score for result in results.values())
    for label in HEURISTICS:
        result = results[label]
        row[f"{label}_gap_pct"] = round(100 * (best - result.score) / best, 2) if best else 0.0
        row[f"{label}_s"] = round(result.runtime_s, 2)
    popular = results["most-popular"].score
    row["gain_pct"] = round(100 * (best - popular) / popular, 2) if popular else None
    return row


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--n", type=int, nargs="+", default=[30, 40, 50], help="locations")
    parser.add_argument("--files", type=int, nargs="+", default=[20, 50, 100])
    parser.add_argument("--capacity", type=float, nargs="+", default=[0.05, 0.2, 0.5])
    parser.add_argument("--fit", type=float, nargs="+", default=[1 / 3, 2 / 3])
    parser.add_argument("--locality", type=float, nargs="+", default=[0.5, 1.0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1])
    parser.add_argument("--time-limit", type=float, default=60.0, help="seconds per exact solve")
    parser.add_argument(
        "--out", type=Path, default=Path(__file__).parent / "results" / "bench_caching.csv"
    )
    args = parser.parse_args(argv)
    grid = list(
        itertools.product(args.n, args.files, args.capacity, args.fit, args.locality, args.seeds)
    )
    rows = []
    began = time.perf_counter()
    for point in tqdm(grid, desc="caching instances"):
        rows.append(run_one(*point, args.time_limit))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print_table(rows)
    print(f"\n{len(rows)} instances in {time.perf_counter() - began:.0f} s; CSV: {args.out}")
    return 0


def print_table(rows: list[dict]) -> None:
    columns = [
        ("n", "n"),
        ("files", "F"),
        ("capacity", "cap"),
        ("fit", "fit"),
        ("locality", "loc"),
        ("seed", "seed"),
        ("visited", "vis"),
        ("exact_status", "exact"),
        ("exact_s", "time s"),
        ("exact_gap_pct", "gap %"),
        ("alternating_gap_pct", "alt %"),
        ("alternating-greedy_gap_pct", "alt-gr %"),
        ("most-popular_gap_pct", "pop %"),
        ("greedy_gap_pct", "greedy %"),
        ("gain_pct", "gain %"),
    ]
    text = [[head for _, head in columns]]
    for row in rows:
        text.append([_cell(row[key]) for key, _ in columns])
    widths = [max(len(line[k]) for line in text) for k in range(len(columns))]
    for line in text:
        print("  ".join(cell.rjust(width) for cell, width in zip(line, widths, strict=True)))
    solved = [row for row in rows if row["exact_status"] == "optimal"]
    print(f"\nproven optimal: {len(solved)} of {len(rows)}")
    for key, label in (
        ("alternating_gap_pct", "alternating (ILS tours)"),
        ("alternating-greedy_gap_pct", "alternating (greedy tours)"),
        ("most-popular_gap_pct", "most-popular (ILS tour)"),
        ("greedy_gap_pct", "most-popular + greedy"),
        ("gain_pct", "co-design gain over most-popular"),
    ):
        values = [row[key] for row in rows if row[key] is not None]
        print(f"mean {label}: {np.mean(values):.2f} % (max {np.max(values):.2f} %)")


def _cell(value) -> str:
    if isinstance(value, float):
        return f"{value:.2f}"
    return str(value)


if __name__ == "__main__":
    raise SystemExit(main())
