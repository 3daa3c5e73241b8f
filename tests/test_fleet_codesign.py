"""Fleet co-design: brute force (every assignment x every cache per UAV) against the exact
model and the heuristic; one UAV is today's caching reward; distinct caches never lose to a
shared one at the optimum."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from test_fleet_data import tiny

from cachetraj.caching.solve import solve_caching
from cachetraj.caching.zipf import zipf_catalogue
from cachetraj.errors import TourError
from cachetraj.fleet import UAV, Fleet, check_fleet
from cachetraj.fleet.codesign import (
    codesign_heuristic,
    codesign_reward,
    shared_cache,
    solve_codesign_brute_force,
    solve_codesign_exact,
)


def case(seed: int, n: int = 7, k: int = 2, locality: float = 0.8, budget: float = 2.5):
    instance = tiny(seed, n, budget)
    catalogue = zipf_catalogue(
        instance, files=5, locality=locality, capacity=2, seed=seed, sizes="equal"
    )
    return instance, Fleet.identical(instance, k), catalogue


def enumerate_everything(instance, fleet, catalogue) -> float:
    """Every owner of every location x every cache per UAV (independent of the module)."""
    optional = [int(i) for i in fleet.optional(instance)]
    from cachetraj.fleet.enumerate import shortest_paths_by_set

    caches = [
        c
        for r in range(catalogue.n_files + 1)
        for c in itertools.combinations(range(catalogue.n_files), r)
        if catalogue.sizes[list(c)].sum() <= catalogue.capacity + 1e-9
    ]
    weights = np.asarray(catalogue.weights)
    paths = [shortest_paths_by_set(instance.times, u.start, u.end, optional) for u in fleet.uavs]
    best = -1.0
    for owners in itertools.product(range(fleet.size + 1), repeat=len(optional)):
        sets = [
            [i for i, o in zip(optional, owners, strict=True) if o == k + 1]
            for k in range(fleet.size)
        ]
        masks = [sum(1 << optional.index(i) for i in s) for s in sets]
        if any(paths[k][0][mask] > fleet.uavs[k].budget + 1e-6 for k, mask in enumerate(masks)):
            continue
        total = 0.0
        for k, s in enumerate(sets):
            served = s + ([instance.start] if k == 0 else [])
            total += max(weights[np.ix_(served, list(c))].sum() if c else 0.0 for c in caches)
        best = max(best, total)
    return best


@pytest.mark.parametrize("seed", range(4))
def test_brute_force_and_exact_agree_with_full_enumeration(seed):
    instance, fleet, catalogue = case(seed)
    brute = solve_codesign_brute_force(instance, fleet, catalogue)
    assert brute.score == pytest.approx(enumerate_everything(instance, fleet, catalogue))
    assert codesign_reward(instance, fleet, catalogue, brute.tours, brute.caches) == pytest.approx(
        brute.score
    )
    exact = solve_codesign_exact(instance, fleet, catalogue, incumbent=seed % 2 == 0)
    check_fleet(instance, fleet, exact.tours)
    assert exact.status == "optimal" and exact.score == pytest.approx(brute.score)


@pytest.mark.parametrize("seed", range(6))
def test_heuristic_and_shared_cache_below_the_optimum(seed):
    instance, fleet, catalogue = case(seed, n=8, k=2 + seed % 2)
    brute = solve_codesign_brute_force(instance, fleet, catalogue)
    ours = codesign_heuristic(instance, fleet, catalogue, time_limit=0.5, seed=seed)
    shared = shared_cache(instance, fleet, catalogue, time_limit=0.3, seed=seed)
    for result in (ours, shared):
        assert codesign_reward(instance, fleet, catalogue, result.tours, result.caches) == (
            pytest.approx(result.score)
        )
        assert result.score <= brute.score + 1e-9
    assert ours.score >= 0.9 * brute.score


def test_one_uav_is_todays_caching_reward():
    instance, _, catalogue = case(2, n=8)
    single = solve_caching(instance, catalogue, method="exact")
    fleet = solve_codesign_brute_force(instance, Fleet.identical(instance, 1), catalogue)
    assert fleet.score == pytest.approx(single.score)


def test_per_uav_capacities_and_bad_caches():
    instance, _, catalogue = case(3)
    fleet = Fleet((UAV(2.5, 0, 0, capacity=1), UAV(2.5, 0, 0, capacity=3)))
    brute = solve_codesign_brute_force(instance, fleet, catalogue)
    assert [len(c) for c in brute.caches][0] <= 1
    exact = solve_codesign_exact(instance, fleet, catalogue)
    assert exact.score == pytest.approx(brute.score)
    with pytest.raises(TourError, match="over its capacity"):
        codesign_reward(instance, fleet, catalogue, brute.tours, [catalogue.files[:3]] * 2)


def test_heuristic_interrupted_before_its_first_round_returns_a_checked_pair():
    from cachetraj import interrupt

    instance, fleet, catalogue = case(1, n=8)
    with interrupt.stopping_on_signals():
        interrupt.request()
        result = codesign_heuristic(instance, fleet, catalogue, time_limit=5.0, seed=1)
    check_fleet(instance, fleet, result.tours)
    assert codesign_reward(instance, fleet, catalogue, result.tours, result.caches) == (
        pytest.approx(result.score)
    )
