"""Fleet scenarios: ``[fleet] count = K`` and ``[[uav]]`` tables, solved through the real CLI
(the tours, caches, one UAV equal to today's single-UAV solve, bad input as one line)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cachetraj.cli import main
from cachetraj.fleet.check import check_fleet_result
from cachetraj.fleet.codesign import codesign_reward
from cachetraj.io import load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

CSV = "id,x_km,y_km,score\nbase,0,0,0\nA,0.7,0,5\nB,0,1.4,3\nC,-2.1,0,4\nD,0.5,0.5,2\n"
UAV = '[uav]\nspeed_kmh = 42.0\nbudget_min = 5.0\nstart = "base"\n'
LOCATIONS = '[locations]\nfile = "p.csv"\n'
CODESIGN = (
    f"[locations]\nfile = {str(SCENARIOS / 'codesign-locations.csv')!r}\n[caching]\n"
    f"capacity = 12.0\nfiles = {str(SCENARIOS / 'codesign-files.csv')!r}\n"
    f"popularity = {str(SCENARIOS / 'codesign-popularity.csv')!r}\n"
)
CODESIGN_UAV = '[uav]\nspeed_kmh = 70.0\nbudget_min = 4.0\nstart = "depot"\n'


def scenario(tmp_path: Path, toml: str, name: str = "s.toml") -> Path:
    (tmp_path / "p.csv").write_text(CSV.replace("score", "demand") if "[caching]" in toml else CSV)
    path = tmp_path / name
    path.write_text(toml)
    return path


def solve_json(capsys, path: Path, *argv: str | Path) -> dict:
    status = main(["solve", str(path), *map(str, argv), "--json"])
    out, err = capsys.readouterr()
    assert status == 0, err
    return json.loads(out)


def test_a_fleet_of_one_is_todays_solve(tmp_path, capsys):
    single = solve_json(capsys, scenario(tmp_path, UAV + LOCATIONS, "one.toml"))
    for fleet in ("[fleet]\ncount = 1\n", ""):
        toml = UAV.replace("[uav]", "[[uav]]") if not fleet else UAV + fleet
        record = solve_json(capsys, scenario(tmp_path, toml + LOCATIONS))
        assert record["tours"] == [single["tour"]] and record["score"] == single["score"]
        assert record["status"] == single["status"] == "optimal"
        assert record["method"] == single["method"] and record["caches"] is None


def test_a_fleet_of_one_is_todays_codesign(tmp_path, capsys):
    single = solve_json(capsys, scenario(tmp_path, CODESIGN_UAV + CODESIGN, "one.toml"))
    one = CODESIGN_UAV + "[fleet]\ncount = 1\n" + CODESIGN
    record = solve_json(capsys, scenario(tmp_path, one))
    assert record["tours"] == [single["tour"]] and record["caches"] == [single["cache"]]
    assert record["score"] == single["score"] and record["method"] == single["method"]


def test_identical_fleet_through_the_cli(tmp_path, capsys):
    path = scenario(tmp_path, UAV + "[fleet]\ncount = 2\n" + LOCATIONS)
    record = solve_json(capsys, path, "--method", "brute-force")
    exact = solve_json(capsys, path)
    assert record["score"] == exact["score"] and exact["status"] == "optimal"
    assert len(exact["tours"]) == 2 and exact["caches"] is None
    loaded = load_scenario(path)
    check_fleet_result(loaded.instance, loaded.fleet, _result(exact))
    assert main(["solve", str(path)]) == 0
    out = capsys.readouterr().out
    assert "2 identical UAVs" in out and "uav1:" in out and "uav2:" in out and " min:" in out


def test_different_uavs(tmp_path, capsys):
    toml = (
        '[[uav]]\nname = "slow"\nspeed_kmh = 42.0\nbudget_min = 3.0\nstart = "base"\n'
        '[[uav]]\nname = "fast"\nspeed_kmh = 84.0\nstart = "A"\n' + LOCATIONS
    )
    path = scenario(tmp_path, toml)
    fleet = load_scenario(path).fleet
    assert [u.name for u in fleet.uavs] == ["slow", "fast"]
    assert [u.speed for u in fleet.uavs] == [1.0, 2.0]
    assert [u.budget for u in fleet.uavs] == [3.0, 3.0]  # the second takes the first's
    assert (fleet.uavs[1].start, fleet.uavs[1].end) == (1, 1)
    record = solve_json(capsys, path)
    assert [tour[0] for tour in record["tours"]] == ["base", "A"]
    assert record["score"] == solve_json(capsys, path, "--method", "brute-force")["score"]


def test_fleet_codesign_with_capacities(tmp_path, capsys):
    toml = (
        CODESIGN_UAV.replace("[uav]", "[[uav]]")
        + '[[uav]]\nname = "small"\ncapacity = 3.0\n'
        + CODESIGN
    )
    path = scenario(tmp_path, toml)
    loaded = load_scenario(path)
    assert [u.capacity for u in loaded.fleet.uavs] == [None, 3.0]
    record = solve_json(capsys, path, "--method", "heuristic", "--time-limit", "0.5")
    assert len(record["tours"]) == 2 and len(record["caches"]) == 2
    reward = codesign_reward(
        loaded.instance, loaded.fleet, loaded.catalogue, record["tours"], record["caches"]
    )
    assert reward == pytest.approx(record["score"])


@pytest.mark.parametrize(
    ("toml", "message"),
    [
        (UAV + "[fleet]\ncount = 0\n", "fleet.count: must be at least 1 UAV, got 0"),
        (UAV + "[fleet]\ncount = 2.5\n", "fleet.count: must be a whole number of UAVs"),
        (UAV + "[fleet]\ncuont = 2\n", "fleet.cuont: unknown key; did you mean 'count'"),
        ("fleet = 3\n" + UAV, "fleet: must be a table [fleet]"),
        (
            UAV.replace("[uav]", "[[uav]]") + '[[uav]]\nstart = "nowhere"\n',
            "uav[2].start: 'nowhere' is not a location id",
        ),
        (
            UAV.replace("[uav]", "[[uav]]") + "[fleet]\ncount = 2\n",
            "fleet: give either [fleet] count = K (identical UAVs) or [[uav]] tables, not both",
        ),
        (
            UAV.replace("[uav]", "[[uav]]") + "[[uav]]\nhover_min = 1.0\n",
            "uav[2].hover_min: unknown key",
        ),
        (
            UAV.replace("[uav]", "[[uav]]").replace("5.0", "-1.0"),
            "uav[1].budget_min: must be non-negative",
        ),
        (
            UAV.replace("[uav]", "[[uav]]").replace('"base"', '"nowhere"'),
            "uav[1].start: 'nowhere' is not a location id",
        ),
        (
            '[[uav]]\nenergy_wh = 50.0\nstart = "base"\n',
            "uav[1].energy_wh: UAVs that differ take flight-time budgets",
        ),
    ],
)
def test_bad_fleet_tables_are_one_line_and_exit_2(tmp_path, capsys, toml, message):
    path = scenario(tmp_path, toml + LOCATIONS)
    assert main(["solve", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1
    assert message in err, err
    assert err.startswith(f"cachetraj: error: {path}: ")


def test_bundled_fleet_scenarios(capsys):
    fleet = load_scenario(SCENARIOS / "fleet.toml")
    assert fleet.fleet.size == 3 and len(fleet.fleet.identical_groups()) == 1
    options = ("--method", "heuristic", "--time-limit", "0.5")
    record = solve_json(capsys, SCENARIOS / "fleet.toml", *options)
    check_fleet_result(fleet.instance, fleet.fleet, _result(record))
    assert record["score"] <= 91  # the proven optimum (scenarios/README.md)
    codesign = load_scenario(SCENARIOS / "fleet-codesign.toml")
    assert [u.name for u in codesign.fleet.uavs] == ["big", "fast"]
    assert codesign.catalogue is not None and codesign.fleet.uavs[1].capacity == 6.0


def _result(record: dict):
    from cachetraj.fleet.result import FleetResult

    keys = ("method", "status", "score", "bound", "runtime_s", "caches")
    fields = {key: record[key] for key in keys}
    tours = tuple(tuple(tour) for tour in record["tours"])
    return FleetResult(tours=tours, lengths=tuple(record["lengths"]), **fields)


def test_fleet_csv_and_plot(tmp_path, capsys):
    import csv

    path = scenario(tmp_path, UAV.replace("5.0", "3.0") + "[fleet]\ncount = 2\n" + LOCATIONS)
    table, image = tmp_path / "tours.csv", tmp_path / "tours.png"
    record = solve_json(capsys, path, "--csv", table, "--plot", image)
    rows = list(csv.DictReader(table.read_text().splitlines()))
    assert list(rows[0]) == ["uav", "order", "id", "x", "y", "score", "time"]
    for k, tour in enumerate(record["tours"]):
        mine = [row for row in rows if row["uav"] == f"uav{k + 1}"]
        assert [row["id"] for row in mine] == tour
        assert float(mine[-1]["time"]) == pytest.approx(record["lengths"][k])
    assert sum(float(row["score"]) for row in rows) == pytest.approx(record["score"])
    assert image.read_bytes().startswith(b"\x89PNG")
    assert main(["solve", str(path), "--csv", str(table)]) == 2  # never overwritten
    assert "exists; pass --force" in capsys.readouterr().err


def test_plot_tours_has_a_legend_per_uav_and_units():
    from cachetraj.plot import plot_tours

    loaded = load_scenario(SCENARIOS / "fleet-codesign.toml")
    tours = [["depot", "clinic", "depot"], ["depot", "market", "harbour", "depot"]]
    caches = [["news", "maps"], ["weather"]]
    ax = plot_tours(
        loaded.instance,
        tours,
        ["big", "fast"],
        title="t",
        caches=caches,
        catalogue=loaded.catalogue,
        capacities=[12.0, 6.0],
    )
    legend = [text.get_text() for text in ax.get_legend().get_texts()]
    assert legend[:3] == ["not visited", "big", "fast"] and "start" in legend
    assert ax.get_xlabel() == "x (km)" and ax.get_ylabel() == "y (km)"
    box = ax.texts[-1].get_text() if ax.texts else ""
    assert "big cache (2 files)" in box and "used 1 of 6" in box


def test_one_uav_readers_refuse_a_fleet(tmp_path, capsys):
    from cachetraj.errors import InputError
    from cachetraj.experiments.sweep_file import load_sweep
    from cachetraj.io import read_instance

    path = scenario(tmp_path, UAV + "[fleet]\ncount = 2\n" + LOCATIONS)
    with pytest.raises(InputError, match="a scenario with 2 UAVs"):
        read_instance(path)
    assert main(["check", str(path), "--tour", "base A base"]) == 2
    assert "has 2 UAVs; check takes one tour" in capsys.readouterr().err
    sweep = tmp_path / "sweep.toml"
    sweep.write_text('scenario = "s.toml"\n[grid]\nmethod = ["greedy"]\n')
    with pytest.raises(InputError, match="scenario: 's.toml' has 2 UAVs; sweeps solve one UAV"):
        load_sweep(sweep)


# -- fuzz: generated fleet tables are solved or refused in one line, never a traceback --------
def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a TOML basic string
    if isinstance(value, float) and value != value:
        return "nan"
    if isinstance(value, float) and abs(value) == float("inf"):
        return "inf" if value > 0 else "-inf"
    return repr(value)


VALUES = st.one_of(
    st.integers(-2, 4),
    st.floats(-1.0, 200.0),
    st.sampled_from([float("nan"), float("inf")]),
    st.sampled_from(["base", "A", "C", "nowhere", ""]),
    st.booleans(),
)
KEYS = st.sampled_from(["name", "speed_kmh", "budget_min", "start", "end", "capacity", "hover"])
TABLES = st.lists(st.dictionaries(KEYS, VALUES, max_size=4), min_size=1, max_size=3)


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    shape=st.sampled_from(["count", "tables", "tables", "both"]),
    count=VALUES,
    tables=TABLES,
    method=st.sampled_from(["brute-force", "exact", "heuristic"]),
)
def test_fuzzed_fleet_tables(tmp_path, capsys, shape, count, tables, method):
    lines = [UAV if shape == "count" else ""]
    if shape in ("count", "both"):
        lines.append(f"[fleet]\ncount = {_toml(count)}\n")
    for k, table in enumerate(tables if shape != "count" else []):
        first = UAV.replace("[uav]", "[[uav]]") if k == 0 else "[[uav]]\n"
        given = {key: v for key, v in table.items() if k or key + " =" not in UAV}
        lines.append(first + "".join(f"{key} = {_toml(v)}\n" for key, v in given.items()))
    path = scenario(tmp_path, "".join(lines) + LOCATIONS)
    status = main(["solve", str(path), "--method", method, "--time-limit", "0.2", "--json"])
    out, err = capsys.readouterr()
    if status == 0:
        record = json.loads(out)
        loaded = load_scenario(path)
        fleet = loaded.fleet
        if fleet is not None and record["status"] != "infeasible":
            check_fleet_result(loaded.instance, fleet, _result(record))
    else:
        assert status == 2 and out == "" and err.count("\n") == 1, err
        assert err.startswith("cachetraj: error: "), err


def test_fleet_codesign_with_delivery_time_is_refused(tmp_path, capsys):
    toml = CODESIGN_UAV + "rate_mbps = 10.0\n[fleet]\ncount = 2\n" + CODESIGN
    path = scenario(tmp_path, toml)
    assert main(["solve", str(path)]) == 2
    err = capsys.readouterr().err
    assert "uav.rate_mbps: fleet co-design does not model the delivery time" in err
    assert err.count("\n") == 1


def test_workers_are_refused_for_a_fleet(capsys):
    path = SCENARIOS / "fleet.toml"
    assert main(["solve", str(path), "--method", "heuristic", "--workers", "2"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1
    assert "--workers: applies to one UAV's heuristic, not to a fleet" in err


def test_options_are_refused_for_a_fleet(capsys):
    path = SCENARIOS / "fleet.toml"
    assert main(["solve", str(path), "--option", "leave_start=true"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1
    assert "--option: applies to one UAV's method, not to a fleet" in err
