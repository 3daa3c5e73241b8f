"""The paper's greedy insertion heuristic (Algorithm 1), in two utility variants.

Both start from the tour ``(start, end)`` (see :func:`shortest_start` for times that break
the triangle inequality) and repeatedly insert the unvisited location and hop
``(a, b)`` of highest utility among the insertions that keep the tour within the budget:

``greedy`` (the pseudo-code, step 23)
    ``lambda_i / (t + d_ai + d_ib - d_ab)``: the reward over the *new total* time ``t'``.
``greedy-added`` (the text)
    ``lambda_i / (d_ai + d_ib - d_ab)``: the reward over the *added* time.

As in the pseudo-code (``max(g_c[:, 2]) > 0``), the loop stops when the best utility is not
positive, so zero-score locations are never inserted. Ties go to the first hop along the tour,
then to the lowest location index (the order in which the pseudo-code scans them). A positive
reward over a zero (or, for non-metric times, negative) time is an infinite utility.

The added times live in a ``candidates x hops`` matrix whose columns follow the tour; an
insertion shifts the columns after the split hop and computes only the two new ones, so a step
costs ``O(n * hops)`` vector work.
"""

from __future__ import annotations

import time

import numpy as np

from cachetraj.instance import BUDGET_TOL, Instance
from cachetraj.paths import path_to, shortest_paths
from cachetraj.result import Result


def greedy(instance: Instance, *, time_limit: float | None = None, seed: int = 0) -> Result:
    """The paper's greedy with the pseudo-code's utility, reward / new total time.

    Parameters
    ----------
    instance
        The instance (closed tour or path).
    time_limit, seed
        Unused: the greedy is deterministic and fast.

    Returns
    -------
    Result
        Status ``feasible`` with no bound, or ``infeasible`` if even ``(start, end)`` is over
        the budget.
    """
    return _greedy(instance, per_total_time=True, method="greedy")


def greedy_added(instance: Instance, *, time_limit: float | None = None, seed: int = 0) -> Result:
    """The paper's greedy with the text's utility, reward / added time (see :func:`greedy`)."""
    return _greedy(instance, per_total_time=False, method="greedy-added")


def greedy_tour(instance: Instance, *, per_total_time: bool = True) -> list[int] | None:
    """The greedy tour as instance indices, or ``None`` if no tour fits the budget."""
    times = instance.times
    tour = shortest_start(instance)
    if tour is None:
        return None
    length = instance.tour_length(tour)
    candidates = instance.customers
    scores = instance.scores[candidates]
    # added[c, h]: extra time of inserting candidate c into hop h; column h is hop
    # (tour[h], tour[h + 1]).
    added = np.full((len(candidates), len(candidates) + 1), np.inf)
    for hop, (a, b) in enumerate(zip(tour, tour[1:], strict=False)):
        added[:, hop] = _added_time(times, candidates, a, b)
    hops = len(tour) - 1
    open_ = scores > 0  # not yet visited, and worth inserting
    open_[np.isin(candidates, tour)] = False
    while open_.any():
        block = added[:, :hops]
        fits = block <= instance.budget - length + BUDGET_TOL
        denominator = block + length if per_total_time else block
        with np.errstate(divide="ignore", invalid="ignore"):
            utility = np.where(denominator > 0, scores[:, None] / denominator, np.inf)
        utility = np.where(fits & open_[:, None], utility, 0.0)
        # Transposed so that argmax scans hop by hop, then candidate by candidate.
        best = int(np.argmax(utility.T))
        hop, c = divmod(best, len(candidates))
        if not utility[c, hop] > 0:
            break
        node = int(candidates[c])
        a, b = tour[hop], tour[hop + 1]
        length += float(times[a, node] + times[node, b] - times[a, b])
        tour.insert(hop + 1, node)
        added[:, hop + 2 : hops + 1] = added[:, hop + 1 : hops]
        added[:, hop] = _added_time(times, candidates, a, node)
        added[:, hop + 1] = _added_time(times, candidates, node, b)
        open_[c] = False
        hops += 1
    return tour


def shortest_start(instance: Instance) -> list[int] | None:
    """The tour to start from: ``[start, end]``, or ``None`` if no tour fits the budget.

    A closed tour starts empty. For a path whose direct hop is over the budget, travel times
    that break the triangle inequality may still allow a detour: the shortest start-to-end
    path (Dijkstra) is used if it fits; if it does not, no tour does.
    """
    start, end = instance.start, instance.end
    limit = instance.budget + BUDGET_TOL
    times = instance.times
    if times[start, end] <= limit:
        return [start, end]
    distance, parent = shortest_paths(times, start)
    if not distance[end] <= limit:
        return None
    return path_to(parent, start, end)


def _added_time(times: np.ndarray, candidates: np.ndarray, a: int, b: int) -> np.ndarray:
    return times[a, candidates] + times[candidates, b] - times[a, b]


def _greedy(instance: Instance, *, per_total_time: bool, method: str) -> Result:
    began = time.perf_counter()
    tour = greedy_tour(instance, per_total_time=per_total_time)
    runtime = time.perf_counter() - began
    if tour is None:
        return Result.infeasible(method, runtime_s=runtime)
    return Result.from_indices(
        instance,
        tour,
        method=method,
        status="feasible",
        runtime_s=runtime,
        stats={"inserted": len(tour) - 2},
    )
