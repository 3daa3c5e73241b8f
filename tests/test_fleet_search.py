"""The fleet heuristic: feasible, never above the optimum, usually at it on tiny instances,
deterministic for a seed and a number of rounds, near the proven optima on Chao's sets."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_fleet_data import TOP_DIR, tiny

from cachetraj.fleet import UAV, Fleet, check_fleet_result
from cachetraj.fleet.enumerate import solve_fleet_brute_force
from cachetraj.fleet.search import fleet_heuristic
from cachetraj.instance import Instance
from cachetraj.io import read_top


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(3, 10),
    budget=st.floats(0.5, 4.0),
    path=st.booleans(),
    k=st.integers(1, 3),
)
def test_feasible_and_never_above_the_optimum(seed, n, budget, path, k):
    instance = tiny(seed, n, budget, path)
    fleet = Fleet.identical(instance, k)
    found = fleet_heuristic(instance, fleet, max_rounds=20, seed=seed)
    check_fleet_result(instance, fleet, found)
    assert found.score <= solve_fleet_brute_force(instance, fleet).score + 1e-9


def test_reaches_the_optimum_on_tiny_instances():
    hits = 0
    for seed in range(12):
        instance = tiny(seed, 10, 2.0)
        fleet = Fleet.identical(instance, 2 + seed % 2)
        found = fleet_heuristic(instance, fleet, max_rounds=60, seed=seed)
        hits += found.score >= solve_fleet_brute_force(instance, fleet).score - 1e-9
    assert hits >= 11


def test_different_uavs_and_determinism():
    instance = tiny(4, 10, 2.0)
    fleet = Fleet((UAV(1.0, 0, 0), UAV(2.0, 3, 3, speed=1.5), UAV(1.5, 0, 0)))
    runs = [fleet_heuristic(instance, fleet, max_rounds=30, seed=3) for _ in range(2)]
    check_fleet_result(instance, fleet, runs[0])
    assert runs[0].tours == runs[1].tours


def test_infeasible_when_a_uav_cannot_reach_its_end():
    instance = tiny(1, 6, 2.0, path=True)
    fleet = Fleet((UAV(10.0, 0, 5), UAV(0.0, 0, 5)))
    assert fleet_heuristic(instance, fleet, max_rounds=5).status == "infeasible"


def diamond(radius: int) -> Instance:
    """Chao's set 6 in small: the points of a diamond lattice, from its bottom corner to its
    top one, each worth 6 times its distance from the axis; the budget just fits a path
    along one edge. The optimum of two UAVs flies both edges (mirror images); a greedy
    first tour down one edge leaves a second whose best path the short tour searches of
    the fleet rounds do not find (the heuristic stayed at 324 of 432 for radius 6)."""
    points = [
        (x, y)
        for y in range(-radius, radius + 1)
        for x in range(-radius, radius + 1)
        if abs(x) + abs(y) <= radius and (x + y - radius) % 2 == 0
    ]
    coords = np.array(points, dtype=float)
    budget = 2 * radius * np.sqrt(2) + 0.05
    scores = 6.0 * np.abs(coords[:, 0])
    return Instance.from_coordinates(coords, scores, budget=budget, end=len(points) - 1)


def test_deep_search_of_one_tour_finds_the_mirror_path():
    # radius 8: since the single-tour search inserts chains of locations, its short runs in
    # the fleet rounds find the mirror path themselves up to radius 7
    instance = diamond(8)
    fleet = Fleet.identical(instance, 2)
    # the budget allows only diagonal steps up, one location per row: two disjoint paths
    # earn at most the two outermost locations of each row, which the two edges are (the
    # fleet exact engine proves 432 at radius 6 in about 5 s, too slow to repeat here)
    optimum = 2 * 6.0 * sum(8 - abs(y) for y in range(-8, 9))
    assert optimum == 768.0
    # 200 rounds found it on 8 to 9 of seeds 0-9 (which ones depends on the single-tour
    # search's random stream), 400 on all 10
    for seed in range(3):
        found = fleet_heuristic(instance, fleet, max_rounds=400, seed=seed)
        check_fleet_result(instance, fleet, found)
        assert found.score == pytest.approx(optimum)
        assert found.stats.get("best_by_deep", 0) >= 1  # the deep search found it
    again = fleet_heuristic(instance, fleet, max_rounds=400, seed=2)
    assert again.tours == found.tours  # reproducible per seed


#: optima proven by the fleet exact engine (benchmarks/results/top_optima.csv)
PROVEN = {
    "p2.2.k": 275.0,
    "p1.3.m": 175.0,
    "p2.3.h": 165.0,
    "p2.4.k": 180.0,
    "p6.2.f": 588.0,  # two mirror paths (see diamond): needs the deep search of one tour
}


@pytest.mark.skipif(not TOP_DIR.is_dir(), reason="Chao's TOP instances are not beside the repo")
@pytest.mark.parametrize(("name", "value"), PROVEN.items())
def test_near_proven_optima(name, value):
    instance, fleet = read_top(TOP_DIR / f"{name}.txt")
    found = fleet_heuristic(instance, fleet, time_limit=2.0, seed=0)
    check_fleet_result(instance, fleet, found)
    assert found.score >= 0.97 * value
