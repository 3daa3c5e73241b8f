"""Interrupts: Ctrl-C (SIGINT) or SIGTERM during a solve is its time limit reached now.

In-process: a real signal sent to this process during a solve. Subprocess: the real CLI,
signalled a moment after it starts; it must exit 130 with the best tour so far (valid JSON
with ``--json``, status ``interrupted``) or, signalled before the solve, one line.
"""

from __future__ import annotations

import json
import os
import random
import signal
import threading
import time

import numpy as np
import pytest
from processes import run_cli, signal_and_wait, start_cli, wait_for_line

from cachetraj import check, interrupt, load_scenario, paper_instance, solve
from cachetraj.result import Result

BIG = """name = "big"
[uav]
speed_kmh = 70.0
budget_min = 8.0
start = "depot"
[locations]
generate = {{ model = "paper", n = {n}, seed = 1 }}
"""


@pytest.fixture
def big(tmp_path):
    path = tmp_path / "big.toml"
    path.write_text(BIG.format(n=150))
    return path


def _kill_soon(delay: float, number: int = signal.SIGINT) -> threading.Timer:
    timer = threading.Timer(delay, os.kill, (os.getpid(), number))
    timer.start()
    return timer


def test_clock_reads_inf_once_a_stop_is_requested():
    with interrupt.stopping_on_signals() as stop:
        assert interrupt.clock() < np.inf
        interrupt.request()
        assert interrupt.clock() == np.inf and interrupt.requested()
    assert stop.requested and not interrupt.requested()


def test_handlers_are_restored():
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with interrupt.stopping_on_signals():
        assert signal.getsignal(signal.SIGINT) is not before[0]
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


def test_interrupted_status():
    result = Result("heuristic", "feasible", (0, 1, 0), 3.0, 1.0, bound=4.0)
    assert result.interrupted().status == "interrupted"
    assert result.interrupted().gap == pytest.approx(0.25)
    proven = Result("exact", "optimal", (0, 0), 0.0, 0.0, bound=0.0)
    assert proven.interrupted() is proven


@pytest.mark.parametrize("number", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize("method", ["heuristic", "exact", "highs-loop"])
def test_a_signal_stops_a_solve_in_process(method, number):
    # the compiled search reads the clock in object mode: a KeyboardInterrupt raised there
    # was a SystemError; SCIP caught SIGINT itself and printed to stdout
    instance = paper_instance(150, budget_min=8.0, seed=2)
    solve(instance, "heuristic", max_iterations=5)  # compiled code loaded before the clock
    timer = _kill_soon(1.0, number)
    began = time.perf_counter()
    try:
        result = solve(instance, method, time_limit=60)
    finally:
        timer.join()
    assert time.perf_counter() - began < 10
    assert result.status == "interrupted"
    check(instance, list(result.tour))
    if method != "heuristic":
        assert result.bound is not None and result.gap is not None


def test_a_signal_stops_every_worker():
    # the searches in threads read the same clock: all stop, the best tour comes back
    instance = paper_instance(150, budget_min=8.0, seed=2)
    solve(instance, "heuristic", max_iterations=5)
    timer = _kill_soon(1.0)
    began = time.perf_counter()
    try:
        result = solve(instance, "heuristic", time_limit=60, workers=2)
    finally:
        timer.join()
    assert time.perf_counter() - began < 10
    assert result.status == "interrupted" and result.stats["workers"] == 2
    check(instance, list(result.tour))


def _signal_cli(args, delay, number, timeout=20.0):
    process = start_cli(args)
    return signal_and_wait(process, delay, number, timeout)


def _signal_the_solve(args, number, delay=1.0):
    """Signal a ``-v`` CLI ``delay`` s after it loaded its compiled code (the solve starts
    then): a fixed delay from the start would, on a loaded machine, hit the loading."""
    process = start_cli(args)
    wait_for_line(process, "local search in")  # loaded, or compiled after a change
    return signal_and_wait(process, delay, number, timeout=20.0)


def _assert_interrupted(status, out, err, *, json_mode=True, scenario=None):
    assert status == 130, (status, out, err)
    assert "Traceback" not in err and "Error" not in out
    if not out:  # stopped before the solve began
        assert err.strip().splitlines() == ["cachetraj: error: interrupted"], err
        return None
    if not json_mode:
        assert "status    interrupted" in out or "status    optimal" in out, out
        return None
    record = json.loads(out)  # nothing but the JSON object on stdout
    assert record["status"] in ("interrupted", "optimal")
    if scenario is not None:
        instance = load_scenario(scenario).instance
        check(instance, record["tour"])
    return record


@pytest.mark.parametrize(
    "method, number",
    [
        ("heuristic", signal.SIGINT),
        ("exact", signal.SIGINT),
        ("highs-loop", signal.SIGTERM),
    ],
)
def test_the_cli_returns_the_best_tour_on_a_signal(big, method, number):
    args = ["solve", big, "--method", method, "--time-limit", "60", "--json", "-v"]
    status, out, err, waited = _signal_the_solve(args, number)
    record = _assert_interrupted(status, out, err, scenario=big)
    assert waited < 5
    assert record is not None and record["status"] == "interrupted"
    if method != "heuristic":
        assert record["bound"] is not None and record["gap"] is not None


@pytest.fixture
def fleet_file(tmp_path):
    """A Team Orienteering file (2 UAVs, 60 locations) that SCIP does not prove in seconds."""
    rng = np.random.default_rng(5)
    points = rng.uniform(0, 20, (60, 2))
    scores = rng.integers(1, 20, 60)
    lines = ["n 62", "m 2", "tmax 30.0", "10 10 0"]
    lines += [f"{x:.2f} {y:.2f} {s}" for (x, y), s in zip(points, scores, strict=True)]
    path = tmp_path / "fleet.txt"
    path.write_text("\n".join([*lines, "10 10 0"]) + "\n")
    return path


@pytest.mark.parametrize(
    "method, number", [("exact", signal.SIGINT), ("heuristic", signal.SIGTERM)]
)
def test_the_fleet_cli_returns_its_best_tours_on_a_signal(fleet_file, method, number):
    from cachetraj.fleet import check_fleet
    from cachetraj.io.top import read_top

    args = ["solve", fleet_file, "--method", method, "--time-limit", "60", "--json", "-v"]
    status, out, err, waited = _signal_the_solve(args, number)
    assert status == 130, (status, out, err)
    assert waited < 5 and "Traceback" not in err
    record = json.loads(out)  # nothing but the JSON object on stdout
    assert record["status"] == "interrupted"
    checked = check_fleet(*read_top(fleet_file), record["tours"])
    assert checked.score == pytest.approx(record["score"])


CACHING = """name = "caching"
[uav]
speed_kmh = 70.0
budget_min = 6.0
[locations]
generate = { model = "paper", n = 25, seed = 3 }
[caching]
capacity_fraction = 0.15
zipf = { files = 40, exponent = 0.8, locality = 0.5, seed = 1, sizes = "equal" }
"""


def test_a_signal_within_a_highs_round_is_one_clean_stop(tmp_path):
    # HiGHS stopped by our callback says kInterrupt, which appsi neither maps (it reported
    # "unknown" and the loop raised RuntimeError) nor keeps quiet about (a WARNING on stderr)
    path = tmp_path / "caching.toml"
    path.write_text(CACHING)
    args = ["solve", path, "--method", "exact", "--engine", "highs-loop", "--json", "-v"]
    process = start_cli([*args, "--time-limit", "60"])
    wait_for_line(process, "round 1:")  # the next HiGHS round (several seconds) has begun
    status, out, err, waited = signal_and_wait(process, 0.5, signal.SIGINT, timeout=20.0)
    assert status == 130 and waited < 5, (status, out, err)
    assert "WARNING" not in err and "kInterrupt" not in err and "Traceback" not in err, err
    record = json.loads(out)
    assert record["status"] == "interrupted" and record["gap"] is not None
    check(load_scenario(path).instance, record["tour"])


@pytest.mark.slow
def test_signals_at_random_moments(big):
    """60 solves signalled at random moments: each exits 130 within 5 s, no traceback."""
    # compiled code is built once after a change of the sources, and that cannot stop early
    warm = run_cli(["solve", big, "--method", "heuristic", "--max-iterations", "5"])
    assert warm.returncode == 0, warm.stderr
    draw = random.Random(13)
    outcomes = {"interrupted": 0, "before": 0, "optimal": 0}
    for trial in range(60):
        method = draw.choice(["heuristic", "exact", "highs-loop", "greedy-2opt"])
        number = draw.choice([signal.SIGINT, signal.SIGTERM])
        json_mode = draw.random() < 0.7
        args = ["solve", big, "--method", method, "--time-limit", "60"]
        args += ["--json"] if json_mode else []
        delay = draw.uniform(0.0, 4.0)
        status, out, err, waited = _signal_cli(args, delay, number)
        if status in (0, -signal.SIGTERM, -signal.SIGINT) and out:
            # done before the signal (one while exiting ends the process as by default)
            assert "interrupted" not in out and "Traceback" not in err
            continue
        message = f"trial {trial}: {method} {number} after {delay:.2f} s"
        assert status is not None, f"{message}: did not exit"
        assert waited < 5, f"{message}: took {waited:.1f} s"
        record = _assert_interrupted(status, out, err, json_mode=json_mode, scenario=big)
        key = "before" if not out else (record or {}).get("status", "interrupted")
        outcomes[key] += 1
    assert outcomes["interrupted"] >= 20, outcomes
