"""The paper's experiment (Fig. 2): greedy against the exact method on random instances.

For every seed and budget ``D_max`` one instance of :func:`cachetraj.generate.paper_instance`
is solved by the paper's greedy and by the exact method (one row per engine, the HiGHS
lazy-cut loop by default; each solve capped by ``--time-limit``). Every tour is checked.
Printed per ``D_max``: mean score, run time, visited locations (depot included) and journey
time, the greedy's gap to the best exact tour, the exact method's own bound gap and how many
solves were proven optimal. One CSV row per solve goes to ``--out``.

Usage::

    python benchmarks/bench_paper.py --seeds 3 --time-limit 60
    python benchmarks/bench_paper.py --engines highs-loop,scip --n 80 --budgets 2,6,10
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import pandas as pd
from tqdm import tqdm

from cachetraj import check_result, solve
from cachetraj.generate import paper_instance

DEFAULT_OUT = Path(__file__).resolve().parent / "results" / "bench_paper.csv"
FIELDS = [
    "seed",
    "n",
    "budget",
    "method",
    "status",
    "score",
    "bound",
    "bound_gap",
    "length",
    "visited",
    "runtime_s",
    "rounds",
    "cuts",
]


def run(n: int, budgets: list[float], seeds: int, engines: list[str], time_limit: float):
    """Solve every (seed, budget) instance with the greedy and each exact engine."""
    rows = []
    jobs = [(seed, budget) for seed in range(seeds) for budget in budgets]
    for seed, budget in tqdm(jobs, desc="instances", unit="inst"):
        instance = paper_instance(n, budget, seed=seed)
        results = [solve(instance, "greedy")]
        for engine in engines:
            results.append(solve(instance, "exact", engine=engine, time_limit=time_limit))
        for result in results:
            check_result(instance, result)
            rows.append(
                {
                    "seed": seed,
                    "n": n,
                    "budget": budget,
                    "method": result.method,
                    "status": result.status,
                    "score": result.score,
                    "bound": result.bound,
                    "bound_gap": result.gap,
                    "length": result.length,
                    "visited": result.visited,
                    "runtime_s": result.runtime_s,
                    "rounds": result.stats.get("rounds"),
                    "cuts": result.stats.get("cuts", 0) + result.stats.get("root_cuts", 0),
                }
            )
    return pd.DataFrame(rows, columns=FIELDS)


def summary(frame: pd.DataFrame) -> pd.DataFrame:
    """Means per budget and method, with the gap to the best exact tour of each instance."""
    exact = frame[frame["method"].str.startswith("exact")]
    best = exact.groupby(["seed", "budget"])["score"].max().rename("best_exact")
    frame = frame.join(best, on=["seed", "budget"])
    frame["gap_to_exact"] = (frame["best_exact"] - frame["score"]) / frame["best_exact"]
    frame["proven"] = frame["status"] == "optimal"
    table = frame.groupby(["budget", "method"]).agg(
        score=("score", "mean"),
        time_s=("runtime_s", "mean"),
        max_time_s=("runtime_s", "max"),
        visited=("visited", "mean"),
        journey_min=("length", "mean"),
        gap_to_exact_pct=("gap_to_exact", "mean"),
        bound_gap_pct=("bound_gap", "mean"),
        proven=("proven", "sum"),
        solves=("proven", "size"),
    )
    for column in ("gap_to_exact_pct", "bound_gap_pct"):
        table[column] *= 100
    return table


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--n", type=int, default=50, help="locations besides the depot")
    parser.add_argument(
        "--budgets", default="2,4,6,8,10,12,14,16", help="comma-separated D_max in minutes"
    )
    parser.add_argument("--seeds", type=int, default=3, help="instances per budget")
    parser.add_argument("--engines", default="highs-loop", help="comma-separated exact engines")
    parser.add_argument("--time-limit", type=float, default=60.0, help="seconds per exact solve")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="CSV of every solve")
    parser.add_argument("--force", action="store_true", help="overwrite --out if it exists")
    args = parser.parse_args(argv)
    if args.out.exists() and not args.force:
        print(f"{args.out} exists; pass --force to overwrite it", file=sys.stderr)
        return 2
    budgets = [float(b) for b in args.budgets.split(",")]
    engines = [e.strip() for e in args.engines.split(",") if e.strip()]

    frame = run(args.n, budgets, args.seeds, engines, args.time_limit)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    frame.to_csv(args.out, index=False, quoting=csv.QUOTE_MINIMAL)
    print(f"n = {args.n}, {args.seeds} seeds, exact capped at {args.time_limit:g} s per solve")
    with pd.option_context("display.width", 160, "display.float_format", "{:.2f}".format):
        print(summary(frame).to_string())
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
