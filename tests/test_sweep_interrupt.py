"""A sweep interrupted at any moment exits within 5 s, keeps only whole rows and resumes to
the result of an uninterrupted run (real CLI processes, real signals)."""

from __future__ import annotations

import csv
import os
import random
import signal
import subprocess
import sys
import time

import pytest
from processes import environment, run_cli, wait_until_running

from cachetraj.experiments.store import read_results

SWEEP = """name = "interrupted"
[generator]
model = "paper"
n = 25
[grid]
seed = [0, 1, 2, 3]
budget = [3, 5]
method = ["greedy", "exact", "greedy-2opt"]
"""
#: Columns that must agree between an interrupted-and-resumed and an uninterrupted sweep.
SAME = ["key", "seed", "budget", "method", "status", "score", "visited", "length"]


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sweep")
    path = folder / "sweep.toml"
    path.write_text(SWEEP)
    reference = folder / "reference.csv"
    done = run_cli(["sweep", path, "--out", reference, "--workers", "1", "--quiet"])
    assert done.returncode == 0, done.stderr
    return path, _rows(reference)


def _rows(path):
    frame = read_results(path)
    return frame[SAME].sort_values("key").reset_index(drop=True).round(9)


def _whole_rows_only(path):
    if not path.exists():
        return
    text = path.read_text()
    assert text == "" or text.endswith("\n"), "a half-written line"
    lines = list(csv.reader(text.splitlines()))
    assert all(len(line) == len(lines[0]) for line in lines), "a malformed row"


def _interrupt(path, out, *, workers, delay, number, group):
    args = ["sweep", path, "--out", out, "--workers", str(workers), "--quiet"]
    process = subprocess.Popen(
        [sys.executable, "-m", "cachetraj.cli", *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=environment(),
        start_new_session=True,  # its own process group, as a terminal's Ctrl-C sees it
    )
    try:
        wait_until_running(process)
        time.sleep(delay)
        if process.poll() is None:
            if group:
                os.killpg(process.pid, number)
            else:
                process.send_signal(number)
        sent = time.monotonic()
        try:
            out_text, err = process.communicate(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.communicate()
            pytest.fail(f"the sweep did not exit ({workers} workers, signal {number})")
        waited = time.monotonic() - sent
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    return process.returncode, out_text, err, waited


def _check_trial(sweep_file, out, *, workers, delay, number, group):
    path, reference = sweep_file
    status, out_text, err, waited = _interrupt(
        path, out, workers=workers, delay=delay, number=number, group=group
    )
    assert "Traceback" not in err, err
    if status == 0 or (status == -signal.SIGTERM and " runs of " in out_text):
        return False  # finished before the signal (a SIGTERM while exiting: as by default)
    assert status == 130, (status, err)
    assert waited < 5, f"exited {waited:.1f} s after the signal"
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("cachetraj: error: interrupted"), err
    _whole_rows_only(out)
    resumed = run_cli(["sweep", path, "--out", out, "--workers", "1", "--quiet"])
    assert resumed.returncode == 0, resumed.stderr
    assert _rows(out).equals(reference)
    return True


@pytest.mark.parametrize(
    "workers, number, group",
    [
        (2, signal.SIGINT, True),
        pytest.param(1, signal.SIGINT, False, marks=pytest.mark.slow),
        pytest.param(2, signal.SIGTERM, False, marks=pytest.mark.slow),
    ],
)
def test_an_interrupted_sweep_resumes_to_the_same_rows(
    sweep_file, tmp_path, workers, number, group
):
    out = tmp_path / "out.csv"
    assert _check_trial(sweep_file, out, workers=workers, delay=1.5, number=number, group=group), (
        "finished before the signal: a longer sweep is needed"
    )


@pytest.mark.slow
def test_sweeps_interrupted_at_random_moments(sweep_file, tmp_path):
    """50 sweeps signalled at random moments: none hangs, each resumes to the same rows."""
    draw = random.Random(1313)
    interrupted = 0
    for trial in range(50):
        out = tmp_path / f"out-{trial}.csv"
        if draw.random() < 0.3:  # resuming a file that holds some rows already
            run_cli(["sweep", sweep_file[0], "--out", out, "--workers", "1", "--quiet"])
            rows = out.read_text().splitlines(keepends=True)
            out.write_text("".join(rows[: 1 + draw.randrange(len(rows) - 1)]))
        interrupted += _check_trial(
            sweep_file,
            out,
            workers=draw.choice([1, 2]),
            delay=draw.uniform(0.0, 4.0),
            number=draw.choice([signal.SIGINT, signal.SIGTERM]),
            group=draw.random() < 0.5,
        )
    assert interrupted >= 30
