"""Nearest-neighbour candidate lists without a dense matrix, for large instances."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from cachetraj.instance import Instance


@dataclass(frozen=True)
class Neighbours:
    """The ``k`` nearest locations of each location, their travel times, and the reverse.

    ``near[i]`` lists the neighbours of ``i`` (nearest first, ``i`` itself excluded) and
    ``time[i, r] = d(i, near[i, r])``. ``reverse(j)`` lists the locations that have ``j``
    among their neighbours.
    """

    near: np.ndarray
    time: np.ndarray
    _reverse_start: np.ndarray
    _reverse: np.ndarray

    def reverse(self, j: int) -> np.ndarray:
        """Locations whose neighbour lists hold ``j``."""
        return self._reverse[self._reverse_start[j] : self._reverse_start[j + 1]]


def nearest_neighbours(instance: Instance, k: int) -> Neighbours:
    """Candidate lists from a k-d tree on the instance's coordinates.

    The tree ranks by planar distance; the times are the metric's own (``metric.pairs``),
    so a metric that is not planar Euclidean (rounded, GEO) still gets exact times and only
    the ranking is approximate.
    """
    if instance.coords is None:
        raise ValueError("nearest-neighbour lists need coordinates")
    n = instance.n
    k = max(1, min(k, n - 1))
    _, near = cKDTree(instance.coords).query(instance.coords, k=k + 1)
    near = _drop_self(np.asarray(near, dtype=np.int64).reshape(n, k + 1), k)
    rows = np.repeat(np.arange(n), k).reshape(n, k)
    time = np.asarray(instance.metric.pairs(rows, near), dtype=float)
    order = np.argsort(near, axis=None, kind="stable")
    reverse = (order // k).astype(np.int64)
    counts = np.bincount(near.ravel(), minlength=n)
    start = np.concatenate(([0], np.cumsum(counts)))
    return Neighbours(near, time, start, reverse)


def _drop_self(near: np.ndarray, k: int) -> np.ndarray:
    # The query returns each point among its own neighbours, usually first; with duplicate
    # points it may come later, so drop it wherever it is (or the last column if absent).
    own = near == np.arange(len(near))[:, None]
    missing = ~own.any(axis=1)
    own[missing, -1] = True
    return near[~own].reshape(len(near), k)
