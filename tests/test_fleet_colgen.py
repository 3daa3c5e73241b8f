"""The column-generation bound of fleets: the Lagrangian bound for any multipliers, the
converged master, and the exact engine with and without it, judged by brute force."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import tiny_instances
from hypothesis import given, settings
from hypothesis import strategies as st
from test_fleet_data import TOP_DIR, tiny

from cachetraj.errors import InputError
from cachetraj.fleet import UAV, Fleet, check_fleet, check_fleet_result
from cachetraj.fleet.colgen import column_bound, lagrangian_bound
from cachetraj.fleet.enumerate import solve_fleet_brute_force
from cachetraj.fleet.exact import solve_fleet_exact
from cachetraj.io import read_top


@settings(max_examples=30, deadline=None)
@given(instance=tiny_instances(max_n=7), k=st.integers(2, 3), seed=st.integers(0, 1000))
def test_lagrangian_bound_holds_for_any_multipliers(instance, k, seed):
    # with explicit matrices too (no triangle inequality); multipliers 0 .. twice a score
    fleet = Fleet.identical(instance, k)
    brute = solve_fleet_brute_force(instance, fleet)
    if brute.status == "infeasible":
        return
    optional = fleet.optional(instance)
    rng = np.random.default_rng(seed)
    pi = rng.uniform(0, 2, len(optional)) * instance.scores[optional]
    pi[rng.random(len(optional)) < 0.3] = 0.0
    bound, tours, solved = lagrangian_bound(instance, fleet, pi, deadline=np.inf)
    assert solved
    assert np.isfinite(bound) and bound >= brute.score - 1e-6
    for tour in tours:
        assert tour is None or fleet.instance_of(instance, 0).fits(tour)


def test_lagrangian_bound_counts_each_uav_of_a_group():
    # no multipliers: every UAV of the group may collect the one-UAV optimum
    instance = tiny(3, 9, 2.0)
    fleet = Fleet.identical(instance, 3)
    bound, _, _ = lagrangian_bound(
        instance, fleet, np.zeros(len(fleet.optional(instance))), deadline=np.inf
    )
    brute = solve_fleet_brute_force(instance, fleet)
    assert bound >= brute.score - 1e-6
    with pytest.raises(ValueError, match="pi needs"):
        lagrangian_bound(instance, fleet, -np.ones(len(fleet.optional(instance))), deadline=np.inf)


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(5, 9), k=st.integers(2, 3), path=st.booleans())
def test_converged_master_bounds_the_optimum(seed, n, k, path):
    instance = tiny(seed, n, 2.0, path)
    fleet = Fleet.identical(instance, k)
    brute = solve_fleet_brute_force(instance, fleet)
    if brute.status == "infeasible":
        return
    column = column_bound(instance, fleet, deadline=np.inf, seed=seed)
    assert column.converged
    assert column.bound == pytest.approx(column.lp, abs=1e-6)
    assert column.bound >= brute.score - 1e-6
    if column.tours is not None:
        checked = check_fleet(instance, fleet, fleet.ids_of_tours(instance, column.tours))
        assert checked.score == pytest.approx(column.score)
        assert column.score <= brute.score + 1e-6


@pytest.mark.parametrize("columns", [0.0, 0.5])
@pytest.mark.parametrize("seed", range(4))
def test_exact_with_and_without_columns_matches_brute_force(columns, seed):
    instance = tiny(seed, 9, 2.0, path=seed % 2 == 1)
    fleet = Fleet.identical(instance, 2 + seed % 2)
    exact = solve_fleet_exact(instance, fleet, columns=columns, time_limit=60)
    check_fleet_result(instance, fleet, exact)
    brute = solve_fleet_brute_force(instance, fleet)
    assert exact.status == ("infeasible" if brute.status == "infeasible" else "optimal")
    assert exact.score == pytest.approx(brute.score)


def test_columns_with_different_uavs():
    # two groups, each with its own row and pricing problem
    instance = tiny(7, 9, 2.0)
    fleet = Fleet((UAV(1.0, 0, 0), UAV(2.0, 0, 0, speed=1.5), UAV(1.5, 3, 3), UAV(1.5, 3, 3)))
    brute = solve_fleet_brute_force(instance, fleet)
    column = column_bound(instance, fleet, deadline=np.inf)
    assert column.converged and column.bound >= brute.score - 1e-6
    exact = solve_fleet_exact(instance, fleet, columns=1.0, time_limit=60)
    check_fleet_result(instance, fleet, exact)
    assert exact.score == pytest.approx(brute.score)


@pytest.mark.slow
@pytest.mark.skipif(not TOP_DIR.is_dir(), reason="Chao's TOP instances are not beside the repo")
def test_column_bound_proves_p5_2_j():
    # branch-and-cut alone stops at a 12.9 % gap in 120 s; the converged master's bound
    # meets the fleet heuristic's plan
    instance, fleet = read_top(TOP_DIR / "p5.2.j.txt")
    result = solve_fleet_exact(instance, fleet, time_limit=300)
    check_fleet_result(instance, fleet, result)
    assert result.status == "optimal" and result.score == pytest.approx(580.0)
    assert "model_s" not in result.stats  # no branch-and-cut


@pytest.mark.parametrize("share", [-0.1, 1.5, "half"])
def test_columns_share_is_checked(share):
    instance = tiny(1, 6, 2.0)
    with pytest.raises(InputError, match="columns must be a share"):
        solve_fleet_exact(instance, Fleet.identical(instance, 2), columns=share)
