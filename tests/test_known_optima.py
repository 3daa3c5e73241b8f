"""Exact engines reproduce the proven optima of the public OP benchmarks.

Every proven row of ``known_values.csv`` for Tsiligirides (start != end, unrounded), Chao and
the OPLib instances up to 76 nodes (closed tours, TSPLIB distances, depot score counted) is
a test case per engine of :data:`cachetraj.solve.exact.ENGINES`. A finished (optimal) solve
must equal the known optimum; a solve stopped by its time limit must hold a tour no better
and a bound no lower. The rows in ``FAST`` (measured at about 2 s or less each with the
HiGHS loop) run by default, the others are marked slow.
"""

from __future__ import annotations

import csv

import pytest
from conftest import OP_DIR

from cachetraj import METHODS, check_result, solve
from cachetraj.solve.exact import ENGINES, solve_exact

io = pytest.importorskip("cachetraj.io")

FAST = {
    *(
        f"tsiligirides/set1/tsiligirides_problem_1_budget_{t}.txt"
        for t in ("05", 10, 15, 70, 73, 75)
    ),
    *(f"tsiligirides/set1/tsiligirides_problem_1_budget_{t}.txt" for t in (80, 85)),
    *(f"tsiligirides/set2/tsiligirides_problem_2_budget_{t}.txt" for t in (20, 23, 25, 45)),
    *(f"tsiligirides/set3/tsiligirides_problem_3_budget_{t}.txt" for t in ("015", "035", "050")),
    *(f"tsiligirides/set3/tsiligirides_problem_3_budget_{t}.txt" for t in (100, 105, 110)),
    "oplib/instances/gen1/att48-gen1-50.oplib",
    "oplib/instances/gen1/gr48-gen1-50.oplib",
    "oplib/instances/gen1/hk48-gen1-50.oplib",
    "oplib/instances/gen2/att48-gen2-50.oplib",
}
TIME_LIMIT = {True: 60.0, False: 300.0}  # fast rows, slow rows
HEURISTIC_ROWS = {f"oplib/instances/gen{g}/att48-gen{g}-50.oplib" for g in (1, 2, 3)}
EXACT_METHODS = {"exact", "highs-loop", "brute-force"}


def proven_rows() -> list[dict]:
    path = OP_DIR / "known_values.csv"
    if not path.is_file():
        return []
    with open(path, newline="") as handle:
        rows = [row for row in csv.DictReader(handle) if row["proven_optimal"] == "true"]
    return [row for row in rows if not row["set"].startswith("oplib") or int(row["n_nodes"]) <= 76]


ROWS = proven_rows()


def cases() -> list:
    return [
        pytest.param(
            row,
            id=row["instance"].rsplit("/", 1)[-1],
            marks=() if row["instance"] in FAST else pytest.mark.slow,
        )
        for row in ROWS
    ]


def load(row: dict):
    if not OP_DIR.is_dir():
        pytest.skip(f"benchmark data not found at {OP_DIR}")
    return io.read_instance(OP_DIR / row["instance"])


def test_fast_rows_exist(op_dir):
    assert {row["instance"] for row in ROWS} >= FAST


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("row", cases())
def test_exact_reproduces_proven_optimum(row, engine):
    instance = load(row)
    best = float(row["best_known"])
    result = solve_exact(instance, engine=engine, time_limit=TIME_LIMIT[row["instance"] in FAST])
    check_result(instance, result)
    assert result.status in ("optimal", "time_limit")
    assert result.score <= best + 1e-6
    assert result.bound is not None and result.bound >= best - 1e-6
    if result.status == "optimal":
        assert result.score == pytest.approx(best, abs=1e-6)


@pytest.mark.parametrize("method", sorted(set(METHODS) - EXACT_METHODS))
@pytest.mark.parametrize("row", [r for r in cases() if r.values[0]["instance"] in HEURISTIC_ROWS])
def test_no_heuristic_beats_a_proven_optimum(row, method):
    instance = load(row)
    result = solve(instance, method, time_limit=0.5)
    check_result(instance, result)
    assert result.score <= float(row["best_known"]) + 1e-6
