"""The paper's exact method: solve without subtour constraints, cut the subtours off, repeat.

Each round solves the UTD model (:func:`~cachetraj.models.utd.build_utd_model`) with the
cuts found so far on HiGHS, through Pyomo's persistent appsi interface so that only the new
rows are sent; the subtours of the integer solution
(:func:`~cachetraj.solve.separation.integer_subtours`) get subtour cuts, until the solution
is one tour. HiGHS offers no lazy-constraint callback, so every round restarts its
branch-and-bound (see ``shared/PEERS.md``). Two additions keep that affordable, both exact:
the best tour seen is passed on as a MIP start, and by default the LP relaxation's
fractional subtours are cut once, before the first round.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Literal

import numpy as np
import pyomo.environ as pyo
from pyomo.contrib.appsi.base import TerminationCondition
from pyomo.contrib.appsi.solvers import Highs

from cachetraj.heuristics.greedy import greedy_tour
from cachetraj.instance import BUDGET_TOL, Instance
from cachetraj.models.utd import add_subtour_cut, build_utd_model, reachable, tour_from_values
from cachetraj.result import Result
from cachetraj.solve.fractional import fractional_subtours
from cachetraj.solve.separation import integer_subtours

METHOD = "exact/highs-loop"

#: HiGHS settings of every round. A zero gap makes "optimal" mean proven; the tight
#: feasibility tolerance keeps the budget row exact enough for :data:`BUDGET_TOL`.
HIGHS_OPTIONS = {
    "mip_rel_gap": 0.0,
    "mip_abs_gap": 1e-9,
    "mip_feasibility_tolerance": 1e-9,
    "primal_feasibility_tolerance": 1e-9,
}

_PROVEN = 1e-6  # relative score-to-bound distance accepted as a proof of optimality


class _Incumbent:
    """The best feasible tour seen, with its exactly recomputed score."""

    def __init__(self, instance: Instance, tour: Sequence[int]):
        self.instance = instance
        self.tour = list(tour)
        self.score = self.score_of(tour)

    def score_of(self, tour: Sequence[int]) -> float:
        return float(self.instance.scores[sorted(set(tour))].sum())

    def offer(self, tour: Sequence[int]) -> bool:
        """Keep ``tour`` if it fits the budget and beats the incumbent; say if it fits."""
        times = self.instance.times
        if float(times[tour[:-1], tour[1:]].sum()) > self.instance.budget + BUDGET_TOL:
            return False
        score = self.score_of(tour)
        if score > self.score:
            self.tour, self.score = list(tour), score
        return True


def _set_start(model: pyo.ConcreteModel, tour: Sequence[int]) -> None:
    """Give the variables the values of ``tour`` (read by HiGHS as a MIP start)."""
    used = set(zip(tour, tour[1:], strict=False))
    for arc in model.A:
        model.x[arc].set_value(1.0 if arc in used else 0.0)
    visited = set(tour)
    for i in model.N:
        if not model.y[i].fixed:
            model.y[i].set_value(1.0 if i in visited else 0.0)


def _nogood(model: pyo.ConcreteModel, tour: Sequence[int]):
    """Cut off exactly the arcs of ``tour``, a tour HiGHS accepted within its tolerances
    that overruns the budget in exact arithmetic (valid: any solution containing these
    arcs is at least as long)."""
    if not hasattr(model, "budget_nogoods"):
        model.budget_nogoods = pyo.ConstraintList()
    arcs = list(zip(tour, tour[1:], strict=False))
    return model.budget_nogoods.add(sum(model.x[a] for a in arcs) <= len(arcs) - 1)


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
    **_,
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
        (min-cut separation, :func:`~cachetraj.solve.fractional.fractional_subtours`) until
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
        shortest start-to-end trip exceeds the budget. ``stats``: ``rounds`` (integer solves),
        ``cuts`` (their subtour cuts), ``nogoods`` (tours cut off for overrunning the
        budget by round-off), ``highs_s`` (time in those solves), ``build_s`` (greedy and
        model), and with ``root_cuts`` ``root_rounds``, ``root_cuts``, ``root_s``.
    """
    began = time.perf_counter()
    deadline = None if time_limit is None else began + time_limit
    s, e = instance.start, instance.end
    if cuts_per_subtour not in ("one", "all"):
        raise ValueError(f"cuts_per_subtour must be 'one' or 'all', got {cuts_per_subtour!r}")
    first = greedy_tour(instance)  # None only if no tour fits at all
    if first is None:
        return Result.infeasible(METHOD, runtime_s=time.perf_counter() - began)

    incumbent = _Incumbent(instance, first)
    model = build_utd_model(instance)
    build_s = time.perf_counter() - began
    bound = float(instance.scores[reachable(instance)].sum())
    stats = {"rounds": 0, "cuts": 0, "nogoods": 0, "highs_s": 0.0, "build_s": build_s}

    def finish(status: str) -> Result:
        return Result.from_indices(
            instance,
            incumbent.tour,
            method=METHOD,
            status=status,
            score=incumbent.score,
            bound=incumbent.score if status == "optimal" else max(bound, incumbent.score),
            runtime_s=time.perf_counter() - began,
            stats=stats,
        )

    def proven() -> bool:
        return bound - incumbent.score <= _PROVEN * max(1.0, abs(incumbent.score))

    # nothing in reach (no arcs), or the greedy's tour visits every location in reach
    if len(model.A) == 0 or proven():
        return finish("optimal")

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
    arcs = list(model.A)
    arc_vars = [model.x[a] for a in arcs]
    if root_cuts:
        bound = min(bound, _root_cuts(solver, model, deadline, stats))

    while True:
        if proven():  # a tour met the bound: no round is needed to prove it
            return finish("optimal")
        if deadline is not None:
            remaining = deadline - time.perf_counter()
            if remaining <= 0:
                return finish("time_limit")
            solver.config.time_limit = remaining
        if warm_start:
            _set_start(model, incumbent.tour)
        tick = time.perf_counter()
        results = solver.solve(model)
        stats["highs_s"] += time.perf_counter() - tick
        stats["rounds"] += 1
        condition = results.termination_condition
        if condition == TerminationCondition.infeasible:
            return Result.infeasible(METHOD, runtime_s=time.perf_counter() - began, stats=stats)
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
        fits = incumbent.offer(tour)
        subtours = integer_subtours(values, s, e)
        if condition == TerminationCondition.maxTimeLimit:
            return finish("time_limit")
        new_rows = []
        for subset in subtours:
            targets = subset if cuts_per_subtour == "all" else [_best_node(instance, subset)]
            new_rows.extend(add_subtour_cut(model, subset, k) for k in sorted(targets))
        stats["cuts"] += len(new_rows)
        if not subtours and not fits:
            new_rows.append(_nogood(model, tour))
            stats["nogoods"] += 1
        if log:
            print(
                f"round {stats['rounds']}: bound {bound:g}, best tour {incumbent.score:g}, "
                f"{len(subtours)} subtours, {stats['cuts']} cuts"
            )
        if not new_rows:
            return finish("optimal" if proven() else "feasible")
        solver.add_constraints(new_rows)


def _root_cuts(
    solver: Highs, model: pyo.ConcreteModel, deadline: float | None, stats: dict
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
    while deadline is None or time.perf_counter() < deadline:
        if deadline is not None:
            solver.config.time_limit = deadline - time.perf_counter()
        results = solver.solve(model)
        if results.termination_condition != TerminationCondition.optimal:
            break
        bound = min(bound, results.best_feasible_objective)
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
