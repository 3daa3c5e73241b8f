"""Exact fleet solution of tiny instances by enumeration: the reference of the tests.

For every UAV and every set of optional locations the shortest start -> set -> end path is
found by dynamic programming over subsets (Held-Karp); then every assignment of disjoint sets
to the UAVs is tried (a dynamic programme over the UAVs and the locations already taken).
Optional locations are those that are no UAV's start or end; another UAV's start or end is
not used as a stop (on metric times it would only lengthen a tour).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time

import numpy as np

from cachetraj.fleet.fleet import Fleet
from cachetraj.fleet.result import FleetResult
from cachetraj.instance import BUDGET_TOL, Instance

#: Largest number of optional locations accepted.
MAX_OPTIONAL = 10


def shortest_paths_by_set(
    times: np.ndarray, start: int, end: int, optional: list[int]
) -> tuple[np.ndarray, list]:
    """Shortest start -> S -> end length for every subset ``S`` (bit ``b``: ``optional[b]``),
    and a function giving the path of a subset."""
    m = len(optional)
    size = 1 << m
    best = np.full((size, max(m, 1)), math.inf)
    came = np.full((size, max(m, 1)), -1, dtype=np.int64)
    for b, i in enumerate(optional):
        best[1 << b, b] = times[start, i]
    for mask in range(1, size):
        for b in range(m):
            here = best[mask, b]
            if not mask >> b & 1 or here == math.inf:
                continue
            for c in range(m):
                if mask >> c & 1:
                    continue
                value = here + times[optional[b], optional[c]]
                nxt = mask | 1 << c
                if value < best[nxt, c]:
                    best[nxt, c], came[nxt, c] = value, b
    lengths = np.full(size, math.inf)
    last = np.full(size, -1, dtype=np.int64)
    lengths[0] = 0.0 if start == end else times[start, end]
    for mask in range(1, size):
        closing = best[mask, :m] + times[[optional[b] for b in range(m)], end]
        last[mask] = int(np.argmin(closing))
        lengths[mask] = closing[last[mask]]

    def path(mask: int) -> list[int]:
        stops, b = [], int(last[mask]) if mask else -1
        while mask:
            stops.append(optional[b])
            mask, b = mask & ~(1 << b), int(came[mask, b])
        return [start, *reversed(stops), end]

    return lengths, path


def subsets_by_uav(instance: Instance, fleet: Fleet):
    """The optional locations, and per UAV: the subsets (bit masks) whose shortest path fits
    its budget, and a function giving a subset's path. ``None`` if a UAV cannot even fly
    from its start to its end."""
    optional = [int(i) for i in fleet.optional(instance)]
    if len(optional) > MAX_OPTIONAL:
        raise ValueError(f"fleet brute force handles at most {MAX_OPTIONAL} optional locations")
    feasible, paths = [], []
    for uav in fleet.uavs:
        lengths, path = shortest_paths_by_set(instance.times, uav.start, uav.end, optional)
        fits = np.flatnonzero(lengths <= uav.budget * uav.speed + BUDGET_TOL)
        if 0 not in fits:
            return None
        feasible.append(fits)
        paths.append(path)
    return optional, feasible, paths


def best_assignment(values: list[np.ndarray], feasible: list[np.ndarray]):
    """Disjoint subsets, one per UAV among its feasible ones, of the largest summed value
    (``values[k][mask]``): ``(value, masks)``."""
    size = len(values)
    ranked = [
        fits[np.argsort(-values[k][fits], kind="stable")].tolist()
        for k, fits in enumerate(feasible)
    ]
    tops = [float(values[k][feasible[k]].max()) for k in range(size)]
    rest = [sum(tops[k:]) for k in range(size + 1)]

    @functools.cache
    def best(k: int, used: int) -> tuple[float, tuple[int, ...]]:
        if k == size:
            return 0.0, ()
        top, choice = -math.inf, ()
        for mask in ranked[k]:
            if mask & used:
                continue
            if values[k][mask] + rest[k + 1] <= top:
                break  # ranked by value: no later subset can do better
            value, others = best(k + 1, used | mask)
            value += values[k][mask]
            if value > top + 1e-12:
                top, choice = value, (mask, *others)
        return top, choice

    return best(0, 0)


def solve_fleet_brute_force(
    instance: Instance, fleet: Fleet, *, time_limit: float | None = None, seed: int = 0
) -> FleetResult:
    """Optimal fleet tours of a tiny instance by enumeration (``time_limit``, ``seed`` unused).

    Returns ``optimal`` (bound = score) or ``infeasible`` when some UAV cannot even fly from
    its start to its end. Raises ``ValueError`` above :data:`MAX_OPTIONAL` optional locations.
    """
    began = time.perf_counter()
    found = subsets_by_uav(instance, fleet)
    if found is None:
        return FleetResult.infeasible("fleet-brute-force", time.perf_counter() - began)
    optional, feasible, paths = found
    m = len(optional)
    scores = np.array([instance.scores[i] for i in optional])
    bits = (np.arange(1 << m)[:, None] >> np.arange(m)) & 1  # row: a subset's members
    set_score = bits @ scores if m else np.zeros(1)
    _, masks = best_assignment([set_score] * fleet.size, feasible)
    tours = [paths[k](mask) for k, mask in enumerate(masks)]
    result = FleetResult.from_indices(
        instance, fleet, tours, method="fleet-brute-force", status="optimal"
    )
    return dataclasses.replace(result, bound=result.score, runtime_s=time.perf_counter() - began)
