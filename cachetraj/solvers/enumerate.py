"""Exact solution of tiny instances by dynamic programming over subsets (Held-Karp).

For every set ``S`` of optional locations the shortest start -> S -> end path is found; the
best set is the highest-scoring one whose shortest path fits the budget. Simple enough to be
obviously correct, it is the reference the exact solvers are tested against.
"""

from __future__ import annotations

import math
import time

from cachetraj.errors import InputError
from cachetraj.instance import BUDGET_TOL, Instance
from cachetraj.result import Result

#: Largest number of optional locations accepted (work and memory grow as 2^n n^2).
MAX_OPTIONAL = 12


def solve_brute_force(
    instance: Instance, *, time_limit: float | None = None, seed: int = 0
) -> Result:
    """Optimal tour of a tiny instance by enumerating every subset of optional locations.

    Parameters
    ----------
    instance
        At most :data:`MAX_OPTIONAL` locations besides start and end.
    time_limit, seed
        Ignored: the enumeration always runs to the end and is deterministic.

    Returns
    -------
    Result
        Status ``optimal`` with ``bound = score``, or ``infeasible`` for a path whose
        start-to-end trip alone exceeds the budget. Among optimal tours the shortest is taken.

    Raises
    ------
    InputError
        If the instance has more than :data:`MAX_OPTIONAL` optional locations.
    """
    began = time.perf_counter()
    method = "brute-force"
    optional = [int(k) for k in instance.customers]
    m = len(optional)
    if m > MAX_OPTIONAL:
        raise InputError(
            f"brute force handles at most {MAX_OPTIONAL} optional locations, the instance has "
            f"{m}; use the exact method"
        )
    times = instance.times.tolist()
    s, e = instance.start, instance.end
    limit = instance.budget + BUDGET_TOL
    full = 1 << m
    # cost[S][j]: shortest path from the start through exactly the set S, ending at optional[j]
    cost = [[math.inf] * m for _ in range(full)]
    parent = [[-1] * m for _ in range(full)]
    for j, node in enumerate(optional):
        cost[1 << j][j] = times[s][node]
    for subset in range(1, full):
        row = cost[subset]
        for j in range(m):
            here = row[j]
            if here > limit:  # times are non-negative: no extension can fit
                continue
            out = times[optional[j]]
            for k in range(m):
                bit = 1 << k
                if subset & bit:
                    continue
                value = here + out[optional[k]]
                if value < cost[subset | bit][k]:
                    cost[subset | bit][k] = value
                    parent[subset | bit][k] = j

    scores = instance.scores.tolist()
    subset_score = [0.0] * full
    best: tuple[float, float, int, int] | None = None  # (score, -length, subset, last)
    for subset in range(full):
        if subset:
            low = (subset & -subset).bit_length() - 1
            subset_score[subset] = subset_score[subset & (subset - 1)] + scores[optional[low]]
            length, last = min(
                (cost[subset][j] + times[optional[j]][e], j) for j in range(m) if subset >> j & 1
            )
        else:
            length, last = times[s][e], -1
        if length <= limit:
            key = (subset_score[subset], -length, subset, last)
            if best is None or key[:2] > best[:2]:
                best = key
    if best is None:
        return Result.infeasible(method, runtime_s=time.perf_counter() - began)

    _, _, subset, last = best
    middle = []
    while last >= 0:
        middle.append(optional[last])
        subset, last = subset & ~(1 << last), parent[subset][last]
    tour = [s, *reversed(middle), e]
    score = instance.tour_score(tour)
    return Result.from_indices(
        instance,
        tour,
        method=method,
        status="optimal",
        score=score,
        bound=score,
        runtime_s=time.perf_counter() - began,
        stats={"subsets": full},
    )
