"""Fleet co-design: which UAV visits which locations, in what order, carrying which files.

Each UAV ``k`` carries its own cache ``C_k`` (capacity: its ``capacity``, else the
catalogue's); a location is served by at most one UAV, and the reward is
``sum_k sum_{i visited by k} sum_{f in C_k} w_if`` (``w_if = demand_i P[i, f]``). A location
that is some UAV's start or end is served by the first UAV (fleet order) that starts or ends
there (with one UAV: today's caching reward, start and end included).

* :func:`codesign_reward` -- the independent reward of given tours and caches;
* :func:`solve_codesign_brute_force` -- exact on tiny instances: every feasible set per UAV
  (Held-Karp), its best cache by exact knapsack, every disjoint assignment;
* :func:`solve_codesign_exact` -- the fleet model with one caching model per UAV
  (:func:`cachetraj.caching.model.build_caching_model`) by the fleet branch-and-cut;
* :func:`codesign_heuristic` -- alternation: the fleet local search with each UAV's scores
  the rewards of its cache, then each cache re-chosen by exact knapsack on its tour;
* :func:`shared_cache` -- the baseline: one most-popular cache on every UAV.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Hashable, Sequence

import numpy as np

from cachetraj import interrupt
from cachetraj.caching.catalogue import Catalogue, check_alignment
from cachetraj.caching.knapsack import best_cache
from cachetraj.errors import InputError, TourError
from cachetraj.fleet.check import check_fleet
from cachetraj.fleet.enumerate import best_assignment, subsets_by_uav
from cachetraj.fleet.fleet import Fleet
from cachetraj.fleet.result import FleetResult
from cachetraj.instance import Instance

#: Weight of the unserved locations' rewards when the next round's caches are chosen.
OPTIMISM = 0.3


def _check(instance: Instance, catalogue: Catalogue) -> None:
    """The catalogue's alignment, and no delivery time: the fleet models do not count it."""
    check_alignment(instance, catalogue)
    if catalogue.has_delivery:
        raise InputError(
            "delivery time is modelled for one UAV only; drop rate_mbps for a fleet",
            field="rate_mbps",
        )


def capacities(fleet: Fleet, catalogue: Catalogue) -> list[float]:
    return [catalogue.capacity if u.capacity is None else u.capacity for u in fleet.uavs]


def credited_ends(fleet: Fleet) -> list[list[int]]:
    """Per UAV, the starts and ends whose reward it earns (each end credited once, to the
    first UAV that starts or ends there)."""
    seen: set[int] = set()
    out = []
    for uav in fleet.uavs:
        mine = [i for i in dict.fromkeys((uav.start, uav.end)) if i not in seen]
        seen.update(mine)
        out.append(mine)
    return out


def _dense(catalogue: Catalogue) -> np.ndarray:
    weights = catalogue.weights
    return weights.toarray() if hasattr(weights, "toarray") else np.asarray(weights)


def _served(fleet: Fleet, tours: Sequence[Sequence[int]]) -> list[list[int]]:
    """Per UAV, the locations whose reward it earns: its optional stops and credited ends."""
    ends = fleet.ends()
    credit = credited_ends(fleet)
    return [
        sorted({i for i in tour if i not in ends} | set(credit[k])) for k, tour in enumerate(tours)
    ]


def codesign_reward(
    instance: Instance,
    fleet: Fleet,
    catalogue: Catalogue,
    tours: Sequence[Sequence[Hashable]],
    caches: Sequence[Sequence[Hashable]],
) -> float:
    """The reward of tours (location ids) and caches (file ids), checked: the tours by the
    fleet checker, each cache within its UAV's capacity. Raises :class:`TourError`."""
    _check(instance, catalogue)
    check_fleet(instance, fleet, tours)
    if len(caches) != fleet.size:
        raise TourError(f"{len(caches)} caches for {fleet.size} UAVs")
    weights = _dense(catalogue)
    indices = [[instance.index(i) for i in tour] for tour in tours]
    total = 0.0
    for k, (served, cache) in enumerate(zip(_served(fleet, indices), caches, strict=True)):
        files = [catalogue.file_index(f) for f in cache]
        if len(set(files)) != len(files):
            raise TourError(f"UAV {k + 1}: a file is cached twice")
        size = float(catalogue.sizes[files].sum())
        if size > capacities(fleet, catalogue)[k] + 1e-9:
            raise TourError(f"UAV {k + 1}: cache of size {size:g} over its capacity")
        total += float(weights[np.ix_(served, files)].sum()) if files and served else 0.0
    return total


def _result(instance, fleet, catalogue, tours, caches, method, status, **fields) -> FleetResult:
    reward = codesign_reward(
        instance,
        fleet,
        catalogue,
        [instance.ids_of(t) for t in tours],
        [catalogue.files_of(c) for c in caches],
    )
    result = FleetResult.from_indices(
        instance, fleet, tours, method=method, status=status, score=reward, **fields
    )
    return dataclasses.replace(result, caches=tuple(catalogue.files_of(c) for c in caches))


def best_caches(fleet, catalogue, tours) -> list[list[int]]:
    """Each UAV's best cache for its tour (exact knapsack on the file values it serves)."""
    weights = _dense(catalogue)
    caps = capacities(fleet, catalogue)
    return [
        best_cache(weights[served].sum(axis=0), catalogue.sizes, caps[k])
        for k, served in enumerate(_served(fleet, tours))
    ]


def solve_codesign_brute_force(
    instance: Instance, fleet: Fleet, catalogue: Catalogue, *, time_limit=None, seed: int = 0
) -> FleetResult:
    """Optimal co-design of a tiny instance: every feasible set per UAV with its best cache,
    every disjoint assignment (see :mod:`cachetraj.fleet.enumerate`)."""
    began = time.perf_counter()
    _check(instance, catalogue)
    found = subsets_by_uav(instance, fleet)
    method = "fleet-codesign-brute-force"
    if found is None:
        return FleetResult.infeasible(method, time.perf_counter() - began)
    optional, feasible, paths = found
    weights = _dense(catalogue)
    caps = capacities(fleet, catalogue)
    credit = credited_ends(fleet)
    values = []
    for k in range(fleet.size):
        value = np.full(1 << len(optional), -np.inf)
        for mask in feasible[k]:
            served = [optional[b] for b in range(len(optional)) if mask >> b & 1] + credit[k]
            files = weights[served].sum(axis=0)
            value[mask] = files[best_cache(files, catalogue.sizes, caps[k])].sum()
        values.append(value)
    _, masks = best_assignment(values, feasible)
    tours = [paths[k](mask) for k, mask in enumerate(masks)]
    result = _result(
        instance, fleet, catalogue, tours, best_caches(fleet, catalogue, tours), method, "optimal"
    )
    return dataclasses.replace(result, bound=result.score, runtime_s=time.perf_counter() - began)


def solve_codesign_exact(
    instance: Instance,
    fleet: Fleet,
    catalogue: Catalogue,
    *,
    time_limit: float | None = None,
    seed: int = 0,
    incumbent: bool = True,
) -> FleetResult:
    """Optimal co-design by the fleet branch-and-cut on the fleet model whose blocks are the
    UAVs' caching models (location form); the heuristic's tours and caches seed it."""
    from cachetraj.caching.model import build_caching_model
    from cachetraj.fleet.exact import _ordered, solve_fleet_model
    from cachetraj.fleet.model import build_fleet_model

    began = time.perf_counter()
    _check(instance, catalogue)
    method = "fleet-codesign-exact/scip"
    caps = capacities(fleet, catalogue)
    credit = credited_ends(fleet)
    ends = fleet.ends()
    blocks = []
    for k in range(fleet.size):
        block = build_caching_model(
            fleet.instance_of(instance, k), catalogue.with_capacity(caps[k])
        )
        block.reward.deactivate()
        blocks.append(block)

    def objective(m):
        return sum(
            block.reward_at[i]
            for k, block in enumerate(m.blocks)
            for i in block.L
            if i not in ends or i in credit[k]
        )

    model = build_fleet_model(instance, fleet, blocks=blocks, objective=objective)
    start, values, stats = None, [], {}
    if incumbent:
        found = codesign_heuristic(instance, fleet, catalogue, time_limit=1.0, seed=seed)
        if found.status != "infeasible":
            tours = [[instance.index(i) for i in t] for t in found.tours]
            start = _ordered(model, fleet, tours, "lowest")
            stats["incumbent_score"] = found.score
            caches = best_caches(fleet, catalogue, start)
            rewards = _dense(catalogue)
            for k, (block, served, cache) in enumerate(
                zip(model.blocks, _served(fleet, start), caches, strict=True)
            ):
                values += [(block.cached[f], 1.0 if f in cache else 0.0) for f in block.F]
                for i in block.L:
                    earned = i in served and (i not in ends or i in credit[k])
                    value = float(rewards[i, cache].sum()) if earned and cache else 0.0
                    values.append((block.reward_at[i], value))
    remaining = None if time_limit is None else max(0.0, time_limit - (time.perf_counter() - began))
    status, tours, _ = solve_fleet_model(
        model, time_limit=remaining, seed=seed, start_tours=start, start_values=values, stats=stats
    )
    if status == "infeasible":
        return FleetResult.infeasible(method, time.perf_counter() - began, stats=stats)
    bound = stats.pop("bound")
    tours = tours or start or [[u.start, u.end] for u in fleet.uavs]
    result = _result(
        instance, fleet, catalogue, tours, best_caches(fleet, catalogue, tours), method, status
    )
    bound = result.score if status == "optimal" else max(result.score, bound or np.inf)
    return dataclasses.replace(
        result, bound=bound, runtime_s=time.perf_counter() - began, stats=stats
    )


def codesign_heuristic(
    instance: Instance,
    fleet: Fleet,
    catalogue: Catalogue,
    *,
    time_limit: float | None = None,
    seed: int = 0,
    rounds: int = 8,
) -> FleetResult:
    """Alternate the fleet local search (each UAV's scores: its cache's rewards) and the
    exact knapsack of each UAV's cache on its tour, from the shared most-popular cache, for
    ``rounds`` rounds within ``time_limit`` (default 1 s). Between rounds each UAV's cache
    is chosen for its tour's rewards plus :data:`OPTIMISM` times those of the locations no
    UAV serves yet; the result's caches are the exact knapsacks on its tours.

    Within :func:`cachetraj.heuristics.ils.work_limit` every round runs and each fleet
    local search runs that many rounds of moves, whatever the time limit: the result then
    depends on the seed alone."""
    from cachetraj.fleet.search import fleet_heuristic
    from cachetraj.heuristics.ils import work_budget

    began = time.perf_counter()
    time_limit = 1.0 if time_limit is None else time_limit
    # under a work limit the rounds do not stop by wall time (only on an interrupt)
    timed = work_budget() is None
    _check(instance, catalogue)
    weights = _dense(catalogue)
    caps = capacities(fleet, catalogue)
    caches = [popular_cache(catalogue, caps[k]) for k in range(fleet.size)]
    best, best_value, tours = None, -np.inf, None
    for r in range(rounds):
        left = time_limit - (interrupt.clock() - began)  # -inf once interrupted
        # the first round always runs: its search returns its construction at once when
        # interrupted, so that there is a pair to return
        if r > 0 and (left == -np.inf or (timed and left <= 0)):
            break
        scores = np.stack([weights[:, c].sum(axis=1) for c in caches])
        found = fleet_heuristic(
            instance,
            fleet,
            time_limit=max(left, 0.0) / (rounds - r),
            seed=seed + r,
            scores=scores,
            initial=tours,
        )
        if found.status == "infeasible":
            return FleetResult.infeasible("fleet-codesign-heuristic", time.perf_counter() - began)
        tours = [[instance.index(i) for i in t] for t in found.tours]
        exact = best_caches(fleet, catalogue, tours)
        result = _result(
            instance, fleet, catalogue, tours, exact, "fleet-codesign-heuristic", "feasible"
        )
        if result.score > best_value + 1e-9:
            best, best_value = result, result.score
        # the next round's caches: each UAV's best for its tour plus a share of what no UAV
        # serves yet (so that an empty or poor tour still has a cache worth flying to)
        served = _served(fleet, tours)
        free = np.ones(instance.n, dtype=bool)
        for s in served:
            free[s] = False
        spare = weights[free].sum(axis=0)
        caches = [
            best_cache(weights[s].sum(axis=0) + OPTIMISM * spare, catalogue.sizes, caps[k])
            for k, s in enumerate(served)
        ]
    return dataclasses.replace(best, runtime_s=time.perf_counter() - began)


def popular_cache(catalogue: Catalogue, capacity: float) -> list[int]:
    """The most popular files overall: exact knapsack on each file's total weight."""
    return best_cache(_dense(catalogue).sum(axis=0), catalogue.sizes, capacity)


def shared_cache(
    instance: Instance,
    fleet: Fleet,
    catalogue: Catalogue,
    *,
    time_limit: float | None = None,
    seed: int = 0,
) -> FleetResult:
    """The baseline: every UAV carries the one most-popular cache (of the smallest capacity);
    the tours are the fleet local search's for the rewards it earns."""
    from cachetraj.fleet.search import fleet_heuristic

    began = time.perf_counter()
    _check(instance, catalogue)
    cache = popular_cache(catalogue, min(capacities(fleet, catalogue)))
    scores = _dense(catalogue)[:, cache].sum(axis=1)
    found = fleet_heuristic(
        instance,
        fleet,
        time_limit=1.0 if time_limit is None else time_limit,
        seed=seed,
        scores=np.broadcast_to(scores, (fleet.size, instance.n)),
    )
    if found.status == "infeasible":
        return FleetResult.infeasible("fleet-shared-cache", time.perf_counter() - began)
    tours = [[instance.index(i) for i in t] for t in found.tours]
    result = _result(
        instance, fleet, catalogue, tours, [cache] * fleet.size, "fleet-shared-cache", "feasible"
    )
    return dataclasses.replace(result, runtime_s=time.perf_counter() - began)
