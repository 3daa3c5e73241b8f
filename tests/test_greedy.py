"""The paper's greedy (Algorithm 1): checked tours, hand-traced steps, the two utilities."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import tiny_instances
from hypothesis import given, settings

from cachetraj import Instance, check_result
from cachetraj.heuristics.greedy import greedy, greedy_added, greedy_tour
from cachetraj.methods import solve
from cachetraj.solvers.enumerate import solve_brute_force


def _line_example() -> Instance:
    # Depot at the origin, distances are the travel times.
    coords = [(0, 0), (1, 0), (0, 2), (2, 0)]
    return Instance.from_coordinates(coords, [0, 2, 3, 1], budget=6)


def test_hand_traced_example_follows_algorithm_1():
    # Step 1, tour (0, 0), t = 0: utilities 2/2, 3/4, 1/4 -> insert 1, t = 2.
    # Step 2: location 2 adds 2 + sqrt(5) - 1 in either hop (tie: first hop), utility
    # 3 / 5.236 against 1 / 4 for location 3 -> insert 2 before 1, t = 1 + sqrt(5) + 2.
    # Step 3: location 3 would bring t to 8.06, 6.83 or 7.24, all over 6 -> stop.
    instance = _line_example()
    assert greedy_tour(instance) == [0, 2, 1, 0]
    result = greedy(instance)
    assert check_result(instance, result).score == pytest.approx(5)
    assert result.length == pytest.approx(3 + math.sqrt(5))
    assert result.status == "feasible" and result.bound is None
    assert greedy_added(instance).tour == result.tour


def test_the_two_utilities_differ():
    # Path from (0, 0) to (10, 0), t = 10 before any insertion. Location 1 is almost on the
    # way (adds 0.002, score 1); location 2 is a detour of 1.66 worth 10. Over added time the
    # first wins (500 vs 6), over the new total time the second (0.1 vs 0.86), and after
    # either one the other no longer fits.
    instance = Instance.from_coordinates(
        [(0, 0), (10, 0), (5, 0.1), (5, 3)], [0, 0, 1, 10], budget=11.7, end=1
    )
    by_total = greedy(instance)
    by_added = greedy_added(instance)
    check_result(instance, by_total)
    check_result(instance, by_added)
    assert by_total.tour == (0, 3, 1) and by_total.score == 10
    assert by_added.tour == (0, 2, 1) and by_added.score == 1


def test_zero_scores_are_not_inserted():
    instance = Instance.from_coordinates([(0, 0), (1, 0), (0, 1)], [0, 0, 4], budget=100)
    assert greedy(instance).tour == (0, 2, 0)
    assert greedy_added(instance).tour == (0, 2, 0)


def test_path_over_budget_is_infeasible():
    instance = Instance.from_coordinates([(0, 0), (5, 0), (1, 1)], [1, 1, 1], budget=4, end=1)
    for method in ("greedy", "greedy-added"):
        result = solve(instance, method)
        assert result.status == "infeasible"
        check_result(instance, result)


def test_detour_when_the_direct_hop_is_over_budget():
    # Times that break the triangle inequality: 0 -> 1 takes 10, but 0 -> 2 -> 1 only 2.
    times = [[0, 10, 1], [10, 0, 1], [1, 1, 0]]
    instance = Instance.from_matrix(times, [0, 0, 3], budget=3, end=1)
    assert greedy_tour(instance) == [0, 2, 1]
    assert check_result(instance, greedy(instance)).score == 3


def test_coincident_location_is_free():
    # Location 1 sits on the depot: zero added and zero total time, an infinite utility, so it
    # goes first although location 2 is worth more; then 2 fits exactly (6 <= 6).
    instance = Instance.from_coordinates([(0, 0), (0, 0), (3, 0)], [0, 1, 5], budget=6)
    assert greedy_tour(instance) == [0, 2, 1, 0]
    assert greedy_tour(instance, per_total_time=False) == [0, 2, 1, 0]
    assert check_result(instance, greedy(instance)).score == 6


def test_paper_like_instance_is_checked():
    rng = np.random.default_rng(3)
    coords = np.clip(rng.normal(0, 1, (80, 2)), -1, 1)
    coords[0] = 0
    scores = np.clip(rng.normal(5, 2.5, 80), 0, 10)
    for budget in (2, 6, 10, 16):
        instance = Instance.from_coordinates(coords, scores, budget=budget, speed_kmh=70)
        for method in ("greedy", "greedy-added"):
            result = solve(instance, method)
            checked = check_result(instance, result)
            assert checked.length <= budget + 1e-6


@settings(max_examples=150, deadline=None)
@given(tiny_instances())
def test_tours_are_checked(instance):
    feasible = solve_brute_force(instance).status != "infeasible"
    for method in ("greedy", "greedy-added"):
        result = solve(instance, method)
        check_result(instance, result)
        assert (result.status == "feasible") == feasible


@settings(max_examples=80, deadline=None)
@given(tiny_instances())
def test_never_above_brute_force(instance):
    optimum = solve_brute_force(instance)
    for method in ("greedy", "greedy-added"):
        result = solve(instance, method)
        if optimum.status == "infeasible":
            assert result.status == "infeasible"
        else:
            assert result.score <= optimum.score + 1e-9
