"""The ``cachetraj`` command line.

Subcommands are registered in :data:`COMMANDS`: each entry names a function
``add(subparsers)`` that adds the subcommand's parser (``subparsers.add_parser(...)``) and sets
its ``run`` default to a function ``run(args) -> int`` (the exit status). Modules that register
a subcommand should import heavy dependencies inside ``run``, so that ``cachetraj --help``
stays fast. Every :class:`~cachetraj.errors.InputError` or unreadable file a command raises
ends as one line ``cachetraj: error: <message>`` on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import importlib
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from cachetraj import report
from cachetraj.errors import InputError

#: subcommand name -> "module:function" adding its parser to the subparsers action
COMMANDS: dict[str, str] = {
    "solve": "cachetraj.cli:add_solve_command",
    "check": "cachetraj.cli:add_check_command",
    "sweep": "cachetraj.cli_experiments:add_sweep_command",
    "reproduce": "cachetraj.cli_experiments:add_reproduce_command",
}


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 success, 2 bad input)."""
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except InputError as error:
        return _fail(str(error))
    except OSError as error:
        where = f"{error.filename}: " if error.filename else ""
        return _fail(f"{where}{error.strerror or error}")
    except KeyboardInterrupt:
        return _fail("interrupted", status=130)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered subcommand."""
    from cachetraj.version import __version__

    parser = argparse.ArgumentParser(
        prog="cachetraj",
        description="UAV trajectory design (orienteering) jointly with content caching.",
    )
    parser.add_argument("--version", action="version", version=f"cachetraj {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for target in COMMANDS.values():
        module, name = target.split(":")
        getattr(importlib.import_module(module), name)(subparsers)
    return parser


def _fail(message: str, status: int = 2) -> int:
    print(f"cachetraj: error: {message}", file=sys.stderr)
    return status


# -- solve ----------------------------------------------------------------------------------
def add_solve_command(subparsers: argparse._SubParsersAction) -> None:
    """Register ``cachetraj solve``."""
    from cachetraj.methods import METHODS

    parser = subparsers.add_parser(
        "solve",
        help="solve a scenario or benchmark instance",
        description=(
            "Solve a scenario (.toml), an OPLib instance (.oplib) or a KU Leuven OP instance "
            "(.txt) and print the tour. Scenario times and budgets are in minutes."
        ),
    )
    parser.add_argument("path", metavar="PATH", type=Path, help="a .toml, .oplib or .txt file")
    parser.add_argument(
        "--method",
        default="exact",
        help=(
            f"solution method: {', '.join(METHODS)} (default: exact); a caching scenario "
            "takes the methods of cachetraj.caching.solve_caching"
        ),
    )
    parser.add_argument("--engine", help="engine of the exact method (e.g. highs-loop)")
    parser.add_argument(
        "--budget", type=float, help="override the file's budget (scenarios: minutes)"
    )
    parser.add_argument("--time-limit", type=float, metavar="S", help="wall-clock seconds")
    parser.add_argument("--seed", type=int, default=0, help="seed of randomised methods")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--csv", type=Path, metavar="OUT", help="write the tour as CSV")
    parser.add_argument("--plot", type=Path, metavar="OUT", help="draw the tour (.png, .pdf, .svg)")
    parser.add_argument("--force", action="store_true", help="overwrite existing output files")
    parser.set_defaults(run=run_solve)


def run_solve(args: argparse.Namespace) -> int:
    """``cachetraj solve``: read, solve, report; outputs are checked before the solve."""
    outputs = [path for path in (args.csv, args.plot) if path is not None]
    for path in outputs:
        _check_output(path, args.force)
    if args.plot is not None:
        _check_plot_format(args.plot)
    if args.time_limit is not None and not (math.isfinite(args.time_limit) and args.time_limit > 0):
        raise InputError(
            f"must be a positive number, got {args.time_limit:g}", field="--time-limit"
        )
    if args.seed < 0:
        raise InputError(f"must be non-negative, got {args.seed}", field="--seed")

    from cachetraj.cli_fleet import is_fleet_file, run_fleet_solve

    if is_fleet_file(args.path):  # a Team Orienteering file: its whole fleet is solved
        return run_fleet_solve(args)
    instance, catalogue, unit = _load(args.path)
    if args.budget is not None:
        instance = instance.with_budget(_budget(args.budget))
    solver = _solver(args, catalogue)
    # Only JSON goes to stdout in --json mode: anything a solver prints is sent to stderr.
    redirect = contextlib.redirect_stdout(sys.stderr) if args.json else contextlib.nullcontext()
    with redirect:
        result = solver(instance)

    if args.json:
        record = {"instance": instance.name, "budget": instance.budget, **result.to_dict()}
        print(json.dumps(_finite(record), allow_nan=False))
    else:
        print(report.summary(instance, result, unit=unit))
    if args.csv is not None:
        report.write_tour_csv(args.csv, instance, result, force=args.force)
    if args.plot is not None:
        _write_plot(args.plot, instance, result, catalogue)
    return 0


def _load(path: Path) -> tuple[Any, Any, str]:
    """Instance, caching catalogue (or ``None``) and time unit of a file."""
    from cachetraj.io import load_scenario, read_instance

    if path.suffix.lower() == ".toml":
        scenario = load_scenario(path)
        return scenario.instance, scenario.catalogue, " min"
    return read_instance(path), None, ""


def _solver(args: argparse.Namespace, catalogue: Any):
    """The solve to run, with the method, its options and the engine checked before any work
    starts (by the same registries as the Python API and the sweeps)."""
    options = {} if args.engine is None else {"engine": args.engine}
    if catalogue is not None:
        from cachetraj.caching.solve import CACHING_METHODS, ENGINES, solve_caching

        _check_method(args, CACHING_METHODS, ENGINES, options)

        def solver(instance):
            return solve_caching(
                instance,
                catalogue,
                method=args.method,
                time_limit=args.time_limit,
                seed=args.seed,
                **options,
            )

        return solver

    from cachetraj.methods import METHODS, solve
    from cachetraj.solvers.exact import ENGINES

    _check_method(args, METHODS, ENGINES, options)

    def solver(instance):
        return solve(instance, args.method, time_limit=args.time_limit, seed=args.seed, **options)

    return solver


def _check_method(args: argparse.Namespace, methods: Any, engines: Any, options: dict) -> None:
    """``--method`` registered, ``--engine`` (if given) an option it takes and registered."""
    methods.check(args.method, field="--method")
    methods.check_options(args.method, options, field="--engine")
    if args.engine is not None:
        engines.check(args.engine, field="--engine")


def _check_output(path: Path, force: bool) -> None:
    if path.is_dir():
        raise InputError("is a directory", source=str(path))
    if path.exists() and not force:
        raise InputError("exists; pass --force to overwrite it", source=str(path))
    if not path.parent.is_dir():
        raise InputError(f"folder {str(path.parent)!r} does not exist", source=str(path))


def _check_plot_format(path: Path) -> None:
    from matplotlib.backend_bases import FigureCanvasBase

    formats = FigureCanvasBase.get_supported_filetypes()
    if path.suffix.lower().lstrip(".") not in formats:
        raise InputError(
            f"unknown image format {path.suffix or '(none)'!r}; use one of "
            f"{', '.join('.' + ext for ext in sorted(formats))}",
            source=str(path),
        )


# -- check ----------------------------------------------------------------------------------
def add_check_command(subparsers: argparse._SubParsersAction) -> None:
    """Register ``cachetraj check``."""
    parser = subparsers.add_parser(
        "check",
        help="check a tour against an instance",
        description=(
            "Check that a tour (location ids from start to end) is feasible for a scenario or "
            "benchmark instance and recompute its length and score. Exit status 0: feasible; "
            "1: not a feasible tour; 2: bad input."
        ),
    )
    parser.add_argument("path", metavar="PATH", type=Path, help="a .toml, .oplib or .txt file")
    tour = parser.add_mutually_exclusive_group(required=True)
    tour.add_argument("--tour", help="location ids, separated by spaces or commas")
    tour.add_argument(
        "--csv", type=Path, metavar="FILE", help="a CSV with an id column (as solve --csv writes)"
    )
    parser.add_argument("--budget", type=float, help="override the file's budget")
    parser.set_defaults(run=run_check)


def run_check(args: argparse.Namespace) -> int:
    """``cachetraj check``: the independent checker on a given tour."""
    from cachetraj.check import check
    from cachetraj.errors import TourError

    instance, _, unit = _load(args.path)
    if args.budget is not None:
        instance = instance.with_budget(_budget(args.budget))
    tokens = args.tour.replace(",", " ").split() if args.tour is not None else _csv_ids(args.csv)
    # Ids typed or read as text: match them to the instance's ids (ints for benchmarks).
    by_text = {str(location): location for location in instance.ids}
    tour = [by_text.get(token, token) for token in tokens]
    try:
        checked = check(instance, tour)
    except TourError as error:
        print(f"cachetraj: not a feasible tour: {error}", file=sys.stderr)
        return 1
    print(
        f"feasible: {len(set(tour))} locations, length {checked.length:.6g} of "
        f"{instance.budget:.6g}{unit}, score {checked.score:.6g}"
    )
    return 0


def _csv_ids(path: Path) -> list[str]:
    from cachetraj.readers import read_text

    rows = list(csv.DictReader(read_text(path).splitlines()))
    if not rows or "id" not in rows[0]:
        raise InputError("needs a header line with an id column", source=str(path))
    return [row["id"].strip() for row in rows if row["id"] and row["id"].strip()]


def _budget(value: float) -> float:
    if not (math.isfinite(value) and value >= 0):
        raise InputError(f"must be a non-negative number, got {value:g}", field="--budget")
    return value


# -- output ---------------------------------------------------------------------------------
def _write_plot(path: Path, instance: Any, result: Any, catalogue: Any) -> None:
    from cachetraj.plot import plot_tour

    ax = plot_tour(instance, result, catalogue=catalogue)
    ax.figure.savefig(path, dpi=150)


def _finite(value: Any) -> Any:
    """``value`` with non-finite floats (JSON has none) replaced by ``None``."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {key: _finite(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(item) for item in value]
    return value


if __name__ == "__main__":
    sys.exit(main())
