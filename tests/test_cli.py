"""The command line, run in-process through ``main`` (and once as the console script)."""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest
from conftest import OP_DIR

from cachetraj import check, load_scenario, read_instance
from cachetraj.cli import COMMANDS, main

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
DEMO = SCENARIOS / "demo.toml"

CSV = "id,x_km,y_km,score\nbase,0,0,0\nA,0.7,0,5\nB,0,1.4,3\nC,-2.1,0,4\n"
TOML = '[uav]\nspeed_kmh = 42.0\nbudget_min = 5.0\nstart = "base"\n[locations]\nfile = "p.csv"\n'


@pytest.fixture
def greedy():
    pytest.importorskip("cachetraj.heuristics.greedy")


def run(capsys, *argv) -> tuple[int, str, str]:
    status = main([str(arg) for arg in argv])
    out, err = capsys.readouterr()
    return status, out, err


def run_json(capsys, *argv) -> dict:
    status, out, err = run(capsys, *argv, "--json")
    assert status == 0, err
    return json.loads(out)


def scenario(tmp_path, toml: str = TOML, csv_text: str = CSV) -> Path:
    (tmp_path / "p.csv").write_text(csv_text)
    path = tmp_path / "s.toml"
    path.write_text(toml)
    return path


def test_summary(capsys, greedy):
    status, out, err = run(capsys, "solve", DEMO, "--method", "greedy")
    assert status == 0 and err == ""
    for label in ("instance  demo", "method", "status    feasible", "score", "visited", "tour"):
        assert label in out
    assert "of 7 min" in out
    assert "depot -> " in out


def test_json_is_one_object_with_the_result(capsys, greedy):
    record = run_json(capsys, "solve", DEMO, "--method", "greedy")
    assert {"score", "tour", "length", "status", "bound", "gap", "runtime_s", "method"} <= set(
        record
    )
    assert record["instance"] == "demo" and record["budget"] == 7.0
    instance = load_scenario(DEMO).instance
    checked = check(instance, record["tour"])  # ids as in the file: strings
    assert checked.score == pytest.approx(record["score"])
    assert checked.length == pytest.approx(record["length"])


def test_budget_override(capsys, greedy):
    wide = run_json(capsys, "solve", DEMO, "--method", "greedy", "--budget", "100")
    assert wide["budget"] == 100.0
    assert wide["visited"] == 18  # everything fits
    narrow = run_json(capsys, "solve", DEMO, "--method", "greedy", "--budget", "3")
    assert narrow["length"] <= 3.0 < wide["length"]


def test_budget_too_small_to_leave_the_depot(capsys, greedy):
    record = run_json(capsys, "solve", DEMO, "--method", "greedy", "--budget", "0.1")
    assert record["tour"] == ["depot", "depot"]
    assert record["score"] == 0 and record["length"] == 0
    assert record["status"] != "infeasible"


@pytest.mark.skipif(not OP_DIR.is_dir(), reason="no benchmark data")
@pytest.mark.parametrize(
    "relative",
    [
        "tsiligirides/set2/tsiligirides_problem_2_budget_15.txt",
        "oplib/instances/gen2/gr48-gen2-50.oplib",
    ],
)
def test_benchmark_files(capsys, greedy, relative):
    record = run_json(capsys, "solve", OP_DIR / relative, "--method", "greedy")
    instance = read_instance(OP_DIR / relative)
    assert all(isinstance(node, int) for node in record["tour"])
    assert check(instance, record["tour"]).score == record["score"]


def test_exact_with_engine(capsys, tmp_path):
    exact = pytest.importorskip("cachetraj.solvers.exact")
    engine = next(iter(exact.ENGINES))
    path = scenario(tmp_path)
    record = run_json(capsys, "solve", path, "--engine", engine, "--time-limit", "60")
    assert record["status"] == "optimal"
    # base-A-B-base takes 1 + 2.236 + 2 = 5.24 > 5; A (5) alone beats B (3); C is 3 min out.
    assert record["score"] == 5 and record["tour"] == ["base", "A", "base"]


def test_option_values_are_toml_or_plain_strings():
    from cachetraj.cli_options import parse_options

    texts = ["a=1", "b = 0.5", "c=true", "d=[1, 2]", "e='x y'", "f=pairs", "g="]
    options = parse_options(texts)
    assert options == {"a": 1, "b": 0.5, "c": True, "d": [1, 2], "e": "x y", "f": "pairs", "g": ""}


def test_options_reach_the_method_and_the_engine(capsys):
    pytest.importorskip("cachetraj.solvers.exact")
    plain = run_json(capsys, "solve", DEMO, "--time-limit", "60")
    for option in ("arrival_cuts=true", "leave_start=false", "tolerance=0.1"):
        record = run_json(capsys, "solve", DEMO, "--time-limit", "60", "--option", option)
        assert record["status"] == "optimal" and record["score"] == plain["score"]
    heuristic = ("solve", DEMO, "--method", "heuristic", "--max-iterations", "20")
    assert "neighbours" not in run_json(capsys, *heuristic)["stats"]
    # the candidate-list search of large instances, which reports its neighbour lists
    assert "neighbours" in run_json(capsys, *heuristic, "--option", "large=true")["stats"]


def test_csv_output_and_no_overwrite(capsys, tmp_path, greedy):
    out = tmp_path / "tour.csv"
    record = run_json(capsys, "solve", DEMO, "--method", "greedy", "--csv", out)
    with out.open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert list(rows[0]) == ["order", "id", "x", "y", "score", "time"]
    assert [row["id"] for row in rows] == record["tour"]
    assert sum(float(row["score"]) for row in rows) == pytest.approx(record["score"])
    assert float(rows[-1]["time"]) == pytest.approx(record["length"])
    assert (rows[0]["x"], rows[0]["y"], rows[0]["time"]) == ("0", "0", "0")

    out.write_text("keep me")
    status, stdout, err = run(capsys, "solve", DEMO, "--method", "greedy", "--csv", out)
    assert status == 2 and stdout == ""  # refused before solving
    assert err == f"cachetraj: error: {out}: exists; pass --force to overwrite it\n"
    assert out.read_text() == "keep me"
    status, _, _ = run(capsys, "solve", DEMO, "--method", "greedy", "--csv", out, "--force")
    assert status == 0 and out.read_text().startswith("order,id")


def test_plot_output(capsys, tmp_path, greedy):
    pytest.importorskip("cachetraj.plot")
    out = tmp_path / "tour.png"
    status, _, err = run(capsys, "solve", DEMO, "--method", "greedy", "--plot", out)
    assert status == 0, err
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    status, _, err = run(capsys, "solve", DEMO, "--method", "greedy", "--plot", out)
    assert status == 2 and "exists; pass --force" in err


def test_caching_scenario(capsys, tmp_path):
    caching = pytest.importorskip("cachetraj.caching")
    toml = TOML + "[caching]\ncapacity_fraction = 0.5\nzipf = { files = 4, seed = 2 }\n"
    path = scenario(tmp_path, toml, CSV.replace("score", "demand"))
    method = "most-popular"
    assert method in caching.CACHING_METHODS
    record = run_json(capsys, "solve", path, "--method", method)
    assert record["cache"] and all(isinstance(file, str) for file in record["cache"])
    status, out, _ = run(capsys, "solve", path, "--method", method)
    assert status == 0 and "cache" in out
    status, _, err = run(capsys, "solve", path, "--method", "greedy-2opt")
    assert status == 2 and "unknown caching method 'greedy-2opt'" in err


def test_caching_exact_takes_an_engine(capsys, tmp_path):
    caching = pytest.importorskip("cachetraj.caching.methods")
    toml = TOML + "[caching]\ncapacity_fraction = 0.5\nzipf = { files = 4, seed = 2 }\n"
    path = scenario(tmp_path, toml, CSV.replace("score", "demand"))
    for engine in caching.ENGINES:
        record = run_json(capsys, "solve", path, "--engine", engine, "--time-limit", "60")
        assert record["method"] == f"exact/{engine}" and record["status"] == "optimal"
    pairs = run_json(capsys, "solve", path, "--option", "rewards=pairs", "--time-limit", "60")
    assert pairs["status"] == "optimal" and pairs["score"] == pytest.approx(record["score"])
    for option, message in [
        ("rewards=7", "--option: rewards must be a string, got 7"),
        ("arrival_cuts=true", "caching method 'exact' takes no option 'arrival_cuts'"),
    ]:
        status, _, err = run(capsys, "solve", path, "--option", option)
        assert status == 2 and message in err and err.count("\n") == 1
        assert record["cache"]
    status, out, err = run(capsys, "solve", path, "--method", "most-popular", "--engine", "scip")
    assert status == 2 and out == ""
    assert "--engine: caching method 'most-popular' takes no option 'engine'" in err
    status, _, err = run(capsys, "solve", path, "--engine", "warp")
    assert status == 2 and "--engine: unknown exact engine 'warp'" in err


BAD_SCENARIOS = [
    (TOML.replace("[uav]", "[uav"), CSV, "TOML syntax error"),
    (TOML.replace("speed_kmh", "speed_kph"), CSV, "uav.speed_kph: unknown key"),
    (TOML.replace('"p.csv"', '"q.csv"'), CSV, "q.csv: file not found"),
    (TOML, CSV.replace("score", "points"), "p.csv: missing column score (each location's reward)"),
    (TOML, CSV + "A,1,1,1\n", "duplicate id 'A'"),
    (TOML.replace('"base"', '"home"'), CSV, "uav.start: 'home' is not a location id"),
    (TOML + 'end = "nowhere"\n', CSV, "locations.end: unknown key"),
    (TOML.replace("\n[loc", '\nend = "far"\n[loc'), CSV, "uav.end: 'far' is not a location id"),
    (TOML, CSV.replace("0.7,0,5", "0.7,0,nan"), "score: line 3: 'nan' is not a finite number"),
    (TOML, CSV.replace("0.7,0,5", "0.7,0,-5"), "score: line 3: must be non-negative"),
    (TOML.replace("5.0", "-5.0"), CSV, "uav.budget_min: must be non-negative"),
    (TOML.replace("42.0", "0.0"), CSV, "uav.speed_kmh: must be positive"),
    (TOML, CSV.replace("0.7,0,5", "seven,0,5"), "x_km: line 3: 'seven' is not a finite number"),
    (
        TOML.replace('file = "p.csv"', "generate = { model = 'grid', n = 3, seed = 0 }"),
        CSV,
        "unknown model 'grid'",
    ),
]


@pytest.mark.parametrize(("toml", "csv_text", "message"), BAD_SCENARIOS, ids=lambda v: str(v)[:30])
def test_bad_scenarios_exit_2_with_one_line(capsys, tmp_path, toml, csv_text, message):
    status, out, err = run(
        capsys, "solve", scenario(tmp_path, toml, csv_text), "--method", "greedy"
    )
    assert status == 2 and out == ""
    assert err.startswith("cachetraj: error: ") and err.count("\n") == 1
    assert message in err


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--method", "fancy"], "--method: unknown method 'fancy'; choose one of exact"),
        (
            ["--method", "greedy", "--engine", "highs-loop"],
            "--engine: method 'greedy' takes no option 'engine'; its options: time_limit, seed",
        ),
        (["--engine", "warp"], "--engine: unknown exact engine 'warp'"),
        (["--budget", "-1"], "--budget: must be a non-negative number, got -1"),
        (["--budget", "nan"], "--budget: must be a non-negative number"),
        (["--time-limit", "0"], "--time-limit: must be a positive number"),
        (["--seed", "-2"], "--seed: must be non-negative"),
        (["--method", "heuristic", "--workers", "0"], "--workers: must be positive, got 0"),
        (
            ["--method", "greedy", "--workers", "2"],
            "--workers: method 'greedy' takes no option 'workers'",
        ),
        (["--workers", "2"], "takes no option 'workers'"),
        (["--option", "nokey"], "--option: expected KEY=VALUE, got 'nokey'"),
        (["--option", "arrival_cuts=yes"], "arrival_cuts must be true or false, got 'yes'"),
        (["--option", "tolerance=true"], "--option: tolerance must be a number, got True"),
        (["--option", "warp=1"], "--option: exact engine 'scip' takes no option 'warp'"),
        (["--option", "time_limit=3"], "--option: time_limit has a flag of its own: --time-limit"),
        (["--option", "tolerance=0.1", "--option", "tolerance=0.2"], "tolerance given twice"),
        (
            ["--engine", "highs-loop", "--option", "arrival_cuts=true"],
            "--option: exact engine 'highs-loop' takes no option 'arrival_cuts'",
        ),
        (["--method", "greedy", "--option", "x=1"], "--option: method 'greedy' takes no option"),
        (["--csv", "/no/such/folder/t.csv"], "folder '/no/such/folder' does not exist"),
        (["--plot", "tour.xyz"], "unknown image format '.xyz'"),
    ],
)
def test_bad_options_exit_2(capsys, arguments, message):
    status, out, err = run(capsys, "solve", DEMO, *arguments)
    assert status == 2 and out == ""
    assert err.startswith("cachetraj: error: ") and message in err


def test_bad_paths_exit_2(capsys, tmp_path):
    (tmp_path / "folder.toml").mkdir()
    for path, message in [
        (tmp_path / "none.toml", "none.toml: file not found"),
        (tmp_path / "none.oplib", "none.oplib: file not found"),
        (tmp_path / "folder.toml", "folder.toml: is a directory, not a file"),
        (tmp_path / "x.dat", "unknown file type '.dat'"),
    ]:
        status, _, err = run(capsys, "solve", path)
        assert status == 2 and message in err and "Traceback" not in err


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root reads any file")
def test_unreadable_file_exits_2(capsys, tmp_path):
    path = scenario(tmp_path)
    path.chmod(0)
    status, _, err = run(capsys, "solve", path)
    assert status == 2 and "permission denied" in err


def test_usage_errors_are_argparse_exits(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main([])
    assert exit_info.value.code == 2
    with pytest.raises(SystemExit) as exit_info:
        main(["solve", str(DEMO), "--budget", "plenty"])
    assert exit_info.value.code == 2
    assert "invalid float value: 'plenty'" in capsys.readouterr().err


def _add_echo_command(subparsers):
    parser = subparsers.add_parser("echo")
    parser.add_argument("word")
    parser.set_defaults(run=lambda args: print(args.word) or 0)


def test_subcommands_from_other_modules(capsys, monkeypatch):
    monkeypatch.setitem(COMMANDS, "echo", "test_cli:_add_echo_command")
    assert run(capsys, "echo", "hello") == (0, "hello\n", "")


def test_console_script(tmp_path):
    script = shutil.which("cachetraj")
    if script is None:
        pytest.skip("the cachetraj console script is not installed")
    good = subprocess.run(
        [script, "solve", str(scenario(tmp_path)), "--method", "greedy", "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert good.returncode == 0, good.stderr
    assert json.loads(good.stdout)["tour"][0] == "base"
    bad = subprocess.run(
        [script, "solve", str(tmp_path / "missing.toml")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2
    assert bad.stderr == f"cachetraj: error: {tmp_path / 'missing.toml'}: file not found\n"


def test_check_round_trip_and_infeasible_tours(capsys, tmp_path, greedy):
    out = tmp_path / "tour.csv"
    record = run_json(capsys, "solve", DEMO, "--method", "greedy", "--csv", out)
    status, stdout, _ = run(capsys, "check", DEMO, "--csv", out)
    assert status == 0
    assert f"score {record['score']:.6g}" in stdout and "of 7 min" in stdout
    status, stdout, _ = run(capsys, "check", DEMO, "--tour", "depot,school, clinic depot")
    # 0.6946 + 0.7649 + 0.6021 km at 70 km/h.
    assert (status, stdout) == (0, "feasible: 3 locations, length 1.76705 of 7 min, score 17\n")
    for tour, message in [
        ("depot windpark village-nw depot", "over the budget 7"),
        ("depot school school depot", "visited twice"),
        ("depot nowhere depot", "unknown location id 'nowhere'"),
    ]:
        status, _, err = run(capsys, "check", DEMO, "--tour", tour)
        assert status == 1 and message in err
    status, _, err = run(capsys, "check", DEMO, "--tour", "depot school depot", "--budget", "1")
    assert status == 1 and "over the budget 1" in err


@pytest.mark.skipif(not OP_DIR.is_dir(), reason="no benchmark data")
def test_check_benchmark_ids(capsys):
    status, stdout, _ = run(
        capsys,
        "check",
        OP_DIR / "tsiligirides/set1/tsiligirides_problem_1_budget_05.txt",
        "--tour",
        "1 29 2",
    )
    assert (status, stdout) == (0, "feasible: 3 locations, length 4.14257 of 5, score 10\n")


def test_check_bad_tour_file(capsys, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("order,name\n0,depot\n")
    status, _, err = run(capsys, "check", DEMO, "--csv", bad)
    assert status == 2 and "bad.csv: needs a header line with an id column" in err
