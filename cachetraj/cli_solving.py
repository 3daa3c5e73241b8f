"""The block every ``cachetraj solve`` runs its solve in, for one UAV or a fleet."""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Iterator
from pathlib import Path

from cachetraj import interrupt
from cachetraj.outputs import solver_output_to_stderr


@contextlib.contextmanager
def solving(max_iterations: int | None) -> Iterator[interrupt.Stop]:
    """Anything a solver prints (Python or C) goes to stderr, so that only the report goes to
    stdout; Ctrl-C or SIGTERM is the time limit reached now (the yielded stop's
    ``requested``: exit 130); ``--max-iterations`` bounds every local search
    (:func:`cachetraj.heuristics.ils.work_limit`)."""
    from cachetraj.heuristics.ils import work_limit

    with (
        solver_output_to_stderr(),
        interrupt.stopping_on_signals() as stop,
        work_limit(max_iterations),
    ):
        yield stop


def solve_outputs(
    args: argparse.Namespace, exports: list[tuple[Path, str]]
) -> list[tuple[Path, str]]:
    """Every file ``solve`` writes, as ``(path, option)``: ``--csv``, ``--plot``, then
    ``exports`` (the files of the ``--export`` paths)."""
    given = [(args.csv, "--csv"), (args.plot, "--plot")]
    return [(path, option) for path, option in given if path is not None] + exports
