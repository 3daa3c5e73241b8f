"""Table I side by side: the paper's HiGHS loop against SCIP branch-and-cut, in one run.

Instances: the paper's distribution (:func:`cachetraj.paper_instance`: depot at (0, 0),
locations N(0, 1) restricted to [-1, 1] km, scores N(5, 2.5) restricted to [0, 10], 70 km/h),
``--n`` locations besides the depot, D_max from ``--budgets``, several ``--seeds``; optionally
the OPLib instance kroA150-gen3-50 (optimum 5039). Each engine gets its own time cap
(``--loop-cap``, ``--scip-cap``); a capped loop run reports its bound and gap.

Per run: engine, status, score, bound, gap, time, nodes (SCIP) or rounds (loop), cuts.
Printed: one row per D_max with each engine's solved count and mean time, and the ratio
loop time / SCIP time (a lower bound where the loop hit its cap, marked ``>``); a last row
totals every run. With
``--ablation`` the SCIP engine also runs with one ingredient switched off at a time (start
incumbent, visit-all shortcut, fractional separation, the restart after the root, max-flow
separation at the root only) or the 2-cycle rows switched on.

With ``--oplib-all`` the run is the OPLib benchmark instead: every OPLib instance of
``known_values.csv`` (``--min-nodes`` / ``--max-nodes``, or a reproducible random
``--sample``; ``--conflicting``: only those with conflicting locations,
:mod:`cachetraj.solvers.conflicts`), each solved by the SCIP configurations of
``--configs`` (:data:`CONFIGS`) with ``--time-limit`` seconds in the same run; printed:
proven count, mean time and mean gap per size band and generation; every score is checked
against the known value (none may beat a proven optimum).

    python benchmarks/bench_exact.py                                   # Table I, n = 80
    python benchmarks/bench_exact.py --n 50 --seeds 0 1 2 --loop-cap 30
    python benchmarks/bench_exact.py --no-loop --ablation --budgets 6 8 10 --oplib
    python benchmarks/bench_exact.py --oplib-all --min-nodes 100 --max-nodes 400 \\
        --sample 8 --sample-seed 2 --time-limit 60 --configs scip-no-root-fixing scip
"""

from __future__ import annotations

import argparse
import csv
import os
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
from tqdm import tqdm

from cachetraj import check_result, paper_instance
from cachetraj.solvers.exact import solve_exact
from cachetraj.solvers.fractional import fractional_subtours

OP_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "benchmarks" / "op"
OPLIB = OP_DIR / "oplib"
KROA = OPLIB / "instances" / "gen3" / "kroA150-gen3-50.oplib"

#: label -> options of the scip engine, one ingredient off at a time
ABLATION = {
    "scip": {},
    "scip-no-incumbent": {"incumbent": False},
    "scip-no-trivial": {"trivial": False},
    "scip-with-2cycle": {"strengthen": True},
    "scip-integer-cuts-only": {"fractional": False},
    "scip-no-restart": {"restart": False},
    "scip-flow-every-node": {"flow_depth": None},
    "scip-no-root-fixing": {"root_fixing": False},
    "scip-no-conflicts": {"conflicts": False},
    "scip-no-tour-search": {"tour_search": False},
    "scip-all-root-cuts": {"binding_cuts": False},
    "scip-may-stay-home": {"leave_start": False},
}

#: label -> options of the scip engine, for ``--configs`` (the ablation's and the new ones)
CONFIGS = {
    **ABLATION,
    "scip-start-10s": {"start_time": 10.0},
    "scip-separate-depth-5": {"separation_depth": 5},
    "scip-arrival-cuts": {"arrival_cuts": True},
}

#: size bands of the OPLib table: (label, fewest nodes, most nodes)
BANDS = (("<100", 0, 99), ("100-199", 100, 199), ("200-400", 200, 400), (">400", 401, 10**9))


def run(problem, label: str, engine: str, options: dict, cap: float, **fields) -> dict:
    began = time.perf_counter()
    result = solve_exact(problem, engine=engine, time_limit=cap, **options)
    elapsed = time.perf_counter() - began
    check_result(problem, result)
    stats = result.stats
    cuts = sum(v for k, v in stats.items() if k.startswith("cuts") or k.endswith("_cuts"))
    return {
        **fields,
        "engine": label,
        "status": result.status,
        "score": round(result.score, 6),
        "bound": None if result.bound is None else round(result.bound, 6),
        "gap": None if result.gap is None else round(result.gap, 6),
        "time_s": round(elapsed, 3),
        "nodes": stats.get("nodes"),
        "rounds": stats.get("rounds", stats.get("separation_calls")),
        "cuts": cuts,
        "trivial": stats.get("trivial"),
    }


def summarise(rows: list[dict], labels: list[str]) -> None:
    """Print solved counts and mean times per instance family and D_max, and the totals."""
    by_case: dict[tuple, dict[str, dict]] = defaultdict(dict)
    for row in rows:
        by_case[(row["instance"], row["budget"])][row["engine"]] = row
    groups: dict[tuple, list[dict[str, dict]]] = defaultdict(list)
    for (instance, budget), runs in by_case.items():
        groups[(instance.rsplit("-seed", 1)[0], budget)].append(runs)
    width = max(16, *(len(label) + 2 for label in labels))
    header = f"{'instances':<18}{'D_max':>6}" + "".join(f"{label:>{width}}" for label in labels)
    both = "highs-loop" in labels and "scip" in labels
    print(header + (f"{'loop/scip':>11}" if both else ""))
    print(f"{'':<24}" + f"{'proven  mean s':>{width}}" * len(labels))
    for (family, budget), cases in sorted(groups.items()):
        line = f"{family:<18}{budget:>6g}"
        means = {}
        for label in labels:
            runs = [case[label] for case in cases if label in case]
            proven = sum(r["status"] == "optimal" for r in runs)
            means[label] = sum(r["time_s"] for r in runs) / max(1, len(runs))
            line += f"{f'{proven}/{len(runs)} {means[label]:8.2f}':>{width}}"
        if both:
            capped = any(case["highs-loop"]["status"] != "optimal" for case in cases)
            ratio = means["highs-loop"] / max(1e-9, means["scip"])
            line += f"{('>' if capped else '') + f'{ratio:.1f}':>11}"
        print(line)
    line = f"{'all':<18}{'':>6}"
    totals = {}
    for label in labels:
        runs = [row for row in rows if row["engine"] == label]
        proven = sum(r["status"] == "optimal" for r in runs)
        totals[label] = sum(r["time_s"] for r in runs)
        line += f"{f'{proven}/{len(runs)} {totals[label] / max(1, len(runs)):8.2f}':>{width}}"
    if both:
        capped = any(r["status"] != "optimal" for r in rows if r["engine"] == "highs-loop")
        ratio = totals["highs-loop"] / max(1e-9, totals["scip"])
        line += f"{('>' if capped else '') + f'{ratio:.1f}':>11}"
    print(line)


def oplib_rows(args) -> list[dict]:
    """The OPLib rows of ``known_values.csv`` within the node range, or a sample of them."""
    with open(args.op_dir / "known_values.csv", newline="") as handle:
        rows = [
            row
            for row in csv.DictReader(handle)
            if row["set"].startswith("oplib")
            and args.min_nodes <= int(row["n_nodes"]) <= args.max_nodes
        ]
    if args.conflicting:
        from cachetraj.io import read_instance
        from cachetraj.solvers.conflicts import conflict_matrix

        rows = [
            row
            for row in rows
            if conflict_matrix(read_instance(args.op_dir / row["instance"])).any()
        ]
    if args.instances:
        rows = [row for row in rows if Path(row["instance"]).stem in args.instances]
    if args.sample is not None and args.sample < len(rows):
        picked = np.random.default_rng(args.sample_seed).choice(len(rows), args.sample, False)
        rows = [rows[k] for k in sorted(picked)]
    return rows


def run_oplib_all(args) -> list[dict]:
    """Solve every chosen OPLib instance with every configuration; check against the known
    value (no score above a proven optimum, no proof of another value)."""
    from cachetraj.io import read_instance

    rows = []
    work = [(row, label) for row in oplib_rows(args) for label in args.configs]
    for row, label in tqdm(work, desc="OPLib solves"):
        instance = read_instance(args.op_dir / row["instance"])
        best, proven = float(row["best_known"]), row["proven_optimal"] == "true"
        fields = {"instance": instance.name, "budget": instance.budget}
        result = run(instance, label, "scip", CONFIGS[label], args.time_limit, **fields)
        if proven and result["score"] > best + 1e-6:
            raise AssertionError(f"{label} beats the proven optimum of {row['instance']}")
        if result["status"] == "optimal" and proven and abs(result["score"] - best) > 1e-6:
            raise AssertionError(f"{label} proves {result['score']} for {row['instance']}")
        rows.append(
            {
                **result,
                "n_nodes": int(row["n_nodes"]),
                "generation": row["set"].removeprefix("oplib_"),
                "best_known": best,
                "below_best_pct": round(100 * (best - result["score"]) / max(1.0, best), 4),
                "load": round(os.getloadavg()[0], 2),
            }
        )
    return rows


def summarise_oplib(rows: list[dict], labels: list[str]) -> None:
    """Print proven count, mean time and mean gap per size band and per generation."""
    width = max(24, *(len(label) + 2 for label in labels))
    print(f"{'group':<12}" + "".join(f"{label:>{width}}" for label in labels))
    print(f"{'':<12}" + f"{'proven  mean s  gap %':>{width}}" * len(labels))
    bands = [(name, lambda r, lo=lo, hi=hi: lo <= r["n_nodes"] <= hi) for name, lo, hi in BANDS]
    generations = sorted({row["generation"] for row in rows})
    groups = bands + [(g, lambda r, g=g: r["generation"] == g) for g in generations]
    for name, member in [*groups, ("all", lambda r: True)]:
        line = f"{name:<12}"
        for label in labels:
            runs = [r for r in rows if r["engine"] == label and member(r)]
            if not runs:
                line += f"{'-':>{width}}"
                continue
            proven = sum(r["status"] == "optimal" for r in runs)
            mean_s = sum(r["time_s"] for r in runs) / len(runs)
            gap = 100 * sum(r["gap"] or 0.0 for r in runs) / len(runs)
            line += f"{f'{proven}/{len(runs)} {mean_s:7.1f} {gap:6.2f}':>{width}}"
        print(line)


def warm_up() -> None:
    """Compile the start heuristic and the min-cut separation (numba) before any clock."""
    solve_exact(paper_instance(15, 3, seed=0), engine="scip")
    # a point whose violated set {1, 2} only a minimum cut finds
    tails, heads = np.array([0, 1, 1, 2]), np.array([1, 0, 2, 1])
    fractional_subtours(
        tails, heads, np.array([0.75, 0.75, 0.2, 0.2]), np.array([1, 0.95, 0.2]), 0, 0
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--n", type=int, nargs="+", default=[80], help="locations besides depot")
    parser.add_argument("--budgets", type=float, nargs="+", default=list(range(2, 17)))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--loop-cap", type=float, default=60.0, help="seconds per loop run")
    parser.add_argument("--scip-cap", type=float, default=60.0, help="seconds per SCIP run")
    parser.add_argument("--no-loop", action="store_true", help="skip the HiGHS loop")
    parser.add_argument("--ablation", action="store_true", help="SCIP with parts switched off")
    parser.add_argument("--oplib", action="store_true", help="also kroA150-gen3-50")
    parser.add_argument("--oplib-all", action="store_true", help="the OPLib benchmark instead")
    parser.add_argument("--op-dir", type=Path, default=OP_DIR, help="known_values.csv's folder")
    parser.add_argument("--min-nodes", type=int, default=0)
    parser.add_argument("--max-nodes", type=int, default=10**9)
    parser.add_argument("--sample", type=int, help="this many OPLib instances at random")
    parser.add_argument("--instances", nargs="+", help="only these OPLib names (--oplib-all)")
    parser.add_argument("--sample-seed", type=int, default=0)
    parser.add_argument(
        "--conflicting",
        action="store_true",
        help="only the OPLib instances with locations no tour visits together",
    )
    parser.add_argument("--time-limit", type=float, default=600.0, help="seconds (--oplib-all)")
    parser.add_argument("--configs", nargs="+", choices=list(CONFIGS), default=["scip"])
    parser.add_argument("--csv", type=Path, help="default: results/bench_exact[_oplib].csv")
    args = parser.parse_args()
    results = Path(__file__).parent / "results"
    if args.oplib_all:
        args.csv = args.csv or results / "bench_exact_oplib.csv"
        warm_up()
        rows = run_oplib_all(args)
        write_csv(rows, args.csv)
        summarise_oplib(rows, args.configs)
        return
    args.csv = args.csv or results / "bench_exact.csv"

    configs = [("scip", "scip", {})]
    if args.ablation:
        configs = [(label, "scip", options) for label, options in ABLATION.items()]
    if not args.no_loop:
        configs.insert(0, ("highs-loop", "highs-loop", {}))
    cases = [
        (paper_instance(n, budget, seed=seed), budget)
        for n in args.n
        for budget in args.budgets
        for seed in args.seeds
    ]
    if args.oplib:
        from cachetraj.io import read_instance

        kroa = read_instance(KROA)
        cases.append((kroa, kroa.budget))
    warm_up()
    rows = []
    work = [(case, config) for case in cases for config in configs]
    for (instance, budget), (label, engine, options) in tqdm(work, desc="solves"):
        cap = args.loop_cap if engine == "highs-loop" else args.scip_cap
        rows.append(
            run(instance, label, engine, options, cap, instance=instance.name, budget=budget)
        )
    write_csv(rows, args.csv)
    summarise(rows, [label for label, _, _ in configs])


def write_csv(rows: list[dict], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
