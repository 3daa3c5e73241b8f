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
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from cachetraj.caching.catalogue import Catalogue
from cachetraj.caching.knapsack import best_cache
from cachetraj.caching.model import check_alignment
from cachetraj.instance import Instance
from cachetraj.methods import METHODS, solve
from cachetraj.result import Result

#: UTD methods that accept a starting tour (option ``initial``, location ids).
WARM_STARTABLE = frozenset({"heuristic"})


def default_tour_method() -> str:
    """The UTD method the caching heuristics plan tours with: the project's best heuristic
    (``heuristic``) where registered, else the paper's ``greedy``."""
    return "heuristic" if "heuristic" in METHODS else "greedy"


def plan_tour(
    instance: Instance,
    catalogue: Catalogue,
    cache: Sequence[int],
    *,
    tour_method: str,
    time_limit: float | None = None,
    seed: int = 0,
    initial: Sequence[int] | None = None,
) -> list[int] | None:
    """Tour (instance indices) for the rewards of ``cache``, or ``None`` if no tour fits.

    ``initial`` (a feasible tour, indices) is the starting tour of methods that take one
    (:data:`WARM_STARTABLE`) and ignored by the others.
    """
    scored = instance.with_scores(catalogue.location_rewards(cache))
    options = {}
    if initial is not None and tour_method in WARM_STARTABLE:
        options["initial"] = instance.ids_of(initial)
    result = solve(scored, tour_method, time_limit=time_limit, seed=seed, **options)
    if result.status == "infeasible":
        return None
    return [instance.index(location) for location in result.tour]


def cache_for_tour(catalogue: Catalogue, tour: Sequence[int]) -> list[int]:
    """The best cache (file indices) for a tour: an exact knapsack."""
    return best_cache(catalogue.file_values(tour), catalogue.sizes, catalogue.capacity)


def popular_cache(catalogue: Catalogue) -> list[int]:
    """The cache of highest global request mass ``sum_i demand_i P[i, f]`` that fits."""
    return best_cache(catalogue.weights.sum(axis=0), catalogue.sizes, catalogue.capacity)


def caching_result(
    instance: Instance,
    catalogue: Catalogue,
    tour: Sequence[int],
    cache: Sequence[int],
    *,
    method: str,
    status: str,
    began: float,
    **fields,
) -> Result:
    """Result of a (tour, cache) pair: score = its reward, ``cache`` = its file ids."""
    return Result.from_indices(
        instance,
        tour,
        method=method,
        status=status,
        score=catalogue.reward(tour, cache),
        cache=catalogue.files_of(cache),
        runtime_s=time.perf_counter() - began,
        **fields,
    )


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
    if large or (large is None and _is_large(instance, catalogue)):
        from cachetraj.caching.large import large_most_popular

        return large_most_popular(
            instance,
            catalogue,
            time_limit=time_limit,
            seed=seed,
            tour_method=tour_method,
            method=method,
        )
    tour_method = tour_method or default_tour_method()
    cache = popular_cache(catalogue)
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
    if large or (large is None and _is_large(instance, catalogue)):
        from cachetraj.caching.large import large_alternating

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

    everything = list(range(catalogue.n_files))
    first_tour = tour_for(everything)
    if first_tour is None:
        return Result.infeasible("alternating", runtime_s=time.perf_counter() - began)
    start_caches = [popular_cache(catalogue), cache_for_tour(catalogue, first_tour)]
    start_caches += [_random_cache(catalogue, rng) for _ in range(max(0, starts - 2))]

    best_tour, best_cache_ = first_tour, start_caches[1]
    best_reward = catalogue.reward(best_tour, best_cache_)
    rounds = 0
    for cache in start_caches[:starts]:
        if deadline is not None and time.perf_counter() >= deadline:
            break
        reward, tour = -np.inf, None
        for _ in range(max_rounds):
            tour = tour_for(cache, tour)
            new_cache = cache_for_tour(catalogue, tour)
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


def _is_large(instance: Instance, catalogue: Catalogue) -> bool:
    from cachetraj.caching.large import is_large

    return is_large(instance, catalogue)


def _random_cache(catalogue: Catalogue, rng: np.random.Generator) -> list[int]:
    """Files in random order, each taken if it still fits."""
    room = catalogue.capacity
    chosen = []
    for f in rng.permutation(catalogue.n_files):
        if catalogue.sizes[f] <= room:
            chosen.append(int(f))
            room -= catalogue.sizes[f]
    return chosen
