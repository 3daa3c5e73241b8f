"""The iterated local search core behind ``heuristic`` (dense matrix) and the polishing of
:mod:`.large`: compiled perturbation, repair and descent rounds on a :class:`TourData`.

See :mod:`.ils` for the method (the perturbations, the acceptance, the restarts).
"""

from __future__ import annotations

import threading

import numpy as np

from cachetraj.heuristics import tour_ops
from cachetraj.heuristics.local_search import improve, open_mask
from cachetraj.heuristics.tour_ops import TourData
from cachetraj.instance import BUDGET_TOL
from cachetraj.jit import integer, jit, jit_nogil, new_state, now, uniform

#: Iterations without a new best before each restart.
RESTART_AFTER = 40
#: Iterations without a new best over which the largest perturbation grows to the tour ...
GROW_OVER = 30
#: ... or to this many locations, if fewer. Repairing a perturbation costs about its size,
#: and one that takes out most of a tour of 100-200 locations rarely leads back above it:
#: on OPLib at 200-400 nodes with 1 s (52 instances x 4 seeds) the mean gap fell from 0.88 %
#: unbounded to 0.71 % (0.80 % with 60, 0.98 % with 15); below 200 nodes 0.079 -> 0.041 %.
PERTURB_MAX = 30
#: Record-to-record acceptance: a tour within this fraction of the best score since the
#: last restart may replace the current one.
ACCEPT = 0.97
#: Relative noise on the insertion ratios when a perturbed tour is repaired.
NOISE = 0.3
#: Relative noise on the insertion ratios of a fresh restart.
FRESH_NOISE = 0.6
#: Share of perturbations that pass through a looser budget instead of removing locations.
LOOSEN = 0.3
#: Largest relative budget increase of such a perturbation.
LOOSEN_MAX = 0.4
#: Share of those cut back first by the cheapest run of consecutive locations that fits
#: (:func:`~.tour_ops.drop_cheapest_stretch`), then by lowest score per saved time. On
#: OPLib at 200-400 nodes (52 instances x 8 seeds, 1 000 iterations each) the mean gap
#: went from 0.961 % (none) to 0.782 % (0.25), 0.823 % (0.5) and 0.975 % (all).
STRETCH = 0.25
#: Share of perturbations that insert a chain of nearby unvisited locations.
CHAIN = 0.2
#: Largest number of locations in such a chain.
CHAIN_MAX = 4
#: The second start tour comes down to the budget from this much over it ...
SHRINK_FROM = 0.5
#: ... in this many steps.
SHRINK_STEPS = 5


def search(
    data: TourData,
    t: np.ndarray,
    rng: np.random.Generator,
    deadline: float,
    max_iterations: int | None,
    workers: int = 1,
) -> tuple[np.ndarray, int, int]:
    """Iterated local search from tour ``t``: ``(best tour, iterations run, best iteration)``.

    The search itself is compiled; ``rng`` only seeds it. With ``workers > 1``, as many
    searches with their own seeds run in threads (the compiled code releases the GIL), each
    with the whole deadline and ``max_iterations``; the best tour wins (the first of equals,
    so the result depends on the seed alone), and the iterations are their sum.
    """
    seeds = [int(seed) for seed in rng.integers(2**63 - 1, size=workers)]
    tours = [tour_ops.buffer(t, len(data.scores)) for _ in seeds]
    outcomes: list[tuple[int, int, int]] = [(0, 0, 0)] * workers
    errors: list[BaseException] = []

    def run(k: int) -> None:
        try:
            outcomes[k] = _search(
                data.problem(),
                data.budget + BUDGET_TOL,
                tours[k],
                len(t),
                new_state(seeds[k]),
                float(deadline),
                -1 if max_iterations is None else int(max_iterations),
            )
        except BaseException as error:  # raised in the caller's thread, after the others end
            errors.append(error)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(1, workers)]
    for thread in threads:
        thread.start()
    run(0)
    for thread in threads:
        thread.join()
    if errors:
        raise errors[0]
    # the search's own comparison: a higher score, or the same on a shorter tour; ties
    # stay with the first worker
    value = [
        (tour_ops.score(data.scores, tour, m), tour_ops.length(data.times, tour, m))
        for tour, (m, _, _) in zip(tours, outcomes, strict=True)
    ]
    winner = 0
    for k in range(1, workers):
        if _better(*value[k], *value[winner]):
            winner = k
    m, _, found = outcomes[winner]
    iterations = sum(outcome[1] for outcome in outcomes)
    return tours[winner][:m].copy(), int(iterations), int(found)


@jit_nogil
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
    shrunk = t.copy()
    sm = _shrink(problem, limit, shrunk, m, deadline, work, state)
    if _better(
        tour_ops.score(scores, shrunk, sm),
        tour_ops.length(times, shrunk, sm),
        tour_ops.score(scores, current, cm),
        tour_ops.length(times, current, cm),
    ):
        current[:] = shrunk
        cm = sm
    t[:] = current
    m, best_score = cm, tour_ops.score(scores, current, cm)
    best_length = tour_ops.length(times, t, m)
    candidate = np.empty_like(t)
    found, stale, iteration = 0, 0, 0
    # record-to-record against the best of this run (since the last restart), not the
    # best overall: a fresh start's tours are rarely within ACCEPT of the best, and it
    # could not climb from its first local optimum
    run_score = best_score
    while max_iterations < 0 or iteration < max_iterations:
        if now() >= deadline or not open_mask(scores, t, m).any():
            break  # out of time, or every location with a score is on the tour
        iteration += 1
        candidate[:] = current
        km = _perturb_and_repair(problem, limit, candidate, cm, stale, deadline, work, state)
        key_score = tour_ops.score(scores, candidate, km)
        if key_score >= ACCEPT * run_score - tour_ops.EPS:
            current[:] = candidate
            cm = km
            run_score = max(run_score, key_score)
        key_length = tour_ops.length(times, candidate, km)
        if _better(key_score, key_length, best_score, best_length):
            t[:] = candidate
            m, best_score, best_length = km, key_score, key_length
            run_score = max(run_score, best_score)
            found, stale = iteration, 0
            if best_score >= ceiling - tour_ops.EPS:
                break
        else:
            stale += 1
            if stale % RESTART_AFTER == 0:
                # alternately back to the best tour and afresh from a noisy construction
                if (stale // RESTART_AFTER) % 2:
                    cm = _fresh_start(problem, limit, start, current, deadline, work, state)
                    run_score = tour_ops.score(scores, current, cm)
                else:
                    current[:] = t
                    cm = m
                    run_score = best_score
    return m, iteration, found


@jit
def _perturb_and_repair(problem, limit, t, m, stale, deadline, work, state):
    times, near, scores, _ = problem
    draw = uniform(state)
    if draw < LOOSEN:
        return _loosen_and_repair(problem, limit, t, m, deadline, work, state)
    if draw < LOOSEN + CHAIN:
        return _chain_and_repair(problem, limit, t, m, deadline, work, state)
    interior = m - 2
    out = np.zeros(len(scores), np.bool_)
    if interior > 0:
        grown = 1 + interior * min(stale, GROW_OVER) // GROW_OVER
        most = max(1, min(interior, PERTURB_MAX, grown))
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
    m, _ = tour_ops.insert_greedily(times, near, scores, t, m, open_, slack, NOISE, state)
    return improve(problem, limit, t, m, deadline, work, state)


@jit
def _chain_and_repair(problem, limit, t, m, deadline, work, state):
    # a location off the tour and its nearest unvisited neighbours, inserted as one path at
    # its cheapest hop, then the tour cut back by lowest score per saved time: a cluster
    # each of whose locations alone costs too much detour enters as a whole
    times, near, scores, _ = problem
    open_ = open_mask(scores, t, m)
    candidates = np.flatnonzero(open_)
    if len(candidates) == 0:
        return m
    c = candidates[integer(state, 0, len(candidates))]
    size = integer(state, 2, CHAIN_MAX + 1)
    chain = np.empty(size, np.int64)
    chain[0] = c
    open_[c] = False
    k = 1
    while k < size:
        last, nxt = chain[k - 1], -1
        for r in range(near.shape[1]):
            if open_[near[last, r]]:
                nxt = near[last, r]
                break
        if nxt < 0:
            break
        chain[k] = nxt
        open_[nxt] = False
        k += 1
    best, at, reverse = np.inf, -1, False
    for h in range(m - 1):
        a, b = t[h], t[h + 1]
        forward = times[a, chain[0]] + times[chain[k - 1], b] - times[a, b]
        backward = times[a, chain[k - 1]] + times[chain[0], b] - times[a, b]
        if forward < best:
            best, at, reverse = forward, h, False
        if backward < best:
            best, at, reverse = backward, h, True
    for q in range(k):
        m = tour_ops.insert_at(t, m, at + q, chain[k - 1 - q] if reverse else chain[q])
    m = tour_ops.drop_until_fits(times, scores, t, m, limit)
    return improve(problem, limit, t, m, deadline, work, state)


@jit
def _loosen_and_repair(problem, limit, t, m, deadline, work, state):
    # Strategic oscillation: the local optimum of a budget up to LOOSEN_MAX larger may take
    # in a far region worth more than the cheap locations near the route; cutting it back
    # to the budget by lowest score per saved time keeps that region if it pays. Removal
    # moves alone cannot get there: every step that drops cheap locations loses score.
    # Cutting one location at a time keeps the tour's shape; cutting the cheapest run of
    # consecutive ones first gives up a whole stretch for the new region.
    times, _, scores, _ = problem
    looser = limit * (1 + uniform(state) * LOOSEN_MAX)
    m = improve(problem, looser, t, m, deadline, work, state)
    if uniform(state) < STRETCH:
        m = tour_ops.drop_cheapest_stretch(times, scores, t, m, limit)
    m = tour_ops.drop_until_fits(times, scores, t, m, limit)
    return improve(problem, limit, t, m, deadline, work, state)


@jit
def _shrink(problem, limit, t, m, deadline, work, state):
    # The start tour's local optimum for budgets from SHRINK_FROM over the budget down to
    # it in SHRINK_STEPS even steps, each cut back to the next by lowest score per saved
    # time: the ratio insertion from a small tour fills the cheap locations near the start
    # first, and the large budget lets valuable far ones in before the budget is tight.
    times, _, scores, _ = problem
    for k in range(SHRINK_STEPS):
        level = limit * (1 + SHRINK_FROM * (SHRINK_STEPS - 1 - k) / (SHRINK_STEPS - 1))
        m = tour_ops.drop_until_fits(times, scores, t, m, level)
        m = improve(problem, level, t, m, deadline, work, state)
    return m


@jit
def _fresh_start(problem, limit, start, t, deadline, work, state):
    # the tour emptied (but for the start-to-end path it began with), refilled with noise
    times, near, scores, _ = problem
    first, last = start[0], start[len(start) - 1]
    if times[first, last] <= limit:
        t[0], t[1] = first, last
        m = 2
    else:
        m = len(start)
        t[:m] = start
    open_ = open_mask(scores, t, m)
    slack = limit - tour_ops.length(times, t, m)
    m, _ = tour_ops.insert_greedily(times, near, scores, t, m, open_, slack, FRESH_NOISE, state)
    return improve(problem, limit, t, m, deadline, work, state)


@jit
def _better(score, length, best_score, best_length):
    # a higher score, or the same score on a shorter tour (round-off is no improvement)
    if abs(score - best_score) > tour_ops.EPS:
        return score > best_score
    return length < best_length - tour_ops.EPS
