"""Reproducible experiments: heuristics under an iteration budget give the same row under
any worker count and machine load; rows record the stopping rule, iterations and seed; a
file made under another stopping rule is not resumed."""

from __future__ import annotations

from pathlib import Path

import pytest

from cachetraj import paper_instance, solve
from cachetraj.cli import main
from cachetraj.errors import InputError
from cachetraj.experiments.sweep import load_sweep, run_sweep
from cachetraj.heuristics.ils import work_limit

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

SWEEP = """name = "codesign-cell"
scenario = "{scenario}"
[grid]
capacity = [6.0]
budget = [7.0]
method = ["alternating", "most-popular"]
seed = [0, 1]
{extra}
"""


def _sweep(tmp_path, extra="max_iterations = [200]"):
    path = tmp_path / "cell.toml"
    path.write_text(SWEEP.format(scenario=SCENARIOS / "codesign.toml", extra=extra))
    return load_sweep(path)


def test_a_work_limit_replaces_the_time_limit():
    instance = paper_instance(60, budget_min=6.0, seed=3)
    with work_limit(150):
        first = solve(instance, "heuristic", time_limit=0.01, seed=2)
        second = solve(instance, "heuristic", time_limit=5.0, seed=2)
    assert first.tour == second.tour and first.stats["iterations"] <= 150
    with pytest.raises(InputError, match="positive integer"), work_limit(0):
        pass


def test_the_same_rows_under_any_worker_count(tmp_path):
    sweep = _sweep(tmp_path)
    one = run_sweep(sweep, tmp_path / "one.csv", workers=1, progress=False)
    two = run_sweep(sweep, tmp_path / "two.csv", workers=2, progress=False)
    same = ["key", "method", "seed", "score", "tour", "cache", "stopping", "iterations"]
    assert one[same].equals(two[same])
    assert set(one["stopping"]) == {"iterations"}


def test_a_file_of_another_stopping_rule_is_not_resumed(tmp_path):
    out = tmp_path / "cell.csv"
    timed = _sweep(tmp_path, extra="time_limit = [0.2]")
    frame = run_sweep(timed, out, workers=1, progress=False)
    assert set(frame["stopping"]) == {"time"} and set(frame["seed"]) == {0, 1}
    with pytest.raises(InputError, match="made under stopping 'time'.*'iterations'"):
        run_sweep(_sweep(tmp_path), out, workers=1, progress=False)


def test_solve_takes_max_iterations(capsys):
    argv = ["solve", str(SCENARIOS / "demo.toml"), "--method", "heuristic", "--json"]
    outputs = set()
    for limit in ("0.05", "2"):
        assert main([*argv, "--max-iterations", "40", "--time-limit", limit]) == 0
        outputs.add(capsys.readouterr().out.split('"runtime_s"')[0])
    assert len(outputs) == 1
    assert main([*argv, "--max-iterations", "0"]) == 2
    assert "--max-iterations" in capsys.readouterr().err


def test_joint_under_a_work_limit_depends_on_the_seed_alone():
    from cachetraj.caching import solve_caching, zipf_catalogue

    instance = paper_instance(25, 4.0, seed=2)
    catalogue = zipf_catalogue(instance, files=30, locality=0.7, seed=2)
    with work_limit(15):
        first = solve_caching(instance, catalogue, method="joint", seed=4, time_limit=0.01)
        again = solve_caching(instance, catalogue, method="joint", seed=4, time_limit=5.0)
    assert first.stats["rounds"] == again.stats["rounds"] == 15
    assert (first.tour, first.cache) == (again.tour, again.cache)


def test_the_fleet_heuristic_under_a_work_limit_depends_on_the_seed_alone():
    from cachetraj.fleet import Fleet, check_fleet_result
    from cachetraj.fleet.search import fleet_heuristic

    instance = paper_instance(40, budget_min=3.0, seed=5)
    fleet = Fleet.identical(instance, 2)
    with work_limit(25):
        first = fleet_heuristic(instance, fleet, time_limit=0.001, seed=3)
        again = fleet_heuristic(instance, fleet, time_limit=5.0, seed=3)
    assert first.stats["rounds"] == again.stats["rounds"] == 25
    assert first.tours == again.tours
    check_fleet_result(instance, fleet, first)
