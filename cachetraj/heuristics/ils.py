"""``heuristic``: iterated local search for the orienteering problem (closed tours and paths).

Each iteration perturbs the current tour (removes a random segment or random locations,
then repairs it by noisy ratio insertion that keeps the removed locations out; or, in a
share :data:`LOOSEN` of the iterations, fills it up to a randomly loosened budget and cuts
it back) and descends to a local optimum of
:func:`~cachetraj.heuristics.local_search.improve` (insertion, 2-opt, Or-opt, exchanges).
A tour replaces the current one if its score is within :data:`ACCEPT` of the best
(record-to-record travel); after a run of iterations without a new best the search
restarts, alternately from the best tour and from a noisy construction. Perturbations grow
with the number of iterations since the last new best, up to the whole tour. Every move is
priced in one numpy pass over the tour's submatrix (:mod:`.tour_ops`).

Determinism: every random choice comes from ``numpy.random.default_rng(seed)``, so the same
seed and the same number of iterations give the same tour. A wall-clock limit makes the
number of iterations depend on the machine; pass ``max_iterations`` (tests do) for a result
that depends on the seed alone.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Hashable, Sequence

import numpy as np

from cachetraj.check import check
from cachetraj.errors import InputError, TourError
from cachetraj.heuristics import tour_ops
from cachetraj.heuristics.greedy import greedy_tour
from cachetraj.heuristics.local_search import improve, open_mask
from cachetraj.heuristics.tour_ops import TourData
from cachetraj.instance import Instance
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
    **_,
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
        earlier solve with other scores; by default the paper's greedy (added-time utility).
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
    """Iterated local search from tour ``t``: ``(best tour, iterations run, best iteration)``."""
    ceiling = float(data.scores[data.scores > 0].sum())
    current = improve(data, t, deadline)
    current_key = _key(data, current)
    best, best_key, found = current, current_key, 0
    stale = 0
    iteration = 0
    while max_iterations is None or iteration < max_iterations:
        if time.perf_counter() >= deadline or not open_mask(data, best).any():
            break  # out of time, or every location with a score is on the tour
        iteration += 1
        candidate = _perturb_and_repair(data, current, rng, stale, deadline)
        key = _key(data, candidate)
        if key[0] >= ACCEPT * best_key[0] - tour_ops.EPS:
            current, current_key = candidate, key
        if _better(key, best_key):
            best, best_key, found, stale = candidate, key, iteration, 0
            if best_key[0] >= ceiling - tour_ops.EPS:
                break
        else:
            stale += 1
            if stale % RESTART_AFTER == 0:
                # alternately back to the best tour and afresh from a noisy construction
                if (stale // RESTART_AFTER) % 2:
                    current = _fresh_start(data, t, rng, deadline)
                    current_key = _key(data, current)
                else:
                    current, current_key = best, best_key
    return best, iteration, found


def _perturb_and_repair(
    data: TourData, t: np.ndarray, rng: np.random.Generator, stale: int, deadline: float
) -> np.ndarray:
    interior = len(t) - 2
    if rng.random() < LOOSEN:
        return _loosen_and_repair(data, t, rng, deadline)
    if interior > 0:
        most = max(1, min(interior, 1 + interior * min(stale, GROW_OVER) // GROW_OVER))
        size = int(rng.integers(1, most + 1))
        if rng.random() < 0.5:
            first = int(rng.integers(1, interior - size + 2))
            removed = np.arange(first, first + size)
        else:
            removed = 1 + rng.choice(interior, size=size, replace=False)
        keep = np.ones(len(t), dtype=bool)
        keep[removed] = False
        kept, out = t[keep], t[removed]
    else:
        kept, out = t, np.array([], dtype=int)
    open_ = open_mask(data, kept)
    open_[out] = False
    repaired, _ = tour_ops.insert_greedily(data, kept, open_, noise=NOISE, rng=rng)
    return improve(data, repaired, deadline)


def _loosen_and_repair(
    data: TourData, t: np.ndarray, rng: np.random.Generator, deadline: float
) -> np.ndarray:
    # Strategic oscillation: the local optimum of a budget up to LOOSEN_MAX larger may take
    # in a far region worth more than the cheap locations near the route; cutting it back
    # to the budget by lowest score per saved time keeps that region if it pays. Removal
    # moves alone cannot get there: every step that drops cheap locations loses score.
    looser = data.budget * (1 + rng.uniform(0, LOOSEN_MAX))
    wide = improve(dataclasses.replace(data, budget=looser), t, deadline)
    return improve(data, tour_ops.drop_until_fits(data, wide), deadline)


def _fresh_start(
    data: TourData, t: np.ndarray, rng: np.random.Generator, deadline: float
) -> np.ndarray:
    # the tour emptied (but for the start-to-end path it began with), refilled with noise
    empty = np.array([t[0], t[-1]]) if data.times[t[0], t[-1]] <= data.budget else t
    repaired, _ = tour_ops.insert_greedily(
        data, empty, open_mask(data, empty), noise=FRESH_NOISE, rng=rng
    )
    return improve(data, repaired, deadline)


def _key(data: TourData, t: np.ndarray) -> tuple[float, float]:
    # a tour repeats no location but the start of a closed one
    distinct = t[:-1] if t[0] == t[-1] else t
    return float(data.scores[distinct].sum()), tour_ops.length(data, t)


def _better(a: tuple[float, float], b: tuple[float, float]) -> bool:
    # a higher score, or the same score on a shorter tour (round-off is no improvement)
    if abs(a[0] - b[0]) > tour_ops.EPS:
        return a[0] > b[0]
    return a[1] < b[1] - tour_ops.EPS


def _initial_tour(instance: Instance, initial: Sequence[Hashable] | None) -> np.ndarray | None:
    if initial is None:
        tour = greedy_tour(instance, per_total_time=False)
        return None if tour is None else np.array(tour)
    try:
        check(instance, list(initial))
    except TourError as error:
        raise InputError(f"the initial tour is not feasible: {error}", field="initial") from None
    return np.array([instance.index(location) for location in initial])
