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
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from cachetraj import interrupt, report
from cachetraj.cli_options import FIELD, check_kinds, parse_options
from cachetraj.errors import InputError
from cachetraj.interrupt import INTERRUPTED
from cachetraj.outputs import json_safe

#: subcommand name -> "module:function" adding its parser to the subparsers action
COMMANDS: dict[str, str] = {
    "solve": "cachetraj.cli:add_solve_command",
    "check": "cachetraj.cli:add_check_command",
    "sweep": "cachetraj.cli_experiments:add_sweep_command",
    "reproduce": "cachetraj.cli_experiments:add_reproduce_command",
}


#: Methods that run no compiled code (the others load it before their clock starts).
NO_COMPILED_CODE = ("greedy", "greedy-added", "brute-force")


def main(argv: Sequence[str] | None = None, *, prog: str = "cachetraj") -> int:
    """Run the command line; returns the exit status (0 success, 2 bad input, 130
    interrupted)."""
    args = build_parser(prog=prog).parse_args(argv)
    _configure_logging(args.verbose)
    try:
        with _terminate_as_interrupt():
            return args.run(args)
    except InputError as error:
        return _fail(str(error))
    except OSError as error:
        where = f"{error.filename}: " if error.filename else ""
        return _fail(f"{where}{error.strerror or error}")
    except KeyboardInterrupt:
        _forget_uncaught_interrupt()
        return _fail("interrupted", status=INTERRUPTED)


def _forget_uncaught_interrupt() -> None:
    """Keep the exit status 130 of an interrupt caught here.

    CPython marks a KeyboardInterrupt that leaves code run by ``exec`` of a string
    (``dataclasses`` and ``scipy.stats`` do so while their modules import) as uncaught,
    even when a caller catches it, and then ends ``python -m`` by SIGINT (status -2) instead
    of our 130. Each such ``exec`` clears the mark when it starts: running one clears it.
    """
    exec("None")


@contextlib.contextmanager
def _terminate_as_interrupt():
    """SIGTERM raises KeyboardInterrupt (as Ctrl-C does) while the block runs."""

    def raise_interrupt(signum, frame):
        raise KeyboardInterrupt

    try:
        previous = signal.signal(signal.SIGTERM, raise_interrupt)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def build_parser(prog: str = "cachetraj") -> argparse.ArgumentParser:
    """The argument parser with every registered subcommand."""
    from cachetraj.version import __version__

    parser = argparse.ArgumentParser(
        prog=prog,
        description="UAV trajectory design (orienteering) jointly with content caching.",
    )
    parser.add_argument("--version", action="version", version=f"cachetraj {__version__}")
    parser.add_argument(
        "-v",
        "--verbose",
        action="count",
        default=0,
        help="more detail on stderr (each step of a solve); progress shows without it",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for target in COMMANDS.values():
        module, name = target.split(":")
        getattr(importlib.import_module(module), name)(subparsers)
    return parser


def _configure_logging(verbose: int) -> None:
    """The ``cachetraj`` logger to stderr: progress and notices by default (INFO), each
    step with ``-v`` (DEBUG). Nothing of it goes to stdout, so ``--json`` stays valid."""
    import logging

    class Stderr(logging.StreamHandler):
        """Writes to the current ``sys.stderr`` (tests and callers may swap it)."""

        def emit(self, record: logging.LogRecord) -> None:
            self.stream = sys.stderr
            super().emit(record)

    logger = logging.getLogger("cachetraj")
    for old in [h for h in logger.handlers if getattr(h, "cachetraj_cli", False)]:
        logger.removeHandler(old)
    handler = Stderr()
    handler.setFormatter(logging.Formatter("cachetraj: %(message)s"))
    handler.cachetraj_cli = True  # type: ignore[attr-defined]
    logger.addHandler(handler)
    logger.propagate = False
    logger.setLevel(logging.DEBUG if verbose else logging.INFO)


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
        "--budget",
        type=float,
        help="override the file's budget (scenarios: minutes, or Wh with [uav] energy_wh)",
    )
    parser.add_argument("--time-limit", type=float, metavar="S", help="wall-clock seconds")
    parser.add_argument("--seed", type=int, default=0, help="seed of randomised methods")
    parser.add_argument(
        "--max-iterations",
        type=int,
        metavar="N",
        help="run the local search N rounds instead of until the time limit (the same "
        "answer on any machine; a fleet: N rounds of its fleet search); exact solves keep "
        "--time-limit",
    )
    parser.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="method heuristic: N searches side by side in threads, one per core, the best "
        "tour kept (default 1)",
    )
    parser.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="an option of the method, or of the exact method's engine (e.g. "
        "arrival_cuts=true, rewards=pairs); VALUE a TOML value (true, 0.5, an array) or a "
        "plain string (repeatable; the Python API's keyword options)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--csv", type=Path, metavar="OUT", help="write the tour as CSV")
    parser.add_argument("--plot", type=Path, metavar="OUT", help="draw the tour (.png, .pdf, .svg)")
    parser.add_argument(
        "--export",
        type=Path,
        action="append",
        default=[],
        metavar="OUT",
        help=(
            "write the tour as a mission or map, by extension: .plan (QGroundControl), "
            ".waypoints (QGC WPL 110), .geojson, .kml; needs lat, lon locations or "
            "[locations] origin (repeatable); a fleet writes a .plan or .waypoints file per "
            "UAV (m.plan: m.uav1.plan, m.uav2.plan, ...) and one map of all its UAVs"
        ),
    )
    parser.add_argument("--force", action="store_true", help="overwrite existing output files")
    parser.add_argument(
        "-v",
        "--verbose",
        action="count",
        default=argparse.SUPPRESS,
        help="more detail on stderr (as cachetraj -v)",
    )
    parser.set_defaults(run=run_solve)


def run_solve(args: argparse.Namespace) -> int:
    """``cachetraj solve``: read, solve, report; outputs are checked before the solve."""
    from cachetraj.cli_solving import solve_outputs
    from cachetraj.mission import check_export, export_mission
    from cachetraj.outputs import check_distinct, check_output

    # the exports are checked once the file is read: a fleet writes other files for them
    for path in (args.csv, args.plot):
        if path is not None:
            check_output(path, args.force)
    if args.plot is not None:
        _check_plot_format(args.plot)
    if args.time_limit is not None and not (math.isfinite(args.time_limit) and args.time_limit > 0):
        raise InputError(
            f"must be a positive number, got {args.time_limit:g}", field="--time-limit"
        )
    if args.seed < 0:
        raise InputError(f"must be non-negative, got {args.seed}", field="--seed")
    if args.max_iterations is not None and args.max_iterations < 1:
        raise InputError(f"must be positive, got {args.max_iterations}", field="--max-iterations")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"must be positive, got {args.workers}", field="--workers")

    # Until the solve begins, a signal is held, then ends the command (one line, exit 130):
    # imports, reading and loading (or, after a change, compiling) the machine code cannot
    # stop early and break if an exception is raised inside them.
    with interrupt.holding_signals():
        from cachetraj.cli_fleet import is_fleet_file, run_fleet_solve, run_top_solve

        top = is_fleet_file(args.path)
    if top:  # a Team Orienteering file: its whole fleet is solved
        _single_uav_only(args)
        return run_top_solve(args)
    with interrupt.holding_signals():
        instance, catalogue, unit, altitude, fleet = _load(args.path)
    if fleet is not None:  # a scenario with a [fleet] table or [[uav]] tables
        _single_uav_only(args)
        return run_fleet_solve(args, instance, fleet, catalogue, unit, altitude)
    with interrupt.holding_signals():
        check_distinct(solve_outputs(args, [(path, "--export") for path in args.export]))
        for path in args.export:
            check_output(path, args.force)
            check_export(path, instance, source=str(args.path))
        if args.budget is not None:
            instance = instance.with_budget(_budget(args.budget))
        solver = _solver(args, catalogue)
        if args.method not in NO_COMPILED_CODE:
            from cachetraj.heuristics.ils import warm_up

            warm_up()
    from cachetraj.cli_solving import solving

    with solving(args.max_iterations) as stop:
        try:
            result = solver(instance)
        except InputError as error:  # e.g. too large for the method: name the file
            if error.source is not None:
                raise
            raise InputError(error.problem, source=str(args.path), field=error.field) from None
    if stop.requested:
        result = result.interrupted()

    if args.json:
        record = {"instance": instance.name, "budget": instance.budget, **result.to_dict()}
        print(json.dumps(json_safe(record), allow_nan=False))
    else:
        print(report.summary(instance, result, unit=unit))
    if args.csv is not None:
        report.write_tour_csv(args.csv, instance, result, force=args.force)
    if args.plot is not None:
        _write_plot(args.plot, instance, result, catalogue)
    for path in args.export:
        export_mission(
            path, instance, result, altitude_m=altitude, catalogue=catalogue, force=args.force
        )
    return INTERRUPTED if stop.requested else 0


def _load(path: Path) -> tuple[Any, Any, str, float, Any]:
    """Instance, caching catalogue (or ``None``), budget unit, mission altitude and fleet (a
    scenario's ``[fleet]`` or ``[[uav]]``, else ``None``) of a file."""
    from cachetraj.readers import read_text

    if path.suffix.lower() in (".toml", ".oplib", ".txt"):
        read_text(path)  # a missing or unreadable file is reported before the readers load
    from cachetraj.io import load_scenario, read_instance
    from cachetraj.mission import DEFAULT_ALTITUDE_M

    if path.is_dir():
        raise InputError("is a directory, not a file", source=str(path))
    if path.suffix.lower() == ".toml":
        scenario = load_scenario(path)
        uav = scenario.uav
        unit = f" {uav.budget_unit}"
        return scenario.instance, scenario.catalogue, unit, uav.altitude_m, scenario.fleet
    return read_instance(path), None, "", DEFAULT_ALTITUDE_M, None


#: Methods whose stopping rule is a proof or the time limit (never an iteration budget).
PROVING = ("exact", "highs-loop", "brute-force")


def _solver(args: argparse.Namespace, catalogue: Any):
    """The solve to run, with the method, its options and the engine checked before any work
    starts (by the same registries as the Python API and the sweeps)."""
    given = {"engine": args.engine, "workers": args.workers}
    options = {option: value for option, value in given.items() if value is not None}
    extra = parse_options(args.option)
    if args.max_iterations is not None and args.method not in PROVING:
        args.time_limit = None  # the iteration budget is the stopping rule
    if catalogue is not None:
        from cachetraj.caching.methods import CACHING_METHODS, ENGINES

        _check_method(args, CACHING_METHODS, ENGINES, options, extra)
        options |= extra
        from cachetraj.caching.solve import solve_caching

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

    _check_method(args, METHODS, ENGINES, options, extra)
    options |= extra

    def solver(instance):
        return solve(instance, args.method, time_limit=args.time_limit, seed=args.seed, **options)

    return solver


def _single_uav_only(args: argparse.Namespace) -> None:
    if args.workers is not None:
        raise InputError("applies to one UAV's heuristic, not to a fleet", field="--workers")
    if args.option:
        raise InputError("applies to one UAV's method, not to a fleet", field="--option")


def _check_method(
    args: argparse.Namespace, methods: Any, engines: Any, options: dict, extra: dict
) -> None:
    """``--method`` registered, ``--engine`` and ``--workers`` (if given) options it takes,
    the engine registered, each ``--option`` one the method (or, if it forwards them, its
    engine) declares, of its default's kind."""
    # the method's module is imported here, before the solve's output redirection: the
    # HiGHS loop's Pyomo output capture deadlocked when first imported inside it
    methods.get(args.method, field="--method")
    for option in options:
        methods.check_options(args.method, [option], field=f"--{option}")
    if args.engine is not None:
        engines.check(args.engine, field="--engine")
    if not extra:
        return
    engine = args.engine or methods.defaults(args.method).get("engine")
    if methods.options(args.method) is None and engine is not None:  # forwarded (exact)
        engines.check_options(engine, extra, field=FIELD)
        check_kinds(extra, engines.defaults(engine))
    else:
        methods.check_options(args.method, extra, field=FIELD)
        check_kinds(extra, methods.defaults(args.method))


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

    instance, catalogue, unit, _, fleet = _load(args.path)
    if fleet is not None and fleet.size > 1:
        raise InputError(
            f"has {fleet.size} UAVs; check takes one tour (a fleet's tours: "
            "cachetraj.fleet.check_fleet)",
            source=str(args.path),
        )
    if args.budget is not None:
        instance = instance.with_budget(_budget(args.budget))
    # a caching scenario's reward depends on the cache: the tour alone gives its demand
    what = "score" if catalogue is None else "demand (the reward depends on the cache)"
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
        f"{instance.budget:.6g}{unit}, {what} {checked.score:.6g}"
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


if __name__ == "__main__":
    sys.exit(main())
