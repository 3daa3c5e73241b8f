"""The fleet model and its branch-and-cut: brute force on tiny instances, monotone in K,
one UAV as the single-UAV engine, time limits with bound and gap, known optima."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from conftest import tiny_instances
from hypothesis import given, settings
from hypothesis import strategies as st
from test_fleet_data import TOP_DIR, tiny

from cachetraj import Instance
from cachetraj.fleet import UAV, Fleet, check_fleet_result
from cachetraj.fleet.enumerate import solve_fleet_brute_force
from cachetraj.fleet.exact import solve_fleet_exact
from cachetraj.fleet.model import build_fleet_model
from cachetraj.fleet.solve import solve_fleet
from cachetraj.io import read_top
from cachetraj.solvers.exact import solve_exact

OPTIMA = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "top_optima.csv"


@settings(max_examples=12, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(4, 9),
    budget=st.floats(0.8, 4.0),
    path=st.booleans(),
    k=st.integers(2, 3),
    symmetry=st.sampled_from(["lowest", "score", "none"]),
)
def test_exact_matches_brute_force(seed, n, budget, path, k, symmetry):
    instance = tiny(seed, n, budget, path)
    fleet = Fleet.identical(instance, k)
    exact = solve_fleet_exact(instance, fleet, symmetry=symmetry, incumbent=seed % 2 == 0)
    check_fleet_result(instance, fleet, exact)
    brute = solve_fleet_brute_force(instance, fleet)
    assert exact.status == ("infeasible" if brute.status == "infeasible" else "optimal")
    assert exact.score == pytest.approx(brute.score)


@settings(max_examples=40, deadline=None)
@given(instance=tiny_instances(max_n=7), k=st.integers(2, 3))
def test_exact_matches_brute_force_without_the_triangle_inequality(instance, k):
    # tiny_instances draws explicit matrices too: a detour may be shorter than a direct hop
    fleet = Fleet.identical(instance, k)
    exact = solve_fleet_exact(instance, fleet)
    check_fleet_result(instance, fleet, exact)
    brute = solve_fleet_brute_force(instance, fleet)
    assert exact.status == ("infeasible" if brute.status == "infeasible" else "optimal")
    assert exact.score == pytest.approx(brute.score)


def test_incompatible_pairs_count_detours():
    # 1 -> 2 directly takes 10, by way of 3 only 2: one UAV visits both (0-1-3-2-0, 4 of
    # 4), the other the far location 4 (the pair's row once cut this optimum off: 20, not 24)
    times = np.array(
        [[0, 1, 1, 5, 2], [1, 0, 10, 1, 9], [1, 10, 0, 1, 9], [5, 1, 1, 0, 9], [2, 9, 9, 9, 0]],
        dtype=float,
    )
    instance = Instance.from_matrix(times, [0, 10, 10, 0, 4], budget=4.0, start=0, end=0)
    fleet = Fleet.identical(instance, 2)
    exact = solve_fleet_exact(instance, fleet)
    check_fleet_result(instance, fleet, exact)
    assert exact.status == "optimal" and exact.score == pytest.approx(24.0)
    assert solve_fleet_brute_force(instance, fleet).score == pytest.approx(24.0)


def test_exact_with_different_uavs():
    instance = tiny(7, 9, 2.0)
    fleet = Fleet(
        (UAV(1.0, 0, 0), UAV(2.0, 0, 0, speed=1.5), UAV(1.5, 3, 3), UAV(1.5, 3, 3, name="twin"))
    )
    exact = solve_fleet_exact(instance, fleet)
    check_fleet_result(instance, fleet, exact)
    assert exact.score == pytest.approx(solve_fleet_brute_force(instance, fleet).score)


def test_more_uavs_never_worse():
    instance = tiny(11, 10, 2.0, path=True)
    scores = [solve_fleet_exact(instance, Fleet.identical(instance, k)).score for k in (1, 2, 3)]
    assert scores[0] <= scores[1] <= scores[2]


def test_one_uav_is_the_single_uav_engine():
    instance = tiny(5, 10, 2.5)
    single = solve_exact(instance)
    fleet = solve_fleet(instance, Fleet.identical(instance, 1), "exact")
    assert fleet.tours == (single.tour,) and fleet.score == single.score
    model_one = solve_fleet_exact(instance, Fleet.identical(instance, 1))
    assert model_one.score == pytest.approx(single.score)


def test_model_structure():
    instance = tiny(2, 8, 2.0)
    model = build_fleet_model(instance, Fleet.identical(instance, 3))
    assert len(model.blocks) == 3 and len(model.symmetry) > 0
    assert not model.uav0.objective.active and model.objective.active
    with pytest.raises(Exception, match="unknown symmetry rule"):
        build_fleet_model(instance, Fleet.identical(instance, 2), symmetry="orbits")


@pytest.mark.skipif(not TOP_DIR.is_dir(), reason="Chao's TOP instances are not beside the repo")
def test_time_limit_gives_bound_and_gap():
    instance, fleet = read_top(TOP_DIR / "p4.2.j.txt")
    result = solve_fleet_exact(instance, fleet, time_limit=4.0)
    check_fleet_result(instance, fleet, result)
    assert result.status in ("time_limit", "optimal")
    assert result.bound is not None and result.bound >= result.score
    assert result.gap is not None and 0 <= result.gap < 1


#: quick instances whose optima are proven in seconds (values as in top_optima.csv)
QUICK = {"p2.2.a": 90.0, "p2.3.g": 145.0, "p2.4.k": 180.0, "p2.2.k": 275.0, "p3.4.k": 350.0}


@pytest.mark.skipif(not TOP_DIR.is_dir(), reason="Chao's TOP instances are not beside the repo")
@pytest.mark.parametrize(("name", "value"), QUICK.items())
def test_known_optima(name, value):
    instance, fleet = read_top(TOP_DIR / f"{name}.txt")
    result = solve_fleet_exact(instance, fleet, time_limit=60)
    check_fleet_result(instance, fleet, result)
    assert result.status == "optimal" and result.score == pytest.approx(value)


def _proven() -> list[tuple[str, float]]:
    if not OPTIMA.exists():
        return []
    with OPTIMA.open() as handle:
        return [(row["instance"], float(row["value"])) for row in csv.DictReader(handle)]


@pytest.mark.slow
@pytest.mark.skipif(not TOP_DIR.is_dir(), reason="Chao's TOP instances are not beside the repo")
@pytest.mark.parametrize(("name", "value"), _proven()[::5])
def test_every_fifth_proven_optimum_reproduced(name, value):
    instance, fleet = read_top(TOP_DIR / f"{name}.txt")
    result = solve_fleet_exact(instance, fleet, time_limit=120)
    assert result.status == "optimal" and result.score == pytest.approx(value)
    assert np.isfinite(result.bound)
