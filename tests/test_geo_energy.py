"""Real UAVs on real maps: WGS84 coordinates, hover time and the energy budget."""

from __future__ import annotations

import contextlib
import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pyproj import Geod

import cachetraj as ct
from cachetraj.distances import EuclideanTime, GeodesicTime, MissionCost
from cachetraj.energy import RotaryWing
from cachetraj.errors import TourError
from cachetraj.geo import from_grid, to_grid

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
WGS84 = Geod(ellps="WGS84")


# -- coordinates ----------------------------------------------------------------------------
@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_geodesic_times_are_pyprojs_lengths_over_the_speed(seed):
    rng = np.random.default_rng(seed)
    latlon = np.column_stack([rng.uniform(-89.9, 89.9, 12), rng.uniform(-180, 180, 12)])
    metric = GeodesicTime(latlon, speed_kmh=54.0)
    i, j = rng.integers(0, 12, 40), rng.integers(0, 12, 40)
    _, _, metres = WGS84.inv(latlon[i, 1], latlon[i, 0], latlon[j, 1], latlon[j, 0])
    np.testing.assert_allclose(metric.pairs(i, j), 60.0 * np.asarray(metres) / 1000 / 54.0)
    matrix = metric.matrix()
    np.testing.assert_allclose(matrix, matrix.T, rtol=1e-12, atol=1e-9)
    assert (np.diag(matrix) == 0).all()
    # broadcast shapes, as the large-instance heuristics ask
    block = metric.pairs(i[:5, None], j[None, :7])
    np.testing.assert_allclose(block, matrix[i[:5, None], j[None, :7]])


def test_known_geodesic_length():
    # Paris (Hôtel de Ville) to the Eiffel Tower: about 4.24 km
    metric = GeodesicTime([[48.8566, 2.3522], [48.8582, 2.2945]], speed_kmh=60.0)
    assert metric.pairs(np.array([0]), np.array([1]))[0] == pytest.approx(4.2378, abs=1e-3)


def test_grid_round_trip_and_scale():
    origin = (48.8566, 2.3522)
    xy = np.array([[0.0, 0.0], [3.0, 4.0], [-2.0, 1.5]])
    latlon = from_grid(xy, origin)
    np.testing.assert_allclose(latlon[0], origin)
    np.testing.assert_allclose(to_grid(latlon, origin), xy, atol=1e-9)
    # azimuthal equidistant: distances from the origin are exact geodesic lengths
    _, _, metres = WGS84.inv(origin[1], origin[0], latlon[1, 1], latlon[1, 0])
    assert metres / 1000 == pytest.approx(5.0, rel=1e-9)


def test_paris_scenario():
    scenario = ct.load_scenario(SCENARIOS / "paris.toml")
    instance = scenario.instance
    assert instance.n == 22 and instance.latlon is not None
    assert instance.metric.flight.kind == "geodesic"
    assert scenario.uav.speed_rule == "max-range" and scenario.uav.budget_unit == "Wh"
    assert scenario.uav.speed_kmh == pytest.approx(3.6 * RotaryWing().max_range_speed())
    # the km grid is centred on the start
    np.testing.assert_allclose(instance.coords[instance.start], 0.0, atol=1e-9)
    result = ct.solve(instance, "greedy-2opt")
    checked = ct.check_result(instance, result)
    assert 0 < result.score < instance.scores.sum()
    assert checked.hover == result.visited - 1  # one minute at each visited landmark


def test_plot_of_a_geographic_scenario_is_in_degrees():
    from cachetraj.plot import plot_tour

    instance = ct.load_scenario(SCENARIOS / "paris.toml").instance
    ax = plot_tour(instance, ct.solve(instance, "greedy"))
    assert "longitude" in ax.get_xlabel() and "latitude" in ax.get_ylabel()
    x0, x1 = ax.get_xlim()
    assert 2.2 < x0 < x1 < 2.5  # degrees east, not km


# -- hover ----------------------------------------------------------------------------------
def _tours(instance):
    """Every tour of a tiny instance: each subset of the optional locations, each order."""
    optional = [int(k) for k in instance.customers]
    for size in range(len(optional) + 1):
        for subset in itertools.combinations(optional, size):
            for order in itertools.permutations(subset):
                yield instance.ids_of([instance.start, *order, instance.end])


def _enumerated_optimum(instance) -> float:
    best = -math.inf
    for tour in _tours(instance):
        with contextlib.suppress(TourError):
            best = max(best, ct.check(instance, tour).score)
    return best


def _random_instance(seed, *, closed=True, energy=None, n=7):
    rng = np.random.default_rng(seed)
    coords = rng.uniform(-1, 1, (n, 2))
    hover = rng.uniform(0, 1.5, n)
    end = 0 if closed else n - 1
    hover[[0, end]] = 0
    budget = rng.uniform(2.0, 8.0) if energy is None else rng.uniform(5.0, 20.0)
    scores = rng.integers(0, 10, n).astype(float)
    return ct.Instance.from_coordinates(
        coords, scores, budget=budget, speed_kmh=40.0, end=end, hover=hover, energy=energy
    )


@pytest.mark.parametrize("closed", [True, False], ids=["closed", "path"])
@pytest.mark.parametrize("energy", [None, RotaryWing()], ids=["time", "energy"])
def test_folded_cost_of_every_tour_is_flight_plus_hover(closed, energy):
    instance = _random_instance(3, closed=closed, energy=energy, n=6)
    flight, hover = instance.metric.flight, instance.metric.hover
    for tour in _tours(instance):
        steps = [instance.index(location) for location in tour]
        folded = float(instance.times[steps[:-1], steps[1:]].sum())
        minutes = float(flight.matrix()[steps[:-1], steps[1:]].sum())
        held = float(hover[steps[1:-1]].sum())
        if energy is None:
            expected = minutes + held
        else:
            expected = (energy.power(40.0 / 3.6) * minutes + (energy.P0 + energy.Pi) * held) / 60
        assert folded == pytest.approx(expected, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("closed", [True, False], ids=["closed", "path"])
def test_exact_equals_enumeration_with_hover(seed, closed):
    energy = RotaryWing() if seed % 2 else None
    instance = _random_instance(seed, closed=closed, energy=energy)
    expected = _enumerated_optimum(instance)
    for method in ("exact", "brute-force"):
        result = ct.solve(instance, method)
        ct.check_result(instance, result)
        assert result.score == pytest.approx(expected), method
    heuristic = ct.solve(instance, "heuristic", time_limit=0.2)
    ct.check_result(instance, heuristic)
    assert heuristic.score <= expected + 1e-9


def test_zero_hover_reproduces_todays_results_exactly():
    plain = ct.paper_instance(30, 5.0, seed=4)
    assert isinstance(plain.metric, EuclideanTime)
    again = ct.Instance.from_coordinates(
        plain.coords, plain.scores, budget=5.0, speed_kmh=70.0, hover=np.zeros(plain.n)
    )
    assert isinstance(again.metric, EuclideanTime)  # no hover: the very same metric
    folded = MissionCost(plain.metric, np.zeros(plain.n))
    np.testing.assert_array_equal(folded.matrix(), plain.times)  # bit for bit
    zero = ct.Instance(plain.ids, plain.scores, folded, 5.0, coords=plain.coords)
    for method in ("exact", "greedy", "greedy-2opt"):
        one, two = ct.solve(plain, method), ct.solve(zero, method)
        assert one.tour == two.tour and one.score == two.score and one.length == two.length


def test_checker_recomputes_flight_and_hover_from_the_raw_data():
    instance = _random_instance(1).with_budget(100.0)
    tour = instance.ids_of([0, 1, 2, 0])
    checked = ct.check(instance, tour)
    flight = instance.metric.flight.matrix()
    assert checked.flight == pytest.approx(flight[0, 1] + flight[1, 2] + flight[2, 0])
    assert checked.hover == pytest.approx(instance.metric.hover[[1, 2]].sum())
    assert checked.length == pytest.approx(checked.flight + checked.hover)
    # a budget just under flight + hover refuses the tour
    tight = instance.with_budget(checked.flight + checked.hover - 1e-3)
    with pytest.raises(TourError, match="over the budget"):
        ct.check(tight, tour)


def test_hover_at_the_start_is_refused():
    with pytest.raises(ct.InputError, match="takes off and lands"):
        ct.Instance.from_coordinates([[0, 0], [1, 0]], [0, 1], budget=5, hover=[1.0, 0.0])


# -- energy ---------------------------------------------------------------------------------
def _zeng(v, P0=79.86, Pi=88.63, U=120.0, v0=4.03, d0=0.6, rho=1.225, s=0.05, A=0.503):
    # eq. (12) of Zeng, Xu & Zhang (2019), written out as printed
    return (
        P0 * (1 + 3 * v**2 / U**2)
        + Pi * math.sqrt(math.sqrt(1 + v**4 / (4 * v0**4)) - v**2 / (2 * v0**2))
        + 0.5 * d0 * rho * s * A * v**3
    )


def test_power_against_the_formula():
    model = RotaryWing()
    assert model.power(0.0) == pytest.approx(79.86 + 88.63, rel=1e-15)
    assert model.hover_power == pytest.approx(168.49)
    for v in (0.5, 5.0, 10.0, 18.3, 30.0):
        assert model.power(v) == pytest.approx(_zeng(v), rel=1e-12)
    other = RotaryWing(P0=100.0, d0=0.3, A=0.8)
    assert other.power(12.0) == pytest.approx(_zeng(12.0, P0=100.0, d0=0.3, A=0.8), rel=1e-12)


def test_optimum_speeds():
    model = RotaryWing()
    endurance, reach = model.max_endurance_speed(), model.max_range_speed()
    # the values Zeng, Xu & Zhang report for these parameters: about 10.2 and 18.3 m/s
    assert endurance == pytest.approx(10.21, abs=0.01)
    assert reach == pytest.approx(18.30, abs=0.01)
    grid = np.linspace(0.01, 60, 600_001)
    power = np.array([_zeng(v) for v in grid[::100]])
    assert endurance == pytest.approx(grid[::100][power.argmin()], abs=0.01)
    assert reach == pytest.approx(grid[::100][(power / grid[::100]).argmin()], abs=0.01)
    assert model.power(endurance) == pytest.approx(power.min(), rel=1e-6)


def test_energy_checker_and_report():
    instance = _random_instance(5, energy=RotaryWing())
    result = ct.solve(instance, "exact")
    checked = ct.check_result(instance, result)
    v = 40.0 / 3.6
    expected = (_zeng(v) * checked.flight + (79.86 + 88.63) * checked.hover) / 60
    assert checked.energy == pytest.approx(expected, rel=1e-12)
    assert checked.length == checked.energy <= instance.budget + ct.BUDGET_TOL
    assert "Wh" in instance.metric.describe()


def test_bad_power_parameters():
    with pytest.raises(ct.InputError, match="v0: must be a positive"):
        RotaryWing(v0=0.0)
    with pytest.raises(ct.InputError, match="d0: must be a non-negative"):
        RotaryWing(d0=-1.0)


# -- sweeps ---------------------------------------------------------------------------------
def test_sweep_over_battery_and_hover(tmp_path):
    from cachetraj.experiments import result_from_row
    from cachetraj.experiments.sweep import load_sweep, run_sweep

    path = tmp_path / "sweep.toml"
    path.write_text(
        f'scenario = "{(SCENARIOS / "paris.toml").as_posix()}"\n'
        '[grid]\nbudget = [40.0, 80.0]\nhover = [0.0, 2.0]\nmethod = ["greedy-2opt"]\n'
    )
    sweep = load_sweep(path)
    frame = run_sweep(sweep, tmp_path / "r.csv", workers=1, progress=False)
    assert len(frame) == 4
    for _, row in frame.iterrows():
        instance, _ = sweep.problem(row)
        assert instance.budget == row["budget"]  # Wh: the scenario's unit
        checked = ct.check_result(instance, result_from_row(row))
        assert checked.hover == pytest.approx(row["hover"] * (row["visited"] - 1))
        assert checked.energy <= row["budget"] + ct.BUDGET_TOL
    visited = frame.set_index(["budget", "hover"])["visited"]
    assert visited[(80.0, 0.0)] > visited[(80.0, 2.0)]


def test_with_hover_keeps_flight_and_energy():
    instance = _random_instance(2, energy=RotaryWing())
    other = instance.with_hover(0.75)
    assert other.metric.flight is instance.metric.flight
    assert other.metric.energy is instance.metric.energy
    assert other.metric.hover[instance.start] == 0 and other.metric.hover[1] == 0.75
    assert isinstance(instance.with_budget(3.0).with_hover(0.0).metric, MissionCost)  # energy
    plain = ct.paper_instance(5, 3.0, seed=0)
    assert plain.with_hover(1.0).with_hover(0.0).metric is plain.metric


def test_paris_codesign_scenario():
    from cachetraj.caching.check import check_caching_result

    scenario = ct.load_scenario(SCENARIOS / "paris-codesign.toml")
    instance, catalogue = scenario.instance, scenario.catalogue
    assert catalogue is not None and instance.metric.energy is not None
    result = ct.solve_caching(instance, catalogue, method="most-popular")
    check_caching_result(instance, catalogue, result)
    checked = ct.check(instance, result.tour)
    assert checked.energy <= 60.0 + ct.BUDGET_TOL and checked.hover == result.visited - 1
