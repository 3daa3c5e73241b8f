"""Size guards: the dense matrix is checked before it is built, brute force refuses large
instances, and the heuristic honours its time limit at 200 000 locations."""

from __future__ import annotations

import time

import numpy as np
import pytest

from cachetraj import paper_instance, solve
from cachetraj.cli import main
from cachetraj.distances import MatrixTooLarge, matrix_limit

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
