"""The degree bound: above every tour (brute force, any times), the same with or without the
dense matrix, and given up when its pass would not end in time."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import tiny_instances
from hypothesis import given, settings

from cachetraj import Instance, paper_instance
from cachetraj.solvers.degree_bound import cheapest_hops, degree_bound
from cachetraj.solvers.enumerate import solve_brute_force


@settings(max_examples=300, deadline=None)
@given(tiny_instances(max_n=8))
def test_the_bound_is_above_every_tour(instance):
    optimum = solve_brute_force(instance)
    if optimum.status != "infeasible":
        assert degree_bound(instance) >= optimum.score - 1e-9


@settings(max_examples=100, deadline=None)
@given(tiny_instances(max_n=8))
def test_cheapest_hops_are_those_of_the_matrix(instance):
    times = np.array(instance.times, dtype=float)
    np.fill_diagonal(times, np.inf)
    out, into, through = cheapest_hops(instance)
    assert np.array_equal(out, times.min(axis=1))
    assert np.array_equal(into, times.min(axis=0))
    n = instance.n
    for v in range(n):
        ways = [
            times[w, v] + times[v, u] for w in range(n) for u in range(n) if len({w, u, v}) == 3
        ]
        assert through[v] == pytest.approx(0.5 * min(ways, default=math.inf))


def test_asymmetric_times_take_a_second_best_where_in_and_out_share_a_neighbour():
    times = np.array([[0, 1, 5, 9], [1, 0, 2, 7], [5, 3, 0, 1], [9, 8, 4, 0]], dtype=float)
    instance = Instance.from_matrix(times, [0, 1, 1, 1], budget=10.0)
    # location 1: in from 0 (1), out to 0 (1) is one neighbour; best distinct: 1 + 2 or 3 + 1
    assert cheapest_hops(instance)[2][1] == pytest.approx(1.5)


def test_without_the_matrix_the_bound_is_the_same(monkeypatch):
    instance = paper_instance(300, budget_min=6.0, seed=3)
    assert instance.metric._matrix is None
    without = degree_bound(instance)
    assert instance.metric._matrix is None  # the pass built no matrix
    instance.times  # noqa: B018 - built now, the pass reads its rows
    assert degree_bound(instance) == pytest.approx(without, rel=1e-12)


def test_the_bound_rounds_down_integer_scores_and_holds_on_oplib(op_dir):
    from cachetraj.io import read_oplib

    instance = read_oplib(op_dir / "oplib" / "instances" / "gen1" / "rd400-gen1-50.oplib")
    bound = degree_bound(instance)
    assert bound == int(bound) and bound >= 239  # the published optimum


def test_a_pass_that_would_end_too_late_is_given_up():
    instance = paper_instance(3_000, budget_min=8.0, seed=1)
    assert degree_bound(instance, deadline=0.0) is None
