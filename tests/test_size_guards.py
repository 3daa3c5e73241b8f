"""Size guards: the dense matrix is checked before it is built, brute force refuses large
instances, and the heuristic honours its time limit at 200 000 locations."""

from __future__ import annotations

import json
import logging
import time

import numpy as np
import pytest

from cachetraj import Instance, check_result, paper_instance, solve
from cachetraj.cli import main
from cachetraj.distances import MatrixTooLarge, matrix_limit
from cachetraj.models.utd import (
    ModelTooLarge,
    arc_limit,
    build_utd_model,
    check_model_size,
    count_arcs,
)
from cachetraj.solvers.degree_bound import degree_bound

HUGE = """name = "huge"
[uav]
speed_kmh = 70.0
budget_min = 8.0
start = "depot"
[locations]
generate = {{ model = "paper", n = {n}, seed = 1 }}
"""


def _scenario(tmp_path, n):
    path = tmp_path / "huge.toml"
    path.write_text(HUGE.format(n=n))
    return path


def test_the_cap_reads_the_environment(monkeypatch):
    monkeypatch.setenv("CACHETRAJ_MATRIX_LIMIT", "3M")
    assert matrix_limit() == 3 * 2**20
    monkeypatch.setenv("CACHETRAJ_MATRIX_LIMIT", "lots")
    with pytest.raises(ValueError, match="CACHETRAJ_MATRIX_LIMIT"):
        matrix_limit()


def test_the_matrix_is_refused_before_it_is_built(monkeypatch):
    monkeypatch.setenv("CACHETRAJ_MATRIX_LIMIT", "1M")
    instance = paper_instance(400, budget_min=8.0, seed=1)
    with pytest.raises(MatrixTooLarge, match=r"method 'greedy' cannot.*1.2\d MiB.*'heuristic'"):
        solve(instance, "greedy")
    assert instance.metric._matrix is None
    assert solve(instance, "heuristic", max_iterations=3, large=True).status == "feasible"


def test_blockwise_matrix_equals_the_pairs():
    instance = paper_instance(300, budget_min=8.0, seed=4)
    n = instance.n
    rows, cols = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    expected = instance.metric.pairs(rows, cols)
    np.fill_diagonal(expected, 0.0)
    assert np.array_equal(instance.times, expected)


@pytest.mark.parametrize("method", ["exact", "greedy", "greedy-2opt", "highs-loop"])
def test_huge_instances_exit_2_in_one_line(capsys, tmp_path, method):
    path = _scenario(tmp_path, 200_000)
    assert main(["solve", str(path), "--method", method]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.count("\n") == 1 and err.startswith(f"cachetraj: error: {path}: method ")
    assert "298 GiB" in err and "'heuristic'" in err


def test_brute_force_refuses_large_instances(capsys, tmp_path):
    path = _scenario(tmp_path, 30)
    assert main(["solve", str(path), "--method", "brute-force"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "at most 12 optional locations" in err and str(path) in err


WIDE = """name = "wide"
[uav]
speed_kmh = 70.0
budget_min = 60.0
[locations]
generate = { model = "paper", n = 40, seed = 2 }
"""
CACHING = """
[caching]
capacity_fraction = 0.2
zipf = { files = 10, exponent = 0.8, locality = 0.5, seed = 1, sizes = "equal" }
"""


def test_the_arc_cap_reads_the_environment(monkeypatch):
    monkeypatch.setenv("CACHETRAJ_ARC_LIMIT", "5e5")
    assert arc_limit() == 500_000
    monkeypatch.setenv("CACHETRAJ_ARC_LIMIT", "-3")
    with pytest.raises(ValueError, match="CACHETRAJ_ARC_LIMIT"):
        arc_limit()


@pytest.mark.parametrize("prune", [True, False])
@pytest.mark.parametrize("budget", [0.5, 8.0, 60.0])
def test_the_arc_count_is_the_models(prune, budget):
    instance = paper_instance(30, budget_min=budget, seed=3)
    assert count_arcs(instance, prune=prune) == len(build_utd_model(instance, prune=prune).A)


def test_the_model_is_refused_before_it_is_built(monkeypatch):
    instance = paper_instance(40, budget_min=60.0, seed=2)
    monkeypatch.setenv("CACHETRAJ_ARC_LIMIT", str(count_arcs(instance) - 1))
    with pytest.raises(ModelTooLarge, match=r"41 locations give an exact model of 1,640 arc"):
        build_utd_model(instance)
    # the budget prunes: a short one leaves a model under the same cap
    assert solve(instance.with_budget(2.0), "exact").status == "optimal"


@pytest.mark.parametrize(("budget", "path"), [(3.0, False), (1.5, True), (8.0, False)])
def test_the_size_check_counts_the_models_arcs_without_the_matrix(monkeypatch, budget, path):
    def fresh():
        closed = paper_instance(60, budget_min=budget, seed=2)
        if not path:
            return closed
        return Instance.from_coordinates(
            closed.coords, closed.scores, budget=budget, end=60, speed_kmh=70.0
        )

    arcs = count_arcs(fresh())  # by Dijkstra on the matrix
    monkeypatch.setenv("CACHETRAJ_ARC_LIMIT", str(arcs))
    instance = fresh()
    check_model_size(instance)
    monkeypatch.setenv("CACHETRAJ_ARC_LIMIT", str(arcs - 1))
    with pytest.raises(ModelTooLarge, match=f"{arcs:,} arc variables"):
        check_model_size(instance)
    assert not instance.metric.has_matrix


@pytest.mark.parametrize("engine", ["scip", "highs-loop"])
def test_over_the_cap_caching_exact_returns_the_joint_pair_and_a_bound(
    capsys, monkeypatch, tmp_path, engine
):
    monkeypatch.setenv("CACHETRAJ_ARC_LIMIT", "1000")
    path = tmp_path / "wide.toml"
    path.write_text(WIDE + CACHING)
    command = ["solve", str(path), "--method", "exact", "--engine", engine, "--json"]
    assert main([*command, "--time-limit", "1"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["method"] == f"exact/{engine}" and record["cache"]
    assert "1,640 arc variables" in record["stats"]["too_large"]
    assert record["bound"] >= record["score"] > 0


@pytest.mark.parametrize("engine", ["scip", "highs-loop"])
def test_over_the_cap_exact_returns_the_search_tour_and_the_degree_bound(
    monkeypatch, caplog, engine
):
    instance = paper_instance(40, budget_min=3.0, seed=2)
    optimum = solve(instance, "exact").score
    monkeypatch.setenv("CACHETRAJ_ARC_LIMIT", "100")
    # an earlier CLI test stops the package's logger at its own stderr handler
    monkeypatch.setattr(logging.getLogger("cachetraj"), "propagate", True)
    with caplog.at_level(logging.WARNING, logger="cachetraj"):
        result = solve(instance, "exact", engine=engine, time_limit=1.0)
    assert "No model is built" in caplog.text  # the CLI shows it on stderr
    check_result(instance, result)
    assert result.method == f"exact/{engine}" and result.status == "time_limit"
    assert "arc variables" in result.stats["too_large"]
    assert result.score <= optimum + 1e-9 <= result.bound + 2e-9
    assert result.bound == degree_bound(instance)


def test_over_the_cap_a_tour_through_everything_is_proven(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("CACHETRAJ_ARC_LIMIT", "1000")
    path = tmp_path / "wide.toml"
    path.write_text(WIDE)
    assert main(["solve", str(path), "--method", "exact", "--time-limit", "2"]) == 0
    assert "optimal" in capsys.readouterr().out  # 60 minutes: every location fits


def test_huge_instances_are_refused_when_the_bound_would_not_end_in_time(monkeypatch):
    # 6 000 locations: 36 million pairs take seconds, over half of a 0.05 s limit
    monkeypatch.setenv("CACHETRAJ_MATRIX_LIMIT", "1M")
    instance = paper_instance(6_000, budget_min=8.0, seed=1)
    with pytest.raises(MatrixTooLarge, match="method 'exact' cannot"):
        solve(instance, "exact", time_limit=0.05)


@pytest.mark.slow
@pytest.mark.parametrize("limit", [1.0, 2.0, 4.0])
def test_the_time_limit_holds_at_200_000_locations(limit):
    from cachetraj.heuristics.ils import warm_up

    warm_up()
    instance = paper_instance(200_000, budget_min=8.0, seed=1)
    began = time.perf_counter()
    result = solve(instance, "heuristic", time_limit=limit)
    took = time.perf_counter() - began
    assert took <= 1.1 * limit + 0.2, took
    assert result.status == "feasible"
