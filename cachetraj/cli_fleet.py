"""``cachetraj solve`` on a fleet: a Team Orienteering file (Chao's format) or a scenario with
a ``[fleet]`` table or ``[[uav]]`` tables is solved for all its UAVs by the fleet methods
(:mod:`cachetraj.fleet.solve`), with a catalogue by the fleet co-design methods."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from pathlib import Path
from typing import Any

from cachetraj.errors import InputError
from cachetraj.outputs import json_safe


def is_fleet_file(path: Path) -> bool:
    """Whether ``path`` is a fleet problem the fleet methods solve (a TOP ``.txt`` file)."""
    from cachetraj.io.top import is_top

    return path.suffix.lower() == ".txt" and is_top(path)


def run_top_solve(args: argparse.Namespace) -> int:
    """Solve a TOP file for its ``m`` UAVs (:func:`run_fleet_solve`)."""
    from cachetraj.io.top import read_top

    instance, fleet = read_top(args.path)
    return run_fleet_solve(args, instance, fleet)


def run_fleet_solve(
    args: argparse.Namespace,
    instance: Any,
    fleet: Any,
    catalogue: Any = None,
    unit: str = "",
    altitude: float | None = None,
) -> int:
    """Solve ``instance`` for ``fleet`` with ``--method`` and report it (text or ``--json``
    with ``tours`` and ``caches``); with a catalogue by the fleet co-design methods.

    A one-UAV fleet is today's single-UAV solve (:func:`cachetraj.fleet.solve.solve_fleet`);
    ``--budget`` is every UAV's budget; ``--max-iterations`` bounds every local search, as
    for one UAV (:func:`cachetraj.fleet.search.fleet_heuristic`: its rounds); ``--export``
    writes one mission file per UAV or one map of all (:func:`cachetraj.mission.
    export_fleet_mission`) at ``altitude`` metres (default the missions' default).
    """
    from cachetraj.fleet.fleet import Fleet
    from cachetraj.fleet.solve import FLEET_CODESIGN_METHODS, FLEET_METHODS
    from cachetraj.mission import DEFAULT_ALTITUDE_M, export_fleet_mission

    _check_exports(args, instance, fleet)
    if args.budget is not None:
        if not (math.isfinite(args.budget) and args.budget >= 0):
            raise InputError(
                f"must be a non-negative number, got {args.budget:g}", field="--budget"
            )
        instance = instance.with_budget(args.budget)
        fleet = Fleet(tuple(dataclasses.replace(u, budget=args.budget) for u in fleet.uavs))
    methods = FLEET_METHODS if catalogue is None else FLEET_CODESIGN_METHODS
    methods.check(args.method, field="--method")
    options = {} if args.engine is None else {"engine": args.engine}
    methods.check_options(args.method, options, field="--engine")
    from cachetraj import interrupt
    from cachetraj.cli_solving import solving
    from cachetraj.heuristics.ils import warm_up

    if args.max_iterations is not None and args.method not in ("exact", "brute-force"):
        args.time_limit = None  # as for one UAV: the iteration budget is the stopping rule
    # as for one UAV: the machine code loads with a signal held, then Ctrl-C / SIGTERM is the
    # time limit reached now (the best tours so far, status interrupted, exit 130)
    with interrupt.holding_signals():
        warm_up()
    with solving(args.max_iterations) as stop:
        result = _solve(instance, fleet, catalogue, args, options)
    if stop.requested and result.status not in ("optimal", "infeasible"):
        result = dataclasses.replace(result, status="interrupted")
    if args.json:
        record = {"instance": instance.name, "budget": instance.budget, **result.to_dict()}
        print(json.dumps(json_safe(record), allow_nan=False))
    else:
        from cachetraj.fleet.fleet import describe

        print(f"{instance.name}: {describe(fleet)}")
        print(result.summary(fleet, unit=unit))
    names = [uav.name or f"uav{k + 1}" for k, uav in enumerate(fleet.uavs)][: len(result.tours)]
    if args.csv is not None:
        from cachetraj.report import write_tours_csv

        speeds = [uav.speed for uav in fleet.uavs][: len(result.tours)]
        write_tours_csv(args.csv, instance, result.tours, names, speeds, force=args.force)
    if args.plot is not None:
        _write_plot(args.plot, instance, fleet, result, catalogue, names)
    for path in getattr(args, "export", None) or []:
        export_fleet_mission(
            path,
            instance,
            fleet,
            result,
            altitude_m=DEFAULT_ALTITUDE_M if altitude is None else altitude,
            catalogue=catalogue,
            force=args.force,
        )
    return interrupt.INTERRUPTED if stop.requested else 0


def _check_exports(args: argparse.Namespace, instance: Any, fleet: Any) -> None:
    """Refuse, before the solve, an ``--export`` of unknown format or without map positions,
    or any file it writes (one per UAV for a mission: :func:`cachetraj.mission.fleet_paths`)
    that exists without ``--force`` or is another output's too."""
    from cachetraj.cli_solving import solve_outputs
    from cachetraj.mission import check_export, fleet_paths
    from cachetraj.outputs import check_distinct, check_output

    exports = []
    for path in getattr(args, "export", None) or []:
        check_export(path, instance, source=str(args.path))
        written = fleet_paths(path, fleet.size)
        for k, target in enumerate(written, start=1):
            if target == path:  # a map of the whole fleet, written as given
                check_output(target, args.force)
            else:
                why = f"the mission of UAV {k} of {path.name}"
                check_output(target, args.force, field="--export", written_for=why)
        exports += [(target, "--export") for target in written]
    check_distinct(solve_outputs(args, exports))


def _write_plot(
    path: Path, instance: Any, fleet: Any, result: Any, catalogue: Any, names: list[str]
) -> None:
    """The map of the fleet's tours (:func:`cachetraj.plot.plot_tours`), saved to ``path``."""
    from cachetraj.plot import plot_tours

    capacities = None
    if catalogue is not None:
        from cachetraj.fleet.codesign import capacities as cache_capacities

        capacities = cache_capacities(fleet, catalogue)
    title = f"{result.method}: score {result.score:.4g}, {fleet.size} UAVs ({result.status})"
    ax = plot_tours(
        instance,
        result.tours,
        names,
        title=title,
        caches=result.caches,
        catalogue=catalogue,
        capacities=capacities,
    )
    ax.figure.savefig(path, dpi=150)


def _solve(instance: Any, fleet: Any, catalogue: Any, args: argparse.Namespace, options: dict):
    from cachetraj.fleet.solve import solve_fleet, solve_fleet_codesign

    common = {"time_limit": args.time_limit, "seed": args.seed, **options}
    if catalogue is None:
        return solve_fleet(instance, fleet, args.method, **common)
    return solve_fleet_codesign(instance, fleet, catalogue, args.method, **common)
