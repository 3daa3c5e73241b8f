"""Conflict cliques (cachetraj.solvers.conflicts): sound against brute force, separated
cliques that are cliques and violated, and a root LP they make tighter."""

from __future__ import annotations

import itertools

import numpy as np
from conftest import tiny_instances
from hypothesis import given, settings
from hypothesis import strategies as st

from cachetraj import Instance
from cachetraj.models.utd import model_arcs
from cachetraj.paths import reachable
from cachetraj.solvers.conflicts import conflict_matrix, violated_cliques
from cachetraj.solvers.enumerate import solve_brute_force
from cachetraj.solvers.root_fixing import root_fixing


def visits_both(instance: Instance, i: int, j: int) -> bool:
    """Whether some tour within the budget visits ``i`` and ``j`` (brute force)."""
    scores = np.zeros(instance.n)
    scores[[i, j]] = 1.0
    return solve_brute_force(instance.with_scores(scores)).score >= 2.0 - 1e-9


@settings(max_examples=120, deadline=None)
@given(instance=tiny_instances(max_n=8))
def test_conflicting_pairs_are_never_visited_together(instance):
    conflicts = conflict_matrix(instance)
    assert (conflicts == conflicts.T).all() and not conflicts.diagonal().any()
    assert not conflicts[[instance.start, instance.end]].any()
    optional = instance.customers.tolist()
    for i, j in itertools.combinations(optional, 2):
        if conflicts[i, j]:
            assert not visits_both(instance, i, j)


def test_a_detour_shorter_than_the_direct_hop_is_no_conflict():
    # 1 -> 2 takes 10 directly, 2 by way of 3: the tour 0-1-3-2-0 (4) visits both
    times = np.array(
        [[0, 1, 1, 5, 2], [1, 0, 10, 1, 9], [1, 10, 0, 1, 9], [5, 1, 1, 0, 9], [2, 9, 9, 9, 0]],
        dtype=float,
    )
    instance = Instance.from_matrix(times, [0, 10, 10, 0, 4], budget=4.0, start=0, end=0)
    conflicts = conflict_matrix(instance)
    assert visits_both(instance, 1, 2) and not conflicts[1, 2]
    assert conflicts[1, 4] and not visits_both(instance, 1, 4)


@settings(max_examples=80, deadline=None)
@given(
    points=st.lists(
        st.tuples(st.integers(0, 6), st.integers(0, 6)), min_size=3, max_size=8, unique=True
    ),
    budget=st.floats(0, 30),
)
def test_every_conflict_is_found_where_times_are_euclidean(points, budget):
    # with the triangle inequality the bound is a tour's length: nothing is missed
    instance = Instance.from_coordinates(points, [0] + [1] * (len(points) - 1), budget=budget)
    conflicts = conflict_matrix(instance)
    ok = reachable(instance)
    for i, j in itertools.combinations(instance.customers.tolist(), 2):
        if ok[i] and ok[j]:
            assert conflicts[i, j] == (not visits_both(instance, i, j))


@settings(max_examples=200, deadline=None)
@given(
    edges=st.lists(st.booleans(), min_size=45, max_size=45),
    y=st.lists(st.floats(0, 1), min_size=10, max_size=10),
)
def test_separated_cliques_are_violated_maximal_cliques(edges, y):
    n, tolerance = 10, 0.05
    conflicts = np.zeros((n, n), dtype=bool)
    conflicts[np.triu_indices(n, 1)] = edges
    conflicts |= conflicts.T
    y = np.array(y)
    found = violated_cliques(y, conflicts, tolerance=tolerance)
    assert len({tuple(c) for c in found}) == len(found)
    for clique in found:
        assert clique == sorted(clique)
        assert all(conflicts[a, b] for a, b in itertools.combinations(clique, 2))
        assert y[clique].sum() > 1 + tolerance
        others = np.setdiff1d(np.arange(n), clique)
        assert not any(conflicts[k, clique].all() for k in others)  # maximal
    violated_edge = (conflicts & (y[:, None] + y[None, :] > 1 + tolerance)).any()
    if violated_edge:
        assert found


def spread_instance() -> Instance:
    """Seven unit-score points around a depot, budget 14: two of them fit a tour, and the
    root LP without cliques (3.32) spreads its visits over pairs no tour takes together."""
    points = [(0, 0), (2, 5), (4, 3), (2, -4), (-3, 4), (-2, 4), (-4, -2), (5, 0)]
    return Instance.from_coordinates(points, [0] + [1] * 7, budget=14.0)


def test_cliques_tighten_the_root_lp_to_the_optimum():
    instance = spread_instance()
    assert solve_brute_force(instance).score == 2.0
    arcs, start_tour = model_arcs(instance), [0, 0]
    plain = root_fixing(instance, arcs, reachable(instance), start_tour)
    cut = root_fixing(
        instance, arcs, reachable(instance), start_tour, conflicts=conflict_matrix(instance)
    )
    assert plain.bound > 3.3
    assert cut.stats["cliques"] >= 1
    assert 2.0 - 1e-9 <= cut.bound <= 2.0 + 1e-6
