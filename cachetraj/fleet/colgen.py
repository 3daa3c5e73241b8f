"""A column-generation bound for fleets: the set-packing LP over single-UAV tours (the master
of the branch-and-price of Boussier, Feillet & Gendreau 2007), priced by the single-UAV
search and certified by the single-UAV exact engine.

Master, over the tours ``r`` found so far, each of one group ``g`` of interchangeable UAVs
with score ``p_r`` (its optional locations)::

    max sum_r p_r l_r   s.t.   sum_{r visits i} l_r <= 1   (each optional location i)
                               sum_{r of g} l_r <= |g|     (each group g),   l >= 0

Relaxing the location rows with multipliers ``pi >= 0`` leaves, per group, ``|g|`` copies of
one UAV's orienteering problem with scores ``score_i - pi_i``; so for *any* ``pi >= 0``::

    fleet optimum <= fixed + sum_i pi_i + sum_g |g| max(0, U_g(pi))

with ``U_g`` any upper bound on that problem's optimum (the exact engine's bound, also when
it stops at its time limit) and ``fixed`` the scores of the fleet's ends. With the master's
duals this is the master's LP value once no tour prices in, and it is a valid bound at every
step before. Tours with a positive reduced cost are found by the single-UAV ``heuristic`` on
those scores; only when it finds none is the exact engine asked, which either finds one or
certifies the bound. The columns also give a fleet plan: the master solved in integers.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import highspy
import numpy as np

from cachetraj.fleet.fleet import Fleet
from cachetraj.instance import Instance
from cachetraj.interrupt import clock
from cachetraj.progress import Progress
from cachetraj.solvers.outcome import proven

#: Smallest reduced cost of a tour worth adding (in score units).
EPS = 1e-6


@dataclass
class ColumnBound:
    """What :func:`column_bound` reached."""

    #: An upper bound on the fleet optimum (``inf`` if no pricing problem was bounded).
    bound: float
    #: The last master LP's value (with the fixed scores).
    lp: float
    #: Whether no tour prices in (then ``bound`` is the LP value).
    converged: bool
    #: The best fleet plan the columns make (one tour per UAV, instance indices), or ``None``.
    tours: list[list[int]] | None
    #: Its score (``-inf`` without one).
    score: float
    stats: dict = field(default_factory=dict)


def column_bound(
    instance: Instance,
    fleet: Fleet,
    *,
    deadline: float,
    start_tours: Sequence[Sequence[int]] | None = None,
    seed: int = 0,
    pricing_time: float = 0.05,
    exact_time: float | None = 2.0,
    progress: str | None = None,
) -> ColumnBound:
    """Column generation on the set-packing master until no tour prices in or ``deadline``.

    Parameters
    ----------
    instance, fleet
        The instance and its UAVs (no caches: plain team orienteering).
    deadline
        ``time.perf_counter()`` value to stop at (the last exact pricing included); an
        interrupt (:mod:`cachetraj.interrupt`) stops it too.
    start_tours
        Tours (instance indices, one per UAV) to start the master from.
    seed
        Seed of the pricing searches.
    pricing_time
        Seconds of each heuristic pricing search.
    exact_time
        Seconds of an exact pricing round (without a limit once a round finds no tour
        without proving that there is none).
    progress
        Name on progress lines (the start tours' score and the bound,
        :mod:`cachetraj.progress`); ``None``: none.
    """
    from cachetraj.heuristics.ils import heuristic

    began = clock()
    optional = np.asarray(fleet.optional(instance), dtype=np.int64)
    row_of = np.full(instance.n, -1, dtype=np.int64)
    row_of[optional] = np.arange(len(optional))
    ends = sorted(fleet.ends())
    fixed = float(instance.scores[ends].sum())
    groups = fleet.identical_groups()
    master = _Master(len(optional), [len(g) for g in groups])
    columns: list[tuple[int, list[int]]] = []  # (group, tour)
    seen: set[tuple[int, frozenset[int]]] = set()

    def add(g: int, tour: Sequence[int]) -> bool:
        rows = sorted({int(row_of[i]) for i in tour if row_of[i] >= 0})
        key = (g, frozenset(rows))
        if key in seen:
            return False
        seen.add(key)
        master.add(g, rows, float(instance.scores[optional[rows]].sum()) if rows else 0.0)
        columns.append((g, [int(i) for i in tour]))
        return True

    incumbent = None
    if start_tours is not None:
        for k, tour in enumerate(start_tours):
            add(_group_of(groups, k), tour)
        visited = sorted({i for tour in start_tours for i in tour if row_of[i] >= 0})
        incumbent = fixed + float(instance.scores[visited].sum())
    lines = None if progress is None else Progress(progress)
    pricing = [fleet.instance_of(instance, g[0]) for g in groups]
    bound, converged, iterations, exact_calls = np.inf, False, 0, 0
    first_exact = exact_time
    lp = -np.inf
    while clock() < deadline:
        iterations += 1
        if lines is not None:
            lines.update(incumbent, None if np.isinf(bound) else bound)
        lp, pi, mu = master.solve()
        adjusted = np.zeros(instance.n)
        adjusted[optional] = instance.scores[optional] - pi
        added = 0
        for g, single in enumerate(pricing):
            # a short search, and once more with five times as long if it finds nothing
            for attempt in range(2):
                left = max(0.0, deadline - clock())
                found = heuristic(
                    single.with_scores(np.maximum(adjusted, 0.0)),
                    time_limit=min(pricing_time * (1 + 4 * attempt), left),
                    seed=seed + 2 * iterations + attempt,
                )
                tour = [single.index(i) for i in found.tour]
                if found.tour and _reduced(adjusted, tour) - mu[g] > EPS:
                    added += add(g, tour)
                    break
        if added:
            continue
        # the search finds no tour: the exact engine finds one (mostly long before it can
        # prove there is none, hence the short limit; lifted when it finds nothing, as the
        # proof is then what is left) or bounds every group
        exact_calls += len(pricing)
        value, found, solved = lagrangian_bound(
            instance, fleet, pi, deadline=deadline, seed=seed, time_limit=exact_time
        )
        for g, tour in enumerate(found):
            if tour is not None and _reduced(adjusted, tour) - mu[g] > EPS:
                added += add(g, tour)
        bound = min(bound, value)
        if not added:
            if solved:
                converged = proven(value, fixed + lp)
                break
            exact_time = None
        else:
            exact_time = first_exact
    # the integer master gets up to a second past the deadline (at most half the time the
    # columns had): in 0.1 s HiGHS found no plan over p4.2.r's 1 100 columns
    floor = min(1.0, 0.5 * (deadline - began))
    plan, score = _best_plan(
        master, columns, groups, fleet, fixed, min(5.0, max(floor, deadline - clock()))
    )
    stats = {
        "iterations": iterations,
        "columns": len(columns),
        "exact_pricing": exact_calls,
    }
    return ColumnBound(
        bound=float(bound),
        lp=float(fixed + lp),
        converged=converged,
        tours=plan,
        score=score,
        stats=stats,
    )


def lagrangian_bound(
    instance: Instance,
    fleet: Fleet,
    pi: np.ndarray,
    *,
    deadline: float,
    seed: int = 0,
    time_limit: float | None = None,
) -> tuple[float, list[list[int] | None], bool]:
    """The bound of the location rows relaxed with multipliers ``pi >= 0`` (one per
    optional location, in :meth:`Fleet.optional` order).

    Each group's pricing problem is solved by the exact engine for at most ``time_limit``
    seconds and until ``deadline``; its bound counts also when it stops early (``inf`` if
    one gets no time). Returns ``(bound, tours, solved)``: ``tours`` holds the best tour of
    each group's problem (instance indices, ``None`` where there is none), ``solved``
    whether every one was proven optimal.
    """
    from cachetraj.solvers.exact import solve_exact

    optional = np.asarray(fleet.optional(instance), dtype=np.int64)
    pi = np.asarray(pi, dtype=float)
    if len(pi) != len(optional) or (pi < 0).any():
        raise ValueError("pi needs one value >= 0 per optional location")
    adjusted = np.zeros(instance.n)
    adjusted[optional] = np.maximum(instance.scores[optional] - pi, 0.0)
    value = float(instance.scores[sorted(fleet.ends())].sum() + pi.sum())
    groups = fleet.identical_groups()
    tours: list[list[int] | None] = [None] * len(groups)
    solved = True
    for g, group in enumerate(groups):
        single = fleet.instance_of(instance, group[0])
        left = deadline - clock()
        if left <= 0:
            return np.inf, tours, False
        limit = left if time_limit is None else min(left, time_limit)
        found = solve_exact(
            single.with_scores(adjusted), time_limit=limit, seed=seed, progress=None
        )
        if found.status == "infeasible":
            continue
        solved = solved and found.status == "optimal"
        tours[g] = [single.index(i) for i in found.tour] if found.tour else None
        upper = np.inf if found.bound is None else float(found.bound)
        value += len(group) * max(0.0, upper)
    return value, tours, solved


def _group_of(groups: list[list[int]], k: int) -> int:
    return next(g for g, members in enumerate(groups) if k in members)


def _reduced(adjusted: np.ndarray, tour: Sequence[int]) -> float:
    # a tour's score less the location duals (each location once)
    return float(adjusted[sorted(set(tour))].sum())


class _Master:
    """The set-packing LP in HiGHS, minimising the negated scores (so the duals of its
    ``<=`` rows are ``<= 0``; ``pi`` is their negation)."""

    def __init__(self, locations: int, sizes: Sequence[int]) -> None:
        self.locations = locations
        self.highs = highspy.Highs()
        self.highs.setOptionValue("output_flag", False)
        rows = locations + len(sizes)
        upper = np.concatenate([np.ones(locations), np.asarray(sizes, dtype=float)])
        self.highs.addRows(
            rows,
            np.full(rows, -highspy.kHighsInf),
            upper,
            0,
            np.zeros(rows, dtype=np.int32),
            np.array([], dtype=np.int32),
            np.array([], dtype=float),
        )
        self.count = 0
        self.groups = len(sizes)

    def add(self, group: int, rows: Sequence[int], score: float) -> None:
        index = np.array([*rows, self.locations + group], dtype=np.int32)
        self.highs.addCol(-score, 0.0, highspy.kHighsInf, len(index), index, np.ones(len(index)))
        self.count += 1

    def solve(self) -> tuple[float, np.ndarray, np.ndarray]:
        """``(value, pi, mu)``: the LP value (scores) and the duals, clipped at 0."""
        if self.count == 0:
            return 0.0, np.zeros(self.locations), np.zeros(self.groups)
        self.highs.run()
        dual = -np.asarray(self.highs.getSolution().row_dual)
        dual = np.maximum(dual, 0.0)
        value = -self.highs.getInfo().objective_function_value
        return float(value), dual[: self.locations], dual[self.locations :]

    def integer(self, time_limit: float) -> np.ndarray | None:
        """The master in integers (``l`` binary) within ``time_limit``: the chosen columns'
        values, or ``None`` without a solution."""
        lp = self.highs.getLp()
        mip = highspy.Highs()
        mip.setOptionValue("output_flag", False)
        mip.setOptionValue("time_limit", max(0.01, time_limit))
        lp.integrality_ = [highspy.HighsVarType.kInteger] * lp.num_col_
        mip.passModel(lp)
        mip.changeColsBounds(
            lp.num_col_,
            np.arange(lp.num_col_, dtype=np.int32),
            np.zeros(lp.num_col_),
            np.ones(lp.num_col_),
        )
        mip.run()
        if mip.getInfo().primal_solution_status != 2:
            return None
        return np.asarray(mip.getSolution().col_value)


def _best_plan(
    master: _Master,
    columns: list[tuple[int, list[int]]],
    groups: list[list[int]],
    fleet: Fleet,
    fixed: float,
    time_limit: float,
) -> tuple[list[list[int]] | None, float]:
    # the integer master: at most |g| disjoint tours per group, handed to its UAVs in order
    if not columns:
        return None, -np.inf
    values = master.integer(time_limit)
    if values is None:
        return None, -np.inf
    tours: list[list[int] | None] = [None] * fleet.size
    free = [list(g) for g in groups]
    score = fixed
    for value, (g, tour) in zip(values, columns, strict=True):
        if value > 0.5 and free[g]:
            tours[free[g].pop(0)] = tour
    for k, uav in enumerate(fleet.uavs):
        if tours[k] is None:
            tours[k] = [uav.start, uav.end]
    score += float(-np.dot(values.round(), master.highs.getLp().col_cost_))
    return [list(t) for t in tours], score
