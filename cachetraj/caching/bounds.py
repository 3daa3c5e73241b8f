"""Bounds on every tour-and-cache pair that need no joint model, for catalogues at scale.

Two relaxations, each a fractional knapsack (the LP of the cache's 0/1 knapsack), so each
bounds the reward of every pair:

* the whole catalogue's: the cache's reward at the locations a tour visits is at most its
  reward at every location, ``sum over cached f of sum_i demand_i P[i, f]``;
* the tour's: location ``i`` earns at most ``r_i``, the fractional knapsack of its own
  file rewards within the capacity, so a pair is worth at most the tour's score with scores
  ``r``, which the degree bound of :mod:`cachetraj.solvers.degree_bound` bounds.

Both read the popularity as it is stored (sparse or dense) and nothing of size locations x
files beyond it. The caching ``exact`` method reports the lesser where its model is not
built (:func:`cachetraj.caching.exact.solve_exact`).
"""

from __future__ import annotations

import math

import numpy as np

from cachetraj.caching.catalogue import CAPACITY_TOL, Catalogue
from cachetraj.instance import Instance
from cachetraj.solvers.degree_bound import degree_bound, fractional_knapsack


def fractional_cache_value(values: np.ndarray, sizes: np.ndarray, capacity: float) -> float:
    """The most value files of these ``values`` and ``sizes`` hold within ``capacity``,
    a file split if need be (an upper bound on every cache's)."""
    values, sizes = np.asarray(values, dtype=float), np.asarray(sizes, dtype=float)
    keep = values > 0
    return fractional_knapsack(values[keep], sizes[keep], capacity + CAPACITY_TOL)


def location_reward_bounds(catalogue: Catalogue) -> np.ndarray:
    """``r_i`` of each location: the fractional knapsack of its file rewards (module docstring)."""
    rows, cols, values = catalogue.nonzero_weights()
    sizes = catalogue.sizes[cols]
    ratio = np.divide(values, sizes, out=np.full(len(values), np.inf), where=sizes > 0)
    # within each location, its files by reward per size, best first; then the running size
    order = np.lexsort((-ratio, rows))
    rows, values, sizes = rows[order], values[order], sizes[order]
    filled = np.cumsum(sizes)
    starts = np.searchsorted(rows, np.arange(catalogue.n_locations))
    before = np.concatenate([[0.0], filled])[starts]  # running size where each row begins
    filled -= np.repeat(before, np.diff(np.append(starts, len(rows))))
    room = catalogue.capacity + CAPACITY_TOL
    whole = filled <= room
    # the first file of a row that does not fit whole enters by the share that does
    share = np.where(whole, 1.0, 0.0)
    first_over = ~whole & np.concatenate([[True], (rows[1:] != rows[:-1]) | whole[:-1]])
    used = filled - sizes  # size taken before this file
    with np.errstate(divide="ignore", invalid="ignore"):
        share[first_over] = np.clip((room - used[first_over]) / sizes[first_over], 0.0, 1.0)
    return np.bincount(rows, weights=values * share, minlength=catalogue.n_locations)


def caching_bound(
    instance: Instance, catalogue: Catalogue, deadline: float = math.inf
) -> tuple[float, str]:
    """The lesser of the two bounds of the module docstring on every pair's reward.

    Returns ``(bound, kind)``: ``kind`` is ``catalogue`` or ``degree``, whichever is less;
    the degree bound is left out if its pass over all pairs would end after ``deadline``.
    """
    whole = fractional_cache_value(catalogue.file_mass(), catalogue.sizes, catalogue.capacity)
    tour = degree_bound(instance.with_scores(location_reward_bounds(catalogue)), deadline)
    if tour is None or whole <= tour:
        return whole, "catalogue"
    return tour, "degree"
