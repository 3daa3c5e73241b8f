"""Scenario TOML files: the bundled ones, every key, and every kind of bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cachetraj import InputError, check
from cachetraj.generate import paper_instance
from cachetraj.io import load_scenario, read_instance

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"

CSV = "id,x_km,y_km,score\nbase,0,0,0\nA,0.7,0,5\nB,0,1.4,3\nC,-2.1,0,4\n"
TOML = """
name = "tiny"
[uav]
speed_kmh = 42.0
budget_min = 5.0
start = "base"
[locations]
file = "places.csv"
"""


def write(tmp_path, toml: str = TOML, csv: str | None = CSV) -> Path:
    if csv is not None:
        (tmp_path / "places.csv").write_text(csv)
    path = tmp_path / "s.toml"
    path.write_text(toml)
    return path


def test_bundled_demo():
    scenario = load_scenario(SCENARIOS / "demo.toml")
    instance = scenario.instance
    assert instance.name == "demo" and instance.n == 18
    assert instance.ids[instance.start] == "depot" and instance.closed
    assert instance.budget == 7.0
    assert all(isinstance(location, str) for location in instance.ids)
    assert scenario.catalogue is None
    assert scenario.table["uav"]["speed_kmh"] == 70.0
    # The whole round trip does not fit, one out-and-back to the nearest place does.
    assert instance.times[instance.start].max() * 2 < instance.budget
    assert instance.times.sum() / instance.n > instance.budget


def test_bundled_paper_50_is_the_generator_output():
    instance = load_scenario(SCENARIOS / "paper-50.toml").instance
    expected = paper_instance(50, 8.0, seed=1)
    assert instance.n == 51 and instance.name == "paper-50"
    np.testing.assert_array_equal(instance.coords, expected.coords)
    np.testing.assert_array_equal(instance.scores, expected.scores)
    np.testing.assert_array_equal(instance.times, expected.times)


def test_units_ids_and_defaults(tmp_path):
    instance = read_instance(write(tmp_path))
    assert instance.ids == ("base", "A", "B", "C")
    # 0.7 km at 42 km/h is one minute.
    assert check(instance, ["base", "A", "base"]).length == pytest.approx(2.0)
    minimal = "[uav]\nbudget_min = 3\n[locations]\nfile = 'places.csv'\n"
    instance = load_scenario(write(tmp_path, minimal)).instance
    assert instance.name == "s"
    assert instance.start == instance.end == 0  # the first location
    assert instance.times[0, 1] == pytest.approx(0.6)  # 70 km/h by default


def test_path_to_another_end_and_integer_ids(tmp_path):
    csv = "id , x_km, y_km, score, note\n1,0,0,0,start\n2,1,0,2,\n3,2,0,1,end\n"
    toml = "[uav]\nbudget_min = 9\nstart = 1\nend = '3'\n[locations]\nfile = 'places.csv'\n"
    instance = load_scenario(write(tmp_path, toml, csv)).instance
    assert instance.ids == ("1", "2", "3")
    assert (instance.start, instance.end) == (0, 2)


def test_generated_options(tmp_path):
    toml = (
        "[uav]\nbudget_min = 4\nspeed_kmh = 50\n[locations]\n"
        "generate = { model = 'paper', n = 12, seed = 3, restrict = 'clip', "
        "score_bounds = [1, 2] }\n"
    )
    instance = load_scenario(write(tmp_path, toml, None)).instance
    expected = paper_instance(12, 4, seed=3, speed_kmh=50, restrict="clip", score_bounds=(1, 2))
    np.testing.assert_array_equal(instance.scores, expected.scores)
    np.testing.assert_array_equal(instance.times, expected.times)


def test_blank_lines_and_byte_order_mark(tmp_path):
    csv = "\ufeffid,x_km,y_km,score\n\nbase,0,0,0\n\nA,1,1,2\n"
    assert load_scenario(write(tmp_path, csv=csv)).instance.ids == ("base", "A")


def test_caching_scenario_delegates_the_table(tmp_path):
    pytest.importorskip("cachetraj.caching.io")
    csv = "id,x_km,y_km,demand\nbase,0,0,0\nA,0.7,0,5\nB,0,1.4,3\n"
    toml = TOML + "[caching]\ncapacity_fraction = 0.5\nzipf = { files = 4, seed = 2 }\n"
    scenario = load_scenario(write(tmp_path, toml, csv))
    assert scenario.catalogue is not None
    assert scenario.instance.scores.tolist() == [0, 5, 3]  # the demand
    bad = TOML + "[caching]\ncapacity_fraction = 0.5\nzipf = { files = 4, colour = 2 }\n"
    with pytest.raises(InputError, match="caching.zipf.colour"):
        load_scenario(write(tmp_path, bad, csv))
    with pytest.raises(InputError, match="missing column demand .a scenario with a .caching."):
        load_scenario(write(tmp_path, toml, CSV))
    with pytest.raises(InputError, match="missing column score .a demand column needs a .caching."):
        load_scenario(write(tmp_path, TOML, csv))


def toml_with(old: str, new: str) -> str:
    assert old in TOML
    return TOML.replace(old, new)


TOML_ERRORS = [
    (toml_with("[uav]", "[uav"), "TOML syntax error: .* line 3"),
    ("colour = 'red'\n" + TOML, r"s.toml: colour: unknown key; expected one of name"),
    (toml_with("[uav]", "[uva]"), r"uva: unknown key; did you mean 'uav'\?"),
    (toml_with("speed_kmh", "speed_kph"), r"uav.speed_kph: unknown key; did you mean 'speed_kmh'"),
    (toml_with("file =", "files ="), r"locations.files: unknown key; did you mean 'file'"),
    (toml_with('name = "tiny"', "name = 3"), "name: must be a string"),
    (toml_with('[uav]\nspeed_kmh = 42.0\nbudget_min = 5.0\nstart = "base"\n', ""), r"uav: missing"),
    (toml_with("budget_min = 5.0\n", ""), "uav.budget_min: missing"),
    (toml_with("5.0", "-1.0"), "uav.budget_min: must be non-negative, got -1"),
    (toml_with("5.0", "'five'"), "uav.budget_min: must be a finite number, got 'five'"),
    (toml_with("5.0", "nan"), "uav.budget_min: must be a finite number"),
    (toml_with("42.0", "0"), "uav.speed_kmh: must be positive, got 0"),
    (toml_with("42.0", "-5"), "uav.speed_kmh: must be positive, got -5"),
    (toml_with('"base"', '"home"'), r"uav.start: 'home' is not a location id \(ids: base, A"),
    (toml_with('start = "base"', "end = 'D'"), "uav.end: 'D' is not a location id"),
    (toml_with('file = "places.csv"', "file = 'nowhere.csv'"), "nowhere.csv: file not found"),
    (toml_with('file = "places.csv"', "file = 7"), "locations.file: must be a file path"),
    (toml_with('file = "places.csv"', ""), "locations: give exactly one of file and generate"),
    (
        toml_with('file = "places.csv"', "file = 'p.csv'\ngenerate = { model = 'paper' }"),
        "locations: give exactly one",
    ),
    (
        toml_with('file = "places.csv"', "generate = { model = 'uniform', n = 3, seed = 1 }"),
        "locations.generate.model: unknown model 'uniform'; expected one of paper",
    ),
    (
        toml_with('file = "places.csv"', "generate = { n = 3, seed = 1 }"),
        "locations.generate.model: missing",
    ),
    (
        toml_with('file = "places.csv"', "generate = { model = 'paper', seed = 1 }"),
        "locations.generate.n: missing",
    ),
    (
        toml_with('file = "places.csv"', "generate = { model = 'paper', n = 3, sed = 1 }"),
        "locations.generate.sed: unknown key; did you mean 'seed'",
    ),
    (
        toml_with('file = "places.csv"', "generate = { model = 'paper', n = -3, seed = 1 }"),
        "locations.generate.n: must be a non-negative integer",
    ),
    (
        toml_with(
            'file = "places.csv"', "generate = { model = 'paper', n = 3, seed = 1, budget_min = 2 }"
        ),
        "locations.generate.budget_min: unknown key",
    ),
    (toml_with('file = "places.csv"', "generate = 'paper'"), "locations.generate: must be a table"),
    ("caching = 3\n" + TOML, "caching: must be a table"),
]


@pytest.mark.parametrize(("toml", "message"), TOML_ERRORS, ids=[m for _, m in TOML_ERRORS])
def test_bad_scenario_files(tmp_path, toml, message):
    path = write(tmp_path, toml)
    with pytest.raises(InputError, match=message) as error:
        load_scenario(path)
    # Every message starts with the file it is about: the scenario, or the table it names.
    assert str(error.value).startswith(str(tmp_path))


CSV_ERRORS = [
    ("id,x_km,score\nbase,0,0\n", r"places.csv: missing column\(s\) y_km; found id, x_km, score"),
    ("id,x_km,y_km,score\n", "places.csv: no locations listed"),
    ("", "places.csv: empty file"),
    (CSV + "A,1,1,1\n", "places.csv: id: line 6: duplicate id 'A' .first on line 3."),
    (CSV + ",1,1,1\n", "places.csv: id: line 6: empty id"),
    (
        CSV.replace("0.7,0,5", "0.7,0,nan"),
        "places.csv: score: line 3: 'nan' is not a finite number",
    ),
    (CSV.replace("0.7,0,5", "0.7,0,-5"), "places.csv: score: line 3: must be non-negative, got -5"),
    (CSV.replace("0.7,0,5", "0.7,0,"), "places.csv: score: line 3: is empty"),
    (CSV.replace("0.7,0,5", "east,0,5"), "places.csv: x_km: line 3: 'east' is not a finite number"),
    (CSV.replace("0.7,0,5", "0.7,inf,5"), "places.csv: y_km: line 3: 'inf' is not a finite number"),
    (CSV + "D,1,1,1,9,9\n", "places.csv: not a valid CSV table"),
]


@pytest.mark.parametrize(("csv", "message"), CSV_ERRORS, ids=[m for _, m in CSV_ERRORS])
def test_bad_locations_tables(tmp_path, csv, message):
    with pytest.raises(InputError, match=message):
        load_scenario(write(tmp_path, TOML, csv))


def test_missing_scenario(tmp_path):
    with pytest.raises(InputError, match="none.toml: file not found"):
        load_scenario(tmp_path / "none.toml")
