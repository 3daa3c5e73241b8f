"""The exact method beyond its model's size limit, through the CLI: time, memory, bound, gap.

Where the exact model would be over ``CACHETRAJ_ARC_LIMIT`` arcs (two million: about 1 400
locations a budget does not prune), the ``exact`` method returns the ``heuristic`` tour of
its time limit with the degree bound (:mod:`cachetraj.solvers.degree_bound`). Each case is a
scenario of the paper's distribution (``--n`` locations, D_max ``--budget`` minutes, seed 1)
solved by ``cachetraj solve --method exact --time-limit T --json`` in a fresh process (the
machine code compiled once before, untimed, as after an installation); with ``--no-matrix``
also with ``CACHETRAJ_MATRIX_LIMIT`` below the dense matrix (the path of instances past the
matrix's cap; with times that obey the triangle inequality the matrix is not built either
way). Printed and written as CSV: status, score, bound, gap, the solve's own time, the
process's wall time and peak memory; each tour is re-checked here.

    python benchmarks/bench_exact_beyond.py --n 2000 10000 16000 --time-limit 60
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SCENARIO = """name = "beyond-{n}"
[uav]
speed_kmh = 70.0
budget_min = {budget}
start = "depot"
[locations]
generate = {{ model = "paper", n = {n}, seed = 1 }}
"""


def worker(path: Path, time_limit: float, matrix_limit: str | None) -> dict:
    """The CLI on ``path`` as this process's only child: its record, wall time, peak memory."""
    env = dict(os.environ)
    if matrix_limit:
        env["CACHETRAJ_MATRIX_LIMIT"] = matrix_limit
    command = [sys.executable, "-m", "cachetraj", "solve", str(path), "--method", "exact"]
    command += ["--time-limit", str(time_limit), "--json"]
    began = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, check=True, env=env)
    wall = time.perf_counter() - began
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    return {"wall_s": round(wall, 2), "peak_mb": round(peak, 1), "record": done.stdout}


def run_case(n: int, budget: float, time_limit: float, matrix_limit: str | None) -> dict:
    from cachetraj import check
    from cachetraj.io.scenario import load_scenario

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"beyond-{n}.toml"
        path.write_text(SCENARIO.format(n=n, budget=budget))
        command = [sys.executable, __file__, "--worker", str(path), str(time_limit)]
        command += [matrix_limit or ""]
        run = json.loads(subprocess.run(command, capture_output=True, text=True, check=True).stdout)
        instance = load_scenario(path).instance
    record = json.loads(run["record"])
    checked = check(instance, record["tour"])
    assert abs(checked.score - record["score"]) <= 1e-6 * max(1.0, checked.score)
    assert record["bound"] >= record["score"]
    return {
        "n": n,
        "budget_min": budget,
        "matrix_limit": matrix_limit or "default",
        "time_limit_s": time_limit,
        "status": record["status"],
        "score": round(record["score"], 3),
        "bound": round(record["bound"], 3),
        "gap_pct": round(100 * (record["bound"] - record["score"]) / record["bound"], 2),
        "bound_kind": record["stats"].get("bound_kind", "engine"),
        "bound_s": round(record["stats"].get("bound_s", float("nan")), 2),
        "solve_s": round(record["runtime_s"], 2),
        "wall_s": run["wall_s"],
        "peak_mb": run["peak_mb"],
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--n", type=int, nargs="+", default=[2000, 10000])
    parser.add_argument("--budget", type=float, default=8.0, help="D_max, minutes")
    parser.add_argument("--time-limit", type=float, default=60.0)
    parser.add_argument("--no-matrix", action="store_true", help="also without the matrix")
    parser.add_argument(
        "--out", type=Path, default=Path(__file__).parent / "results" / "exact_beyond.csv"
    )
    parser.add_argument("--worker", nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        path, limit, matrix_limit = args.worker
        print(json.dumps(worker(Path(path), float(limit), matrix_limit or None)))
        return 0
    from cachetraj.heuristics.ils import warm_up

    warm_up()  # compiled once here, so that no child's time includes it
    rows = []
    for n in args.n:
        for matrix_limit in [None, "100M"] if args.no_matrix else [None]:
            rows.append(run_case(n, args.budget, args.time_limit, matrix_limit))
            print(rows[-1], flush=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    header = "| " + " | ".join(rows[0]) + " |"
    print(header, "|" + "---|" * len(rows[0]), sep="\n")
    for row in rows:
        print("| " + " | ".join(str(value) for value in row.values()) + " |")
    print(f"CSV: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
