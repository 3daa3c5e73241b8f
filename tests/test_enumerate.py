"""Brute force (subset DP) against a plain enumeration of every ordered visit sequence."""

from __future__ import annotations

import itertools

import pytest
from conftest import tiny_instances
from hypothesis import given, settings

from cachetraj import BUDGET_TOL, Instance, check_result, solve
from cachetraj.solvers.enumerate import MAX_OPTIONAL, solve_brute_force


def permutation_optimum(instance: Instance) -> float | None:
    """Best score over every sequence of distinct optional locations; ``None``: none fits."""
    times = instance.times
    best = None
    optional = [int(k) for k in instance.customers]
    for size in range(len(optional) + 1):
        for middle in itertools.permutations(optional, size):
            tour = [instance.start, *middle, instance.end]
            length = sum(times[a, b] for a, b in zip(tour, tour[1:], strict=False))
            if length <= instance.budget + BUDGET_TOL:
                score = float(instance.scores[sorted(set(tour))].sum())
                best = score if best is None else max(best, score)
    return best


@settings(max_examples=300, deadline=None)
@given(tiny_instances(max_n=7))
def test_brute_force_matches_permutations(instance):
    result = solve_brute_force(instance)
    expected = permutation_optimum(instance)
    if expected is None:
        assert result.status == "infeasible"
        assert result.tour == ()
    else:
        assert result.status == "optimal"
        assert result.score == pytest.approx(expected, abs=1e-9)
        assert result.bound == result.score
    check_result(instance, result)


def test_fixtures(tiny_closed, tiny_path, empty_budget, all_fit):
    assert solve(tiny_closed, "brute-force").score == 14
    assert solve(tiny_path, "brute-force").tour == (0, 1, 2, 3)
    empty = solve(empty_budget, "brute-force")
    assert empty.tour == (0, 0) and empty.length == 0
    full = solve(all_fit, "brute-force")
    assert full.visited == all_fit.n and full.score == pytest.approx(sum(all_fit.scores))


def test_path_out_of_budget_is_infeasible():
    instance = Instance.from_coordinates([(0, 0), (5, 0), (1, 0)], [1, 2, 3], budget=4, end=1)
    result = solve_brute_force(instance)
    assert result.status == "infeasible"
    check_result(instance, result)


def test_shortest_of_equal_scores():
    # 1 and 2 score the same; 2 is nearer, and the budget fits only one of them
    instance = Instance.from_coordinates([(0, 0), (3, 0), (-1, 0)], [0, 4, 4], budget=6.5)
    assert solve_brute_force(instance).tour == (0, 2, 0)


def test_refuses_large_instances():
    n = MAX_OPTIONAL + 2
    instance = Instance.from_coordinates([(k, 0) for k in range(n)], [1] * n, budget=5)
    with pytest.raises(ValueError, match="at most"):
        solve_brute_force(instance)
