"""Exact engines reproduce the proven optima of the public OP benchmarks.

Every proven row of ``known_values.csv`` for Tsiligirides (start != end, unrounded), Chao and
the OPLib instances up to 76 nodes (closed tours, TSPLIB distances, depot score counted) is
a test case per engine of :data:`cachetraj.solvers.exact.ENGINES`. A finished (optimal) solve
must equal the known optimum; a solve stopped by its time limit must hold a tour no better
and a bound no lower. The rows in ``FAST`` (measured at about 2 s or less each with the
HiGHS loop) run by default, the others are marked slow. The scip engine's options beyond
its defaults (:data:`SCIP_OPTIONS`) run on the same rows, the ``SCIP_FAST`` ones by default.
"""

from __future__ import annotations

import csv

import pytest
from conftest import OP_DIR

from cachetraj import METHODS, check_result, solve
from cachetraj.io import read_instance
from cachetraj.solvers.exact import ENGINES, solve_exact

_FAST_TSILIGIRIDES = {
    1: ("05", "10", "15", "70", "73", "75", "80", "85"),
    2: ("20", "23", "25", "45"),
    3: ("015", "035", "050", "100", "105", "110"),
}
FAST = {
    f"tsiligirides/set{k}/tsiligirides_problem_{k}_budget_{budget}.txt"
    for k, budgets in _FAST_TSILIGIRIDES.items()
    for budget in budgets
} | {
    f"oplib/instances/gen{g}/{name}-gen{g}-50.oplib"
    for g, name in ((1, "att48"), (1, "gr48"), (1, "hk48"), (2, "att48"))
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


def cases(rows: list[dict], fast: set[str] = FAST) -> list:
    return [
        pytest.param(
            row,
            id=row["instance"].rsplit("/", 1)[-1],
            marks=() if row["instance"] in fast else pytest.mark.slow,
        )
        for row in rows
    ]


def load(row: dict):
    if not OP_DIR.is_dir():
        pytest.skip(f"benchmark data not found at {OP_DIR}")
    return read_instance(OP_DIR / row["instance"])


def test_fast_rows_exist(op_dir):
    assert {row["instance"] for row in ROWS} >= FAST


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("row", cases(ROWS))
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


#: options of the scip engine beyond its defaults, each run on the proven rows (the fast
#: ones of ``SCIP_FAST`` by default, the others marked slow)
SCIP_OPTIONS = {
    "root-cuts-only": {"separation_depth": 0},
    "start-1s": {"start_time": 1.0},
    "no-root-fixing": {"root_fixing": False},
    "no-tour-search": {"tour_search": False},
    "all-root-cuts": {"binding_cuts": False},
    "may-stay-home": {"leave_start": False},
    "arrival-cuts": {"arrival_cuts": True},
}
SCIP_FAST = {"oplib/instances/gen1/att48-gen1-50.oplib", "oplib/instances/gen2/att48-gen2-50.oplib"}


@pytest.mark.parametrize("options", SCIP_OPTIONS)
@pytest.mark.parametrize("row", cases(ROWS, fast=SCIP_FAST))
def test_scip_options_reproduce_proven_optimum(row, options):
    instance = load(row)
    best = float(row["best_known"])
    result = solve_exact(instance, engine="scip", time_limit=60.0, **SCIP_OPTIONS[options])
    check_result(instance, result)
    assert result.score <= best + 1e-6
    assert result.bound is not None and result.bound >= best - 1e-6
    if result.status == "optimal":
        assert result.score == pytest.approx(best, abs=1e-6)


@pytest.mark.parametrize("method", sorted(set(METHODS) - EXACT_METHODS))
@pytest.mark.parametrize("row", cases([row for row in ROWS if row["instance"] in HEURISTIC_ROWS]))
def test_no_heuristic_beats_a_proven_optimum(row, method):
    instance = load(row)
    result = solve(instance, method, time_limit=0.5)
    check_result(instance, result)
    assert result.score <= float(row["best_known"]) + 1e-6
