"""The ``heuristic`` method at 0.5 s through the CLI (a fresh process each run) beside the
same call in a warm process, on the paper's 80-location instances with a proven optimum.

    PYTHONPATH=. python benchmarks/bench_cli_heuristic.py --instances 10

The CLI loads the compiled search before its clock starts (``stats.load_s``), so both columns
search for the same 0.5 s. Optima come from ``results/optima_paper.csv`` (SCIP, proven).
Writes ``results/bench_cli_heuristic.csv`` and prints the mean and worst gap of each.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from cachetraj import check_result, paper_instance, solve

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def instances(count: int) -> list[dict]:
    """Rows of the 80-location optima whose budget leaves some location out."""
    with open(HERE / "results" / "optima_paper.csv") as handle:
        rows = [r for r in csv.DictReader(handle) if r["n"] == "80" and r["status"] == "optimal"]
    rows = [r for r in rows if float(r["budget"]) <= 10]  # larger budgets visit everything
    return rows[:count]


def cli_run(row: dict, time_limit: float, seed: int, folder: Path) -> dict:
    scenario = folder / f"paper80-{row['seed']}-{row['budget']}.toml"
    scenario.write_text(
        f'name = "paper80"\n[uav]\nbudget_min = {row["budget"]}\nstart = "depot"\n'
        f'[locations]\ngenerate = {{ model = "paper", n = 80, seed = {row["seed"]} }}\n'
    )
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    }
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "cachetraj",
            "solve",
            str(scenario),
            "--method",
            "heuristic",
            "--time-limit",
            str(time_limit),
            "--seed",
            str(seed),
            "--json",
        ],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    return json.loads(done.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--instances", type=int, default=10)
    parser.add_argument("--time", type=float, default=0.5)
    args = parser.parse_args()
    rows = []
    solve(paper_instance(12, 2, seed=0), "heuristic", max_iterations=2)  # warm this process
    with tempfile.TemporaryDirectory() as folder:
        for k, row in enumerate(instances(args.instances)):
            optimum = float(row["score"])
            instance = paper_instance(80, float(row["budget"]), seed=int(row["seed"]))
            warm = solve(instance, "heuristic", time_limit=args.time, seed=k)
            check_result(instance, warm)
            cli = cli_run(row, args.time, k, Path(folder))
            for where, score, stats in (
                ("in-process", warm.score, dict(warm.stats)),
                ("cli", cli["score"], cli["stats"]),
            ):
                rows.append(
                    {
                        "seed": row["seed"],
                        "budget": row["budget"],
                        "where": where,
                        "score": round(score, 6),
                        "optimum": round(optimum, 6),
                        "gap_pct": round(100 * max(0.0, optimum - score) / optimum, 4),
                        "iterations": stats["iterations"],
                        "load_s": round(stats.get("load_s", 0.0), 3),
                    }
                )
    out = HERE / "results" / "bench_cli_heuristic.csv"
    with open(out, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"heuristic at {args.time:g} s, {len(rows) // 2} paper instances n = 80 (gap to optimum)")
    for where in ("in-process", "cli"):
        mine = [r for r in rows if r["where"] == where]
        gaps = [r["gap_pct"] for r in mine]
        iterations = sorted(r["iterations"] for r in mine)
        print(
            f"  {where:10s}: mean gap {sum(gaps) / len(gaps):.3f} %, worst {max(gaps):.3f} %, "
            f"median iterations {iterations[len(iterations) // 2]}"
        )


if __name__ == "__main__":
    main()
