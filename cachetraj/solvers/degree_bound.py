"""A bound on every tour that needs neither the exact model nor the dense matrix.

Every location a tour visits is entered by one hop and left by another (the start is only
left and the end only entered on a path), so a tour's length is half the sum, over its
locations, of the times of the hop in and the hop out. Each such half-sum is at least
``c_v``: half the cheapest way into ``v`` plus the cheapest way out of it, from and to two
distinct other locations (a tour through three or more locations never enters and leaves one
by the same neighbour). The tour's locations therefore fit a knapsack of capacity
``budget - c(start)`` (a closed tour) or ``budget - (out(start) + in(end)) / 2`` (a path)
with weights ``c_v``, and the fractional knapsack of the scores over those weights bounds
every tour's score. The one exception, a closed tour through one location only (in and out
by the depot), is covered by the best single location. Only direct hop times enter, so the
bound holds whether or not the times obey the triangle inequality.

It is weak beside the LP bound (9-76 % above the optimum on 20 OPLib instances of 48-299
nodes) but costs one pass over the pairs, a block of rows at a time from the instance's
metric, in a few megabytes: at 10 000 locations 0.9 s from the matrix's rows, 6 s computing
the pairs, where the exact model would hold 10^8 arcs. The ``exact`` method falls back on it
where the model is over its size limit (:func:`cachetraj.solvers.exact.solve_exact`).
"""

from __future__ import annotations

import math
import time

import numpy as np

from cachetraj.instance import BUDGET_TOL, Instance


def cheapest_hops(
    instance: Instance, deadline: float = math.inf
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Per location: the cheapest hop out, the cheapest hop in, and ``c_v`` (module docstring).

    Returns ``(out, into, through)``: ``out[v]`` the least time from ``v`` to another
    location, ``into[v]`` the least time to ``v`` from another, ``through[v]`` half the least
    ``time(w, v) + time(v, u)`` over distinct ``w`` and ``u`` other than ``v`` (``inf``
    with fewer than three locations). ``None`` if the pass over all pairs, timed on its
    first block of rows, would end after ``deadline`` (``time.perf_counter()`` seconds).
    """
    n = instance.n
    # the two smallest times of each row (hops out) and of each column (hops in), and the
    # location of the smallest: where both are the same neighbour, c_v takes a second best
    out_value, out_index = np.full((n, 2), np.inf), np.full(n, -1)
    in_value, in_index = np.full((n, 2), np.inf), np.full(n, -1)
    blocks = instance.metric.row_blocks()
    began = time.perf_counter()
    for done, rows in enumerate(blocks):
        if done == 1 and began + len(blocks) * (time.perf_counter() - began) > deadline:
            return None
        block = instance.metric.block(rows)
        block[np.arange(len(rows)), rows] = np.inf  # no loops
        out_value[rows] = _two_smallest(block, axis=1).T
        out_index[rows] = np.argmin(block, axis=1)
        least = _two_smallest(block, axis=0)
        better = least[0] < in_value[:, 0]
        in_value[:, 1] = np.where(
            better, np.minimum(in_value[:, 0], least[1]), np.minimum(in_value[:, 1], least[0])
        )
        in_value[:, 0] = np.minimum(in_value[:, 0], least[0])
        in_index[better] = rows[np.argmin(block, axis=0)][better]
    through = np.where(
        out_index == in_index,
        np.minimum(in_value[:, 0] + out_value[:, 1], in_value[:, 1] + out_value[:, 0]),
        in_value[:, 0] + out_value[:, 0],
    )
    return out_value[:, 0], in_value[:, 0], 0.5 * through


def _two_smallest(block: np.ndarray, axis: int) -> np.ndarray:
    # the smallest and second smallest along axis, stacked first (inf if there is no second)
    if block.shape[axis] < 2:
        first = block.min(axis=axis)
        return np.stack([first, np.full_like(first, np.inf)])
    return np.moveaxis(np.partition(block, 1, axis=axis).take([0, 1], axis=axis), axis, 0)


def degree_bound(instance: Instance, deadline: float = math.inf) -> float | None:
    """An upper bound on the score of every tour within the budget (module docstring).

    Parameters
    ----------
    instance
        The instance (closed tour or path); its times come from its metric, a block of
        rows at a time, so no dense matrix is built.
    deadline
        ``time.perf_counter()`` seconds the pass over all pairs must end by.

    Returns
    -------
    float or None
        The bound, rounded down when every score is an integer; ``None`` if the pass would
        end after ``deadline`` (:func:`cheapest_hops`).
    """
    hops = cheapest_hops(instance, deadline)
    if hops is None:
        return None
    out, into, through = hops
    s, e = instance.start, instance.end
    optional = np.ones(instance.n, dtype=bool)
    optional[[s, e]] = False
    optional &= instance.scores > 0  # only their weight could enter a tour's score
    scores, weights = instance.scores[optional], through[optional]
    if instance.closed:
        capacity = instance.budget + BUDGET_TOL - through[s]
        # a tour through one location enters and leaves it by the depot: c_v does not hold
        alone = float(scores.max(initial=0.0))
    else:
        capacity = instance.budget + BUDGET_TOL - 0.5 * (out[s] + into[e])
        alone = 0.0
    bound = instance.fixed_score + max(alone, fractional_knapsack(scores, weights, capacity))
    if instance.integer_scores:
        bound = math.floor(bound + 1e-9 * max(1.0, abs(bound)))
    return float(bound)


def fractional_knapsack(values: np.ndarray, weights: np.ndarray, capacity: float) -> float:
    """The LP of the 0-1 knapsack of items of ``values`` (> 0) and ``weights`` (>= 0): the
    items by value per weight, the first that does not fit split (0 below zero capacity)."""
    if capacity < 0 or not np.isfinite(capacity):
        return 0.0 if capacity < 0 else float(values.sum())
    ratio = np.divide(values, weights, out=np.full(len(values), np.inf), where=weights > 0)
    order = np.argsort(-ratio, kind="stable")
    filled = np.cumsum(weights[order])
    whole = int(np.searchsorted(filled, capacity, side="right"))
    total = float(values[order[:whole]].sum())
    if whole < len(order):
        left = capacity - (filled[whole - 1] if whole else 0.0)
        total += float(values[order[whole]]) * left / float(weights[order[whole]])
    return total
