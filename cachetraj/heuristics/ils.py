"""``heuristic``: iterated local search for the orienteering problem (closed tours and paths).

Each iteration perturbs the current tour (removes a random segment or random locations,
then repairs it by noisy ratio insertion that keeps the removed locations out; or, in a
share :data:`LOOSEN` of the iterations, fills it up to a randomly loosened budget and cuts
it back) and descends to a local optimum of
:func:`~cachetraj.heuristics.local_search.improve` (insertion, 2-opt, Or-opt, exchanges).
A tour replaces the current one if its score is within :data:`ACCEPT` of the best
(record-to-record travel); after a run of iterations without a new best the search
restarts, alternately from the best tour and from a noisy construction. Perturbations grow
with the number of iterations since the last new best, up to the whole tour. The search is
compiled (:mod:`cachetraj.jit`): an iteration at 80 locations costs tens of microseconds.

Determinism: every random choice comes from a generator seeded by ``seed``, so the same seed
and the same number of iterations give the same tour. A wall-clock limit makes the
number of iterations depend on the machine; pass ``max_iterations`` (tests do) for a result
that depends on the seed alone.
"""

from __future__ import annotations

import time
from collections.abc import Hashable, Sequence

import numpy as np

from cachetraj.check import check
from cachetraj.errors import InputError, TourError
from cachetraj.heuristics import tour_ops
from cachetraj.heuristics.greedy import shortest_start
from cachetraj.heuristics.local_search import improve, open_mask
from cachetraj.heuristics.tour_ops import TourData
from cachetraj.instance import BUDGET_TOL, Instance
from cachetraj.jit import integer, jit, new_state, now, uniform
from cachetraj.result import Result

#: Time limit when none is given (and no iteration budget either).
DEFAULT_TIME_LIMIT = 0.5
#: Above this many locations the dense-matrix search gives way to :mod:`.large`.
DENSE_LIMIT = 1500
#: Iterations without a new best before each restart.
RESTART_AFTER = 40
#: Iterations without a new best over which the largest perturbation grows to the tour.
GROW_OVER = 30
#: Record-to-record acceptance: a tour within this fraction of the best score may replace
#: the current one.
ACCEPT = 0.97
#: Relative noise on the insertion ratios when a perturbed tour is repaired.
NOISE = 0.3
#: Relative noise on the insertion ratios of a fresh restart.
FRESH_NOISE = 0.6
#: Share of perturbations that pass through a looser budget instead of removing locations.
LOOSEN = 0.3
#: Largest relative budget increase of such a perturbation.
LOOSEN_MAX = 0.2


def heuristic(
    instance: Instance,
    *,
    time_limit: float | None = None,
    seed: int = 0,
    max_iterations: int | None = None,
    initial: Sequence[Hashable] | None = None,
    large: bool | None = None,
) -> Result:
    """Best tour found by iterated local search within the time or iteration budget.

    Parameters
    ----------
    instance
        The instance (closed tour or path).
    time_limit
        Wall-clock seconds. ``None``: :data:`DEFAULT_TIME_LIMIT`, or no limit if
        ``max_iterations`` is given.
    seed
        Seed of every random choice.
    max_iterations
        Number of perturbation rounds (``None``: until the time limit).
    initial
        A feasible tour (location ids, start to end) to start from, e.g. the tour of an
        earlier solve with other scores; by default the empty tour, which the first descent fills
        by ratio insertion as the paper's greedy (added-time utility) does, and improves.
        Not used by the large-instance search.
    large
        Use the candidate-list search of :mod:`.large` (no dense matrix; needs coordinates).
        ``None``: when the instance has coordinates and more than :data:`DENSE_LIMIT`
        locations.

    Returns
    -------
    Result
        Status ``feasible`` (no bound), or ``infeasible`` if even ``(start, end)`` is over the
        budget. ``stats`` holds the iterations run and the one that found the best tour.
    """
    began = time.perf_counter()
    if time_limit is None and max_iterations is None:
        time_limit = DEFAULT_TIME_LIMIT
    deadline = np.inf if time_limit is None else began + time_limit
    if large is None:
        large = instance.n > DENSE_LIMIT and instance.coords is not None
    if large:
        from cachetraj.heuristics.large import large_heuristic

        return large_heuristic(
            instance, deadline=deadline, seed=seed, max_iterations=max_iterations, began=began
        )
    t = _initial_tour(instance, initial)
    if t is None:
        return Result.infeasible("heuristic", runtime_s=time.perf_counter() - began)
    data = TourData.of(instance.times, instance.scores, instance.budget)
    best, iterations, found = search(data, t, np.random.default_rng(seed), deadline, max_iterations)
    return Result.from_indices(
        instance,
        best,
        method="heuristic",
        status="feasible",
        runtime_s=time.perf_counter() - began,
        stats={"iterations": iterations, "best_iteration": found},
    )


def search(
    data: TourData,
    t: np.ndarray,
    rng: np.random.Generator,
    deadline: float,
    max_iterations: int | None,
) -> tuple[np.ndarray, int, int]:
    """Iterated local search from tour ``t``: ``(best tour, iterations run, best iteration)``.

    The search itself is compiled; ``rng`` only seeds it.
    """
    n = len(data.scores)
    best = tour_ops.buffer(t, n)
    m, iterations, found = _search(
        data.problem(),
        data.budget + BUDGET_TOL,
        best,
        len(t),
        new_state(int(rng.integers(2**63 - 1))),
        float(deadline),
        -1 if max_iterations is None else int(max_iterations),
    )
    return best[:m].copy(), int(iterations), int(found)


@jit
def _search(problem, limit, t, m, state, deadline, max_iterations):
    # the best tour is left in t[:m]; returns (m, iterations, best iteration)
    times, _, scores, _ = problem
    work = tour_ops.workspace(len(scores))
    ceiling = 0.0
    for s in scores:
        if s > 0:
            ceiling += s
    start = t[:m].copy()
    current = t.copy()
    cm = improve(problem, limit, current, m, deadline, work, state)
    t[:] = current
    m, best_score = cm, tour_ops.score(scores, current, cm)
    best_length = tour_ops.length(times, t, m)
    candidate = np.empty_like(t)
    found, stale, iteration = 0, 0, 0
    while max_iterations < 0 or iteration < max_iterations:
        if now() >= deadline or not open_mask(scores, t, m).any():
            break  # out of time, or every location with a score is on the tour
        iteration += 1
        candidate[:] = current
        km = _perturb_and_repair(problem, limit, candidate, cm, stale, deadline, work, state)
        key_score = tour_ops.score(scores, candidate, km)
        if key_score >= ACCEPT * best_score - tour_ops.EPS:
            current[:] = candidate
            cm = km
        key_length = tour_ops.length(times, candidate, km)
        if _better(key_score, key_length, best_score, best_length):
            t[:] = candidate
            m, best_score, best_length = km, key_score, key_length
            found, stale = iteration, 0
            if best_score >= ceiling - tour_ops.EPS:
                break
        else:
            stale += 1
            if stale % RESTART_AFTER == 0:
                # alternately back to the best tour and afresh from a noisy construction
                if (stale // RESTART_AFTER) % 2:
                    cm = _fresh_start(problem, limit, start, current, deadline, work, state)
                else:
                    current[:] = t
                    cm = m
    return m, iteration, found


@jit
def _perturb_and_repair(problem, limit, t, m, stale, deadline, work, state):
    times, _, scores, _ = problem
    if uniform(state) < LOOSEN:
        return _loosen_and_repair(problem, limit, t, m, deadline, work, state)
    interior = m - 2
    out = np.zeros(len(scores), np.bool_)
    if interior > 0:
        most = max(1, min(interior, 1 + interior * min(stale, GROW_OVER) // GROW_OVER))
        size = integer(state, 1, most + 1)
        if uniform(state) < 0.5:
            first = integer(state, 1, interior - size + 2)
            for p in range(first, first + size):
                out[t[p]] = True
        else:
            positions = np.arange(1, interior + 1)
            for k in range(size):  # a partial shuffle: size distinct positions
                r = integer(state, k, interior)
                positions[k], positions[r] = positions[r], positions[k]
                out[t[positions[k]]] = True
        kept = 1
        for p in range(1, m):
            if not out[t[p]]:
                t[kept] = t[p]
                kept += 1
        m = kept
    open_ = open_mask(scores, t, m) & ~out
    slack = limit - tour_ops.length(times, t, m)
    m, _ = tour_ops.insert_greedily(times, scores, t, m, open_, slack, NOISE, state)
    return improve(problem, limit, t, m, deadline, work, state)


@jit
def _loosen_and_repair(problem, limit, t, m, deadline, work, state):
    # Strategic oscillation: the local optimum of a budget up to LOOSEN_MAX larger may take
    # in a far region worth more than the cheap locations near the route; cutting it back
    # to the budget by lowest score per saved time keeps that region if it pays. Removal
    # moves alone cannot get there: every step that drops cheap locations loses score.
    times, _, scores, _ = problem
    looser = limit * (1 + uniform(state) * LOOSEN_MAX)
    m = improve(problem, looser, t, m, deadline, work, state)
    m = tour_ops.drop_until_fits(times, scores, t, m, limit)
    return improve(problem, limit, t, m, deadline, work, state)


@jit
def _fresh_start(problem, limit, start, t, deadline, work, state):
    # the tour emptied (but for the start-to-end path it began with), refilled with noise
    times, _, scores, _ = problem
    first, last = start[0], start[len(start) - 1]
    if times[first, last] <= limit:
        t[0], t[1] = first, last
        m = 2
    else:
        m = len(start)
        t[:m] = start
    open_ = open_mask(scores, t, m)
    slack = limit - tour_ops.length(times, t, m)
    m, _ = tour_ops.insert_greedily(times, scores, t, m, open_, slack, FRESH_NOISE, state)
    return improve(problem, limit, t, m, deadline, work, state)


@jit
def _better(score, length, best_score, best_length):
    # a higher score, or the same score on a shorter tour (round-off is no improvement)
    if abs(score - best_score) > tour_ops.EPS:
        return score > best_score
    return length < best_length - tour_ops.EPS


def _initial_tour(instance: Instance, initial: Sequence[Hashable] | None) -> np.ndarray | None:
    if initial is None:
        tour = shortest_start(instance)
        return None if tour is None else np.array(tour)
    try:
        check(instance, list(initial))
    except TourError as error:
        raise InputError(f"the initial tour is not feasible: {error}", field="initial") from None
    return np.array([instance.index(location) for location in initial])
