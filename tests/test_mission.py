"""Mission export (QGroundControl plan, MAVLink waypoints, GeoJSON, KML), read back by real
readers, and the bad input of real maps through the CLI."""

from __future__ import annotations

import json
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest

import cachetraj as ct
from cachetraj.cli import main
from cachetraj.geo import to_grid
from cachetraj.mission import export_mission

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
PARIS = SCENARIOS / "paris.toml"
KML = "{http://www.opengis.net/kml/2.2}"

GEO_CSV = "id,lat,lon,score,hover_min\nbase,48.85,2.35,0,\nA,48.86,2.35,5,2\nB,48.85,2.37,3,\n"
GEO_TOML = (
    '[uav]\nspeed_kmh = 40.0\nbudget_min = 30.0\nhover_min = 0.5\nstart = "base"\n'
    '[locations]\nfile = "p.csv"\n'
)
KM_CSV = "id,x_km,y_km,score\nbase,0,0,0\nA,0.7,0,5\nB,0,1.4,3\nC,-2.1,0,4\n"
KM_TOML = '[uav]\nspeed_kmh = 42.0\nbudget_min = 5.0\nstart = "base"\n[locations]\nfile = "p.csv"\n'


def scenario(tmp_path: Path, toml: str, csv: str) -> Path:
    (tmp_path / "p.csv").write_text(csv)
    path = tmp_path / "s.toml"
    path.write_text(toml)
    return path


def run(capsys, *argv) -> tuple[int, str, str]:
    status = main([str(arg) for arg in argv])
    out, err = capsys.readouterr()
    return status, out, err


@pytest.fixture(scope="module")
def paris():
    loaded = ct.load_scenario(PARIS)
    return loaded, ct.solve(loaded.instance, "greedy")


def _tour_latlon(instance, result) -> np.ndarray:
    return instance.latlon[[instance.index(location) for location in result.tour]]


def test_waypoints_read_by_pymavlink(tmp_path, paris):
    mavwp = pytest.importorskip("pymavlink.mavwp")
    loaded, result = paris
    instance = loaded.instance
    path = export_mission(tmp_path / "m.waypoints", instance, result, altitude_m=60.0)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == loader.count()
    items = [loader.wp(k) for k in range(loader.count())]
    visited = _tour_latlon(instance, result)[1:-1]
    assert [item.command for item in items] == [16, 22, 178] + [16] * len(visited) + [20]
    home, takeoff, speed = items[:3]
    assert (home.x, home.y) == tuple(instance.latlon[instance.start])
    assert takeoff.z == 60.0 and speed.param2 == pytest.approx(loaded.uav.speed_kmh / 3.6)
    waypoints = items[3:-1]
    np.testing.assert_array_equal([(w.x, w.y) for w in waypoints], visited)
    assert all(w.param1 == 60.0 and w.z == 60.0 and w.frame == 3 for w in waypoints)


def test_plan_fields(tmp_path, paris):
    loaded, result = paris
    instance = loaded.instance
    path = export_mission(tmp_path / "m.plan", instance, result, altitude_m=60.0)
    plan = json.loads(path.read_text())
    assert plan["fileType"] == "Plan" and plan["version"] == 1
    assert plan["groundStation"] == "QGroundControl"
    mission = plan["mission"]
    assert mission["version"] == 2 and mission["vehicleType"] == 2
    assert mission["plannedHomePosition"][:2] == list(instance.latlon[instance.start])
    items = mission["items"]
    assert all(item["type"] == "SimpleItem" and len(item["params"]) == 7 for item in items)
    assert [item["doJumpId"] for item in items] == list(range(1, len(items) + 1))
    assert items[0]["command"] == 22 and items[0]["Altitude"] == 60.0
    assert items[-1]["command"] == 20  # a closed tour returns to launch
    waypoints = [item for item in items if item["command"] == 16]
    np.testing.assert_array_equal(
        [item["params"][4:6] for item in waypoints], _tour_latlon(instance, result)[1:-1]
    )
    assert all(item["params"][0] == 60.0 and item["params"][3] is None for item in waypoints)


def test_geojson_valid_and_equal(tmp_path, paris):
    geojson = pytest.importorskip("geojson")
    loaded, result = paris
    instance = loaded.instance
    path = export_mission(tmp_path / "t.geojson", instance, result)
    collection = geojson.loads(path.read_text())
    assert collection.is_valid, collection.errors()
    points = [f for f in collection["features"] if f["geometry"]["type"] == "Point"]
    (line,) = [f for f in collection["features"] if f["geometry"]["type"] == "LineString"]
    assert len(points) == instance.n
    np.testing.assert_array_equal(
        np.array(line["geometry"]["coordinates"])[:, ::-1], _tour_latlon(instance, result)
    )
    assert line["properties"]["score"] == result.score
    assert line["properties"]["tour"] == list(result.tour)
    visited = {p["properties"]["id"] for p in points if p["properties"]["visited"]}
    assert visited == set(result.tour)
    eiffel = next(p for p in points if p["properties"]["id"] == "eiffel-tower")
    assert eiffel["geometry"]["coordinates"] == [2.2945, 48.8582]
    assert eiffel["properties"]["score"] == 10 and eiffel["properties"]["hover_min"] == 1.0


def test_kml_parsed_by_xml(tmp_path, paris):
    loaded, result = paris
    instance = loaded.instance
    path = export_mission(tmp_path / "t.kml", instance, result, altitude_m=60.0)
    root = ElementTree.parse(path).getroot()
    assert root.tag == f"{KML}kml"
    placemarks = root.findall(f"{KML}Document/{KML}Placemark")
    assert len(placemarks) == instance.n + 1
    text = placemarks[-1].find(f"{KML}LineString/{KML}coordinates").text
    points = np.array([[float(v) for v in point.split(",")] for point in text.split()])
    np.testing.assert_array_equal(points[:, 1::-1], _tour_latlon(instance, result))
    assert (points[:, 2] == 60.0).all()


def test_planar_scenario_with_origin_and_a_path(tmp_path):
    toml = KM_TOML.replace(
        'file = "p.csv"', 'file = "p.csv"\norigin = { lat = 51.5, lon = -0.12 }'
    ).replace('start = "base"', 'start = "base"\nend = "C"\naltitude_m = 30.0')
    loaded = ct.load_scenario(scenario(tmp_path, toml, KM_CSV))
    instance = loaded.instance
    np.testing.assert_allclose(instance.latlon[0], (51.5, -0.12))
    np.testing.assert_allclose(to_grid(instance.latlon, (51.5, -0.12)), instance.coords, atol=1e-9)
    result = ct.solve(instance, "exact")
    path = export_mission(tmp_path / "m.plan", instance, result, altitude_m=30.0)
    items = json.loads(path.read_text())["mission"]["items"]
    assert items[-1]["command"] == 21  # a path lands at its end
    assert items[-1]["params"][4:6] == list(instance.latlon[instance.index("C")])


def test_cli_exports_and_never_overwrites(capsys, tmp_path):
    path = scenario(tmp_path, GEO_TOML, GEO_CSV)
    outputs = [tmp_path / f"m{suffix}" for suffix in (".plan", ".waypoints", ".geojson", ".kml")]
    arguments = ["solve", path, "--method", "greedy"]
    for output in outputs:
        arguments += ["--export", output]
    status, out, err = run(capsys, *arguments)
    assert status == 0, err
    assert all(output.stat().st_size > 0 for output in outputs)
    plan = json.loads(outputs[0].read_text())
    holds = [item["params"][0] for item in plan["mission"]["items"] if item["command"] == 16]
    assert sorted(holds) == [30.0, 120.0]  # B: the default 0.5 min, A: its own 2 min
    status, _, err = run(capsys, *arguments)
    assert status == 2 and "exists; pass --force to overwrite it" in err
    status, _, err = run(capsys, *arguments, "--force")
    assert status == 0, err


def test_csv_time_counts_hover(capsys, tmp_path):
    path = scenario(tmp_path, GEO_TOML, GEO_CSV)
    out = tmp_path / "t.csv"
    status, _, err = run(capsys, "solve", path, "--method", "exact", "--csv", out)
    assert status == 0, err
    rows = out.read_text().splitlines()[1:]
    instance = ct.load_scenario(path).instance
    checked = ct.check(instance, [row.split(",")[1] for row in rows])
    assert float(rows[-1].split(",")[-1]) == pytest.approx(checked.flight + checked.hover)


BAD = [
    (GEO_TOML, GEO_CSV.replace("48.86,", "95.5,"), "lat: line 3: 95.5 is outside -90..90 degrees"),
    (GEO_TOML, GEO_CSV.replace("2.37", "-181"), "lon: line 4: -181 is outside -180..180 degrees"),
    (
        GEO_TOML,
        GEO_CSV.replace("id,", "x_km,y_km,id,")
        .replace("\nbase", "\n0,0,base")
        .replace("\nA", "\n1,0,A")
        .replace("\nB", "\n0,1,B"),
        "not both",
    ),
    (GEO_TOML, GEO_CSV.replace(",5,2", ",5,-2"), "hover_min: line 3: must be non-negative"),
    (GEO_TOML.replace("hover_min = 0.5", "hover_min = -1"), GEO_CSV, "uav.hover_min: must be"),
    (GEO_TOML, GEO_CSV.replace(",0,\n", ",0,3\n"), "'base' is where the UAV takes off"),
    (GEO_TOML.replace("budget_min = 30.0", "energy_wh = 0"), GEO_CSV, "uav.energy_wh: must be"),
    (GEO_TOML.replace("budget_min = 30.0", "energy_wh = -5"), GEO_CSV, "positive energy in Wh"),
    (
        GEO_TOML.replace("budget_min = 30.0", "budget_min = 30.0\nenergy_wh = 9"),
        GEO_CSV,
        "give one budget",
    ),
    (GEO_TOML.replace("40.0", '"fastest"'), GEO_CSV, "uav.speed_kmh: must be a number or one of"),
    (GEO_TOML + "origin = { lat = 1, lon = 2 }\n", GEO_CSV, "gives lat, lon already"),
    (KM_TOML + "origin = { lat = 91, lon = 2 }\n", KM_CSV, "locations.origin.lat: 91 is outside"),
    (KM_TOML + "origin = { lat = 1 }\n", KM_CSV, "locations.origin.lon: missing"),
    (GEO_TOML + "[uav.power]\nv0 = 0\n", GEO_CSV, "uav.power.v0: must be a positive number"),
    (GEO_TOML + "[uav.power]\nP1 = 3\n", GEO_CSV, "uav.power.P1: unknown key"),
    (GEO_TOML.replace("hover_min = 0.5", "altitude_m = 0"), GEO_CSV, "uav.altitude_m: must be"),
]


@pytest.mark.parametrize(("toml", "csv_text", "message"), BAD, ids=[m for _, _, m in BAD])
def test_bad_input_one_line_exit_2(capsys, tmp_path, toml, csv_text, message):
    status, out, err = run(
        capsys, "solve", scenario(tmp_path, toml, csv_text), "--method", "greedy"
    )
    assert status == 2 and out == ""
    assert err.startswith("cachetraj: error: ") and err.count("\n") == 1
    assert message in err


def test_export_errors_exit_2(capsys, tmp_path):
    planar = scenario(tmp_path, KM_TOML, KM_CSV)
    status, out, err = run(capsys, "solve", planar, "--export", tmp_path / "m.plan")
    assert status == 2 and out == "" and err.count("\n") == 1
    assert "s.toml: --export: the locations have no map position" in err
    assert "[locations] origin" in err and not (tmp_path / "m.plan").exists()
    status, _, err = run(capsys, "solve", planar, "--export", tmp_path / "m.gpx")
    assert status == 2 and "unknown export format '.gpx'" in err


def test_energy_scenario_reports_wh(capsys):
    status, out, err = run(capsys, "solve", PARIS, "--method", "greedy", "--json")
    assert status == 0, err
    record = json.loads(out)
    assert record["length"] <= record["budget"] == 60.0
    status, out, _ = run(capsys, "solve", PARIS, "--method", "greedy")
    assert "of 60 Wh" in out and "P(V) = 161.5 W at 18.3 m/s" in out


def test_plan_holds_hover_and_delivery(capsys, tmp_path):
    # a caching scenario placed on the map, with a link rate: each waypoint's hold time is
    # its hover plus the delivery of the cached files it requests, recomputed here
    for name in ("codesign-locations.csv", "codesign-files.csv", "codesign-popularity.csv"):
        (tmp_path / name).write_text((SCENARIOS / name).read_text())
    toml = (SCENARIOS / "codesign.toml").read_text()
    toml = toml.replace('size_unit = "GB"', 'size_unit = "MB"')
    toml = toml.replace("budget_min = 7.0", "budget_min = 7.0\nrate_mbps = 10.0\nhover_min = 0.1")
    toml = toml.replace("[locations]", "[locations]\norigin = { lat = 48.85, lon = 2.35 }")
    path = tmp_path / "codesign.toml"
    path.write_text(toml)
    status, out, _ = run(capsys, "solve", path, "--json", "--export", tmp_path / "m.plan")
    assert status == 0
    record = json.loads(out)
    wanted = delivery_seconds(tmp_path, record["cache"], rate_mbps=10.0)
    items = json.loads((tmp_path / "m.plan").read_text())["mission"]["items"]
    holds = [item["params"][0] for item in items if item["command"] == 16]
    visited = record["tour"][1:-1]
    assert len(holds) == len(visited) and any(wanted.get(k, 0) > 0 for k in visited)
    for location, hold in zip(visited, holds, strict=True):
        assert hold == pytest.approx(6.0 + wanted.get(location, 0.0))


def delivery_seconds(folder: Path, cache, rate_mbps: float) -> dict[str, float]:
    """Seconds to deliver, at each location, the files of ``cache`` it requests, recomputed
    from the codesign CSV files in ``folder`` (sizes in MB)."""
    sizes = {
        row.split(",")[0]: float(row.split(",")[1])
        for row in (folder / "codesign-files.csv").read_text().split()[1:]
    }
    demand = {
        row.split(",")[0]: float(row.split(",")[3])
        for row in (folder / "codesign-locations.csv").read_text().splitlines()[1:]
    }
    wanted: dict[str, float] = {}
    for row in (folder / "codesign-popularity.csv").read_text().split()[1:]:
        location, file, probability = row.split(",")
        if file in cache:
            megabits = demand[location] * float(probability) * sizes[file] * 8.0
            wanted[location] = wanted.get(location, 0.0) + megabits / rate_mbps
    return wanted
