"""``cachetraj.solve_model``: solve a UTD-structured model the analyst extended.

A model built by :func:`~cachetraj.models.build_utd_model` or
:func:`~cachetraj.caching.build_caching_model` may get the analyst's own variables, rows
and objective (a must-visit row, a forbidden pair, hover time in the budget, ...). Either
engine solves it with the subtour cuts it needs:

``scip`` (default)
    Branch-and-cut (:func:`cachetraj.solvers.branch_and_cut.solve_model`): SCIP owns the
    model's rows and accepts only solutions that satisfy them; subtours are cut in the tree.
``highs-loop``
    The paper's loop (:func:`cachetraj.solvers.highs_loop.solve_model_by_cuts`) with
    ``check_rows``: a round's tour becomes the incumbent only if it satisfies every active
    row of the model.

Either way the solution returned is checked once more against every active row
(:func:`~cachetraj.solvers.rows.violated_rows`), the budget (:meth:`Instance.fits`) and for
detached cycles; one that fails is not returned. The model's objective must be maximised.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence
from typing import Any

import pyomo.environ as pyo

from cachetraj.errors import InputError, check_choice
from cachetraj.heuristics.construct import heuristic_start
from cachetraj.models.utd import check_utd_model
from cachetraj.result import Result
from cachetraj.solvers.rows import (
    model_rows,
    objective_value,
    set_tour,
    tour_determined,
    violated_rows,
)
from cachetraj.solvers.separation import integer_subtours

log = logging.getLogger(__name__)

#: Engines of :func:`solve_model`.
MODEL_ENGINES = ("scip", "highs-loop")


def solve_model(
    model: pyo.ConcreteModel,
    engine: str = "scip",
    *,
    time_limit: float | None = None,
    seed: int = 0,
    start_tour: Sequence[int] | None = None,
    verbose: bool = False,
) -> Result:
    """Solve a UTD-structured Pyomo model (the analyst's rows and objective included).

    Parameters
    ----------
    model
        Built on :func:`~cachetraj.models.build_utd_model` (or the caching model), with any
        added variables, rows and a maximised objective. Either formulation works; the
        solution is loaded into it.
    engine
        ``scip`` (branch-and-cut, the default) or ``highs-loop`` (see the module docstring).
    time_limit
        Wall-clock seconds (``None``: until proven).
    seed
        Seed of the solver and of the start heuristic.
    start_tour
        A tour (instance indices) to start from. By default, for a model whose rows use only
        ``x`` and ``y``, the ``heuristic`` method's tour when it satisfies every row.
    verbose
        Show the solver's log.

    Returns
    -------
    Result
        ``tour`` (location ids), ``score`` (the model's objective at the solution),
        ``status`` (``optimal``, ``time_limit``, ``feasible``: a solution without proof,
        ``infeasible``), ``bound`` and ``gap``, ``cache`` (file ids) for a caching model,
        ``method`` ``model/<engine>``. Without an accepted solution the tour is empty and the
        score ``-inf``.

    Raises
    ------
    InputError
        For a model without the UTD components, an unknown engine or a minimised objective.
    """
    check_choice(engine, MODEL_ENGINES, what="engine", field="engine")
    check_utd_model(model, engine=f"solve_model (engine {engine})")
    objectives = list(model.component_data_objects(pyo.Objective, active=True, descend_into=True))
    if len(objectives) != 1:
        raise InputError(f"the model needs one active objective, it has {len(objectives)}")
    if objectives[0].sense != pyo.maximize:
        raise InputError("solve_model maximises: negate a minimised objective", field="sense")
    began = time.perf_counter()
    method = f"model/{engine}"
    instance = model.instance
    rows = model_rows(model)
    if start_tour is None and tour_determined(model, rows):
        start_tour = _start_tour(model, rows, seed, time_limit)
    remaining = None if time_limit is None else max(0.0, time_limit - (time.perf_counter() - began))
    if engine == "scip":
        from cachetraj.solvers.branch_and_cut import solve_model as run

        outcome = run(
            model, time_limit=remaining, seed=seed, start_tour=start_tour, verbose=verbose
        )
    else:
        from cachetraj.solvers.highs_loop import solve_model_by_cuts as run

        outcome = run(
            model,
            time_limit=remaining,
            seed=seed,
            start_tour=start_tour,
            check_rows=True,
            verbose=verbose,
        )
    stats: dict[str, Any] = dict(outcome.stats)
    runtime = time.perf_counter() - began
    if outcome.status == "infeasible":
        return Result.infeasible(method, runtime_s=runtime, stats=stats)
    tour = outcome.tour
    if tour is not None:
        problems = _problems(model, rows, tour)
        if problems:
            log.warning("solve_model: the %s solution is rejected: %s", engine, problems)
            stats["rejected"] = problems
            tour = None
    status = outcome.status
    if tour is None:
        return Result(
            method=method,
            status="time_limit" if status == "time_limit" else "feasible",
            tour=(),
            score=-math.inf,
            length=0.0,
            bound=outcome.bound,
            runtime_s=runtime,
            stats=stats,
        )
    score = objective_value(model)
    bound = score if status == "optimal" else outcome.bound
    if bound is not None:
        bound = max(bound, score)
    return Result.from_indices(
        instance,
        tour,
        method=method,
        status=status,
        score=score,
        bound=bound,
        runtime_s=runtime,
        stats=stats,
        cache=_cache(model),
    )


def _start_tour(model, rows, seed: int, time_limit: float | None) -> list[int] | None:
    """The heuristic's tour if it satisfies every row of ``model`` (the model's values are
    left as they were)."""
    tour = heuristic_start(model.instance, seed=seed, time_limit=time_limit)
    if tour is None or not set(zip(tour, tour[1:], strict=False)) <= set(model.A):
        return None
    saved = [(var, var.value) for var in (*model.x.values(), *model.y.values())]
    set_tour(model, tour)
    ok = not violated_rows(rows)
    for var, value in saved:
        var.set_value(value, skip_validation=True)
    return tour if ok else None


def _problems(model, rows, tour: Sequence[int]) -> list[str]:
    """What is wrong with the solution loaded into ``model`` (nothing: empty)."""
    problems = violated_rows(rows)
    if not model.instance.fits(tour):
        problems.append("budget (exact arithmetic)")
    arcs = {a: pyo.value(model.x[a], exception=False) or 0.0 for a in model.A}
    if integer_subtours(arcs, model.start, model.end):
        problems.append("a detached cycle")
    return problems


def _cache(model) -> tuple | None:
    """The cached files' ids of a caching model's solution, else ``None``."""
    if not (hasattr(model, "cached") and hasattr(model, "catalogue")):
        return None
    files = model.catalogue.files
    return tuple(files[f] for f in model.F if (pyo.value(model.cached[f]) or 0.0) > 0.5)
