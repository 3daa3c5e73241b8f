"""Fleet export (one ``.plan`` / ``.waypoints`` file per UAV, one GeoJSON / KML map of all)
read back by the readers the single-UAV tests use, the refusals before the solve, and
``--max-iterations`` on fleets (the same tours under any time limit, checker-passed)."""

from __future__ import annotations

import json
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest
from test_fleet_scenario import _result  # a FleetResult of a --json record
from test_mission import delivery_seconds, run
from test_mission import scenario as mission_scenario

from cachetraj.cli import main
from cachetraj.fleet.check import check_fleet_result
from cachetraj.fleet.result import FleetResult
from cachetraj.io import load_scenario
from cachetraj.mission import export_fleet_mission, fleet_paths

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
KML = "{http://www.opengis.net/kml/2.2}"

# base (all start there), A and B; a second base D where the third UAV lands (a path)
CSV = (
    "id,lat,lon,score,hover_min\nbase,48.85,2.35,0,\nA,48.86,2.35,5,2\nB,48.85,2.37,3,\n"
    "C,48.853,2.352,1,\nD,48.845,2.345,0,0\nE,48.86,2.36,4,\nF,48.84,2.36,2,1\n"
)
# three different UAVs: a slow one, a fast one, one flying a path from base to D
FLEET = (
    '[[uav]]\nname = "slow"\nspeed_kmh = 40.0\nbudget_min = 6.0\nhover_min = 0.5\n'
    'start = "base"\naltitude_m = 60.0\n'
    '[[uav]]\nname = "fast"\nspeed_kmh = 80.0\n'
    '[[uav]]\nname = "path"\nend = "D"\nbudget_min = 4.0\n'
    '[locations]\nfile = "p.csv"\n'
)
# a fleet of two that cannot visit everything: the search runs all its rounds
PAIR = (SCENARIOS / "fleet.toml").read_text().replace("count = 3", "count = 2")
PAIR = PAIR.replace(
    'file = "demo-locations.csv"', f"file = {str(SCENARIOS / 'demo-locations.csv')!r}"
)


def scenario(tmp_path: Path, toml: str = FLEET, csv: str = CSV) -> Path:
    return mission_scenario(tmp_path, toml, csv)


@pytest.fixture
def solved(tmp_path, capsys):
    """The three-UAV scenario solved exactly with every export format."""
    path = scenario(tmp_path)
    exports = [tmp_path / f"m{suffix}" for suffix in (".plan", ".waypoints", ".geojson", ".kml")]
    argv = ["solve", path, "--json"] + [arg for out in exports for arg in ("--export", out)]
    status, out, err = run(capsys, *argv)
    assert status == 0, err
    loaded = load_scenario(path)
    return loaded, json.loads(out), tmp_path


def _latlon(loaded, tour) -> np.ndarray:
    return loaded.instance.latlon[[loaded.instance.index(location) for location in tour]]


def _hover(loaded, location) -> float:
    return float(loaded.instance.metric.hover[loaded.instance.index(location)])


def test_fleet_paths_name_one_file_per_uav():
    assert fleet_paths("out/m.plan", 2) == [Path("out/m.uav1.plan"), Path("out/m.uav2.plan")]
    assert fleet_paths("m.tour.waypoints", 1) == [Path("m.tour.uav1.waypoints")]
    assert fleet_paths("m.kml", 3) == [Path("m.kml")]


def test_waypoints_of_each_uav_read_by_pymavlink(solved):
    mavwp = pytest.importorskip("pymavlink.mavwp")
    loaded, record, folder = solved
    assert not (folder / "m.waypoints").exists()
    fleet, speed = loaded.fleet, loaded.uav.speed_kmh
    for k, tour in enumerate(record["tours"]):
        loader = mavwp.MAVWPLoader()
        path = folder / f"m.uav{k + 1}.waypoints"
        assert loader.load(str(path)) == loader.count()
        items = [loader.wp(j) for j in range(loader.count())]
        home = items[0]
        assert (home.x, home.y) == tuple(loaded.instance.latlon[fleet.uavs[k].start])
        if len(tour) == 2 and tour[0] == tour[-1]:  # nothing to visit: stays on the ground
            assert len(items) == 1
            continue
        end = 20 if fleet.uavs[k].closed else 21  # return to launch, or land at its end
        assert [item.command for item in items] == [16, 22, 178] + [16] * (len(tour) - 2) + [end]
        assert items[2].param2 == pytest.approx(speed * fleet.uavs[k].speed / 3.6)
        waypoints = items[3:-1]
        visited = _latlon(loaded, tour[1:-1])
        positions = np.reshape([(w.x, w.y) for w in waypoints], (-1, 2))
        np.testing.assert_array_equal(positions, visited)
        holds = [w.param1 for w in waypoints]
        assert holds == pytest.approx([60.0 * _hover(loaded, i) for i in tour[1:-1]])
        assert all(w.z == 60.0 for w in waypoints)
        if end == 21:
            assert (items[-1].x, items[-1].y) == tuple(_latlon(loaded, tour[-1:])[0])


def test_plan_of_each_uav(solved):
    loaded, record, folder = solved
    assert len(record["tours"]) == 3 and not (folder / "m.plan").exists()
    for k, tour in enumerate(record["tours"]):
        plan = json.loads((folder / f"m.uav{k + 1}.plan").read_text())
        assert plan["fileType"] == "Plan" and plan["groundStation"] == "QGroundControl"
        mission = plan["mission"]
        uav = loaded.fleet.uavs[k]
        assert mission["plannedHomePosition"][:2] == list(loaded.instance.latlon[uav.start])
        assert mission["cruiseSpeed"] == pytest.approx(loaded.uav.speed_kmh * uav.speed / 3.6)
        items = mission["items"]
        assert [item["doJumpId"] for item in items] == list(range(1, len(items) + 1))
        waypoints = [item for item in items if item["command"] == 16]
        np.testing.assert_array_equal(
            np.array([item["params"][4:6] for item in waypoints]).reshape(-1, 2),
            _latlon(loaded, tour[1:-1]),
        )
        if items:
            assert items[0]["command"] == 22 and items[-1]["command"] == (20 if uav.closed else 21)
        else:
            assert uav.closed and len(tour) == 2


def test_geojson_has_a_line_per_uav(solved):
    geojson = pytest.importorskip("geojson")
    loaded, record, folder = solved
    collection = geojson.loads((folder / "m.geojson").read_text())
    assert collection.is_valid, collection.errors()
    points = [f for f in collection["features"] if f["geometry"]["type"] == "Point"]
    lines = [f for f in collection["features"] if f["geometry"]["type"] == "LineString"]
    assert len(points) == loaded.instance.n
    assert [line["properties"]["uav"] for line in lines] == [1, 2, 3]
    for line, tour, length, uav in zip(
        lines, record["tours"], record["lengths"], loaded.fleet.uavs, strict=True
    ):
        coordinates = np.array(line["geometry"]["coordinates"])[:, ::-1]
        np.testing.assert_array_equal(coordinates, _latlon(loaded, tour))
        properties = line["properties"]
        assert properties["tour"] == tour and properties["name"] == uav.name
        assert properties["length"] == length and properties["budget"] == uav.budget
    shares = [line["properties"]["score"] for line in lines]
    assert sum(shares) == pytest.approx(record["score"])
    by_id = {p["properties"]["id"]: p["properties"] for p in points}
    for k, tour in enumerate(record["tours"]):
        for order, location in enumerate(tour[1:-1], start=1):
            assert (by_id[location]["uav"], by_id[location]["order"]) == (k + 1, order)
    visited = {location for tour in record["tours"] for location in tour}
    for location, properties in by_id.items():
        assert properties["visited"] == (location in visited)
        assert (properties["uav"] is None) == (location not in visited)
    assert by_id["base"]["uav"] == 1 and by_id["base"]["role"] == "start"
    assert by_id["D"]["role"] == "end"


def test_kml_has_a_placemark_line_per_uav(solved):
    loaded, record, folder = solved
    root = ElementTree.parse(folder / "m.kml").getroot()
    placemarks = root.findall(f"{KML}Document/{KML}Placemark")
    assert len(placemarks) == loaded.instance.n + 3
    for k, (placemark, tour) in enumerate(
        zip(placemarks[loaded.instance.n :], record["tours"], strict=True)
    ):
        data = {
            entry.get("name"): entry.find(f"{KML}value").text
            for entry in placemark.findall(f"{KML}ExtendedData/{KML}Data")
        }
        assert data["uav"] == str(k + 1)
        text = placemark.find(f"{KML}LineString/{KML}coordinates").text
        points = np.array([[float(v) for v in point.split(",")] for point in text.split()])
        np.testing.assert_array_equal(points[:, 1::-1], _latlon(loaded, tour))
        assert (points[:, 2] == 60.0).all()


def test_idle_uav_gets_a_mission_that_stays_on_the_ground(tmp_path):
    mavwp = pytest.importorskip("pymavlink.mavwp")
    geojson = pytest.importorskip("geojson")
    loaded = load_scenario(scenario(tmp_path))
    instance, fleet = loaded.instance, loaded.fleet
    tours = [[0, 1, 3, 0], [0, 0], [0, 4]]  # the second UAV idle, the third flies to D
    result = FleetResult.from_indices(instance, fleet, tours, method="m", status="feasible")
    check_fleet_result(instance, fleet, result)
    written = export_fleet_mission(tmp_path / "i.waypoints", instance, fleet, result)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(written[1])) == loader.count() == 1  # the home position only
    plan = export_fleet_mission(tmp_path / "i.plan", instance, fleet, result)
    assert json.loads(plan[1].read_text())["mission"]["items"] == []
    path = [item["command"] for item in json.loads(plan[2].read_text())["mission"]["items"]]
    assert path == [22, 178, 21]  # a path with nothing on the way still flies to its end
    (map_path,) = export_fleet_mission(tmp_path / "i.geojson", instance, fleet, result)
    collection = geojson.loads(map_path.read_text())
    assert collection.is_valid, collection.errors()
    lines = [f for f in collection["features"] if f["geometry"]["type"] == "LineString"]
    assert lines[1]["properties"]["tour"] == ["base", "base"]
    assert lines[1]["properties"]["score"] == 0.0
    ElementTree.parse(export_fleet_mission(tmp_path / "i.kml", instance, fleet, result)[0])


def test_hold_times_are_hover_and_delivery_of_each_uavs_cache(tmp_path):
    # fleet co-design on the map, with a link rate given in Python (the fleet methods do not
    # model delivery, the export does): each UAV holds for its hover plus the delivery of
    # the files of its own cache that the location requests, recomputed here
    toml = (SCENARIOS / "fleet-codesign.toml").read_text()
    toml = toml.replace('start = "depot"', 'start = "depot"\nhover_min = 0.1')
    toml = toml.replace("[locations]", "[locations]\norigin = { lat = 48.85, lon = 2.35 }")
    for name in ("codesign-locations.csv", "codesign-files.csv", "codesign-popularity.csv"):
        (tmp_path / name).write_text((SCENARIOS / name).read_text())
    (tmp_path / "c.toml").write_text(toml)
    loaded = load_scenario(tmp_path / "c.toml")
    catalogue = loaded.catalogue.with_rate(10.0, "MB")
    instance, fleet = loaded.instance, loaded.fleet
    tours = [["depot", "clinic", "school", "depot"], ["depot", "market", "harbour", "depot"]]
    caches = (("news", "maps"), ("weather",))
    indices = [[instance.index(location) for location in tour] for tour in tours]
    result = FleetResult.from_indices(
        instance, fleet, indices, method="m", status="feasible", caches=caches
    )
    written = export_fleet_mission(
        tmp_path / "c.plan", instance, fleet, result, catalogue=catalogue
    )
    for k, path in enumerate(written):
        wanted = delivery_seconds(tmp_path, caches[k], rate_mbps=10.0)
        items = json.loads(path.read_text())["mission"]["items"]
        holds = [item["params"][0] for item in items if item["command"] == 16]
        assert any(wanted.get(location, 0.0) > 0 for location in tours[k][1:-1])
        expected = [6.0 + wanted.get(location, 0.0) for location in tours[k][1:-1]]
        assert holds == pytest.approx(expected)


def test_codesign_map_through_the_cli(tmp_path, capsys):
    geojson = pytest.importorskip("geojson")
    toml = (SCENARIOS / "fleet-codesign.toml").read_text()
    toml = toml.replace("[locations]", "[locations]\norigin = { lat = 48.85, lon = 2.35 }")
    toml = toml.replace('"codesign-', f'"{SCENARIOS}/codesign-')
    path = tmp_path / "c.toml"
    path.write_text(toml)
    out = tmp_path / "c.geojson"
    options = ("--method", "heuristic", "--max-iterations", "5", "--json", "--export", out)
    status, stdout, err = run(capsys, "solve", path, *options)
    assert status == 0, err
    record = json.loads(stdout)
    collection = geojson.loads(out.read_text())
    assert collection.is_valid, collection.errors()
    lines = [f["properties"] for f in collection["features"] if f["geometry"]["type"] != "Point"]
    assert [line["cache"] for line in lines] == record["caches"]
    assert sum(line["score"] for line in lines) == pytest.approx(record["score"])
    assert all("demand" in f["properties"] for f in collection["features"][:-2])


def test_an_existing_uav_file_is_refused_before_the_solve(tmp_path, capsys):
    path = scenario(tmp_path)
    mine = tmp_path / "m.uav2.plan"
    mine.write_text("keep me")
    status, out, err = run(capsys, "solve", path, "--export", tmp_path / "m.plan")
    assert status == 2 and out == "" and err.count("\n") == 1
    assert err == (
        f"cachetraj: error: {mine}: --export: exists (the mission of UAV 2 of m.plan); "
        "pass --force to overwrite it\n"
    )
    assert mine.read_text() == "keep me"
    assert not (tmp_path / "m.uav1.plan").exists() and not (tmp_path / "m.uav3.plan").exists()
    status, _, err = run(capsys, "solve", path, "--export", tmp_path / "m.plan", "--force")
    assert status == 0, err
    assert json.loads(mine.read_text())["fileType"] == "Plan"


def test_outputs_that_collide_are_refused(tmp_path, capsys):
    path = scenario(tmp_path)
    collide = ("--export", tmp_path / "m.plan", "--csv", tmp_path / "m.uav1.plan")
    for argv in (collide, ("--export", tmp_path / "m.kml", "--export", tmp_path / "m.kml")):
        status, out, err = run(capsys, "solve", path, *argv)
        assert status == 2 and out == "" and err.count("\n") == 1
        assert "--export: would be written" in err
    assert list(tmp_path.glob("m.*")) == []


def test_a_fleet_without_map_positions_is_refused_as_one_uav(capsys, tmp_path):
    status, out, err = run(
        capsys, "solve", SCENARIOS / "fleet.toml", "--export", tmp_path / "f.plan"
    )
    assert status == 2 and out == "" and err.count("\n") == 1
    assert "fleet.toml: --export: the locations have no map position" in err
    status, _, err = run(capsys, "solve", scenario(tmp_path), "--export", tmp_path / "m.gpx")
    assert status == 2 and "unknown export format '.gpx'" in err


def _pair(tmp_path: Path) -> Path:
    path = tmp_path / "pair.toml"
    path.write_text(PAIR)
    return path


@pytest.mark.parametrize("method", ["heuristic"])
def test_max_iterations_gives_the_same_tours_under_any_time_limit(tmp_path, capsys, method):
    path = _pair(tmp_path)
    records = []
    for limit in ("0.01", "3"):
        status, out, err = run(
            capsys, "solve", path, "--method", method, "--max-iterations", "40",
            "--time-limit", limit, "--json",
        )  # fmt: skip
        assert status == 0, err
        records.append(json.loads(out))
    assert records[0]["tours"] == records[1]["tours"]
    assert records[0]["stats"]["rounds"] == 40
    loaded = load_scenario(path)
    check_fleet_result(loaded.instance, loaded.fleet, _result(records[0]))


def test_a_tiny_iteration_budget_gives_checked_tours(tmp_path, capsys):
    path = _pair(tmp_path)
    status, out, err = run(
        capsys, "solve", path, "--method", "heuristic", "--max-iterations", "1", "--json"
    )
    assert status == 0, err
    record = json.loads(out)
    assert record["stats"]["rounds"] == 1 and len(record["tours"]) == 2
    loaded = load_scenario(path)
    check_fleet_result(loaded.instance, loaded.fleet, _result(record))


@pytest.mark.parametrize("method", ["heuristic", "shared-cache"])
def test_max_iterations_makes_fleet_codesign_reproducible(capsys, method):
    from cachetraj.fleet.codesign import codesign_reward

    path = SCENARIOS / "fleet-codesign.toml"
    records = []
    for limit in ("0.01", "2"):
        status, out, err = run(
            capsys, "solve", path, "--method", method, "--max-iterations", "3",
            "--time-limit", limit, "--json",
        )  # fmt: skip
        assert status == 0, err
        records.append(json.loads(out))
    assert (records[0]["tours"], records[0]["caches"]) == (
        records[1]["tours"],
        records[1]["caches"],
    )
    loaded = load_scenario(path)
    reward = codesign_reward(
        loaded.instance, loaded.fleet, loaded.catalogue, records[0]["tours"], records[0]["caches"]
    )
    assert reward == pytest.approx(records[0]["score"])


def test_a_fleet_of_one_still_names_its_uav(tmp_path, capsys):
    # the naming follows the scenario (a fleet), not the count: scripts need no special case
    one = '[uav]\nspeed_kmh = 40.0\nbudget_min = 6.0\nhover_min = 0.5\nstart = "base"\n'
    path = scenario(tmp_path, one + '[fleet]\ncount = 1\n[locations]\nfile = "p.csv"\n')
    status, out, err = run(capsys, "solve", path, "--json", "--export", tmp_path / "one.plan")
    assert status == 0, err
    tour = json.loads(out)["tours"][0]
    items = json.loads((tmp_path / "one.uav1.plan").read_text())["mission"]["items"]
    assert len([item for item in items if item["command"] == 16]) == len(tour) - 2 > 0
    assert not (tmp_path / "one.plan").exists()


def test_bundled_paris_fleet_proves_its_optimum_and_exports_a_mission_per_uav(tmp_path, capsys):
    path = SCENARIOS / "paris-fleet.toml"
    plan, geojson = tmp_path / "paris.plan", tmp_path / "paris.geojson"
    options = ("--json", "--time-limit", "120", "--export", str(plan), "--export", str(geojson))
    assert main(["solve", str(path), *options]) == 0
    record = json.loads(capsys.readouterr().out)
    scenario = load_scenario(path)
    check_fleet_result(scenario.instance, scenario.fleet, _result(record))
    assert record["status"] == "optimal" and record["score"] == pytest.approx(120)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "paris.geojson",
        "paris.uav1.plan",
        "paris.uav2.plan",
    ]
    for k, tour in enumerate(record["tours"], start=1):
        items = json.loads((tmp_path / f"paris.uav{k}.plan").read_text())["mission"]["items"]
        latlon = scenario.instance.latlon
        stops = [scenario.instance.index(i) for i in tour[1:-1]]
        waypoints = [item["params"][4:6] for item in items if item["command"] == 16]
        assert waypoints == [list(latlon[i]) for i in stops]
