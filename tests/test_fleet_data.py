"""Fleet data: the fleet description, its result, the fleet checker, the TOP reader, brute force."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cachetraj import Instance
from cachetraj.cli import main
from cachetraj.errors import InputError, TourError
from cachetraj.fleet import UAV, Fleet, FleetResult, check_fleet, check_fleet_result
from cachetraj.fleet.enumerate import solve_fleet_brute_force
from cachetraj.fleet.solve import solve_fleet
from cachetraj.io import read_instance, read_top
from cachetraj.solvers.enumerate import solve_brute_force

TOP_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "benchmarks" / "top"


def tiny(seed: int, n: int = 8, budget: float = 2.5, path: bool = False) -> Instance:
    rng = np.random.default_rng(seed)
    coords = rng.uniform(-1, 1, (n, 2))
    scores = rng.integers(1, 10, n).astype(float)
    scores[0] = 0.0
    end = n - 1 if path else 0
    if path:
        scores[end] = 0.0
    return Instance.from_coordinates(coords, scores, budget=budget, end=end, name=f"tiny{seed}")


@st.composite
def tiny_fleets(draw):
    seed = draw(st.integers(0, 10_000))
    n = draw(st.integers(3, 9))
    path = draw(st.booleans())
    instance = tiny(seed, n, draw(st.floats(0.5, 4.0)), path)
    return instance, draw(st.integers(1, 3))


# -- the fleet description -----------------------------------------------------------------
def test_identical_fleet():
    instance = tiny(0)
    fleet = Fleet.identical(instance, 3)
    assert fleet.size == 3 and fleet.identical_groups() == [[0, 1, 2]]
    assert fleet.instance_of(instance, 1).budget == instance.budget


@pytest.mark.parametrize("count", [0, -1, 1.5, True])
def test_bad_count(count):
    with pytest.raises(InputError, match="count"):
        Fleet.identical(tiny(0), count)


def test_from_table():
    instance = tiny(0, path=True)
    fleet = Fleet.from_table(
        instance,
        uavs=[{"budget_min": 1.0, "start": 3}, {"speed_kmh": 140.0, "name": "fast"}],
        speed_kmh=70.0,
    )
    assert fleet.uavs[0].start == 3 and fleet.uavs[0].end == 3 and fleet.uavs[0].budget == 1.0
    assert fleet.uavs[1].speed == 2.0 and fleet.uavs[1].end == instance.end
    assert fleet.instance_of(instance, 1).budget == 2 * instance.budget
    assert len(fleet.identical_groups()) == 2
    assert Fleet.from_table(instance, {"count": 2}).size == 2
    assert Fleet.from_table(instance).size == 1


@pytest.mark.parametrize(
    ("fleet", "uavs", "message"),
    [
        ({"count": 2}, [{}], "either \\[fleet\\] count = K .* or \\[\\[uav\\]\\] tables, not both"),
        ({"count": 0}, None, "fleet.count: must be at least 1 UAV, got 0"),
        (None, [{"start": "nowhere"}], "uav\\[1\\].start: 'nowhere' is not a location id"),
        (None, [{}, {"budget": 3}], "uav\\[2\\].budget: unknown key; did you mean 'budget_min'"),
        (None, [{"budget_min": -1}], "uav\\[1\\].budget_min: must be a non-negative"),
        ({"cout": 2}, None, "fleet.cout: unknown key"),
    ],
)
def test_bad_tables(fleet, uavs, message):
    with pytest.raises(InputError, match=message) as error:
        Fleet.from_table(tiny(0), fleet, uavs, speed_kmh=70.0, source="s.toml")
    assert "\n" not in str(error.value)


# -- the checker -----------------------------------------------------------------------------
def test_checker_refuses_shared_and_overlong_tours():
    instance = tiny(0, budget=10.0)
    fleet = Fleet.identical(instance, 2)
    checked = check_fleet(instance, fleet, [[0, 1, 2, 0], [0, 3, 0]])
    assert checked.score == pytest.approx(instance.scores[[1, 2, 3]].sum())
    with pytest.raises(TourError, match="location 2 is on the tours of UAV 1 and 2"):
        check_fleet(instance, fleet, [[0, 1, 2, 0], [0, 2, 0]])
    with pytest.raises(TourError, match="2 tours for 3 UAVs"):
        check_fleet(instance, Fleet.identical(instance, 3), [[0, 0], [0, 0]])
    short = Fleet((UAV(10.0, 0, 0), UAV(0.1, 0, 0)))
    with pytest.raises(TourError, match="UAV 2: tour takes"):
        check_fleet(instance, short, [[0, 0], [0, 1, 0]])
    slow_ok = Fleet((UAV(10.0, 0, 0), UAV(0.1, 0, 0, speed=1000.0)))
    check_fleet(instance, slow_ok, [[0, 0], [0, 1, 0]])


def test_checker_recomputes_the_reported_values():
    instance = tiny(1, budget=10.0)
    fleet = Fleet.identical(instance, 2)
    result = FleetResult.from_indices(
        instance, fleet, [[0, 1, 0], [0, 2, 3, 0]], method="m", status="feasible"
    )
    check_fleet_result(instance, fleet, result)
    bad = FleetResult(**{**result.__dict__, "score": result.score + 1})
    with pytest.raises(TourError, match="reported score"):
        check_fleet_result(instance, fleet, bad)


def test_json_has_tours_and_caches():
    instance = tiny(1, budget=10.0)
    fleet = Fleet.identical(instance, 2)
    result = FleetResult.from_indices(
        instance, fleet, [[0, 1, 0], [0, 2, 0]], method="m", status="optimal"
    )
    record = json.loads(json.dumps(result.to_dict()))
    assert record["tours"] == [[0, 1, 0], [0, 2, 0]] and record["caches"] is None
    assert record["gap"] == 0.0 and len(record["lengths"]) == 2


# -- brute force -----------------------------------------------------------------------------
@settings(max_examples=30, deadline=None)
@given(tiny_fleets())
def test_brute_force_is_feasible_and_monotone(case):
    instance, k = case
    results = [solve_fleet_brute_force(instance, Fleet.identical(instance, j)) for j in (1, k)]
    for j, result in zip((1, k), results, strict=True):
        check_fleet_result(instance, Fleet.identical(instance, j), result)
    assert results[0].score == pytest.approx(solve_brute_force(instance).score)
    assert results[1].score >= results[0].score - 1e-9


def test_one_uav_is_the_single_uav_result():
    instance = tiny(3, budget=3.0)
    for method in ("brute-force", "heuristic"):
        fleet_result = solve_fleet(instance, Fleet.identical(instance, 1), method, seed=1)
        single = solve_fleet(instance, Fleet.identical(instance, 1), method, seed=1)
        assert fleet_result.tours == single.tours
    single = solve_brute_force(instance)
    fleet_result = solve_fleet(instance, Fleet.identical(instance, 1), "brute-force")
    assert fleet_result.tours == (single.tour,) and fleet_result.score == single.score


# -- TOP files -------------------------------------------------------------------------------
TINY_TOP = "n 5\nm 2\ntmax 4.0\n0 0 0\n1 0 5\n0 1 6\n-1 0 7\n0 0.1 0\n"


def test_read_top(tmp_path):
    path = tmp_path / "t.txt"
    path.write_text(TINY_TOP)
    instance, fleet = read_top(path)
    assert instance.n == 5 and instance.start == 0 and instance.end == 4 and fleet.size == 2
    assert instance.ids == (1, 2, 3, 4, 5) and instance.budget == 4.0
    with pytest.raises(InputError, match="Team Orienteering instance with 2 paths"):
        read_instance(path)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("n 5\nm 0\ntmax 4\n", "m = 0"),
        ("n 3\nk 2\ntmax 4\n0 0 0\n1 1 1\n2 2 0\n", "line 2: expected 'm <number>'"),
        ("n 3\nm 2\ntmax 4\n0 0 0\n1 1\n2 2 0\n", "line 5: expected 'x y score'"),
        ("n 4\nm 2\ntmax 4\n0 0 0\n1 1 1\n2 2 0\n", "n = 4 but 3 points follow"),
    ],
)
def test_bad_top_files(tmp_path, text, message):
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(InputError, match=message):
        read_top(path)


def test_cli_solves_a_top_file(tmp_path, capsys):
    path = tmp_path / "t.txt"
    path.write_text(TINY_TOP)
    assert main(["solve", str(path), "--method", "brute-force", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["score"] == 18 and len(record["tours"]) == 2
    assert main(["solve", str(path), "--method", "greedy"]) == 2
    assert "unknown fleet method 'greedy'" in capsys.readouterr().err


@pytest.mark.skipif(not TOP_DIR.is_dir(), reason="Chao's TOP instances are not beside the repo")
def test_reads_every_chao_file():
    files = sorted(TOP_DIR.glob("p*.txt"))
    assert len(files) == 387
    for path in files[::25]:
        instance, fleet = read_top(path)
        assert instance.scores[0] == 0 and instance.scores[-1] == 0 and 2 <= fleet.size <= 4
