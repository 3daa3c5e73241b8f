"""Progress lines: incumbent, bound, gap and elapsed time on the logger, never on stdout."""

from __future__ import annotations

import json
import logging

import pytest

from cachetraj.cli import main
from cachetraj.progress import Progress


class Collect(logging.Handler):
    def __init__(self):
        super().__init__(logging.INFO)
        self.messages: list[str] = []

    def emit(self, record):
        self.messages.append(record.getMessage())


def test_progress_lines_are_rate_limited():
    logger = logging.getLogger("cachetraj.progress")
    collect, level = Collect(), logger.level
    logger.addHandler(collect)
    logger.setLevel(logging.INFO)
    try:
        progress = Progress("exact/scip", interval=3600)
        progress.update(10.0, 12.0)  # within the first interval: quiet
        assert collect.messages == []
        progress.update(10.0, 12.5, force=True)
    finally:
        logger.removeHandler(collect)
        logger.setLevel(level)
    (message,) = collect.messages
    assert message.startswith("exact/scip: ")
    assert "incumbent 10, bound 12.5, gap 20.00 %" in message
    assert progress.line(None, None, 1.0).endswith("incumbent -, bound -, gap -")


@pytest.mark.parametrize("engine", ["scip", "highs-loop"])
def test_exact_progress_goes_to_stderr_and_json_stays_valid(engine, capsys, monkeypatch):
    original = Progress.__init__

    def eager(self, what, *, interval=0.0):
        original(self, what, interval=0.0)

    monkeypatch.setattr(Progress, "__init__", eager)
    status = main(["solve", "scenarios/demo.toml", "--engine", engine, "--budget", "4", "--json"])
    out, err = capsys.readouterr()
    assert status == 0
    json.loads(out)  # stdout is the JSON object only
    assert f"cachetraj: exact/{engine}: " in err
    assert "incumbent" in err and "bound" in err and "gap" in err


def test_fleet_columns_show_progress_and_their_pricing_none(monkeypatch):
    # the column-generation phase reports the fleet's incumbent and bound; the single-UAV
    # exact solves that price it in are not the user's solve and stay quiet
    from test_fleet_data import tiny

    from cachetraj.fleet import Fleet
    from cachetraj.fleet.exact import solve_fleet_exact

    original = Progress.__init__
    names: list[str] = []

    def eager(self, what, *, interval=0.0):
        names.append(what)
        original(self, what, interval=0.0)

    monkeypatch.setattr(Progress, "__init__", eager)
    instance = tiny(4, 9, 2.0)
    solve_fleet_exact(instance, Fleet.identical(instance, 2), columns=1.0, time_limit=30)
    assert "fleet-exact/scip columns" in names
    assert "exact/scip" not in names
