"""Branch-and-cut on SCIP: subtour cuts separated at fractional points throughout the tree.

The Pyomo model (UTD, or the caching model that extends it) is translated generically
(:mod:`cachetraj.solvers.translate`); a SCIP constraint handler then owns subtour elimination on
the model's ``x`` / ``y`` variables, with the cut of :mod:`cachetraj.models.utd`,
``sum_{i in S, j not in S} x[i, j] >= y[k]``, or its equivalent (given the flow rows)
``sum_{i, j in S} x[i, j] <= sum_{i in S - k} y[i]`` where that has fewer terms:

* at integer points (check and enforcement): the subtours of :func:`integer_subtours`;
* at fractional LP points (separation): connected components in every node, and min cuts
  of :func:`~cachetraj.solvers.fractional.fractional_subtours` at the root.

Optional engine-side strengthening adds valid inequalities only, never a different
formulation: the 2-cycle cuts ``x[i, j] + x[j, i] <= y[i]`` (the subtour cuts of the
two-element sets; off by default, they slowed the paper's instances down). A heuristic tour
seeds SCIP as its first incumbent, and visit variables are branched first. SCIP's Gomory and
aggregation separators are switched off, and SCIP restarts once after the root, where
reduced-cost fixing with the start tour's value has removed most arcs (see
:func:`_set_parameters`). With ``root_fixing`` (the default) that elimination comes before
SCIP, on a HiGHS root LP priced over every arc (:mod:`cachetraj.solvers.root_fixing`):
SCIP's model then has only the arcs left, and the LP's cuts as rows. With ``tour_search`` (the
default) the local search on the locations of each node's LP (:mod:`.lp_search`) is SCIP's
primal heuristic, within a tenth of its time.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any, Protocol

import numpy as np
import pyomo.environ as pyo
from pyscipopt import (
    SCIP_EVENTTYPE,
    SCIP_HEURTIMING,
    SCIP_PARAMSETTING,
    SCIP_RESULT,
    Conshdlr,
    Eventhdlr,
    Heur,
    Sepa,
)

from cachetraj import interrupt
from cachetraj.heuristics.construct import heuristic_start, optional_reachable, visit_all_tour
from cachetraj.heuristics.ils import heuristic, warm_up, work_budget
from cachetraj.instance import BUDGET_TOL, Instance
from cachetraj.models.utd import (
    build_utd_model,
    check_model_size,
    check_utd_model,
    model_arcs,
    require_departure,
    round_trip_fits,
    tour_from_values,
)
from cachetraj.paths import reachable
from cachetraj.progress import Progress
from cachetraj.result import Result
from cachetraj.solvers.conflicts import ConflictCliques, conflict_matrix
from cachetraj.solvers.fractional import fractional_subtours
from cachetraj.solvers.lp_search import THRESHOLD, lp_guided_tour
from cachetraj.solvers.outcome import EngineOutcome
from cachetraj.solvers.root_fixing import root_fixing as fix_by_reduced_costs
from cachetraj.solvers.separation import integer_subtours
from cachetraj.solvers.translate import Translation, add_linear, translate

METHOD = "exact/scip"
#: Seconds of the time limit kept from SCIP for it to stop after its limit, for the solution
#: to be read and SCIP freed: this much, and this much per SCIP variable (measured on
#: pr264-gen2-50, 69 432 variables, at load 4 on 2 cores: SCIP stopped up to 0.25 s late,
#: reading took 0.5 s, freeing 0.7 s).
FINISH_RESERVE = 0.1
FINISH_PER_VARIABLE = 2.5e-5
#: SCIP is not started with less time left than this per SCIP variable (its transform and
#: presolve, not stopped by its time limit: 2.8 s for 69 432 variables at load 4).
SCIP_STARTUP_PER_VARIABLE = 4e-5
#: The model is not built with less time left than this per arc, for building it and its
#: translation (9 and 20 microseconds per arc on kroA200-gen3's 39 800, quiet machine) and
#: SCIP's start-up: 1 000 locations (a million arcs) would take more than a minute.
MODEL_PER_ARC = 3e-5 + SCIP_STARTUP_PER_VARIABLE
#: The LP-guided tour search (:mod:`cachetraj.solvers.lp_search`) gets at most this share of
#: SCIP's time so far, in calls of 1/200 of the time limit each (of 60 s without one), within
#: these bounds.
TOUR_SEARCH_SHARE = 0.1
TOUR_SEARCH_SECONDS = (0.1, 1.0)

#: ``(LP visit values, incumbent tour) -> better tour or None`` (instance indices).
TourSearch = Callable[[np.ndarray, list[int]], "list[int] | None"]


class SubtourHandler(Conshdlr):
    """SCIP constraint handler: no tour may contain a cycle that avoids start and end.

    Parameters
    ----------
    model
        The Pyomo model (``x``, ``y``, ``N``, ``A``, ``arcs_out``, ``start``, ``end``).
    translation
        Its SCIP translation (variable map).
    fractional
        Separate violated cuts at fractional LP points too (not only at integer ones).
    tolerance
        Smallest violation of a fractional cut worth adding.
    flow_depth
        Deepest tree level at which fractional points get the max-flow search; deeper ones
        only the connected-component test (``None``: max-flow at every depth).
    separation_depth
        Deepest tree level at which fractional points are separated at all; deeper ones
        are cut only at integer points (``None``: every depth).
    """

    def __init__(
        self,
        model: pyo.ConcreteModel,
        translation: Translation,
        *,
        fractional: bool = True,
        tolerance: float = 0.05,
        flow_depth: int | None = 0,
        separation_depth: int | None = None,
    ):
        self.block, self.start, self.end = model, model.start, model.end
        self.scip = translation.scip
        self.fractional = fractional
        self.tolerance = tolerance
        self.flow_depth = flow_depth
        self.separation_depth = separation_depth
        arcs = list(model.A)
        self.arc_index = {arc: a for a, arc in enumerate(arcs)}
        self.tails = np.array([i for i, _ in arcs], dtype=np.int64)
        self.heads = np.array([j for _, j in arcs], dtype=np.int64)
        # Fixed x / y are constants (of the cuts too); only the free ones are read from SCIP.
        self.arc_base, self.arc_free, self.arc_vars = _split(
            [model.x[arc] for arc in arcs], translation
        )
        self.visit_base, self.visit_free, self.visit_vars = _split(
            [model.y[k] for k in model.N], translation
        )
        self.free_slot = np.full(len(arcs), -1)
        self.free_slot[self.arc_free] = np.arange(len(self.arc_free))
        self.visit_free_slot = np.full(len(self.visit_base), -1)
        self.visit_free_slot[self.visit_free] = np.arange(len(self.visit_free))
        self.out_arcs = {i: list(model.arcs_out[i]) for i in model.arcs_out}
        self.stats = {"cuts_integer": 0, "cuts_fractional": 0, "separation_calls": 0}
        self._transformed: tuple[list, list] | None = None
        self._fixings: tuple | None = None

    # -- values and cuts -----------------------------------------------------------------
    def _transformed_vars(self) -> tuple[list, list]:
        if self._transformed is None:
            get = self.model.getTransformedVar
            self._transformed = (
                [get(var) for var in self.arc_vars],
                [get(var) for var in self.visit_vars],
            )
        return self._transformed

    def _run_fixings(self) -> tuple[np.ndarray, np.ndarray]:
        """Values of the free variables SCIP's presolve fixed in this run (NaN: not fixed).

        A restart re-presolves, so the fixings are read again once per run; within a run a
        fixed variable stays fixed and its value is a constant of every LP point and cut.
        """
        run = self.model.getNRuns()
        if self._fixings is None or self._fixings[0] != run:
            fixed = [
                np.array([v.getLbGlobal() if v.getStatus() == "FIXED" else np.nan for v in vs])
                for vs in self._transformed_vars()
            ]
            live = [np.flatnonzero(np.isnan(values)) for values in fixed]
            self._fixings = (run, fixed, live)
        return self._fixings[1]

    def _values(self, solution=None, *, lp: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Arc and visit values of a solution (``None``: the current LP or pseudo one)."""
        x, y = self.arc_base.copy(), self.visit_base.copy()
        arc_vars, visit_vars = self._transformed_vars()
        if lp:  # the fast path, read straight from the LP columns, once per unfixed one
            arc_fixed, visit_fixed = self._run_fixings()
            arc_live, visit_live = self._fixings[2]
            arc_values, visit_values = arc_fixed.copy(), visit_fixed.copy()
            arc_values[arc_live] = [arc_vars[slot].getLPSol() for slot in arc_live]
            visit_values[visit_live] = [visit_vars[slot].getLPSol() for slot in visit_live]
            x[self.arc_free], y[self.visit_free] = arc_values, visit_values
        else:
            get = self.model.getSolVal
            x[self.arc_free] = [get(solution, var) for var in arc_vars]
            y[self.visit_free] = [get(solution, var) for var in visit_vars]
        return x, y

    def tour(self, solution) -> list[int]:
        """The tour (instance indices) of a SCIP solution."""
        x, _ = self._values(solution)
        return tour_from_values(self.block, dict(zip(self.arc_index, x.tolist(), strict=True)))

    def _subtours(self, x: np.ndarray) -> list[set[int]]:
        used = x > 0.5
        arcs = zip(self.tails[used].tolist(), self.heads[used].tolist(), strict=True)
        return integer_subtours(dict.fromkeys(arcs, 1.0), self.start, self.end)

    def _add_cut(self, members: set[int], k: int, *, force: bool) -> None:
        """Add the subtour cut of ``(S, k)`` as a global cut (in the LP and the cut pool).

        Of its two equivalent forms (equal once the flow rows ``x(delta+(i)) = y[i]`` of
        ``S`` are summed) the one with fewer terms is added: ``x(delta+(S)) >= y[k]`` has
        ``|S| (n - |S|)`` arcs at most, ``x(A(S)) <= y(S) - y[k]`` has ``|S|^2``.
        """
        arcs, visits, within = self._cut_form(members, k)
        side, terms = self._row_terms(arcs, visits)
        lhs, rhs = (None, side) if within else (side, None)
        row = self.model.createEmptyRowUnspec(
            name="subtour", lhs=lhs, rhs=rhs, local=False, removable=True
        )
        self.model.cacheRowExtensions(row)
        for var, coef in terms:
            self.model.addVarToRow(row, var, coef)
        self.model.flushRowExtensions(row)
        self.model.addCut(row, forcecut=force)
        self.model.addPoolCut(row)
        self.model.releaseRow(row)

    def _cut_form(self, members: set[int], k: int) -> tuple[np.ndarray, list[int], bool]:
        """Arcs and visits of the shorter form of the cut of ``(S, k)`` (see :meth:`_add_cut`)
        and whether it is ``x(A(S)) - y(S - k) <= 0`` (else ``x(delta+(S)) - y[k] >= 0``)."""
        inside = np.zeros(len(self.visit_base), dtype=bool)
        inside[list(members)] = True
        within = inside[self.tails] & inside[self.heads]
        leaving = inside[self.tails] & ~inside[self.heads]
        others = sorted(members - {k})
        if within.sum() + len(others) < leaving.sum() + 1:
            return np.flatnonzero(within), others, True
        return np.flatnonzero(leaving), [k], False

    def add_rows(
        self, cuts: Iterable[tuple[set[int], int]], *, deadline: float | None = None
    ) -> int:
        """Add subtour cuts ``(S, k)`` to the SCIP model before the solve, as removable rows
        (e.g. those of an earlier LP); their number. At ``deadline`` (``time.perf_counter()``)
        the rest are left out (they only strengthen the model)."""
        scip, added = self.scip, 0
        for members, k in cuts:
            if deadline is not None and time.perf_counter() >= deadline:
                break
            arcs, visits, within = self._cut_form(members, k)
            constant, terms = 0.0, []
            for group, base, slots, scip_vars, coef in (
                (arcs, self.arc_base, self.free_slot, self.arc_vars, 1.0),
                (visits, self.visit_base, self.visit_free_slot, self.visit_vars, -1.0),
            ):
                for position in np.asarray(group, dtype=np.int64).tolist():
                    if slots[position] < 0:
                        constant += coef * base[position]
                    else:
                        terms.append((scip_vars[slots[position]], coef))
            if not terms:
                continue
            sides = (None, -constant) if within else (-constant, None)
            add_linear(scip, terms, *sides, name="subtour", removable=True)
            added += 1
        return added

    def _row_terms(self, arcs: np.ndarray, visits: list[int]) -> tuple[float, list]:
        """Terms of ``x(arcs) - y(visits)`` and minus its constant (fixed variables)."""
        arc_vars, visit_vars = self._transformed_vars()
        arc_fixed, visit_fixed = self._run_fixings()
        constant, terms = 0.0, []
        for group, base, fixed, scip_vars, coef in (
            (arcs, self.arc_base, arc_fixed, arc_vars, 1.0),
            (np.array(visits, dtype=np.int64), self.visit_base, visit_fixed, visit_vars, -1.0),
        ):
            slots = self.free_slot[group] if coef > 0 else self.visit_free_slot[group]
            # slot -1 (fixed in the model) picks the appended NaN, then the model's value
            values = np.where(slots < 0, base[group], np.append(fixed, np.nan)[slots])
            live = (slots >= 0) & np.isnan(values)
            constant += coef * values[~live].sum()
            terms += [(scip_vars[slot], coef) for slot in slots[live].tolist()]
        return -constant, terms

    # -- SCIP callbacks ------------------------------------------------------------------
    def conscheck(
        self, constraints, solution, checkintegrality, checklprows, printreason, completely
    ):
        x, _ = self._values(solution)
        if self._subtours(x):
            return {"result": SCIP_RESULT.INFEASIBLE}
        return {"result": SCIP_RESULT.FEASIBLE}

    def consenfolp(self, constraints, nusefulconss, solinfeasible):
        x, _ = self._values(lp=True)
        subtours = self._subtours(x)
        for members in subtours:
            self._add_cut(members, next(iter(members)), force=True)
        self.stats["cuts_integer"] += len(subtours)
        return {"result": SCIP_RESULT.SEPARATED if subtours else SCIP_RESULT.FEASIBLE}

    def consenfops(self, constraints, nusefulconss, solinfeasible, objinfeasible):
        x, _ = self._values()
        if self._subtours(x):
            return {"result": SCIP_RESULT.INFEASIBLE}
        return {"result": SCIP_RESULT.FEASIBLE}

    def conssepalp(self, constraints, nusefulconss):
        depth = self.model.getDepth()
        too_deep = self.separation_depth is not None and depth > self.separation_depth
        if not self.fractional or too_deep:
            return {"result": SCIP_RESULT.DIDNOTRUN}
        self.stats["separation_calls"] += 1
        x, y = self._values(lp=True)
        deep = self.flow_depth is not None and depth > self.flow_depth
        found = fractional_subtours(
            self.tails,
            self.heads,
            x,
            y,
            self.start,
            self.end,
            tolerance=self.tolerance,
            max_flow=not deep,
        )
        for members, k in found:
            self._add_cut(members, k, force=False)
        self.stats["cuts_fractional"] += len(found)
        return {"result": SCIP_RESULT.SEPARATED if found else SCIP_RESULT.DIDNOTFIND}

    def conslock(self, constraint, locktype, nlockspos, nlocksneg):
        # The cuts bound x and y from both sides (x(delta+(S)) >= y[k], x(A(S)) <= y(S - k)):
        # moving any of them either way can violate one.
        locks = nlockspos + nlocksneg
        for var in (var for group in self._transformed_vars() for var in group):
            self.model.addVarLocksType(var, locktype, locks, locks)


class RowSeparator(Protocol):
    """Valid inequalities of a model, separated at LP points (strengthening only: the model
    must be exact without them).

    ``variables`` are the Pyomo variables the rows use (fixed ones allowed);
    ``separate(values)`` takes their values at an LP point and returns violated rows
    ``(positions, coefficients, rhs)`` meaning ``sum coefficients * variables[positions] <=
    rhs``.
    """

    variables: list

    def separate(
        self, values: np.ndarray
    ) -> Iterable[tuple[Sequence[int], Sequence[float], float]]:
        """Violated rows at ``values``."""
        ...


class _SeparatorPlugin(Sepa):
    """A :class:`RowSeparator` as a SCIP separator: rows enter as global, removable cuts."""

    def __init__(self, separator: RowSeparator, translation: Translation):
        self.separator = separator
        self.scip_vars = [translation.scip_var(var) for var in separator.variables]
        self.fixed = np.array(
            [
                pyo.value(var) if s is None else np.nan
                for var, s in zip(separator.variables, self.scip_vars, strict=True)
            ]
        )
        self.free = np.flatnonzero(np.isnan(self.fixed))
        self.stats = {"rows": 0, "calls": 0}
        self._transformed: list = []
        self._run = -1

    def sepaexeclp(self):
        if self._run != self.model.getNRuns():  # a restart makes new transformed variables
            get = self.model.getTransformedVar
            self._transformed = [None if s is None else get(s) for s in self.scip_vars]
            self._run = self.model.getNRuns()
        values = self.fixed.copy()
        values[self.free] = [self._transformed[k].getLPSol() for k in self.free.tolist()]
        self.stats["calls"] += 1
        found = 0
        for positions, coefficients, rhs in self.separator.separate(values):
            constant, terms = 0.0, []
            for k, coef in zip(positions, coefficients, strict=True):
                var = self._transformed[k]
                if var is None:
                    constant += coef * self.fixed[k]
                else:
                    terms.append((var, coef))
            row = self.model.createEmptyRowSepa(
                self, "model_cut", lhs=None, rhs=rhs - constant, local=False, removable=True
            )
            self.model.cacheRowExtensions(row)
            for var, coef in terms:
                self.model.addVarToRow(row, var, coef)
            self.model.flushRowExtensions(row)
            self.model.addCut(row)
            self.model.releaseRow(row)
            found += 1
        self.stats["rows"] += found
        return {"result": SCIP_RESULT.SEPARATED if found else SCIP_RESULT.DIDNOTFIND}


class _TourSearchPlugin(Heur):
    """A :data:`TourSearch` as a SCIP primal heuristic after each node's LP: from SCIP's
    incumbent, with the LP's visits of the first UTD block, within
    :data:`TOUR_SEARCH_SHARE` of SCIP's time; a better tour enters as SCIP's solution."""

    def __init__(self, search: TourSearch, handler: SubtourHandler, translation: Translation):
        self.search, self.handler, self.translation = search, handler, translation
        self.tried: set[tuple[bytes, tuple[int, ...]]] = set()
        self.longest = 0.0
        self.misses = 0  # calls since the last one that found a better tour
        self.stats: dict[str, Any] = {
            "tour_search_calls": 0,
            "tour_search_found": 0,
            "tour_search_found_s": [],  # SCIP's clock at each better tour
            "tour_search_s": 0.0,
        }

    def heurexec(self, heurtiming, nodeinfeasible):
        scip = self.model
        now = scip.getSolvingTime()
        # each call that finds nothing halves, thirds, ... the share until one does: where
        # the start tour is optimal the search then costs little of a proof
        share = TOUR_SEARCH_SHARE / (1 + self.misses)
        # the next call within the share too: a solve shorter than ten calls makes none
        call = self.longest or TOUR_SEARCH_SECONDS[0]
        over_share = self.stats["tour_search_s"] + call > share * now
        # a call must end within SCIP's time limit: the longest so far (at first the most)
        too_late = now + (self.longest or TOUR_SEARCH_SECONDS[1]) > scip.getParam("limits/time")
        if nodeinfeasible or not scip.getNSols() or over_share or too_late:
            return {"result": SCIP_RESULT.DIDNOTRUN}
        incumbent = self.handler.tour(scip.getBestSol())
        _, visits = self.handler._values(lp=True)
        key = (np.packbits(visits >= THRESHOLD).tobytes(), tuple(incumbent))
        if key in self.tried:  # the same search from the same tour
            return {"result": SCIP_RESULT.DIDNOTRUN}
        self.tried.add(key)
        began = time.perf_counter()
        tour = self.search(visits, incumbent)
        took = time.perf_counter() - began
        self.longest = max(self.longest, took)
        self.stats["tour_search_s"] += took
        self.stats["tour_search_calls"] += 1
        if tour is None or not self._store(tour):
            self.misses += 1
            return {"result": SCIP_RESULT.DIDNOTFIND}
        self.misses = 0
        self.stats["tour_search_found"] += 1
        self.stats["tour_search_found_s"].append(round(now, 2))
        return {"result": SCIP_RESULT.FOUNDSOL}

    def _store(self, tour: list[int]) -> bool:
        """Give SCIP ``tour`` as a solution; whether it was feasible and kept."""
        values = tour_start(self.handler.block, tour)
        if values is None:  # through an arc the model dropped: no better tour
            return False
        solution = self.model.createOrigSol(self)
        for var, value in _scip_values(self.translation, values):
            self.model.setSolVal(solution, var, value)
        return self.model.trySol(solution, printreason=False)


class _ProgressEvents(Eventhdlr):
    """Progress lines (:class:`~cachetraj.progress.Progress`) from SCIP's events: after each
    LP, node and new incumbent (rate-limited, so the events cost a clock read)."""

    EVENTS = SCIP_EVENTTYPE.BESTSOLFOUND | SCIP_EVENTTYPE.NODESOLVED | SCIP_EVENTTYPE.LPSOLVED

    def __init__(self, progress: Progress, constant: float):
        self.progress = progress
        self.constant = constant

    def eventinit(self):
        self.model.catchEvent(self.EVENTS, self)

    def eventexit(self):
        self.model.dropEvent(self.EVENTS, self)

    def eventexec(self, event):
        scip = self.model
        incumbent = scip.getPrimalbound() + self.constant if scip.getNSols() else None
        bound = scip.getDualbound()
        bound = None if abs(bound) >= 1e19 else bound + self.constant
        self.progress.update(incumbent, bound)
        return {}


def _split(variables: list, translation: Translation) -> tuple[np.ndarray, list[int], list]:
    """Values of the fixed variables (0 at the free ones), positions and SCIP variables of the
    free ones."""
    base = np.zeros(len(variables))
    free, scip_vars = [], []
    for position, var in enumerate(variables):
        scip_var = translation.scip_var(var)
        if scip_var is None:
            base[position] = float(pyo.value(var))
        else:
            free.append(position)
            scip_vars.append(scip_var)
    return base, free, scip_vars


def add_two_cycle_cuts(model: pyo.ConcreteModel, translation: Translation) -> int:
    """Add ``x[i, j] + x[j, i] <= y[i]`` for optional ``i, j`` to the SCIP model.

    These are the subtour cuts of the sets ``{i, j}``, valid for every model that keeps the
    UTD flow structure. (The logical cuts ``x[i, j] <= y[i]`` are not added: the flow
    equations ``sum_j x[i, j] = y[i]`` already imply them.) Returns the number of rows.
    """
    scip = translation.scip
    ends = {model.start, model.end}
    added = 0
    for i, j in model.A:
        if i in ends or j in ends or (j, i) not in model.A:
            continue
        pair = [translation.scip_var(model.x[i, j]), translation.scip_var(model.x[j, i])]
        visit = translation.scip_var(model.y[i])
        if visit is None or any(var is None for var in pair):
            continue
        scip.addCons(pair[0] + pair[1] <= visit, name=f"two_cycle[{i},{j}]")
        added += 1
    return added


def solve_model(
    model: pyo.ConcreteModel,
    *,
    time_limit: float | None = None,
    seed: int = 0,
    start_tour: Sequence[int] | None = None,
    fractional: bool = True,
    strengthen: bool = False,
    tolerance: float = 0.05,
    flow_depth: int | None = 0,
    separation_depth: int | None = None,
    restart: bool = True,
    reliability: float | None = None,
    visits_first: bool = True,
    separators: Sequence[RowSeparator] = (),
    start_values: Iterable[tuple[Any, float]] = (),
    cuts: Iterable[tuple[set[int], int]] = (),
    tour_search: TourSearch | None = None,
    verbose: bool = False,
    progress: str | None = METHOD,
) -> EngineOutcome:
    """Solve a UTD-structured Pyomo model by branch-and-cut and load the solution into it.

    Parameters
    ----------
    model
        A UTD-structured model (:data:`~cachetraj.models.utd.UTD_COMPONENTS`, checked on
        entry); it may add variables, constraints and its own objective.
    time_limit
        Seconds for the translation and SCIP (``None``: no limit).
    seed
        SCIP's random seed shift.
    start_tour
        A feasible tour (instance indices) given to SCIP as a (partial) start solution;
        SCIP completes any variables other than ``x`` and ``y``.
    fractional
        Separate subtour cuts at fractional points (``False``: only at integer points).
    strengthen
        Add the 2-cycle cuts :func:`add_two_cycle_cuts`.
    tolerance
        Smallest violation of a fractional cut worth adding.
    flow_depth
        Deepest tree level with the max-flow search for fractional cuts; below it only
        connected components are cut (``None``: every level). Measured on the paper's
        80-node instances and kroA150-gen3: max-flow at the root only halved the total time
        against every level, with about as many nodes.
    separation_depth
        Deepest tree level with fractional separation at all; below it subtours are cut at
        integer points only (``None``: every level).
    restart
        Let SCIP restart once after the root (see :func:`_set_parameters`).
    reliability
        Strong branchings on a variable before its pseudo-costs are trusted (SCIP's
        ``branching/relpscost/maxreliable``; ``None``: SCIP's default, 5).
    visits_first
        Branch on visit variables ``y`` before arc variables.
    separators
        Valid inequalities of the model's own, separated at every LP point
        (:class:`RowSeparator`).
    start_values
        ``(variable, value)`` pairs of variables other than ``x`` and ``y`` that complete
        ``start_tour`` (e.g. the caching model's cache for it).
    cuts
        Subtour cuts ``(S, k)`` known beforehand (e.g. of a root LP), added as rows.
    tour_search
        Better tours from a node's LP visits and the incumbent, run as SCIP's primal
        heuristic after the LP of nodes (within :data:`TOUR_SEARCH_SHARE` of its time;
        ``None``: none). Only for models whose solutions are their tours (plain UTD).
    verbose
        Show SCIP's log.
    progress
        Name on the progress lines (incumbent, bound, gap, elapsed every few seconds on
        the ``cachetraj.progress`` logger; :mod:`cachetraj.progress`); ``None``: none.

    Returns
    -------
    EngineOutcome
        ``status`` (``optimal``, ``time_limit``, ``infeasible``), ``objective`` (of the
        loaded solution, Pyomo's sense), ``bound`` (SCIP's dual bound), ``tour`` (indices,
        or ``None``) and ``stats``.
    """
    began = time.perf_counter()
    check_utd_model(model, engine="the scip engine")
    start = None
    if start_tour is not None:
        start = tour_start(model, start_tour)
        start = None if start is None else [*start, *start_values]
    if time_limit is not None:  # less the check and the start values
        time_limit = max(0.0, time_limit - (time.perf_counter() - began))
    outcome = solve_scip_model(
        model,
        time_limit=time_limit,
        seed=seed,
        start=start,
        fractional=fractional,
        strengthen=strengthen,
        tolerance=tolerance,
        flow_depth=flow_depth,
        separation_depth=separation_depth,
        restart=restart,
        reliability=reliability,
        visits_first=visits_first,
        cuts=list(cuts),
        separators=separators,
        tour_search=tour_search,
        verbose=verbose,
        progress=progress,
    )
    if outcome.objective is None:
        return outcome
    arc_values = {arc: pyo.value(model.x[arc]) for arc in model.A}
    optimal = outcome.status == "optimal"
    return dataclasses.replace(
        outcome,
        tour=tour_from_values(model, arc_values),
        bound=outcome.objective if optimal else outcome.bound,
    )


def solve_scip_model(
    model: pyo.ConcreteModel,
    *,
    blocks: Sequence[pyo.Block] | None = None,
    time_limit: float | None = None,
    seed: int = 0,
    start: Iterable[tuple[Any, float]] | None = None,
    fractional: bool = True,
    strengthen: bool = False,
    tolerance: float = 0.05,
    flow_depth: int | None = 0,
    separation_depth: int | None = None,
    restart: bool = True,
    reliability: float | None = None,
    visits_first: bool = True,
    branch_first: Iterable[Any] = (),
    cuts: Sequence[tuple[set[int], int]] = (),
    separators: Sequence[RowSeparator] = (),
    tour_search: TourSearch | None = None,
    heuristics: bool = True,
    verbose: bool = False,
    progress: str | None = None,
) -> EngineOutcome:
    """Translate a model to SCIP, own subtour elimination on each of its UTD-structured
    ``blocks`` and solve it with this engine's parameters; the one SCIP solve of
    :func:`solve_model` (one tour) and of the fleet engine (one block per UAV).

    Parameters
    ----------
    model
        The Pyomo model: its variables, constraints and objective are SCIP's.
    blocks
        Its UTD-structured parts (``x``, ``y``, ``A``, ``start``, ``end``, ...), each with a
        subtour handler of its own (default: ``model`` itself, one tour).
    time_limit
        Seconds for the translation and SCIP (``None``: no limit).
    seed
        SCIP's random seed shift.
    start
        A start solution as ``(Pyomo variable, value)`` pairs (:func:`tour_start` for a
        tour); SCIP completes a partial one.
    fractional, strengthen, tolerance, flow_depth, separation_depth, restart, reliability, \
visits_first, separators, tour_search
        As for :func:`solve_model` (the 2-cycle cuts and the visit priority on every block;
        the tour search on the first).
    branch_first
        Pyomo variables branched on before the visit variables.
    cuts
        Subtour cuts ``(S, k)`` of the first block known beforehand, added as rows.
    heuristics
        Keep SCIP's primal heuristics on (``False``: all off but ``tour_search``).
    verbose
        Show SCIP's log.
    progress
        Name on the progress lines (:mod:`cachetraj.progress`); ``None``: none.

    Returns
    -------
    EngineOutcome
        ``status`` (``optimal``, ``time_limit``, ``infeasible``), ``objective`` of the best
        solution (Pyomo's sense; ``None`` without one), SCIP's dual ``bound`` and ``stats``
        (the handlers' cut counts summed). The best solution is loaded into the model;
        ``tour`` is left to the caller.
    """
    blocks = [model] if blocks is None else list(blocks)
    began = time.perf_counter()
    # one deadline for every phase: the translation, the handlers and rows, and SCIP (whose
    # limit is what is left of it when it starts)
    deadline = None if time_limit is None else began + max(0.0, time_limit)
    translation = translate(model, deadline=deadline)
    stats: dict[str, Any] = {"translate_s": time.perf_counter() - began}
    if not translation.complete:  # out of time: no SCIP model to solve
        return EngineOutcome("time_limit", stats=stats)
    if translation.infeasible:
        return EngineOutcome("infeasible", stats=stats)
    scip = translation.scip
    if not verbose:
        scip.hideOutput()
    rows = sum(add_two_cycle_cuts(block, translation) for block in blocks) if strengthen else 0
    stats["two_cycle_rows"] = rows
    handlers = []
    for k, block in enumerate(blocks):
        handler = SubtourHandler(
            block,
            translation,
            fractional=fractional,
            tolerance=tolerance,
            flow_depth=flow_depth,
            separation_depth=separation_depth,
        )
        one = len(blocks) == 1
        scip.includeConshdlr(
            handler,
            "subtours" if one else f"subtours_uav{k}",
            "subtour elimination on the tour's arc and visit variables"
            if one
            else f"subtour elimination on UAV {k + 1}'s arc and visit variables",
            sepapriority=1000,
            enfopriority=-1,
            chckpriority=-1,
            sepafreq=1,
            needscons=False,
        )
        if visits_first:
            for var in handler.visit_vars:
                scip.chgVarBranchPriority(var, 10)
        handlers.append(handler)
    stats["initial_cuts"] = handlers[0].add_rows(cuts, deadline=deadline) if cuts else 0
    for var in branch_first:
        if not var.fixed and var in translation.variables:
            scip.chgVarBranchPriority(translation.variables[var], 20)
    plugins = []
    for k, separator in enumerate(separators):
        plugin = _SeparatorPlugin(separator, translation)
        scip.includeSepa(
            plugin,
            f"model_rows_{k}",
            "the model's own valid inequalities",
            priority=900,
            freq=1,
            maxbounddist=1.0,
        )
        plugins.append(plugin)
    searcher = None
    if tour_search is not None:
        searcher = _TourSearchPlugin(tour_search, handlers[0], translation)
        scip.includeHeur(
            searcher,
            "tour_search",
            "the local search on the locations of a node's LP",
            "L",
            priority=-100,
            freq=1,
            timingmask=SCIP_HEURTIMING.AFTERLPNODE,
        )
    _set_parameters(scip, translation, seed, restart=restart, reliability=reliability)
    if not heuristics:
        scip.setHeuristics(SCIP_PARAMSETTING.OFF)
        if tour_search is not None:  # SCIP's heuristics off, not the caller's
            scip.setIntParam("heuristics/tour_search/freq", 1)
    if progress is not None:
        events = _ProgressEvents(Progress(progress), translation.objective_constant)
        scip.includeEventhdlr(events, "progress", "progress lines on the cachetraj logger")
    if start is not None:
        _add_solution(translation, start)
    stats["setup_s"] = time.perf_counter() - began
    if deadline is not None:
        limit = scip_time_limit(deadline, time_limit, len(translation.variables))
        if limit <= SCIP_STARTUP_PER_VARIABLE * len(translation.variables):
            # too little time left: whatever its limit SCIP transforms and presolves the
            # model first (2.8-3.8 s for pr264-gen2-50's 69 432 variables at load 4 on 2
            # cores, at limits 0 and 0.3 s), and would find nothing in it
            scip.freeProb()
            return EngineOutcome("time_limit", stats=stats)
        scip.setRealParam("limits/time", limit)
    optimize(scip)
    if searcher is not None:
        stats.update(searcher.stats)
    outcome = _read_outcome(translation, handlers, plugins, stats)
    # SCIP's memory goes now, on the clock (0.7 s for pr264-gen2-50's 69 432 variables),
    # not whenever the garbage collector gets to it
    scip.freeProb()
    return outcome


def _read_outcome(
    translation: Translation, handlers: list, plugins: list, stats: dict[str, Any]
) -> EngineOutcome:
    """SCIP's result after the solve: stats, status, bound; the best solution loaded into
    the Pyomo model."""
    scip = translation.scip
    for handler in handlers:
        for key, value in handler.stats.items():
            stats[key] = stats.get(key, 0) + value
    for plugin in plugins:
        stats["model_cuts"] = stats.get("model_cuts", 0) + plugin.stats["rows"]
    stats.update(
        nodes=scip.getNNodes(),
        lp_iterations=scip.getNLPIterations(),
        root_bound=_plain_bound(scip.getDualboundRoot(), translation),
        scip_s=scip.getSolvingTime(),
    )
    status = scip.getStatus()
    if status == "infeasible":
        return EngineOutcome("infeasible", stats=stats)
    bound = _plain_bound(scip.getDualbound(), translation)
    status = "optimal" if status == "optimal" else "time_limit"
    if scip.getNSols() == 0:
        return EngineOutcome("time_limit", bound=bound, stats=stats)
    best = scip.getBestSol()
    for var, scip_var in translation.variables.items():
        value = scip.getSolVal(best, scip_var)
        if var.is_integer() or var.is_binary():
            value = round(value)
        var.set_value(value, skip_validation=True)
    objective = scip.getSolObjVal(best) + translation.objective_constant
    return EngineOutcome(status, objective=objective, bound=bound, stats=stats)


def optimize(scip) -> None:
    """``scip.optimize()`` that a Ctrl-C or SIGTERM stops as its time limit reached now.

    Ctrl-C is ours (:mod:`cachetraj.interrupt`): SCIP's own handler would print to stdout
    and keep the signal from the rest of the program.
    """
    scip.setBoolParam("misc/catchctrlc", False)
    if interrupt.requested():
        scip.setRealParam("limits/time", 0.0)
    with interrupt.on_request(scip.interruptSolve):
        scip.optimize()


def scip_time_limit(deadline: float, time_limit: float, variables: int) -> float:
    """SCIP's ``limits/time`` for a solve of ``time_limit`` seconds (of ``variables`` SCIP
    variables) that must end by ``deadline`` (``time.perf_counter()``): the seconds left,
    less the time SCIP takes to stop and the solution to be read and SCIP freed
    (:data:`FINISH_RESERVE` and :data:`FINISH_PER_VARIABLE`, at most a tenth of the limit);
    0 if none are left (SCIP is then not started)."""
    reserve = min(0.1 * time_limit, FINISH_RESERVE + FINISH_PER_VARIABLE * variables)
    return max(0.0, deadline - time.perf_counter() - reserve)


def _plain_bound(value: float, translation: Translation) -> float | None:
    if abs(value) >= 1e19:  # SCIP's infinity: no bound recorded (e.g. solved in presolve)
        return None
    return float(value) + translation.objective_constant


def _set_parameters(
    scip, translation: Translation, seed: int, *, restart: bool, reliability: float | None
) -> None:
    # SCIP's feasibility test is relative to a row's side: keep the budget row's absolute
    # slack within BUDGET_TOL / 10 so that its tours pass the checker.
    feastol = min(1e-6, max(1e-10, 0.1 * BUDGET_TOL / max(1.0, translation.largest_side)))
    scip.setRealParam("numerics/feastol", feastol)
    scip.setIntParam("randomization/randomseedshift", seed)
    # Strong dual reductions may drop optimal solutions as long as one that SCIP's rows
    # accept survives; the one that survives can be a tour with a subtour, which only the
    # subtour handler rejects later. Seen: a path whose optimum detours through a zero-score
    # location was "proven" one point below it with the heuristic's tour as incumbent.
    scip.setBoolParam("misc/allowstrongdualreds", False)
    # Measured on the paper's instances: Gomory and aggregation cuts cost most of the root
    # time and are almost never applied next to the subtour cuts.
    scip.setIntParam("separating/gomory/freq", -1)
    scip.setIntParam("separating/aggregation/freq", -1)
    # Rapid learning (a sub-SCIP that learns conflicts) took 16-18 % of SCIP's time on
    # st70-gen4-85 and kroA100-gen4-95 and changed no node count (nor on the caching grid's
    # and Chao's instances tried): rat99-gen3-50 proven in 56 s instead of open at 60 s.
    scip.setIntParam("separating/rapidlearning/freq", -1)
    # One restart after the root: reduced-cost fixing with the start tour's value removes
    # most arcs there (90 % and more of them on the paper's and OPLib instances), and only a
    # restart takes them out of the LP; the subtour cuts found so far carry over as rows.
    scip.setIntParam("presolving/maxrestarts", 1 if restart else 0)
    if reliability is not None:
        scip.setRealParam("branching/relpscost/maxreliable", reliability)
    # With a heuristic tour as start these heuristics found nothing in our runs, and on
    # kroA150 (22 350 arcs) they took 12 of SCIP's 30 s.
    for name in ("farkasdiving", "randrounding", "shifting"):
        scip.setIntParam(f"heuristics/{name}/freq", -1)


def tour_start(model: pyo.ConcreteModel, tour: Sequence[int]) -> list[tuple[Any, float]] | None:
    """A tour (instance indices) as start values of a UTD-structured model's (or block's)
    ``x`` and ``y``; ``None`` if it uses a pruned arc (it cannot be feasible)."""
    used = set(zip(tour, tour[1:], strict=False))
    if not used <= set(model.A):
        return None
    visited = set(tour)
    values = [(model.x[arc], 1.0 if arc in used else 0.0) for arc in model.A]
    return values + [(model.y[k], 1.0 if k in visited else 0.0) for k in model.y]


def _scip_values(
    translation: Translation, values: Iterable[tuple[Any, float]]
) -> list[tuple[Any, float]]:
    """``(Pyomo variable, value)`` pairs as ``(SCIP variable, value)``, the variables SCIP
    does not hold (fixed or absent) left out."""
    return [
        (translation.variables[var], value)
        for var, value in values
        if not var.fixed and var in translation.variables
    ]


def _add_solution(translation: Translation, start: Iterable[tuple[Any, float]]) -> None:
    """Give SCIP a start solution (partial if it does not set every free variable)."""
    values = _scip_values(translation, start)
    scip = translation.scip
    complete = len(values) == len(translation.variables)
    solution = scip.createSol() if complete else scip.createPartialSol()
    for var, value in values:
        scip.setSolVal(solution, var, value)
    scip.addSol(solution)


def solve_scip(
    instance: Instance,
    *,
    time_limit: float | None = None,
    seed: int = 0,
    incumbent: bool = True,
    trivial: bool = True,
    fractional: bool = True,
    strengthen: bool = False,
    tolerance: float = 0.05,
    flow_depth: int | None = 0,
    separation_depth: int | None = None,
    restart: bool = True,
    visits_first: bool = True,
    start_time: float | None = None,
    root_fixing: bool = True,
    binding_cuts: bool = True,
    conflicts: bool = True,
    tour_search: bool = True,
    leave_start: bool = True,
    arrival_cuts: bool = False,
    verbose: bool = False,
    progress: str | None = METHOD,
) -> Result:
    """Optimal UTD tour by SCIP branch-and-cut (the ``scip`` engine of ``exact``).

    Parameters
    ----------
    instance
        The instance (closed tour or path).
    time_limit
        Wall-clock seconds for the whole solve (``None``: until proven).
    seed
        Seed of SCIP and of the start heuristic.
    incumbent
        Seed SCIP with a heuristic tour.
    trivial
        First try a short tour through every reachable location with a positive score: if
        it fits the budget it is optimal and no search is needed.
    fractional, strengthen, tolerance, flow_depth, separation_depth, restart, visits_first, \
verbose, progress
        Passed to :func:`solve_model` (see there; ``progress=None``: no progress lines, for
        a solve inside another one).
    start_time
        Seconds of the ``heuristic`` search for the start tour (``None``: the rule of
        :func:`~cachetraj.heuristics.construct.heuristic_start`, at most 3 s); capped at half
        the time limit.
    root_fixing
        Before SCIP, drop the arcs and visits that no tour better than the start tour can
        use, by the reduced costs of the root LP priced over every arc
        (:mod:`cachetraj.solvers.root_fixing`: cuts until none is violated, for a fifth of
        the time limit at most, the pricing as long again), and give SCIP that LP's
        subtour cuts as rows. Measured on 8 OPLib instances of 100-280 nodes (60 s each,
        one run): 5 proven instead of 4, mean gap 10.2 % instead of 15.3 %. An earlier
        version stopped separating once the bound stalled for ten rounds: on the 54 OPLib
        instances below 200 nodes that took 8 s or more, 60 s, side by side, without that
        stop 34 proven instead of 31, 14 % less time on the proofs both made, mean gap
        6.5 % instead of 7.4 % on the rest (pr144-gen3-50's root LP: 4 419 instead of
        7 054 with 3 000 arcs dropped instead of none).
    binding_cuts
        Of the root LP's cuts give SCIP only those binding at its optimum (nonzero dual):
        the root bound is the same, SCIP's LP smaller (pr107-gen3-50: 136 rows of 721,
        each of hundreds of arcs), and SCIP separates again what a node's LP needs. On the
        54 OPLib instances below 200 nodes that took 8 s or more, 60 s, side by side: as
        many proven (32), 8 % less time on the proofs both made, mean gap 7.3 % instead
        of 7.8 % on the rest.
    conflicts
        Separate the cliques of locations no tour within the budget visits together
        (:mod:`cachetraj.solvers.conflicts`), in the root LP and in SCIP.
    tour_search
        Run the local search on the locations of the nodes' LPs from SCIP's incumbent, as
        its primal heuristic (:mod:`cachetraj.solvers.lp_search`: calls of 1/200 of the
        time limit, 0.1-1 s, 0.3 s without a limit, within a tenth of SCIP's time, the next
        call included, so that a solve shorter than ten calls makes none). Not under a
        :func:`~cachetraj.heuristics.ils.work_limit`, whose solves must not depend on
        the clock.
    leave_start
        A closed tour leaves its start where it can fly out to a location and back
        (:func:`~cachetraj.models.utd.require_departure`, in the root LP and the model):
        valid there, as scores are not negative, and stronger, since a start left by
        ``a < 1`` lets the LP visit a fraction ``a`` of a tour ``1 / a`` times as long
        (gr137-gen3-50's root LP: 98 locations at 0.78 each; bound 4 265 -> 4 222, optimum
        3 954).
    arrival_cuts
        Once the root LP is optimal over every arc, it also separates arrival-time cuts
        (:mod:`cachetraj.solvers.arrival_cuts`: the ``"time"`` formulation's LP projected
        on the arcs), one a round, and prices again; SCIP gets the binding ones as rows.
        Where the budget binds the bound falls far: at 60 s, gr137-gen3-50 bound 4 193 ->
        3 974 (gap 5.7 -> 0.5 %), pr107-gen3-50 28.2 -> 7.8 %, d198-gen4-40 3.3 -> 1.9 %,
        pr144-gen3-50 13.6 -> 10.4 % (one run each, side by side).

    Returns
    -------
    Result
        ``optimal`` (proven, ``bound = score``), ``time_limit`` (best tour, SCIP's bound),
        ``feasible`` (only if SCIP's tour overran the budget beyond ``BUDGET_TOL``: the start
        tour, with SCIP's bound) or ``infeasible``. ``stats`` holds nodes, cuts by kind,
        separation calls, root bound and times; ``load_s``, loading the compiled start
        heuristic, comes before the clock (as for the ``heuristic`` method).
    """
    load_s = warm_up() if incumbent else 0.0
    began = time.perf_counter()

    # the one deadline of every phase (start tour, root LP, model, translation, SCIP)
    deadline = np.inf if time_limit is None else began + max(0.0, time_limit)

    def elapsed() -> float:
        return time.perf_counter() - began

    def out_of_time() -> bool:
        return interrupt.requested() or time.perf_counter() >= deadline

    check_model_size(instance)  # before the trivial tour, as slow as the model when too large
    stats: dict[str, Any] = {"load_s": load_s}
    if trivial:
        everything = visit_all_tour(instance)
        stats["trivial"] = everything is not None
        if everything is not None:
            result = Result.from_indices(instance, everything, method=METHOD, status="optimal")
            return _finish(result, result.score, began, stats)
    start_tour = None
    if incumbent:
        start_tour = heuristic_start(instance, seed=seed, time_limit=time_limit, seconds=start_time)
        stats["incumbent_s"] = elapsed()
        if start_tour is not None:
            stats["incumbent_score"] = instance.tour_score(start_tour)
    arcs, visit_ub, cuts, arrival_rows = model_arcs(instance), reachable(instance), [], []
    leave_start = leave_start and round_trip_fits(instance, arcs, visit_ub)
    stats["leave_start"] = leave_start
    conflict = None
    if conflicts and not out_of_time():
        conflict = conflict_matrix(instance, visit_ub)
        stats["conflict_pairs"] = int(conflict.sum()) // 2
        conflict = conflict if conflict.any() else None
    root_bound = math.inf
    if root_fixing and start_tour is not None and not out_of_time():
        now = time.perf_counter()
        share = np.inf if time_limit is None else 0.2 * time_limit
        if MODEL_PER_ARC * len(arcs) > 0.5 * (deadline - now):
            # the whole model would not be solved in time (thousands of locations): the root
            # LP takes the time, for its bound and for the arcs it drops
            share = 0.5 * (deadline - now)
        fixing = fix_by_reduced_costs(
            instance,
            arcs,
            visit_ub,
            start_tour,
            tolerance=tolerance,
            separate_until=min(now + share, deadline),
            deadline=min(now + 2 * share, deadline),
            conflicts=conflict,
            binding_only=binding_cuts,
            leave_start=leave_start,
            arrival_cuts=arrival_cuts,
        )
        stats.update({f"root_{key}": value for key, value in fixing.stats.items()})
        stats["root_lp_bound"] = fixing.bound
        root_bound = fixing.certified_bound  # the LP priced over every arc bounds all tours
        arcs = list(itertools.compress(arcs, fixing.keep_arcs))
        visit_ub, cuts = visit_ub & fixing.keep_visits, fixing.cuts
        arrival_rows = [coefs[fixing.keep_arcs] for coefs in fixing.arrival_cuts]
    # out of time (or stopped, cachetraj.interrupt): the start tour and the root bound
    if out_of_time():
        outcome = EngineOutcome("time_limit")
    elif deadline - time.perf_counter() < MODEL_PER_ARC * len(arcs):
        # too little time left to build the model and start SCIP: the rest goes to the local
        # search from the start tour, since a better tour is all that time can still bring
        outcome = EngineOutcome("time_limit")
        if start_tour is not None:
            start_tour = _search_on(instance, start_tour, deadline, seed)
            stats["incumbent_score"] = instance.tour_score(start_tour)
    else:
        outcome = _search(
            instance,
            arcs,
            visit_ub,
            deadline=deadline,
            seed=seed,
            start_tour=start_tour,
            fractional=fractional,
            strengthen=strengthen,
            tolerance=tolerance,
            flow_depth=flow_depth,
            separation_depth=separation_depth,
            restart=restart,
            visits_first=visits_first,
            cuts=cuts,
            arrival_rows=arrival_rows,
            conflicts=conflict,
            leave_start=leave_start,
            tour_search=_tour_search(instance, time_limit, seed) if tour_search else None,
            verbose=verbose,
            progress=progress,
        )
    stats.update(outcome.stats)
    if outcome.status == "infeasible":
        return Result.infeasible(METHOD, runtime_s=elapsed(), stats=stats)
    fallback = start_tour or [instance.start, instance.end]
    tour = outcome.tour or fallback  # no solution in time: the start tour, else (s, e)
    result = Result.from_indices(instance, tour, method=METHOD, status=outcome.status)
    if not instance.fits(tour):
        # SCIP's tolerances let the tour overrun the budget by more than the checker allows:
        # no proof for the true budget, so report the start tour with SCIP's bound.
        stats["overrun_tour"] = list(tour)
        result = Result.from_indices(instance, fallback, method=METHOD, status="feasible")
    if result.status == "optimal":
        bound = result.score
    elif outcome.bound is None:  # every reachable score: the bound that needs no search
        bound = instance.fixed_score + float(instance.scores[optional_reachable(instance)].sum())
    else:
        bound = max(result.score, outcome.bound)
    # SCIP bounds the tours better than the start within the kept arcs; the root LP all tours
    bound = max(result.score, min(bound, root_bound))
    return _finish(result, bound, began, stats)


def _tour_search(instance: Instance, time_limit: float | None, seed: int) -> TourSearch | None:
    """The LP-guided search of :func:`solve_scip`'s ``tour_search`` (``None`` under a work
    limit), a new seed each call."""
    if work_budget() is not None:
        return None
    low, high = TOUR_SEARCH_SECONDS
    seconds = float(np.clip(0.005 * (60.0 if time_limit is None else time_limit), low, high))
    seeds = itertools.count(seed + 2)  # seed + 1 is the search after an early stop

    def search(visits: np.ndarray, incumbent: list[int]) -> list[int] | None:
        return lp_guided_tour(instance, visits, incumbent, seconds=seconds, seed=next(seeds))

    return search


def _search_on(instance: Instance, tour: list[int], deadline: float, seed: int) -> list[int]:
    """The ``heuristic`` search from ``tour`` until ``deadline`` (less a reserve for the
    result): its tour if better, else ``tour``."""
    left = deadline - time.perf_counter() - FINISH_RESERVE
    if left <= 0:
        return tour
    initial = [instance.ids[i] for i in tour]
    found = heuristic(instance, time_limit=left, seed=seed + 1, initial=initial)
    better = [instance.index(location) for location in found.tour]
    return better if instance.tour_score(better) > instance.tour_score(tour) else tour


def _search(
    instance: Instance,
    arcs: list,
    visit_ub: np.ndarray,
    *,
    deadline: float,
    conflicts: np.ndarray | None,
    leave_start: bool,
    arrival_rows: list[np.ndarray],
    **options: Any,
) -> EngineOutcome:
    """:func:`solve_model` until ``deadline`` (``time.perf_counter()``, ``inf``: none) on the
    UTD model with only ``arcs`` and the visits outside ``visit_ub`` fixed at 0, separating
    the cliques of ``conflicts`` (``None``: none), its tour leaving the start with
    ``leave_start`` where a round trip is left in it, with the root LP's ``arrival_rows``
    (coefficients over ``arcs``) as rows ``<= 0``. The model is freed on return, within
    the time limit (0.3 s for pr264-gen2-50's full model), not after the clock has stopped."""
    model = build_utd_model(instance, arcs=arcs)
    for i in np.flatnonzero(reachable(instance) & ~visit_ub).tolist():
        model.y[i].fix(0)
    if leave_start:
        require_departure(model)
    if arrival_rows:  # coefficients over ``arcs``, of which the model may have pruned some
        position = {arc: k for k, arc in enumerate(arcs)}
        columns = [position[a] for a in model.A]
        model.arrival_cuts = pyo.ConstraintList()
        for coefs in arrival_rows:
            terms = [
                (coefs[k], model.x[a]) for k, a in zip(columns, model.A, strict=True) if coefs[k]
            ]
            if terms:  # a cut on dropped arcs only would be 0 <= 0
                model.arrival_cuts.add(sum(float(c) * x for c, x in terms) <= 0.0)
    separators = []
    if conflicts is not None:
        separators.append(ConflictCliques(model, conflicts, tolerance=options["tolerance"]))
    # the time left once the model is built (2.8 s for pr264-gen2-50's at load 4)
    time_limit = None if np.isinf(deadline) else max(0.0, deadline - time.perf_counter())
    return solve_model(model, time_limit=time_limit, separators=separators, **options)


def _finish(result: Result, bound: float, began: float, stats: dict) -> Result:
    return dataclasses.replace(
        result, bound=bound, runtime_s=time.perf_counter() - began, stats=stats
    )
