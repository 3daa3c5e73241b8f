"""Reduced-cost elimination of arcs and visits before the branch-and-cut.

The LP relaxation of the UTD model (:mod:`cachetraj.models.utd`: flow rows, start rows,
budget row) with subtour cuts is solved by HiGHS on a sparse arc set, the ``neighbours``
nearest heads of every location and the start tour's arcs, and the other arcs are priced in
(added while their reduced cost is negative) until the LP is optimal over every arc. Its
value ``z`` bounds every tour; a tour that uses an arc (or visits a location) whose reduced
cost is ``r`` is worth ``z - r`` at most. Before the pricing ends, each round's duals still
bound every tour, by the Lagrangian bound of the LP over every arc: ``z`` of the arcs in the
LP plus, for each arc outside it, the gain its negative reduced cost could bring (at most
``-r`` with ``x <= 1``); the least of these bounds and its reduced costs serve the same way,
so a time limit that stops the pricing still leaves a certified bound (instances of
thousands of locations, whose pricing does not finish). An arc or visit that cannot reach
the target, a tour better than the start tour, is dropped: the model keeps every better tour
and the start tour, so the branch-and-cut on it stays exact. The cuts found go to the model as rows.

In minimisation form (``min -score . y``) with row duals ``pi`` the reduced cost of arc
``(i, j)`` is ``-pi . A[:, (i, j)]``: the duals of ``i``'s out-row and of ``j``'s in-row (or
of the start and end rows), of the budget row times the arc's time, of every cut whose
set holds ``i`` but not ``j``, and of every arrival-time cut (``arrival_cuts``) times the
arc's coefficient in it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import highspy
import numpy as np

from cachetraj.instance import Instance
from cachetraj.models.utd import MODEL_SLACK
from cachetraj.solvers.arrival_cuts import ArrivalWindows, violated_arrival_set
from cachetraj.solvers.conflicts import violated_cliques
from cachetraj.solvers.fractional import fractional_subtours

#: Most arcs priced in per round (beyond one per location).
_PRICED_PER_ROUND = 200
#: Reduced costs below minus this count as negative (HiGHS's dual feasibility tolerance).
_DUAL_TOL = 1e-7
#: Simplex iterations per row and column of the LP before a re-solve counts as stalled: on
#: pr107-gen2-50's LP of 613 rows and 1 270 columns after a pricing round HiGHS ran 324 023
#: iterations from the last basis (17.5 s, then the deadline), where the re-solves of the
#: other instances measured needed 3 300 at most; from no basis it converged (12 s in all).
_ITERATIONS_PER_LINE = 20
_NO_ITERATION_LIMIT = 2**31 - 1
#: Smallest violation of an arrival-time cut worth adding, in budgets.
ARRIVAL_TOL = 1e-4


@dataclass
class RootFixing:
    """What the root LP proved.

    Attributes
    ----------
    keep_arcs
        Mask over the arcs given: the arcs a tour better than the target may use.
    keep_visits
        Mask over the locations: those such a tour may visit.
    cuts
        Subtour cuts ``(S, k)`` of the LP (valid for every tour): with ``binding_only``
        those whose dual is not zero at the last LP solved to optimality, and the cuts
        added after it (:meth:`_RootLP.binding_cuts`).
    arrival_cuts
        Arrival-time cuts of the LP (:mod:`cachetraj.solvers.arrival_cuts`), each as its
        coefficients over the arcs given (right-hand side 0), chosen as ``cuts`` are.
    bound
        A bound on every tour: the LP bound over every arc if the pricing finished, else the
        least Lagrangian bound of its rounds (module docstring); ``None`` if no round was
        priced in time (then nothing is dropped).
    stats
        Rounds, cuts, arcs in the LP, arcs and visits dropped, whether the pricing finished
        (``converged``), seconds.
    """

    keep_arcs: np.ndarray
    keep_visits: np.ndarray
    cuts: list[tuple[set[int], int]]
    bound: float | None
    stats: dict = field(default_factory=dict)
    arrival_cuts: list[np.ndarray] = field(default_factory=list)

    @property
    def certified_bound(self) -> float:
        """:attr:`bound` plus a margin for HiGHS's dual tolerance summed over the columns, so
        that it bounds every tour (``inf`` without a bound)."""
        if self.bound is None:
            return math.inf
        columns = len(self.keep_arcs) + len(self.keep_visits)
        return self.bound + 1e-6 * max(1.0, abs(self.bound)) + _DUAL_TOL * columns


class _RootLP:
    """The UTD LP relaxation in HiGHS: visit columns ``0 .. n-1``, then the arcs added."""

    def __init__(
        self, instance: Instance, tails: np.ndarray, heads: np.ndarray, visit_ub, leave: bool
    ):
        self.instance, self.leave = instance, leave
        self.s, self.e, self.n = instance.start, instance.end, instance.n
        self.tails, self.heads = tails, heads
        # the budget row in units of the budget (HiGHS lost its way on pr264-gen2-50 with
        # times in the thousands next to the 0/1 rows)
        self.scale = max(1.0, float(instance.budget))
        self.times = instance.times[tails, heads] / self.scale
        self.in_lp = np.full(len(tails), -1)  # arc -> its column, or -1
        self.cut_sets: list[np.ndarray] = []
        self.cut_rows: list[int] = []  # each subtour cut's row (clique rows come between)
        self.cuts: list[tuple[set[int], int]] = []
        self.cliques: list[list[int]] = []
        self.cut_duals: np.ndarray | None = None  # of the cuts at the last optimal solve
        # arrival cuts: coefficients over every arc, in budget units, and their rows
        self.arrival_coefs: list[np.ndarray] = []
        self.arrival_rows: list[int] = []
        self.arrival_duals: np.ndarray | None = None
        self.highs = highspy.Highs()
        self.highs.setOptionValue("output_flag", False)
        # presolve on every re-solve cost 15 times the solve on pr264-gen2-50
        self.highs.setOptionValue("presolve", "off")
        self._add_rows()
        self._add_visits(visit_ub)

    def _add_rows(self) -> None:
        # rows: out-row and in-row per location (unused ones empty and free), start, end or
        # balance, budget
        s, e, n, closed = self.s, self.e, self.n, self.instance.closed
        lower, upper = np.zeros(2 * n + 3), np.zeros(2 * n + 3)
        self.start_row, self.end_row, self.budget_row = 2 * n, 2 * n + 1, 2 * n + 2
        lower[self.start_row] = -np.inf if closed and not self.leave else 1.0
        upper[self.start_row] = 1.0
        lower[self.end_row] = upper[self.end_row] = 0.0 if closed else 1.0  # balance or end
        lower[self.budget_row] = -np.inf
        upper[self.budget_row] = (self.instance.budget + MODEL_SLACK) / self.scale
        for row in (s, e, n + s, n + e):  # replaced by the start and end rows
            lower[row], upper[row] = -np.inf, np.inf
        empty = np.array([], dtype=np.int32)
        self.highs.addRows(len(lower), lower, upper, 0, empty, empty, np.array([]))

    def _add_visits(self, visit_ub: np.ndarray) -> None:
        s, e, n = self.s, self.e, self.n
        optional = np.ones(n, dtype=bool)
        optional[[s, e]] = False
        lower = np.where(optional, 0.0, 1.0)
        upper = np.where(optional, visit_ub.astype(float), 1.0)
        starts, indices, values = [], [], []
        for i in range(n):
            starts.append(len(indices))
            if optional[i]:
                indices += [i, n + i]
                values += [-1.0, -1.0]
        cost = -self.instance.scores.astype(float)
        self._add_columns(cost, lower, upper, starts, indices, values)

    def add_arcs(self, arcs: np.ndarray) -> None:
        """Add the arcs (positions in ``tails``) as columns, with their cut entries."""
        arcs = arcs[self.in_lp[arcs] < 0]
        if not len(arcs):
            return
        starts, indices, values = [], [], []
        for a in arcs.tolist():
            starts.append(len(indices))
            rows, coefs = self._arc_entries(self.tails[a], self.heads[a], self.times[a])
            for row, members in zip(self.cut_rows, self.cut_sets, strict=True):
                if members[self.tails[a]] and not members[self.heads[a]]:
                    rows.append(row)
                    coefs.append(1.0)
            for row, arrival in zip(self.arrival_rows, self.arrival_coefs, strict=True):
                if arrival[a] != 0.0:
                    rows.append(row)
                    coefs.append(float(arrival[a]))
            indices += rows
            values += coefs
        self.in_lp[arcs] = self.highs.getNumCol() + np.arange(len(arcs))
        zeros = np.zeros(len(arcs))
        self._add_columns(zeros, zeros, np.ones(len(arcs)), starts, indices, values)

    def _add_columns(self, cost, lower, upper, starts, indices, values) -> None:
        self.highs.addCols(
            len(cost),
            np.asarray(cost, dtype=float),
            np.asarray(lower, dtype=float),
            np.asarray(upper, dtype=float),
            len(indices),
            np.asarray(starts, dtype=np.int32),
            np.asarray(indices, dtype=np.int32),
            np.asarray(values, dtype=float),
        )

    def _arc_entries(self, i: int, j: int, time_ij: float) -> tuple[list[int], list[float]]:
        s, e, n, closed = self.s, self.e, self.n, self.instance.closed
        rows, coefs = [self.budget_row], [float(time_ij)]
        if i == s:
            rows += [self.start_row] + ([self.end_row] if closed else [])
            coefs += [1.0] + ([-1.0] if closed else [])
        elif i != e:
            rows.append(i)
            coefs.append(1.0)
        if j in (s, e):  # closed: the balance row; a path's end: its in-row (= 1)
            rows.append(self.end_row)
            coefs.append(1.0)
        else:
            rows.append(n + j)
            coefs.append(1.0)
        return rows, coefs

    def add_cuts(self, found: list[tuple[set[int], int]]) -> None:
        """Add ``x(delta+(S)) - y[k] >= 0`` for each ``(S, k)``."""
        columns = np.flatnonzero(self.in_lp >= 0)
        for members, k in found:
            inside = np.zeros(self.n, dtype=bool)
            inside[list(members)] = True
            leaving = columns[inside[self.tails[columns]] & ~inside[self.heads[columns]]]
            indices = [k, *self.in_lp[leaving].tolist()]
            values = [-1.0] + [1.0] * len(leaving)
            self.cut_rows.append(self.highs.getNumRow())
            self._add_row(0.0, np.inf, indices, values)
            self.cut_sets.append(inside)
            self.cuts.append((set(members), k))

    def add_arrival_cut(self, coefficients: np.ndarray) -> None:
        """Add the arrival-time cut ``coefficients . x <= 0`` (over every arc, in time
        units)."""
        scaled = coefficients / self.scale
        columns = np.flatnonzero((self.in_lp >= 0) & (scaled != 0.0))
        self.arrival_rows.append(self.highs.getNumRow())
        self.arrival_coefs.append(scaled)
        self._add_row(-np.inf, 0.0, self.in_lp[columns].tolist(), scaled[columns].tolist())

    def add_cliques(self, cliques: list[list[int]]) -> None:
        """Add ``sum y[k] <= 1`` over each clique of conflicting locations."""
        for clique in cliques:
            self._add_row(-np.inf, 1.0, clique, [1.0] * len(clique))
            self.cliques.append(clique)

    def _add_row(self, lower: float, upper: float, indices: list, values: list) -> None:
        self.highs.addRow(
            lower,
            upper,
            len(indices),
            np.asarray(indices, dtype=np.int32),
            np.asarray(values, dtype=float),
        )

    def solve(self, deadline: float) -> bool:
        """Solve until ``deadline`` (``time.perf_counter()``); whether HiGHS found the optimum.

        A re-solve past :data:`_ITERATIONS_PER_LINE` iterations per row and column has
        stalled on the basis it started from: it starts again without one.
        """
        highs = self.highs
        lines = highs.getNumRow() + highs.getNumCol()
        for limit in (_ITERATIONS_PER_LINE * lines, _NO_ITERATION_LIMIT):
            highs.setOptionValue("simplex_iteration_limit", limit)
            highs.setOptionValue("time_limit", max(1e-3, deadline - time.perf_counter()))
            highs.run()
            if highs.getModelStatus() != highspy.HighsModelStatus.kIterationLimit:
                break
            highs.clearSolver()
        optimal = highs.getModelStatus() == highspy.HighsModelStatus.kOptimal
        if optimal:
            row_dual = np.asarray(highs.getSolution().row_dual)
            self.cut_duals = row_dual[np.asarray(self.cut_rows, dtype=np.int64)]
            self.arrival_duals = row_dual[np.asarray(self.arrival_rows, dtype=np.int64)]
        return optimal

    def binding_cuts(self) -> list[tuple[set[int], int]]:
        """The cuts whose dual is not zero at the last optimal solve, and those added after
        it (every cut if no solve was optimal).

        The others can be dropped without changing that LP's optimum (its duals stay
        feasible); the cut of a later point is found again by the separation that needs it.
        """
        if self.cut_duals is None:
            return list(self.cuts)
        solved = len(self.cut_duals)
        binding = np.abs(self.cut_duals) > _DUAL_TOL
        return [cut for c, cut in enumerate(self.cuts) if c >= solved or binding[c]]

    def binding_arrival_cuts(self, all_cuts: bool = False) -> list[np.ndarray]:
        """The arrival cuts chosen as :meth:`binding_cuts` chooses (every one with
        ``all_cuts``), in time units."""
        duals = None if all_cuts else self.arrival_duals
        solved = 0 if duals is None else len(duals)
        return [
            self.scale * coefs
            for c, coefs in enumerate(self.arrival_coefs)
            if duals is None or c >= solved or abs(duals[c]) > _DUAL_TOL
        ]

    def point(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The LP's arcs (positions), their values and the visit values."""
        values = np.asarray(self.highs.getSolution().col_value)
        arcs = np.flatnonzero(self.in_lp >= 0)
        return arcs, values[self.in_lp[arcs]], values[: self.n]

    def value(self) -> float:
        """The LP bound (the model's objective, maximised)."""
        return -self.highs.getInfo().objective_function_value

    def reduced_costs(self) -> tuple[np.ndarray, np.ndarray]:
        """Reduced costs (minimisation form) of every arc and of the visits."""
        solution = self.highs.getSolution()
        pi = np.asarray(solution.row_dual)
        n = self.n
        tail_dual, head_dual = pi[:n].copy(), pi[n : 2 * n].copy()
        tail_dual[self.s] = pi[self.start_row] - (pi[self.end_row] if self.instance.closed else 0)
        head_dual[self.s] = head_dual[self.e] = pi[self.end_row]
        dual = tail_dual[self.tails] + head_dual[self.heads] + pi[self.budget_row] * self.times
        for row, members in zip(self.cut_rows, self.cut_sets, strict=True):
            weight = pi[row]
            if weight != 0.0:
                dual += weight * (members[self.tails] & ~members[self.heads])
        for row, coefs in zip(self.arrival_rows, self.arrival_coefs, strict=True):
            if pi[row] != 0.0:
                dual += pi[row] * coefs
        return -dual, np.asarray(solution.col_dual)[:n]


def root_fixing(
    instance: Instance,
    arcs: list[tuple[int, int]],
    visit_ub: np.ndarray,
    start_tour: list[int],
    *,
    neighbours: int = 8,
    tolerance: float = 0.05,
    separate_until: float = np.inf,
    deadline: float = np.inf,
    conflicts: np.ndarray | None = None,
    binding_only: bool = True,
    leave_start: bool = False,
    arrival_cuts: bool = False,
) -> RootFixing:
    """Solve the root LP over ``arcs`` by pricing and drop what no better tour can use.

    Parameters
    ----------
    instance
        The instance.
    arcs
        The model's arcs (:func:`cachetraj.models.utd.build_utd_model`'s ``A``).
    visit_ub
        Upper bound of each location's visit (``False``: fixed at 0 in the model).
    start_tour
        A feasible tour (indices): the target to beat, and its arcs are in the first LP.
    neighbours
        Arcs to the nearest heads of each location in the first LP.
    tolerance
        Smallest violation of a subtour cut worth adding.
    separate_until
        ``time.perf_counter()`` value after which no more cuts are separated (the pricing
        then finishes the LP with the cuts it has).
    deadline
        ``time.perf_counter()`` value after which the rounds stop (nothing is dropped then).
    conflicts
        :func:`~cachetraj.solvers.conflicts.conflict_matrix`: its violated cliques are
        separated once no subtour cut is (``None``: none).
    binding_only
        Return only the cuts binding at the last optimal LP (:attr:`RootFixing.cuts`).
    leave_start
        A closed tour leaves its start (the start row an equality; valid where
        :func:`~cachetraj.models.utd.round_trip_fits`). The bound then holds for the tours
        that leave, and so for all (the empty tour scores 0).
    arrival_cuts
        Separate arrival-time cuts (:mod:`cachetraj.solvers.arrival_cuts`), one a round,
        once the LP is optimal over every arc with no subtour cut or clique violated.

    Returns
    -------
    RootFixing
    """
    began = time.perf_counter()
    tails = np.array([i for i, _ in arcs], dtype=np.int64)
    heads = np.array([j for _, j in arcs], dtype=np.int64)
    lp = _RootLP(instance, tails, heads, np.asarray(visit_ub, dtype=bool), leave_start)
    windows = ArrivalWindows.of(instance, tails, heads) if arrival_cuts else None
    lp.add_arcs(_first_arcs(instance, tails, heads, start_tour, neighbours))
    stats = {"rounds": 0, "priced": 0}
    converged = False
    best = None  # the least Lagrangian bound so far and its reduced costs
    while time.perf_counter() < deadline and lp.solve(deadline):
        stats["rounds"] += 1
        # no stop on a stalling bound: on pr144-gen3-50 it stalled for ten rounds at 7 054,
        # and 430 rounds more brought it to 4 419 (SCIP's root, 54 s: 4 413)
        separating = time.perf_counter() < separate_until
        found = _separate(lp, tolerance) if separating else []
        if found:
            lp.add_cuts(found)
        elif separating and conflicts is not None:
            cliques = violated_cliques(lp.point()[2], conflicts, tolerance=tolerance)
            lp.add_cliques(cliques)
            found = cliques
        if found:
            continue
        arc_costs, visit_costs = lp.reduced_costs()
        outside = lp.in_lp < 0
        lagrangian = lp.value() + float(np.maximum(-arc_costs[outside], 0.0).sum())
        if best is None or lagrangian < best[0]:
            best = (lagrangian, arc_costs, visit_costs)
        negative = np.flatnonzero((arc_costs < -_DUAL_TOL) & outside)
        if not len(negative):
            # arrival cuts only on the LP optimal over every arc: their slow rounds then
            # cannot cost the subtour LP its bound and its fixing
            if separating and windows is not None and _separate_arrival(lp, windows):
                continue
            converged = True
            break
        most = _PRICED_PER_ROUND + instance.n
        lp.add_arcs(negative[np.argsort(arc_costs[negative])[:most]])
        stats["priced"] += min(len(negative), most)
    keep_arcs, keep_visits = np.ones(len(arcs), dtype=bool), np.asarray(visit_ub, dtype=bool)
    bound = None
    if best is not None:
        bound, arc_costs, visit_costs = best
        keep_arcs, keep_visits = _survivors(
            instance, lp, bound, arc_costs, visit_costs, start_tour, keep_visits
        )
    cuts = lp.binding_cuts() if binding_only else list(lp.cuts)
    arrival = lp.binding_arrival_cuts(all_cuts=not binding_only)
    stats.update(
        converged=converged,
        cuts=len(lp.cuts),
        cuts_kept=len(cuts),
        cliques=len(lp.cliques),
        arrival_cuts=len(lp.arrival_coefs),
        arrival_cuts_kept=len(arrival),
        lp_arcs=int((lp.in_lp >= 0).sum()),
        arcs_dropped=int((~keep_arcs).sum()),
        visits_dropped=int((np.asarray(visit_ub, dtype=bool) & ~keep_visits).sum()),
        seconds=time.perf_counter() - began,
    )
    return RootFixing(keep_arcs, keep_visits, cuts, bound, stats, arrival)


def _separate(lp: _RootLP, tolerance: float) -> list[tuple[set[int], int]]:
    """The subtour cuts the LP point violates by more than ``tolerance``."""
    columns, x, y = lp.point()
    tails, heads = lp.tails[columns], lp.heads[columns]
    return fractional_subtours(tails, heads, x, y, lp.s, lp.e, tolerance=tolerance)


def _separate_arrival(lp: _RootLP, windows: ArrivalWindows) -> list[np.ndarray]:
    """The most violated arrival cut at the LP point (by a ten-thousandth of the budget), added
    to the LP; as a list of its coefficients (empty if none is violated)."""
    columns, x, _ = lp.point()
    point = np.zeros(len(lp.tails))
    point[columns] = x
    inside = violated_arrival_set(windows, point, ARRIVAL_TOL * lp.scale)
    if inside is None:
        return []
    coefficients = windows.coefficients(inside)
    lp.add_arrival_cut(coefficients)
    return [coefficients]


def _first_arcs(instance, tails, heads, start_tour, neighbours) -> np.ndarray:
    """Positions of the start tour's arcs and of each tail's ``neighbours`` nearest arcs."""
    times = instance.times[tails, heads]
    order = np.lexsort((times, tails))  # by tail, then by time
    rank = np.empty(len(tails), dtype=np.int64)
    first_of_tail = np.searchsorted(tails[order], tails[order])
    rank[order] = np.arange(len(order)) - first_of_tail
    return np.flatnonzero((rank < neighbours) | _in_tour(tails, heads, start_tour))


def _in_tour(tails: np.ndarray, heads: np.ndarray, tour: list[int]) -> np.ndarray:
    """Mask of the arcs ``tour`` uses."""
    used = set(zip(tour, tour[1:], strict=False))
    pairs = zip(tails.tolist(), heads.tolist(), strict=True)
    return np.array([pair in used for pair in pairs], dtype=bool)


def _survivors(instance, lp: _RootLP, bound, arc_costs, visit_costs, start_tour, keep_visits):
    """Arcs and visits a tour better than ``start_tour`` may use, by the reduced costs of the
    round that gave ``bound`` (the LP's, or a Lagrangian bound: the same test holds)."""
    value = instance.tour_score(start_tour)
    # a better tour is worth value + 1 at least with integer scores, more than value else;
    # the margin covers HiGHS's dual tolerances summed over the columns
    target = value + (1.0 if instance.integer_scores else 0.0)
    margin = 1e-6 * max(1.0, abs(bound)) + _DUAL_TOL * (len(arc_costs) + instance.n)
    hopeless_arc = bound - np.maximum(arc_costs, 0.0) < target - margin
    hopeless_visit = bound - np.maximum(visit_costs, 0.0) < target - margin
    in_tour = _in_tour(lp.tails, lp.heads, start_tour)
    keep_visits = keep_visits & ~hopeless_visit
    keep_visits[start_tour] = True
    keep_arcs = (~hopeless_arc & keep_visits[lp.tails] & keep_visits[lp.heads]) | in_tour
    return keep_arcs, keep_visits
