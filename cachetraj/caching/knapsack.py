"""Exact 0/1 knapsack for choosing a cache: which files to carry given their values.

Files with zero value are never taken; files of zero size and positive value always are.
Integral sizes (the common case: equal sizes, sizes in blocks) are solved by dynamic
programming over capacities; other sizes by depth-first branch-and-bound with the Dantzig
(fractional) bound. Both are exact.
"""

from __future__ import annotations

import numpy as np

from cachetraj.caching.catalogue import CAPACITY_TOL

#: Largest dynamic-programming table (items x capacities) before branch-and-bound is used.
MAX_DP_CELLS = 5_000_000


def best_cache(values: np.ndarray, sizes: np.ndarray, capacity: float) -> list[int]:
    """Indices of a maximum-value set of items whose sizes sum to at most ``capacity``.

    Parameters
    ----------
    values, sizes
        Value (>= 0) and size (>= 0) of each item.
    capacity
        Knapsack capacity (>= 0); sizes may exceed it by :data:`CAPACITY_TOL` in total.

    Returns
    -------
    list of int
        The chosen items, ascending.
    """
    values = np.asarray(values, dtype=float)
    sizes = np.asarray(sizes, dtype=float)
    room = capacity + CAPACITY_TOL
    free = np.flatnonzero((values > 0) & (sizes <= 0))
    items = np.flatnonzero((values > 0) & (sizes > 0) & (sizes <= room))
    if len(items) == 0:
        return sorted(int(k) for k in free)
    if sizes[items].sum() <= room:
        chosen = items
    elif np.all(sizes[items] == np.round(sizes[items])) and _dp_fits(len(items), room):
        chosen = items[_dynamic_programming(values[items], sizes[items].astype(int), int(room))]
    else:
        chosen = items[_branch_and_bound(values[items], sizes[items], room)]
    return sorted(int(k) for k in np.concatenate([free, chosen]))


def _dp_fits(n: int, room: float) -> bool:
    return n * (int(room) + 1) <= MAX_DP_CELLS


def _dynamic_programming(values: np.ndarray, sizes: np.ndarray, capacity: int) -> np.ndarray:
    # best[c]: best value with total size <= c; keep[k, c]: item k improves best[c] when added.
    best = np.zeros(capacity + 1)
    keep = np.zeros((len(values), capacity + 1), dtype=bool)
    for k, (value, size) in enumerate(zip(values, sizes, strict=True)):
        if size > capacity:
            continue
        candidate = best[: capacity + 1 - size] + value
        better = candidate > best[size:]
        keep[k, size:] = better
        best[size:] = np.where(better, candidate, best[size:])
    chosen = []
    c = capacity
    for k in range(len(values) - 1, -1, -1):
        if keep[k, c]:
            chosen.append(k)
            c -= sizes[k]
    return np.array(chosen[::-1], dtype=int)


def _branch_and_bound(values: np.ndarray, sizes: np.ndarray, capacity: float) -> np.ndarray:
    with np.errstate(over="ignore"):  # a tiny size gives an infinite ratio: first, rightly
        order = np.argsort(-values / sizes, kind="stable")
    v, w = values[order], sizes[order]
    n = len(v)

    def bound(k: int, room: float, value: float) -> float:
        for j in range(k, n):
            if w[j] > room:
                return value + v[j] * room / w[j]
            room -= w[j]
            value += v[j]
        return value

    best_value, best_set = 0.0, ()
    stack = [(0, capacity, 0.0, ())]
    while stack:
        k, room, value, chosen = stack.pop()
        if value > best_value:
            best_value, best_set = value, chosen
        if k == n or bound(k, room, value) <= best_value * (1 + 1e-12):
            continue
        stack.append((k + 1, room, value, chosen))  # without item k, explored second
        if w[k] <= room:
            stack.append((k + 1, room - w[k], value + v[k], (*chosen, k)))
    return np.sort(order[list(best_set)]).astype(int)
