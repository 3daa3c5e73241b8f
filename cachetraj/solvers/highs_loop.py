"""The paper's exact method: solve without subtour constraints, cut the subtours off, repeat.

Each round solves the model with the cuts found so far on HiGHS, through Pyomo's persistent
appsi interface so that only the new rows are sent; the subtours of the integer solution
(:func:`~cachetraj.solvers.separation.integer_subtours`) get subtour cuts, until the solution
is one tour. HiGHS offers no lazy-constraint callback, so every round restarts its
branch-and-bound (see ``shared/PEERS.md``). Two additions keep that affordable, both exact:
the best tour seen is passed on as a MIP start, and by default the LP relaxation's
fractional subtours are cut once, before the first round.

:func:`solve_model_by_cuts` runs the loop on any model built on
:func:`~cachetraj.models.utd.build_utd_model` (the joint caching model too), as
:func:`cachetraj.solvers.branch_and_cut.solve_model` does for branch-and-cut;
:func:`solve_highs_loop` is the UTD method on top of it.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any, Literal

import highspy
import numpy as np
import pyomo.environ as pyo
from pyomo.contrib.appsi.base import Results, TerminationCondition
from pyomo.contrib.appsi.solvers import Highs

from cachetraj import interrupt
from cachetraj.heuristics.greedy import greedy_tour
from cachetraj.instance import Instance
from cachetraj.models.utd import (
    add_subtour_cut,
    build_utd_model,
    check_model_size,
    check_utd_model,
    tour_from_values,
)
from cachetraj.paths import reachable
from cachetraj.progress import Progress
from cachetraj.result import Result
from cachetraj.solvers.fractional import fractional_subtours
from cachetraj.solvers.outcome import EngineOutcome, Incumbent, proven
from cachetraj.solvers.rows import (
    model_rows,
    objective_value,
    set_tour,
    tour_determined,
    violated_rows,
)
from cachetraj.solvers.separation import integer_subtours

METHOD = "exact/highs-loop"

log = logging.getLogger(__name__)

#: HiGHS settings of every round. A zero gap makes "optimal" mean proven; the tight
#: feasibility tolerance keeps the budget row exact enough for :data:`BUDGET_TOL`.
HIGHS_OPTIONS = {
    "mip_rel_gap": 0.0,
    "mip_abs_gap": 1e-9,
    "mip_feasibility_tolerance": 1e-9,
    "primal_feasibility_tolerance": 1e-9,
}


def solve_highs_loop(
    instance: Instance,
    *,
    time_limit: float | None = None,
    seed: int = 0,
    mip_gap: float = 0.0,
    cuts_per_subtour: Literal["one", "all"] = "one",
    warm_start: bool = True,
    root_cuts: bool = True,
    log: bool = False,
) -> Result:
    """Solve ``instance`` exactly with the lazy subtour-cut loop on HiGHS.

    Parameters
    ----------
    instance
        The instance.
    time_limit
        Wall-clock seconds for the whole loop (model building included); ``None``: no limit.
    seed
        HiGHS's random seed.
    mip_gap
        Relative gap at which each HiGHS solve stops; above 0 the result is ``feasible``
        unless its bound still meets its score.
    cuts_per_subtour
        ``"one"`` (the paper's): a cut ``x(S, V \\ S) >= y_k`` per subtour ``S``, ``k`` its
        best-scoring node; ``"all"``: one such cut per node ``k`` of ``S``. On 12 Tsiligirides
        instances "one" took half the time of "all" in the plain loop (61 s against 118 s)
        and about as long after the root cuts.
    warm_start
        Start every HiGHS solve from the best tour found so far (the greedy's, at first).
    root_cuts
        Before the integer rounds, cut the fractional subtours of the LP relaxation
        (min-cut separation, :func:`~cachetraj.solvers.fractional.fractional_subtours`) until
        none is violated. Not in the paper, exact either way and much faster; ``False``
        with ``warm_start=False`` is the paper's plain loop.
    log
        Print HiGHS's log and a line per round.

    Returns
    -------
    Result
        ``optimal`` when the last round's solution is a single tour; ``time_limit`` with the
        best feasible tour seen (the start's part of each round's solution, or the greedy's),
        the least upper bound proven and the gap; ``infeasible`` for a path whose
        shortest start-to-end trip exceeds the budget. ``stats``: those of
        :func:`solve_model_by_cuts` and ``build_s`` (greedy and model).
    """
    began = time.perf_counter()
    if cuts_per_subtour not in ("one", "all"):
        raise ValueError(f"cuts_per_subtour must be 'one' or 'all', got {cuts_per_subtour!r}")
    check_model_size(instance)
    first = greedy_tour(instance)  # None only if no tour fits at all
    if first is None:
        return Result.infeasible(METHOD, runtime_s=time.perf_counter() - began)
    if interrupt.requested():  # stopped already: the greedy tour, every reachable score
        return Result.from_indices(
            instance,
            first,
            method=METHOD,
            status="time_limit",
            bound=float(instance.scores[reachable(instance)].sum()),
            runtime_s=time.perf_counter() - began,
        )
    model = build_utd_model(instance)
    build_s = time.perf_counter() - began
    outcome = solve_model_by_cuts(
        model,
        time_limit=None if time_limit is None else max(0.0, time_limit - build_s),
        seed=seed,
        start_tour=first,
        bound=float(instance.scores[reachable(instance)].sum()),
        mip_gap=mip_gap,
        cuts_per_subtour=cuts_per_subtour,
        warm_start=warm_start,
        root_cuts=root_cuts,
        verbose=log,
    )
    stats = {**outcome.stats, "build_s": build_s}
    if outcome.status == "infeasible":
        return Result.infeasible(METHOD, runtime_s=time.perf_counter() - began, stats=stats)
    return Result.from_indices(
        instance,
        outcome.tour,
        method=METHOD,
        status=outcome.status,
        score=outcome.objective,
        bound=outcome.bound,
        runtime_s=time.perf_counter() - began,
        stats=stats,
    )


def solve_model_by_cuts(
    model: pyo.ConcreteModel,
    *,
    time_limit: float | None = None,
    seed: int = 0,
    start_tour: Sequence[int] | None = None,
    objective_of: Callable[[Sequence[int]], float] | None = None,
    start_values: Callable[[Sequence[int]], Iterable[tuple[Any, float]]] | None = None,
    bound: float = math.inf,
    mip_gap: float = 0.0,
    cuts_per_subtour: Literal["one", "all"] = "one",
    warm_start: bool = True,
    root_cuts: bool = True,
    check_rows: bool = False,
    verbose: bool = False,
) -> EngineOutcome:
    """Solve a UTD-structured Pyomo model by the lazy subtour-cut loop on HiGHS.

    Parameters
    ----------
    model
        A UTD-structured model (:data:`~cachetraj.models.utd.UTD_COMPONENTS`, checked on
        entry); it may add variables, constraints and its own active objective
        (maximised). Cuts are added to it.
    time_limit
        Seconds for the loop (``None``: no limit).
    seed
        HiGHS's random seed.
    start_tour
        A tour within the budget (instance indices): the first incumbent, and with
        ``warm_start`` the first MIP start.
    objective_of
        The objective value of a tour, computed exactly (default: the UTD score, the sum
        of the scores of its distinct locations). Every tour of a round is offered as an
        incumbent with this value.
    start_values
        ``(variable, value)`` pairs of variables other than ``x`` and ``y`` that complete a
        tour into a MIP start (e.g. the caching model's best cache for it); default: none.
    bound
        An upper bound on the optimum known beforehand (e.g. every reachable score).
    mip_gap, cuts_per_subtour, warm_start, root_cuts
        As for :func:`solve_highs_loop`; ``"one"`` cuts at the node of highest instance
        score.
    check_rows
        Accept an incumbent only if it satisfies every active row of the model
        (:func:`~cachetraj.solvers.rows.violated_rows`), valued by the model's objective:
        for a model whose rows and objective use only ``x`` and ``y``, every round's tour
        (and ``start_tour``) set into them; otherwise only a round's whole solution when it
        is one tour. The best solution's values are loaded into the model at the end.
        ``objective_of`` and ``start_values`` are not used. (``False``: the tours are
        checked against the budget only, valued by ``objective_of``: right for the UTD and
        the caching model as built, not for rows an analyst added.)
    verbose
        Print HiGHS's log and a line per round.

    Returns
    -------
    EngineOutcome
        ``status`` (``optimal``: proven; ``feasible``: the last round's solution is one tour
        but does not meet the bound, with ``mip_gap`` above 0; ``time_limit``;
        ``infeasible``: HiGHS found no solution of the model), ``tour`` (the best tour seen
        within the budget, or ``None``), ``objective`` (its value by ``objective_of``,
        or ``None``), ``bound`` (the least upper bound proven, at least ``objective``;
        ``None`` if none) and ``stats``: ``rounds`` (integer solves), ``cuts`` (their
        subtour cuts), ``nogoods`` (tours cut off for overrunning the budget by
        round-off), ``highs_s`` (time in those solves), and with ``root_cuts``
        ``root_rounds``, ``root_cuts``, ``root_s``.
    """
    check_utd_model(model, engine="the highs-loop engine")
    began = time.perf_counter()
    deadline = None if time_limit is None else began + time_limit
    if cuts_per_subtour not in ("one", "all"):
        raise ValueError(f"cuts_per_subtour must be 'one' or 'all', got {cuts_per_subtour!r}")
    instance = model.instance
    stats = {"rounds": 0, "cuts": 0, "nogoods": 0, "highs_s": 0.0}
    progress = Progress(METHOD)
    if check_rows:
        rows = model_rows(model)
        determined = tour_determined(model, rows)
        best = Incumbent(instance)
        best_values: list[tuple[Any, Any]] = []
        objective_of, start_values = None, None

        def accept_tour(tour: Sequence[int]) -> bool:
            """Set ``tour`` into ``x`` and ``y``; keep it if it satisfies every row."""
            if not determined or not instance.fits(tour):
                return False
            set_tour(model, tour)
            if violated_rows(rows):
                return False
            if best.accept(tour, objective_value(model)):
                best_values[:] = _values(model)
            return True

        def accept_solution(tour: Sequence[int]) -> bool:
            """Keep the loaded solution (one tour) if it satisfies every row."""
            if not instance.fits(tour) or violated_rows(rows):
                return False
            if best.accept(tour, objective_value(model)):
                best_values[:] = _values(model)
            return True

        if start_tour is not None:
            accept_tour(start_tour)
    else:
        best = Incumbent(instance, objective_of, start_tour)

    def finish(status: str) -> EngineOutcome:
        if check_rows:
            for var, value in best_values:
                var.set_value(value, skip_validation=True)
        if status == "optimal":
            final = best.value
        elif best.tour is None:
            final = None if math.isinf(bound) else bound
        else:
            final = max(bound, best.value)
        return EngineOutcome(
            status,
            tour=best.tour,
            objective=best.value if best.tour is not None else None,
            bound=final,
            stats=stats,
        )

    def met() -> bool:
        return best.tour is not None and proven(bound, best.value)

    if len(model.A) == 0 and not (check_rows and not determined):
        # nothing in reach: the empty closed tour is the only tour
        if model.start == model.end:
            empty = [model.start, model.end]
            accept_tour(empty) if check_rows else best.offer(empty)
        return finish("optimal" if best.tour is not None else "infeasible")
    if met():  # the start tour visits every location in reach
        return finish("optimal")
    if interrupt.requested():  # stopped already: no HiGHS to set up
        return finish("time_limit")

    solver = _persistent_highs(
        model, seed=seed, mip_gap=mip_gap, warm_start=warm_start, log=verbose
    )
    arcs = list(model.A)
    arc_vars = [model.x[a] for a in arcs]
    if root_cuts:
        bound = min(bound, _root_cuts(solver, model, deadline, stats, progress, best))

    while True:
        if met():  # a tour met the bound: no round is needed to prove it
            return finish("optimal")
        if interrupt.requested():
            return finish("time_limit")
        if deadline is not None:
            remaining = deadline - time.perf_counter()
            if remaining <= 0:
                return finish("time_limit")
            solver.config.time_limit = remaining
        if warm_start and best.tour is not None:
            if check_rows:  # the best solution, every variable of it
                for var, value in best_values:
                    var.set_value(value, skip_validation=True)
            else:
                _set_start(model, best.tour, start_values)
        tick = time.perf_counter()
        results = _solve(solver, model)  # HiGHS holds the GIL: no progress within a round
        stats["highs_s"] += time.perf_counter() - tick
        stats["rounds"] += 1
        condition = results.termination_condition
        if condition == TerminationCondition.infeasible:
            return finish("infeasible")
        if condition == TerminationCondition.interrupted:  # cachetraj.interrupt: time is up
            condition = TerminationCondition.maxTimeLimit
        if condition not in (TerminationCondition.optimal, TerminationCondition.maxTimeLimit):
            raise RuntimeError(f"HiGHS stopped with {condition} in round {stats['rounds']}")
        if results.best_objective_bound is not None:
            # a relaxation of the true problem: its bound holds for the true optimum
            bound = min(bound, results.best_objective_bound)
        if results.best_feasible_objective is None:
            return finish("time_limit")
        primals = solver.get_primals(vars_to_load=arc_vars)
        values = {a: primals[v] for a, v in zip(arcs, arc_vars, strict=True)}
        tour = tour_from_values(model, values)
        subtours = integer_subtours(values, model.start, model.end)
        if not check_rows:
            fits = best.offer(tour)
        elif subtours:
            fits = accept_tour(tour)
        else:
            _load_rounded(solver, model)
            fits = accept_solution(tour) or accept_tour(tour)
        if condition == TerminationCondition.maxTimeLimit:
            return finish("time_limit")
        new_rows = []
        for subset in subtours:
            targets = subset if cuts_per_subtour == "all" else [_best_node(instance, subset)]
            new_rows.extend(add_subtour_cut(model, subset, k) for k in sorted(targets))
        stats["cuts"] += len(new_rows)
        if not subtours and not fits and not instance.fits(tour):
            new_rows.append(_nogood(model, tour))
            stats["nogoods"] += 1
        progress.update(best.value if best.tour is not None else None, bound)
        message = (
            f"round {stats['rounds']}: bound {bound:g}, best tour {best.value:g}, "
            f"{len(subtours)} subtours, {stats['cuts']} cuts"
        )
        if verbose:
            print(message)
        else:
            log.debug("%s", message)
        if not new_rows:
            if met() or not solver.config.warmstart:
                return finish("optimal" if met() else "feasible")
            # HiGHS 1.16 may hand back the MIP start itself, "optimal" with the objective of
            # the better point its presolve completed the start to. HiGHS keeps a start once
            # given, so a new HiGHS, without starts, solves the model (with its cuts) again.
            solver = _persistent_highs(
                model, seed=seed, mip_gap=mip_gap, warm_start=False, log=verbose
            )
            stats["cold_rounds"] = stats.get("cold_rounds", 0) + 1
            continue
        solver.add_constraints(new_rows)


def _values(model: pyo.ConcreteModel) -> list[tuple[Any, Any]]:
    """Every unfixed variable of ``model`` with its value."""
    return [
        (var, var.value)
        for var in model.component_data_objects(pyo.Var, descend_into=True)
        if not var.fixed
    ]


def _load_rounded(solver: Highs, model: pyo.ConcreteModel) -> None:
    """Load HiGHS's solution into the model, integer variables rounded."""
    for var, value in solver.get_primals().items():
        if value is not None and (var.is_binary() or var.is_integer()):
            value = round(value)
        var.set_value(value, skip_validation=True)


def _persistent_highs(
    model: pyo.ConcreteModel, *, seed: int, mip_gap: float, warm_start: bool, log: bool
) -> Highs:
    """A persistent HiGHS holding ``model``, told of new rows explicitly."""
    solver = Highs()
    solver.config.load_solution = False
    solver.config.stream_solver = log
    solver.config.warmstart = warm_start
    solver.config.mip_gap = mip_gap
    solver.highs_options = {**HIGHS_OPTIONS, "mip_rel_gap": mip_gap, "random_seed": seed}
    # new rows are handed over explicitly, so the model is not rescanned every round
    for flag in (
        "check_for_new_or_removed_constraints",
        "check_for_new_or_removed_vars",
        "check_for_new_or_removed_params",
        "update_constraints",
        "update_vars",
        "update_params",
        "update_named_expressions",
        "check_for_new_objective",
        "update_objective",
    ):
        setattr(solver.update_config, flag, False)
    solver.set_instance(model)
    # a stop request (Ctrl-C, cachetraj.interrupt) ends HiGHS's solve as a time limit would
    highs = solver._solver_model
    for event in (highs.cbSimplexInterrupt, highs.cbIpmInterrupt, highs.cbMipInterrupt):
        event.subscribe(_stop_if_requested)
    return solver


def _solve(solver: Highs, model: pyo.ConcreteModel) -> Results:
    """``solver.solve(model)``; a solve our stop request interrupted reads ``interrupted``.

    appsi knows no HiGHS ``kInterrupt``: it would log "Received unhandled status" (on the
    command line's stderr, beside our one line) and report ``unknown``, which the loop takes
    for a failure.
    """
    appsi_log = logging.getLogger(Highs.__module__)
    appsi_log.addFilter(_not_our_interrupt)
    try:
        results = solver.solve(model)
    finally:
        appsi_log.removeFilter(_not_our_interrupt)
    if solver._solver_model.getModelStatus() == highspy.HighsModelStatus.kInterrupt:
        results.termination_condition = TerminationCondition.interrupted
    return results


def _not_our_interrupt(record: logging.LogRecord) -> bool:
    return "kInterrupt" not in record.getMessage()


def _stop_if_requested(event) -> None:
    if interrupt.requested():
        event.interrupt()


def _set_start(
    model: pyo.ConcreteModel,
    tour: Sequence[int],
    start_values: Callable[[Sequence[int]], Iterable[tuple[Any, float]]] | None,
) -> None:
    """Give the variables the values of ``tour`` (read by HiGHS as a MIP start)."""
    set_tour(model, tour)
    if start_values is not None:
        for var, value in start_values(tour):
            var.set_value(value)


def _nogood(model: pyo.ConcreteModel, tour: Sequence[int]):
    """Cut off exactly the arcs of ``tour``, a tour HiGHS accepted within its tolerances
    that overruns the budget in exact arithmetic (valid: any solution containing these
    arcs is at least as long)."""
    if not hasattr(model, "budget_nogoods"):
        model.budget_nogoods = pyo.ConstraintList()
    arcs = list(zip(tour, tour[1:], strict=False))
    return model.budget_nogoods.add(sum(model.x[a] for a in arcs) <= len(arcs) - 1)


def _root_cuts(
    solver: Highs,
    model: pyo.ConcreteModel,
    deadline: float | None,
    stats: dict,
    progress: Progress,
    best: Incumbent,
) -> float:
    """Cut the LP relaxation's fractional subtours until none is violated (or time is up).

    Returns the least LP optimum seen, an upper bound on the optimum (``inf`` if none).
    """
    bound = np.inf
    options = solver.highs_options
    solver.highs_options = {**options, "solve_relaxation": True}
    arcs = list(model.A)
    tails = np.array([i for i, _ in arcs], dtype=int)
    heads = np.array([j for _, j in arcs], dtype=int)
    optional = [i for i in model.N if not model.y[i].fixed]
    visits = np.array([pyo.value(model.y[i]) if model.y[i].fixed else 0.0 for i in model.N])
    variables = [model.x[a] for a in arcs] + [model.y[i] for i in optional]
    stats["root_rounds"] = stats["root_cuts"] = 0
    tick = time.perf_counter()
    while (deadline is None or time.perf_counter() < deadline) and not interrupt.requested():
        if deadline is not None:
            solver.config.time_limit = deadline - time.perf_counter()
        results = _solve(solver, model)
        if results.termination_condition != TerminationCondition.optimal:
            break
        bound = min(bound, results.best_feasible_objective)
        progress.update(best.value if best.tour is not None else None, bound)
        primals = solver.get_primals(vars_to_load=variables)
        visits[optional] = [primals[model.y[i]] for i in optional]
        found = fractional_subtours(
            tails,
            heads,
            np.array([primals[model.x[a]] for a in arcs]),
            visits,
            model.start,
            model.end,
        )
        stats["root_rounds"] += 1
        if not found:
            break
        solver.add_constraints([add_subtour_cut(model, subset, k) for subset, k in found])
        stats["root_cuts"] += len(found)
    stats["root_s"] = time.perf_counter() - tick
    solver.highs_options = {**options, "solve_relaxation": False}  # HiGHS keeps options set
    return bound


def _best_node(instance: Instance, subset: set[int]) -> int:
    return max(sorted(subset), key=lambda k: instance.scores[k])
