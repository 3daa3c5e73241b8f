"""Exact fleet solve: the fleet model (:mod:`.model`) by SCIP branch-and-cut, one subtour
handler per UAV.

The SCIP solve is the single-UAV engine's
(:func:`~cachetraj.solvers.branch_and_cut.solve_scip_model`): the model is translated
generically and each UAV's block gets its own
:class:`~cachetraj.solvers.branch_and_cut.SubtourHandler` (the single-UAV handler, unchanged,
on that block's ``x`` and ``y``), so subtours are separated per UAV at integer and fractional
points, with the single-UAV engine's parameters; the fleet heuristic's tours seed SCIP as its
first incumbent (ordered to obey the symmetry rule). Before it, a share of the time goes to
the column-generation bound of :mod:`.colgen`, which may prove the best plan optimal by
itself.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
import pyomo.environ as pyo

from cachetraj.errors import InputError
from cachetraj.fleet.colgen import column_bound
from cachetraj.fleet.fleet import Fleet
from cachetraj.fleet.model import build_fleet_model, tours_from_model
from cachetraj.fleet.result import FleetResult
from cachetraj.instance import Instance
from cachetraj.solvers.branch_and_cut import solve_scip_model, tour_start
from cachetraj.solvers.conflicts import ConflictCliques
from cachetraj.solvers.outcome import proven

METHOD = "fleet-exact/scip"
#: Seconds that ``columns`` takes its share of when the solve has no time limit.
UNLIMITED_COLUMNS_S = 200.0


def solve_fleet_exact(
    instance: Instance,
    fleet: Fleet,
    *,
    time_limit: float | None = None,
    seed: int = 0,
    incumbent: bool = True,
    symmetry: str = "lowest",
    incompatible: bool = True,
    conflicts: bool = True,
    strengthen: bool = False,
    fractional: bool = True,
    tolerance: float = 0.05,
    flow_depth: int | None = 0,
    restart: bool = True,
    scip_heuristics: bool = False,
    columns: float = 0.3,
    verbose: bool = False,
) -> FleetResult:
    """Optimal fleet tours by branch-and-cut (or the best found and SCIP's bound in time).

    Parameters
    ----------
    instance, fleet
        The instance and its UAVs.
    time_limit
        Wall-clock seconds for the whole solve, heuristic start included (``None``: none).
    seed
        Seed of SCIP and of the start heuristic.
    incumbent
        Seed SCIP with the fleet heuristic's tours (a tenth of the time, at most 2 s).
    symmetry
        Rule ordering interchangeable UAVs: ``lowest`` (by lowest-index visited location,
        the default: on p1.3.m and p1.4.p it took 145 and 21 nodes against 351 and 263),
        ``score`` (collected scores non-increasing) or ``none``.
    incompatible
        Add the pairwise incompatibility rows of :func:`.model.incompatible_pairs`.
    conflicts
        Separate, for each UAV, the cliques of locations no tour of its own visits together
        (:mod:`cachetraj.solvers.conflicts`; stronger than the pairs).
    strengthen
        Add the 2-cycle cuts of each UAV
        (:func:`~cachetraj.solvers.branch_and_cut.add_two_cycle_cuts`).
    scip_heuristics
        Keep SCIP's primal heuristics on although the fleet heuristic's tours seed it (off
        by default: with the start at the optimum they only cost time; on p1.3.n / p1.3.o
        the bound at 60 s fell from 213.8 / 226.7 to 206.8 / proven 205 in 42 s).
    columns
        Share of the time limit for the column-generation bound of :mod:`.colgen` first
        (of :data:`UNLIMITED_COLUMNS_S` without a limit; 0: none): if that bound meets the
        best fleet plan found (its floor, for integer scores), the plan is optimal without
        branch-and-cut; else branch-and-cut takes the rest of the time and the smaller of
        the two bounds is reported. On Chao's p5.2.j and p5.4.r it proves in about 20 s
        what branch-and-cut alone left at 12.9 % and 21 % gaps after 120 s.
    fractional, tolerance, flow_depth, restart, verbose
        As for :func:`cachetraj.solvers.branch_and_cut.solve_model`.

    Returns
    -------
    FleetResult
        ``optimal`` (bound = score), ``time_limit`` (best tours; the smaller of SCIP's and
        the column bound) or ``infeasible``; ``stats`` holds nodes, cuts, root bound, the
        column phase's figures (``columns_*``) and times.
    """
    if not (isinstance(columns, int | float) and 0 <= columns <= 1):
        raise InputError(f"columns must be a share from 0 to 1, not {columns!r}", field="columns")
    began = time.perf_counter()

    def elapsed() -> float:
        return time.perf_counter() - began

    stats: dict[str, Any] = {}
    start_tours = None
    if incumbent:
        from cachetraj.fleet.search import fleet_heuristic

        budget = 2.0 if time_limit is None else min(2.0, 0.1 * time_limit)
        found = fleet_heuristic(instance, fleet, time_limit=budget, seed=seed)
        stats["incumbent_s"] = elapsed()
        if found.status != "infeasible":
            start_tours = [[instance.index(i) for i in tour] for tour in found.tours]
            stats["incumbent_score"] = found.score
    ceiling = _ceiling(instance, fleet)
    stats["trivial"] = start_tours is not None and found.score >= ceiling - 1e-9
    if stats["trivial"]:  # every location some UAV can reach is visited: nothing to prove
        result = dataclasses.replace(found, method=METHOD, status="optimal", bound=found.score)
        return dataclasses.replace(result, runtime_s=elapsed(), stats=stats)
    column = None
    if columns > 0:
        left = UNLIMITED_COLUMNS_S if time_limit is None else max(0.0, time_limit - elapsed())
        column = column_bound(
            instance,
            fleet,
            deadline=time.perf_counter() + columns * left,
            start_tours=start_tours,
            seed=seed,
            progress=f"{METHOD} columns",
        )
        stats.update({f"columns_{key}": value for key, value in column.stats.items()})
        stats["columns_bound"], stats["columns_lp"] = column.bound, column.lp
        stats["columns_s"] = elapsed()
        if column.tours is not None and (start_tours is None or column.score > found.score):
            found = FleetResult.from_indices(
                instance, fleet, column.tours, method=METHOD, status="feasible"
            )
            start_tours = column.tours
        if start_tours is not None and _meets(instance, column.bound, found.score):
            result = dataclasses.replace(found, method=METHOD, status="optimal", bound=found.score)
            return dataclasses.replace(result, runtime_s=elapsed(), stats=stats)
    model = build_fleet_model(instance, fleet, symmetry=symmetry, incompatible=incompatible)
    stats["model_s"] = elapsed()
    remaining = None if time_limit is None else max(0.0, time_limit - elapsed())
    status, tours, _ = solve_fleet_model(
        model,
        time_limit=remaining,
        seed=seed,
        start_tours=None if start_tours is None else _ordered(model, fleet, start_tours, symmetry),
        conflicts=conflicts,
        strengthen=strengthen,
        fractional=fractional,
        tolerance=tolerance,
        flow_depth=flow_depth,
        restart=restart,
        heuristics=scip_heuristics or start_tours is None,
        verbose=verbose,
        stats=stats,
    )
    if status == "infeasible":
        return FleetResult.infeasible(METHOD, elapsed(), stats=stats)
    bound = stats.pop("bound")
    if tours is None:
        tours = start_tours
    if tours is None:
        tours = [[uav.start, uav.end] for uav in fleet.uavs]
    fits = all(fleet.instance_of(instance, k).fits(t) for k, t in enumerate(tours))
    if not fits and start_tours is not None:
        stats["overrun_tours"] = tours
        tours, status = start_tours, "feasible"
    result = FleetResult.from_indices(
        instance,
        fleet,
        tours,
        method=METHOD,
        status="optimal" if status == "optimal" else "time_limit",
    )
    if status == "feasible":
        result = dataclasses.replace(result, status="feasible")
    if result.status == "optimal":
        bound = result.score
    else:
        bound = ceiling if bound is None else bound
        if column is not None:
            bound = min(bound, column.bound)
        bound = max(result.score, bound)
        if result.status == "time_limit" and _meets(instance, bound, result.score):
            result = dataclasses.replace(result, status="optimal")
            bound = result.score
    return dataclasses.replace(result, bound=bound, runtime_s=elapsed(), stats=stats)


def _meets(instance: Instance, bound: float, score: float) -> bool:
    """Whether ``bound`` proves ``score`` optimal: within the proof tolerance, or below the
    next integer score when every score is an integer."""
    if proven(bound, score):
        return True
    return instance.integer_scores and np.floor(bound + 1e-6) <= score + 1e-9


def solve_fleet_model(
    model: pyo.ConcreteModel,
    *,
    time_limit: float | None = None,
    seed: int = 0,
    start_tours: Sequence[Sequence[int]] | None = None,
    start_values: Sequence[tuple[Any, float]] = (),
    conflicts: bool = True,
    strengthen: bool = False,
    fractional: bool = True,
    tolerance: float = 0.05,
    flow_depth: int | None = 0,
    restart: bool = True,
    heuristics: bool = True,
    verbose: bool = False,
    stats: dict | None = None,
) -> tuple[str, list[list[int]] | None, float | None]:
    """Solve a fleet model (:func:`.model.build_fleet_model`, any blocks) by branch-and-cut.

    Returns ``(status, tours, objective)``: ``optimal``, ``time_limit`` or ``infeasible``;
    the best solution's tours (instance indices, one per UAV, ``None`` without a solution)
    and objective value; the solution is loaded into the model. SCIP's figures and its
    ``bound`` go to ``stats``. With ``conflicts`` each UAV's conflict cliques are separated
    (:class:`~cachetraj.solvers.conflicts.ConflictCliques`).
    """
    stats = {} if stats is None else stats
    stats["incompatible_rows"] = len(model.incompatible)
    separators = [
        ConflictCliques(block, matrix, tolerance=tolerance)
        for block, matrix in zip(model.blocks, model.conflicts, strict=True)
        if conflicts and matrix.any()
    ]
    outcome = solve_scip_model(
        model,
        blocks=list(model.blocks),
        time_limit=time_limit,
        seed=seed,
        start=None if start_tours is None else _start(model, start_tours, start_values),
        fractional=fractional,
        strengthen=strengthen,
        tolerance=tolerance,
        flow_depth=flow_depth,
        restart=restart,
        branch_first=[model.z[i] for i in model.optional],
        separators=separators,
        heuristics=heuristics,
        verbose=verbose,
    )
    stats.update(outcome.stats)
    if outcome.status == "infeasible":
        return "infeasible", None, None
    stats["bound"] = outcome.bound
    tours = None if outcome.objective is None else tours_from_model(model)
    return outcome.status, tours, outcome.objective


def _ceiling(instance: Instance, fleet: Fleet) -> float:
    """The score of every location some UAV can reach, the fleet's ends counted once."""
    from cachetraj.paths import reachable

    mask = np.zeros(instance.n, dtype=bool)
    for k in range(fleet.size):
        mask |= reachable(fleet.instance_of(instance, k))
    mask[list(fleet.ends())] = True
    return float(instance.scores[mask].sum())


def _ordered(
    model: pyo.ConcreteModel, fleet: Fleet, tours: Sequence[Sequence[int]], symmetry: str
) -> list[list[int]]:
    """The tours re-assigned within groups of interchangeable UAVs to obey the symmetry rule."""
    scores = model.instance.scores
    optional = set(model.optional)
    tours = [list(t) for t in tours]
    if symmetry == "none":
        return tours

    def key(tour):
        inner = [i for i in tour if i in optional]
        if symmetry == "score":
            return -float(sum(scores[i] for i in inner))
        return min(inner) if inner else len(scores)

    for group in fleet.identical_groups():
        ranked = sorted((tours[k] for k in group), key=key)
        for k, tour in zip(group, ranked, strict=True):
            tours[k] = tour
    return tours


def _start(
    model: pyo.ConcreteModel,
    tours: Sequence[Sequence[int]],
    others: Sequence[tuple[Any, float]] = (),
) -> list[tuple[Any, float]] | None:
    """Start values of the fleet model: each UAV's tour in its block, ``others``, and which
    locations are served (``None`` if a tour uses a pruned arc: no start at all)."""
    values: list[tuple[Any, float]] = []
    for block, tour in zip(model.blocks, tours, strict=True):
        mine = tour_start(block, tour)
        if mine is None:
            return None
        values += mine
    visited = {i for tour in tours for i in tour}
    served = [(model.z[i], 1.0 if i in visited else 0.0) for i in model.optional]
    return [*values, *others, *served]
