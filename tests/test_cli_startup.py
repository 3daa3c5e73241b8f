"""The command line through real processes: start-up without the heavy libraries,
``python -m cachetraj``, and a heuristic time limit that is the search's own."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("pyomo", "numba", "pyscipopt", "highspy", "scipy", "matplotlib", "pandas")


def run(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    """``python *args`` with this tree first on the path (the subprocess tests this code)."""
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    }
    done = subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, env=env, cwd=ROOT, timeout=300
    )
    if check:
        assert done.returncode == 0, done.stderr
    return done


PROBE = """\
import sys
from cachetraj.cli import main
try:
    status = main({argv!r})
except SystemExit as stop:
    status = stop.code
loaded = [name for name in {heavy!r} if name in sys.modules]
print("LOADED", ",".join(loaded), file=sys.stderr)
"""


@pytest.mark.parametrize(
    "argv",
    [["--help"], ["--version"], ["solve", "missing.toml"], ["solve", "--help"]],
    ids=["help", "version", "missing-file", "solve-help"],
)
def test_start_up_loads_no_heavy_library(argv):
    done = run("-c", PROBE.format(argv=argv, heavy=HEAVY), check=False)
    loaded = done.stderr.rsplit("LOADED", 1)[1].strip()
    assert loaded == "", f"{argv} loaded {loaded}"


def test_import_cachetraj_is_light():
    done = run("-c", f"import sys, cachetraj; print([m for m in {HEAVY!r} if m in sys.modules])")
    assert done.stdout.strip() == "[]"


def test_python_dash_m():
    from cachetraj.version import __version__

    assert run("-m", "cachetraj", "--version").stdout.strip() == f"cachetraj {__version__}"
    missing = run("-m", "cachetraj", "solve", "missing.toml", check=False)
    assert missing.returncode == 2
    assert missing.stderr == "cachetraj: error: missing.toml: file not found\n"
    assert "python -m cachetraj" in run("-m", "cachetraj", "--help").stdout


def test_heuristic_time_limit_is_the_search_time(tmp_path):
    scenario = tmp_path / "paper80.toml"
    scenario.write_text(
        'name = "paper80"\n[uav]\nbudget_min = 6.0\nstart = "depot"\n'
        '[locations]\ngenerate = { model = "paper", n = 80, seed = 1 }\n'
    )
    done = run(
        "-m",
        "cachetraj",
        "solve",
        str(scenario),
        "--method",
        "heuristic",
        "--time-limit",
        "0.5",
        "--json",
    )
    record = json.loads(done.stdout)  # stdout holds the JSON only
    stats = record["stats"]
    assert stats["load_s"] > 0  # loading is measured, and not taken from the limit
    assert stats["iterations"] > 100
    assert record["runtime_s"] == pytest.approx(0.5, abs=0.25)


#: Libraries only the exact engines need: a heuristic solve must not pay for their import.
EXACT_ONLY = ("pyomo", "pyscipopt", "highspy")


@pytest.mark.parametrize(
    ("scenario", "method"),
    [
        ("demo.toml", "heuristic"),
        ("codesign.toml", "joint"),
        ("codesign.toml", "most-popular"),
        ("fleet.toml", "heuristic"),
        ("fleet-codesign.toml", "heuristic"),
    ],
)
def test_heuristic_solves_load_no_exact_engine(scenario, method):
    argv = ["solve", str(ROOT / "scenarios" / scenario), "--method", method]
    argv += ["--time-limit", "0.1", "--json"]
    done = run("-c", PROBE.format(argv=argv, heavy=EXACT_ONLY), check=False)
    assert done.returncode == 0, done.stderr
    loaded = done.stderr.rsplit("LOADED", 1)[1].strip()
    assert loaded == "", f"{scenario} --method {method} loaded {loaded}"
