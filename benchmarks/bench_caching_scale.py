"""Caching co-design at scale: 1 000 x 10 000 and 10 000 x 100 000, sparse popularity.

Each case is the paper's topology (``paper_instance(n, budget, seed)``: depot at (0, 0),
locations N(0, 1) restricted to [-1, 1] km, scores N(5, 2.5) used as demand, 70 km/h) with
a Zipf catalogue in which every location requests only ``requests`` files (``zipf_catalogue(
..., requests=R)``, exponent 0.8, locality 0.5 or 1, equal sizes; stored sparse) and a cache
of 2 % of the catalogue. Every (case, method) runs in a fresh subprocess, which
compiles the tour search first (on-disk numba cache) and then times: generating the
instance and catalogue, the solve (``solve_caching`` with ``--time-limit``-sized limits,
the same for both methods), and the independent checks (``check_result`` and
``check_caching_result``). Peak memory is the subprocess's ``ru_maxrss`` (Python, imports and
all). Prints a table and writes ``results/bench_caching_scale.csv``.

``--cli`` measures what a user of the command line gets instead: each (case, method) is
``cachetraj solve SCENARIO --method M --time-limit T --json`` in a fresh process, on a
scenario file that generates the same instance and catalogue (``generate`` and ``zipf``
tables), with the wall time from launch to exit (imports, reading, generation, search and
output), the process's peak memory, and the independent checks run here on the tour and
cache it printed; the machine code is compiled once before, untimed, as after an
installation. ``--time-limit`` then sets T (default each case's own limit).

    python benchmarks/bench_caching_scale.py                  # the four cases (about 5 min)
    python benchmarks/bench_caching_scale.py --cases 1k       # only 1 000 x 10 000
    python benchmarks/bench_caching_scale.py --cli --cases 1k 10k   # through the CLI
    python benchmarks/bench_caching_scale.py --cli --cases 1k 10k \\
        --methods most-popular joint exact --time-limit 60   # exact: pair, bound, gap
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
from pathlib import Path

#: case name -> (n, files, requests per location, locality, cache share, budget min, time s)
CASES = {
    "1k": (1000, 10_000, 300, 0.5, 0.02, 8.0, 9.0),
    "1k-loc1": (1000, 10_000, 300, 1.0, 0.02, 8.0, 9.0),
    "10k": (10_000, 100_000, 200, 0.5, 0.02, 8.0, 55.0),
    "10k-loc1": (10_000, 100_000, 200, 1.0, 0.02, 8.0, 55.0),
}
METHODS = ("most-popular", "alternating")


def generate(case: str, seed: int):
    """The instance and the sparse Zipf catalogue of a case."""
    from cachetraj import paper_instance
    from cachetraj.caching import zipf_catalogue

    n, files, requests, locality, capacity, budget, _ = CASES[case]
    instance = paper_instance(n, budget, seed=seed)
    catalogue = zipf_catalogue(
        instance,
        files=files,
        requests=requests,
        exponent=0.8,
        locality=locality,
        capacity_fraction=capacity,
        seed=seed,
    )
    return instance, catalogue


def case_fields(case: str, seed: int, method: str, time_limit: float, catalogue) -> dict:
    """The leading fields of a row: the case, the method and its time limit."""
    n, files, requests, locality, _, budget, _ = CASES[case]
    return {
        "case": case,
        "n": n,
        "files": files,
        "requests": requests,
        "locality": locality,
        "capacity": int(round(catalogue.capacity)),
        "budget_min": budget,
        "seed": seed,
        "method": method,
        "time_limit_s": time_limit,
    }


def worker(case: str, method: str, seed: int) -> dict:
    """One (case, method) in this process: a dict of measurements."""
    import resource
    import time

    import numpy as np

    from cachetraj.caching import solve_caching
    from cachetraj.caching.check import check_caching_result
    from cachetraj.check import check_result

    time_limit = CASES[case][-1]
    warm_up_searches()  # before any clock

    began = time.perf_counter()
    instance, catalogue = generate(case, seed)
    generated = time.perf_counter()
    result = solve_caching(instance, catalogue, method=method, time_limit=time_limit, seed=seed)
    solved = time.perf_counter()
    check_result(instance, result)
    reward = check_caching_result(instance, catalogue, result)
    checked = time.perf_counter()
    return {
        **case_fields(case, seed, method, time_limit, catalogue),
        "generate_s": round(generated - began, 2),
        "solve_s": round(solved - generated, 2),
        "check_s": round(checked - solved, 2),
        "total_s": round(checked - began, 2),
        "peak_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        "reward": round(reward, 3),
        "bound": None if result.bound is None else round(result.bound, 3),
        "gap_pct": None if result.gap is None else round(100 * result.gap, 2),
        "visited": result.visited - 1,
        "cached": len(result.cache),
        "sparse": catalogue.is_sparse,
        "dense_matrix_built": instance.metric._matrix is not None,
        "rounds": result.stats.get("rounds"),
        "popularity_mb": round(
            sum(a.nbytes for a in (catalogue.popularity.data, catalogue.popularity.indices))
            / 2**20,
            1,
        ),
        "dense_popularity_mb": round(8 * catalogue.n_locations * catalogue.n_files / 2**20),
        "numpy": np.__version__,
    }


def warm_up_searches() -> None:
    """Compile (or load) both tour searches, the dense one and the large-instance one."""
    from cachetraj import paper_instance, solve

    warm = paper_instance(30, 4.0, seed=0)
    solve(warm, "heuristic", max_iterations=2)
    solve(warm, "heuristic", max_iterations=2, large=True)


def cli_worker(case: str, method: str, seed: int, time_limit: float) -> dict:
    """One (case, method) through ``cachetraj solve`` in a child process of this one (so that
    the children's peak memory is that process's alone): wall time and peak memory."""
    import resource
    import tempfile
    import time

    from bench_caching import zipf_scenario  # beside this file

    n, files, requests, locality, capacity, budget, _ = CASES[case]
    text = zipf_scenario(
        f"scale-{case}",
        n,
        seed,
        budget,
        capacity,
        files,
        locality,
        requests=requests,
        sizes="equal",
    )
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"scale-{case}.toml"
        path.write_text(text)
        command = [sys.executable, "-m", "cachetraj.cli", "solve", str(path), "--method"]
        command += [method, "--time-limit", str(time_limit), "--seed", str(seed), "--json"]
        began = time.perf_counter()
        done = subprocess.run(command, capture_output=True, text=True, check=True)
        wall = time.perf_counter() - began
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    return {"wall_s": round(wall, 2), "peak_mb": round(peak, 1), "record": done.stdout}


def check_cli(case: str, method: str, seed: int, time_limit: float, run: dict) -> dict:
    """The CLI's tour and cache checked on the same instance and catalogue, as a row."""
    from cachetraj.caching.check import check_caching_result
    from cachetraj.check import check_result
    from cachetraj.result import Result

    instance, catalogue = generate(case, seed)
    record = json.loads(run["record"])
    result = Result(
        method=record["method"],
        status=record["status"],
        tour=tuple(record["tour"]),
        score=record["score"],
        length=record["length"],
        cache=tuple(record["cache"]),
    )
    check_result(instance, result)
    reward = check_caching_result(instance, catalogue, result)
    return {
        **case_fields(case, seed, method, time_limit, catalogue),
        "solve_s": round(record["runtime_s"], 2),
        "total_s": run["wall_s"],
        "peak_mb": run["peak_mb"],
        "reward": round(reward, 3),
        "bound": None if record["bound"] is None else round(record["bound"], 3),
        "gap_pct": None if record["gap"] is None else round(100 * record["gap"], 2),
        "visited": result.visited - 1,
        "cached": len(record["cache"]),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument(
        "--out",
        type=Path,
        help="CSV (default results/bench_caching_scale.csv, with --cli ..._scale_cli.csv)",
    )
    parser.add_argument("--cli", action="store_true", help="through cachetraj solve (see above)")
    parser.add_argument(
        "--methods",
        nargs="+",
        default=list(METHODS),
        help="caching methods (most-popular first: the gains are against it); exact reports "
        "its bound and gap",
    )
    parser.add_argument("--time-limit", type=float, help="--cli: the CLI's --time-limit")
    parser.add_argument("--worker", nargs=2, metavar=("N", "METHOD"), help=argparse.SUPPRESS)
    parser.add_argument("--cli-worker", nargs=2, help=argparse.SUPPRESS)
    parser.add_argument("--warm-up", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.warm_up:
        warm_up_searches()
        return 0
    if args.worker:
        print(json.dumps(worker(args.worker[0], args.worker[1], args.seed)))
        return 0
    if args.cli_worker:
        case, method = args.cli_worker
        print(json.dumps(cli_worker(case, method, args.seed, args.time_limit)))
        return 0
    if args.out is None:
        name = "bench_caching_scale_cli.csv" if args.cli else "bench_caching_scale.csv"
        args.out = Path(__file__).parent / "results" / name
    if args.cli:  # the machine code compiled once, untimed, as after an installation
        subprocess.run([sys.executable, __file__, "--warm-up"], check=True)
    rows = []
    for case in args.cases:
        for method in args.methods:
            limit = CASES[case][-1] if args.time_limit is None else args.time_limit
            command = [sys.executable, __file__, "--seed", str(args.seed)]
            if args.cli:
                command += ["--cli-worker", case, method, "--time-limit", str(limit)]
            else:
                command += ["--worker", case, method]
            done = subprocess.run(command, capture_output=True, text=True, check=True)
            row = json.loads(done.stdout.strip().splitlines()[-1])
            if args.cli:
                row = check_cli(case, method, args.seed, limit, row)
            rows.append(row)
            print(f"done: {case} {method}", file=sys.stderr)
    popular = {row["case"]: row["reward"] for row in rows if row["method"] == "most-popular"}
    for row in rows:
        base = popular.get(row["case"])
        row["vs_popular_pct"] = round(100 * (row["reward"] - base) / base, 2) if base else None
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print_table(rows)
    print(f"\nCSV: {args.out}")
    return 0


def print_table(rows: list[dict]) -> None:
    columns = [
        ("n", "n"),
        ("files", "files"),
        ("requests", "req/loc"),
        ("locality", "loc"),
        ("capacity", "cache"),
        ("method", "method"),
        ("time_limit_s", "limit s"),
        ("solve_s", "solve s"),
        ("total_s", "total s"),
        ("peak_mb", "peak MB"),
        ("reward", "reward"),
        ("visited", "visited"),
        ("vs_popular_pct", "vs pop %"),
        ("gap_pct", "gap %"),
    ]
    text = [[head for _, head in columns]]
    for row in rows:
        text.append([str(row[key]) for key, _ in columns])
    widths = [max(len(line[k]) for line in text) for k in range(len(columns))]
    for line in text:
        print("  ".join(cell.rjust(width) for cell, width in zip(line, widths, strict=True)))


if __name__ == "__main__":
    raise SystemExit(main())
