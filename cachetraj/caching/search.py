"""``joint``: iterated search over caches, each tour planned by the compiled UTD search.

The current pair ``(tour, cache)`` is perturbed on the cache side: the locations the cache
is chosen for are the tour's, with a random share of them dropped and some unvisited ones
that some tour can reach added (more of both the longer no new best has been found); the
cache is the exact knapsack for those locations. The tour is then re-planned for the
rewards of that cache by a short run of the iterated local search
(:func:`cachetraj.heuristics.ils.search`) that starts from the current tour, and the cache
re-chosen for the new tour (exact knapsack), once more re-planning the tour if the cache
changed. A pair replaces the current one if its reward is within :data:`ACCEPT` of the
best (record-to-record travel); after :data:`RESTART_AFTER` rounds without a new best the
search returns to the best pair.

Starts: the tour planned as if every file were on board, with its best cache, and the
most-popular cache with its tour (so the result is never below the ``most-popular``
baseline run with the same tour search). Each start's tour search takes at most
:data:`START_SHARE` of the time limit and each round's :data:`ROUND_SHARE`, so that large
instances see rounds too; where :func:`cachetraj.caching.large.is_large` says so (thousands
of locations, millions of location-file pairs) the sparse path's alternation
(:func:`cachetraj.caching.large.large_alternating`) runs instead. Every reward is computed exactly
(:meth:`Catalogue.reward`); the result's pair passes the checker.

With delivery time each tour search runs on the matrix that folds the cache's delivery into
the hover times (:func:`cachetraj.caching.delivery.folded`), from the current tour shortened
until it carries that cache (:func:`~cachetraj.caching.delivery.fit_tour`), and every cache
for a tour fits the minutes the tour leaves; the starts' caches (every file, the most popular)
and the perturbed ones are first cut to what the shortest tour can deliver.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from cachetraj.caching import delivery
from cachetraj.caching.catalogue import Catalogue, check_alignment
from cachetraj.caching.knapsack import best_cache
from cachetraj.caching.large import is_large, large_alternating
from cachetraj.caching.planning import cache_for_tour, caching_result, deliverable, popular_cache
from cachetraj.heuristics.greedy import shortest_start
from cachetraj.heuristics.ils import warm_up, work_budget
from cachetraj.heuristics.search import search
from cachetraj.heuristics.tour_ops import TourData
from cachetraj.instance import Instance
from cachetraj.paths import reachable
from cachetraj.result import Result

#: Time limit when none is given.
DEFAULT_TIME_LIMIT = 1.0
#: Record-to-record acceptance on the reward.
ACCEPT = 0.99
#: Rounds without a new best before the search returns to the best pair.
RESTART_AFTER = 30
#: Tour searches of the two starts run this many times ``tour_iterations``.
START_ITERATIONS = 10
#: Largest share of the time limit for each start's tour search, and for a round's.
START_SHARE = 0.2
ROUND_SHARE = 0.05
#: Share of the time limit kept for the last tour search, on the best pair's cache.
POLISH_SHARE = 0.2


def joint(
    instance: Instance,
    catalogue: Catalogue,
    *,
    time_limit: float | None = None,
    seed: int = 0,
    tour_iterations: int = 30,
    max_rounds: int | None = None,
) -> Result:
    """Tour and cache by iterated cache perturbation and tour search (module docstring).

    Parameters
    ----------
    instance, catalogue
        The problem.
    time_limit
        Wall-clock seconds of the search (loading the compiled code is not counted; it is
        reported as ``stats["load_s"]``). ``None``: :data:`DEFAULT_TIME_LIMIT`, or no limit
        if ``max_rounds`` is given.
    seed
        Seed of every random choice: the same seed and ``max_rounds`` give the same pair.
    tour_iterations
        Iterations of the local search per tour re-plan.
    max_rounds
        Rounds of perturbation (``None``: until the time limit, or as many as the enclosing
        :func:`cachetraj.heuristics.ils.work_limit` allows, which then replaces the time
        limit).

    Returns
    -------
    Result
        Status ``feasible`` (no bound) or ``infeasible``; ``stats``: rounds, best_round,
        load_s.
    """
    if is_large(instance, catalogue):
        # thousands of locations or millions of pairs: the sparse path's alternation, whose
        # tour search needs no dense matrix and whose rounds are few and long
        result = large_alternating(instance, catalogue, time_limit=time_limit, seed=seed)
        return dataclasses.replace(result, method="joint")
    load_s = warm_up()
    began = time.perf_counter()
    check_alignment(instance, catalogue)
    if max_rounds is None and work_budget() is not None:
        # a work limit: rounds instead of wall time, so the pair depends on the seed alone
        max_rounds, time_limit = work_budget(), None
    if time_limit is None and max_rounds is None:
        time_limit = DEFAULT_TIME_LIMIT
    deadline = np.inf if time_limit is None else began + time_limit
    # a share of the time per tour search, so that large instances still see rounds
    start_slice = np.inf if time_limit is None else START_SHARE * time_limit
    round_slice = np.inf if time_limit is None else ROUND_SHARE * time_limit
    first = shortest_start(instance)
    if first is None:
        return Result.infeasible("joint", runtime_s=time.perf_counter() - began)
    rng = np.random.default_rng(seed)
    times, budget = instance.times, instance.budget
    fixed = {instance.start, instance.end}
    optional = np.array([i for i in np.flatnonzero(reachable(instance)) if i not in fixed])

    empty = np.array(first)

    def plan(
        cache: list[int], tour: np.ndarray, start: bool = False, polish: bool = False
    ) -> np.ndarray:
        rewards = catalogue.location_rewards(cache)
        if catalogue.has_delivery:
            carrying = delivery.folded(instance, catalogue, cache)  # the caches are deliverable
            tour = np.array(delivery.fit_tour(carrying, rewards, tour))
            if not carrying.fits(tour.tolist()):  # a direct hop longer than a detour
                tour = empty
            data = TourData.of(carrying.times, rewards, carrying.budget)
        else:
            data = TourData.of(times, rewards, budget)
        iterations = START_ITERATIONS * tour_iterations if start or polish else tour_iterations
        if polish:  # the rest of the time, if there is a time limit
            until, iterations = deadline, (iterations if time_limit is None else None)
        else:
            until = min(deadline, time.perf_counter() + (start_slice if start else round_slice))
        return search(data, tour, rng, until, iterations)[0]

    def pair(tour: np.ndarray) -> tuple[np.ndarray, list[int], float]:
        cache = cache_for_tour(catalogue, tour.tolist(), instance)
        return tour, cache, catalogue.reward(tour.tolist(), cache)

    everything = deliverable(instance, catalogue, list(range(catalogue.n_files)), first)
    popular = popular_cache(catalogue, instance)
    # the starts get longer searches: the baseline's tour should be as good as its own
    popular_tour = plan(popular, empty, start=True)
    candidates = [
        pair(plan(everything, empty, start=True)),
        pair(popular_tour),
        (popular_tour, popular, catalogue.reward(popular_tour.tolist(), popular)),
    ]
    best = max(candidates, key=lambda c: c[2])
    current = best
    rounds = best_round = stale = 0
    rounds_end = deadline - POLISH_SHARE * time_limit if time_limit is not None else np.inf
    while time.perf_counter() < rounds_end and (max_rounds is None or rounds < max_rounds):
        rounds += 1
        stale += 1
        tour = current[0]
        strength = min(1.0, 0.1 + stale / RESTART_AFTER)
        on_tour = np.unique(tour)
        keep = on_tour[rng.random(len(on_tour)) >= 0.3 * strength]
        outside = np.setdiff1d(optional, on_tour)
        extra = outside[
            rng.random(len(outside)) < 0.3 * strength * len(on_tour) / max(1, len(outside))
        ]
        # chosen for a set of locations, not a tour: by the capacity alone, then deliverable
        values = catalogue.file_values(np.concatenate([keep, extra]).tolist())
        chosen = best_cache(values, catalogue.sizes, catalogue.capacity)
        cache = deliverable(instance, catalogue, chosen, first)
        tour, cache_again, reward = pair(plan(cache, tour))
        if cache_again != cache:
            tour, cache_again, reward = pair(plan(cache_again, tour))
        if reward > best[2] * (1 + 1e-12):
            best, best_round, stale = (tour, cache_again, reward), rounds, 0
        if reward >= ACCEPT * best[2]:
            current = (tour, cache_again, reward)
        if stale and stale % RESTART_AFTER == 0:
            current = best
    # the rounds' tour searches are short: the best cache's tour gets a start's search
    # from the best tour, so a cache the rounds settle on early is not left with a weaker
    # tour than the most-popular baseline's full search gives it
    polished = pair(plan(best[1], best[0], polish=True))
    if polished[2] > best[2] * (1 + 1e-12):
        best = polished
    return caching_result(
        instance,
        catalogue,
        best[0].tolist(),
        best[1],
        method="joint",
        status="feasible",
        began=began,
        stats={"rounds": rounds, "best_round": best_round, "load_s": load_s},
    )
