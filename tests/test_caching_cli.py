"""Co-design scenarios through the command line: solutions with a cache, bad inputs exit 2."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from cachetraj.caching import check_cache
from cachetraj.cli import main
from cachetraj.io import load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def solve_json(capsys, *args: str) -> dict:
    assert main(["solve", *args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("method", ["exact", "alternating", "most-popular", "greedy"])
def test_codesign_scenario(capsys, method):
    path = SCENARIOS / "codesign.toml"
    record = solve_json(capsys, str(path), "--method", method)
    scenario = load_scenario(path)
    reward = check_cache(scenario.instance, scenario.catalogue, record["tour"], record["cache"])
    assert record["score"] == pytest.approx(reward)
    assert record["cache"] and reward > 0
    if method == "exact":
        assert record["status"] == "optimal" and record["gap"] == 0


def test_codesign_gain_over_baseline(capsys):
    path = str(SCENARIOS / "codesign.toml")
    exact = solve_json(capsys, path)
    baseline = solve_json(capsys, path, "--method", "most-popular")
    assert exact["score"] > baseline["score"]  # the bundled case shows the co-design gain


def test_zipf_scenario(capsys):
    path = SCENARIOS / "codesign-zipf.toml"
    record = solve_json(capsys, str(path), "--method", "greedy")
    scenario = load_scenario(path)
    assert scenario.catalogue.n_files == 40
    assert len(record["cache"]) == 6
    reward = check_cache(scenario.instance, scenario.catalogue, record["tour"], record["cache"])
    assert record["score"] == pytest.approx(reward)


@pytest.fixture
def scenario_dir(tmp_path) -> Path:
    for name in (
        "codesign.toml",
        "codesign-locations.csv",
        "codesign-files.csv",
        "codesign-popularity.csv",
    ):
        shutil.copy(SCENARIOS / name, tmp_path / name)
    return tmp_path


def edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))


@pytest.mark.parametrize(
    ("file", "old", "new", "words"),
    [
        ("popularity", "school,textbook,0.450", "school,textbook,1.450", "outside [0, 1]"),
        ("popularity", "school,textbook,0.450", "school,textbook,0.950", "'school' sum to 1.4"),
        ("popularity", "school,textbook,0.450", "school,cookbook,0.450", "file 'cookbook' is"),
        ("popularity", "school,textbook,0.450", "schol,textbook,0.450", "location 'schol' is"),
        ("files", "maps,3", "maps,-3", "file 'maps' has a negative size -3"),
        ("files", "maps,3", "news,3", "duplicate file id 'news'"),
        ("toml", "capacity = 12.0", "capacity = -1.0", "caching.capacity: must be non-negative"),
        ("toml", "capacity = 12.0", "capacity = 12.0\ncache = 3", "caching.cache: unknown key"),
        ("toml", 'files = "codesign-files.csv"', 'files = "gone.csv"', "gone.csv: file not found"),
    ],
)
def test_bad_inputs_exit_2(capsys, scenario_dir, file, old, new, words):
    target = {
        "popularity": "codesign-popularity.csv",
        "files": "codesign-files.csv",
        "toml": "codesign.toml",
    }[file]
    edit(scenario_dir / target, old, new)
    assert main(["solve", str(scenario_dir / "codesign.toml"), "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert words in captured.err
    if file != "toml":
        assert target in captured.err  # the message names the table
