"""Start tours for the exact engines: a heuristic's tour, and the visit-all shortcut.

:func:`heuristic_start` is the tour branch-and-cut starts from (the ``heuristic`` method's within
a small share of the time, or the greedy's); :func:`visit_all_tour` is a quick tour through
every reachable location with a positive score, which is optimal if it fits. Its
construction (nearest neighbour, then a first-improvement 2-opt with fixed ends that
re-sums reversed segments, so it holds for asymmetric times) is kept as it was written for
the engine, not replaced by the compiled moves of :mod:`.tour_ops`: those sweep in another
order and would give other tours.
"""

from __future__ import annotations

import numpy as np

from cachetraj.heuristics.greedy import greedy
from cachetraj.heuristics.ils import heuristic
from cachetraj.instance import Instance
from cachetraj.paths import reachable


def heuristic_start(
    instance: Instance,
    *,
    seed: int = 0,
    time_limit: float | None = None,
    seconds: float | None = None,
) -> list[int] | None:
    """A start tour: the ``heuristic`` method's, or the greedy's if that finds none.

    The search takes ``seconds`` (at most half of ``time_limit``), or by default 25 ms per
    location, at most 3 s and a tenth of ``time_limit``. Returns instance indices, or
    ``None`` when neither finds a tour within the budget.
    """
    if seconds is None:
        # on the paper's 80-node instances the local search needs about 2 s to reach the
        # optimum or come close, and a weak start costs the search far more than that
        budget = min(3.0, 0.025 * instance.n)
        share = 0.1
    else:
        budget, share = seconds, 0.5
    if time_limit is not None:
        budget = min(budget, share * time_limit)
    for method in (heuristic, greedy):
        found = method(instance, time_limit=budget, seed=seed)
        if found.status != "infeasible":
            return [instance.index(location) for location in found.tour]
    return None


def visit_all_tour(instance: Instance) -> list[int] | None:
    """A tour through every reachable location with a positive score, if one fits the budget.

    The tour is built by nearest neighbour and improved by 2-opt; a ``None`` only means this
    quick tour is too long, not that no such tour exists.
    """
    wanted = optional_reachable(instance) & (instance.scores > 0)
    tour = [instance.start, *np.flatnonzero(wanted).tolist(), instance.end]
    tour = _two_opt(instance.times, _nearest_neighbour(instance.times, tour))
    return tour if instance.fits(tour) else None


def optional_reachable(instance: Instance) -> np.ndarray:
    """Mask of the locations besides start and end that some feasible tour can visit."""
    mask = reachable(instance)
    mask[[instance.start, instance.end]] = False
    return mask


def _nearest_neighbour(times: np.ndarray, tour: list[int]) -> list[int]:
    """Reorder the inner locations of ``tour`` by nearest neighbour from its first one."""
    todo = list(tour[1:-1])
    order = [tour[0]]
    while todo:
        here = order[-1]
        nxt = min(range(len(todo)), key=lambda p: times[here, todo[p]])
        order.append(todo.pop(nxt))
    return [*order, tour[-1]]


def _two_opt(times: np.ndarray, tour: list[int]) -> list[int]:
    """First-improvement 2-opt with fixed ends (symmetric or not: reversals are re-summed)."""
    route = np.array(tour)
    improved = True
    while improved:
        improved = False
        for a in range(len(route) - 3):
            # reverse route[a+1 .. b] for every b: compare hop (a, a+1) + (b, b+1) exchanges
            b = np.arange(a + 2, len(route) - 1)
            old = times[route[a], route[a + 1]] + times[route[b], route[b + 1]]
            new = times[route[a], route[b]] + times[route[a + 1], route[b + 1]]
            gains = old - new
            best = int(np.argmax(gains))
            if gains[best] > 1e-12:
                candidate = route.copy()
                candidate[a + 1 : b[best] + 1] = route[a + 1 : b[best] + 1][::-1]
                if _length(times, candidate) < _length(times, route) - 1e-12:
                    route = candidate
                    improved = True
    return route.tolist()


def _length(times: np.ndarray, route: np.ndarray) -> float:
    return float(times[route[:-1], route[1:]].sum())
