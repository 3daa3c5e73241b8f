"""The benchmark readers against the shared OP data: sizes, budgets and reference routes.

The reference routes were evaluated independently of this package (see the benchmark
README); reproducing their length and score validates the readers and the distance functions.
"""

from __future__ import annotations

import csv
from functools import cache

import pytest
from conftest import OP_DIR

from cachetraj import check
from cachetraj.io import read_instance, read_oplib_tour


def _rows(name: str) -> list[dict[str, str]]:
    path = OP_DIR / name
    if not path.is_file():
        return []
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


@cache
def _instance(relative: str):
    return read_instance(OP_DIR / relative)


needs_data = pytest.mark.skipif(not OP_DIR.is_dir(), reason=f"no benchmark data at {OP_DIR}")


@needs_data
@pytest.mark.parametrize("row", _rows("known_values.csv"), ids=lambda row: row["instance"])
def test_every_known_instance_parses(row):
    instance = _instance(row["instance"])
    assert instance.n == int(row["n_nodes"])
    assert instance.budget == pytest.approx(float(row["budget"]), abs=0)
    assert instance.ids[instance.start] == int(row["start"])
    assert instance.ids[instance.end] == int(row["end"])
    assert instance.closed == row["instance"].endswith(".oplib")


@needs_data
def test_known_values_cover_all_sets():
    sets = {row["set"] for row in _rows("known_values.csv")}
    assert len(_rows("known_values.csv")) == 269
    assert {"tsiligirides_set1", "chao_set66", "oplib_gen4"} <= sets


@needs_data
@pytest.mark.parametrize("row", _rows("reference_routes_kul.csv"), ids=lambda row: row["instance"])
def test_kul_reference_routes(row):
    instance = _instance(row["instance"])
    tour = [int(point) for point in row["route_points_1based"].split()]
    checked = check(instance, tour)
    assert checked.score == float(row["score"])
    # The table rounds lengths to 6 decimals.
    assert checked.length == pytest.approx(float(row["length"]), abs=1e-6)


@needs_data
@pytest.mark.parametrize(
    "row", _rows("oplib/reference_tours_exact.csv"), ids=lambda row: row["instance"]
)
def test_oplib_reference_tours(row):
    instance = _instance(row["instance"])
    assert instance.budget == float(row["cost_limit"])
    nodes = [int(node) for node in row["tour_node_ids"].split()]
    checked = check(instance, [*nodes, nodes[0]])
    assert checked.length == float(row["cost"])
    assert checked.score == float(row["score"])


@needs_data
@pytest.mark.parametrize(
    "row", _rows("oplib/ea4op_solutions_check.csv"), ids=lambda row: row["solution"]
)
def test_ea4op_tours(row):
    instance = _instance(row["instance"])
    tour = read_oplib_tour(OP_DIR / row["solution"])
    assert len(tour) - 1 == int(row["route_nodes"])
    checked = check(instance, tour)
    assert checked.length == float(row["route_cost_recomputed"])
    assert checked.score == float(row["route_score_recomputed"])
