"""Heuristics for the joint problem: alternating tour/cache improvement, and the baselines.

alternating
    For a fixed tour the best cache is a 0/1 knapsack over files valued by the tour's
    demand-weighted popularity (solved exactly, :func:`~cachetraj.caching.knapsack.best_cache`);
    for a fixed cache every location's reward is fixed and the tour is a UTD problem (solved by
    a UTD method, ``tour_method``). The two steps alternate until the reward stops improving,
    from several starting caches: the most-popular cache, the cache best for the tour planned
    as if every file were on board, and random caches (seeded).
most-popular (the baseline without co-design)
    Cache the files of highest global request mass ``sum_i demand_i P[i, f]`` over *all*
    locations (an exact knapsack on that mass, so the best tour-agnostic cache), then plan the
    tour for the rewards that cache gives.
large instances
    Above :data:`cachetraj.caching.large.LARGE_CELLS` location-file pairs (or past the dense
    tour search's size) both hand over to :mod:`cachetraj.caching.large` (option ``large``).
greedy
    The same cache, with the tour planned by the paper's greedy: the analyst's simplest
    pipeline. With a cache that holds every file it is the UTD greedy on the scores
    ``demand_i sum_f P[i, f]``.
delivery time
    With a link rate every tour is planned with its cache's delivery folded into the hover
    times and every cache for a tour fits the minutes the tour leaves
    (:mod:`cachetraj.caching.planning`); a cache chosen without a tour (most popular, every
    file, random) is first cut to what the shortest tour can deliver.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from cachetraj.caching.catalogue import Catalogue, check_alignment
from cachetraj.caching.large import is_large, large_alternating, large_most_popular
from cachetraj.caching.planning import (
    cache_for_tour,
    caching_result,
    default_tour_method,
    deliverable,
    plan_tour,
    popular_cache,
)
from cachetraj.instance import Instance
from cachetraj.result import Result


def most_popular(
    instance: Instance,
    catalogue: Catalogue,
    *,
    time_limit: float | None = None,
    seed: int = 0,
    tour_method: str | None = None,
    method: str = "most-popular",
    large: bool | None = None,
) -> Result:
    """The baseline: most popular files first, then the tour (see the module docstring).

    Parameters
    ----------
    instance, catalogue
        The problem.
    time_limit, seed
        Passed to the tour method.
    tour_method
        UTD method planning the tour; default :func:`default_tour_method`.
    method
        Name recorded in the result.
    large
        Use :func:`cachetraj.caching.large.large_most_popular` (the whole time limit for
        one tour search); ``None``: when :func:`cachetraj.caching.large.is_large`.
    """
    began = time.perf_counter()
    check_alignment(instance, catalogue)
    if large or (large is None and is_large(instance, catalogue)):
        return large_most_popular(
            instance,
            catalogue,
            time_limit=time_limit,
            seed=seed,
            tour_method=tour_method,
            method=method,
        )
    tour_method = tour_method or default_tour_method()
    cache = popular_cache(catalogue, instance)
    tour = plan_tour(
        instance, catalogue, cache, tour_method=tour_method, time_limit=time_limit, seed=seed
    )
    if tour is None:
        return Result.infeasible(method, runtime_s=time.perf_counter() - began)
    return caching_result(
        instance,
        catalogue,
        tour,
        cache,
        method=method,
        status="feasible",
        began=began,
        stats={"tour_method": tour_method},
    )


def greedy_baseline(
    instance: Instance, catalogue: Catalogue, *, time_limit: float | None = None, seed: int = 0
) -> Result:
    """The most-popular cache with the paper's greedy tour."""
    return most_popular(
        instance, catalogue, time_limit=time_limit, seed=seed, tour_method="greedy", method="greedy"
    )


def alternating(
    instance: Instance,
    catalogue: Catalogue,
    *,
    time_limit: float | None = None,
    seed: int = 0,
    starts: int = 4,
    tour_method: str | None = None,
    tour_time_limit: float | None = 0.2,
    max_rounds: int = 50,
    large: bool | None = None,
) -> Result:
    """Alternate exact cache choice and UTD tour planning from several starts.

    Parameters
    ----------
    instance, catalogue
        The problem.
    time_limit
        Wall-clock seconds; no new round starts after it (the best pair so far is returned).
    seed
        Seed of the random starting caches and of the tour method.
    starts
        Number of starting caches (the first two are deterministic, the rest random).
    tour_method
        UTD method planning tours; default :func:`default_tour_method`. Each tour search
        after the first starts from the previous tour where the method allows it.
    tour_time_limit
        Seconds per tour search (capped by what ``time_limit`` leaves; ``None``: the tour
        method's default). Deterministic methods such as ``greedy`` ignore it.
    max_rounds
        Safety cap on tour/cache rounds per start.
    large
        Use :func:`cachetraj.caching.large.large_alternating` (one chain of rounds under the
        deadline, default 10 s); ``None``: when :func:`cachetraj.caching.large.is_large`.

    Returns
    -------
    Result
        Status ``feasible`` (no bound), or ``infeasible`` if no tour fits. ``stats``: starts,
        rounds, tour_method.
    """
    began = time.perf_counter()
    check_alignment(instance, catalogue)
    if large or (large is None and is_large(instance, catalogue)):
        return large_alternating(
            instance,
            catalogue,
            time_limit=time_limit,
            seed=seed,
            tour_method=tour_method,
            max_rounds=max_rounds,
        )
    if starts < 1:
        raise ValueError(f"starts must be at least 1, got {starts}")
    deadline = None if time_limit is None else began + time_limit
    tour_method = tour_method or default_tour_method()
    rng = np.random.default_rng(seed)

    def tour_for(cache: Sequence[int], initial: Sequence[int] | None = None) -> list[int] | None:
        limit = tour_time_limit
        if deadline is not None:
            left = max(0.0, deadline - time.perf_counter())
            limit = left if limit is None else min(limit, left)
        return plan_tour(
            instance,
            catalogue,
            cache,
            tour_method=tour_method,
            time_limit=limit,
            seed=seed,
            initial=initial,
        )

    everything = deliverable(instance, catalogue, list(range(catalogue.n_files)))
    first_tour = tour_for(everything)
    if first_tour is None:
        return Result.infeasible("alternating", runtime_s=time.perf_counter() - began)
    start_caches = [
        popular_cache(catalogue, instance),
        cache_for_tour(catalogue, first_tour, instance),
    ]
    start_caches += [
        deliverable(instance, catalogue, _random_cache(catalogue, rng))
        for _ in range(max(0, starts - 2))
    ]

    best_tour, best_cache_ = first_tour, start_caches[1]
    best_reward = catalogue.reward(best_tour, best_cache_)
    rounds = 0
    for cache in start_caches[:starts]:
        if deadline is not None and time.perf_counter() >= deadline:
            break
        reward, tour = -np.inf, None
        for _ in range(max_rounds):
            tour = tour_for(cache, tour)
            new_cache = cache_for_tour(catalogue, tour, instance)
            new_reward = catalogue.reward(tour, new_cache)
            rounds += 1
            if new_reward > best_reward:
                best_tour, best_cache_, best_reward = tour, new_cache, new_reward
            improved = new_reward > reward * (1 + 1e-12) + 1e-12
            reward, cache = max(reward, new_reward), new_cache
            if not improved or (deadline is not None and time.perf_counter() >= deadline):
                break
    return caching_result(
        instance,
        catalogue,
        best_tour,
        best_cache_,
        method="alternating",
        status="feasible",
        began=began,
        stats={"starts": starts, "rounds": rounds, "tour_method": tour_method},
    )


def _random_cache(catalogue: Catalogue, rng: np.random.Generator) -> list[int]:
    """Files in random order, each taken if it still fits."""
    room = catalogue.capacity
    chosen = []
    for f in rng.permutation(catalogue.n_files):
        if catalogue.sizes[f] <= room:
            chosen.append(int(f))
            room -= catalogue.sizes[f]
    return chosen
