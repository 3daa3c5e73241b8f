"""Nearest-neighbour candidate lists without a dense matrix, for large instances."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.spatial import cKDTree

from cachetraj.instance import Instance
from cachetraj.interrupt import clock

#: Locations per k-d tree query between deadline checks.
QUERY_BLOCK = 20000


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


def nearest_neighbours(instance: Instance, k: int, deadline: float = np.inf) -> Neighbours | None:
    """Candidate lists from a k-d tree on the instance's coordinates.

    The tree ranks by planar distance; the times are the metric's own (``metric.pairs``),
    so a metric that is not planar Euclidean (rounded, GEO) still gets exact times and only
    the ranking is approximate. ``None`` if ``deadline`` passes before the lists are done
    (the tree is queried in blocks).
    """
    if instance.coords is None:
        raise ValueError("nearest-neighbour lists need coordinates")
    n = instance.n
    k = max(1, min(k, n - 1))
    tree = cKDTree(instance.coords, balanced_tree=False, compact_nodes=False)
    near = np.empty((n, k), dtype=np.int64)
    time = np.empty((n, k))
    rows = np.repeat(np.arange(n), k).reshape(n, k)
    for first in range(0, n, QUERY_BLOCK):
        if clock() >= deadline:
            return None
        block = slice(first, min(n, first + QUERY_BLOCK))
        _, found = tree.query(instance.coords[block], k=k + 1, workers=-1)
        found = np.asarray(found, dtype=np.int64).reshape(-1, k + 1)
        near[block] = _drop_self(found, k, first)
        time[block] = instance.metric.pairs(rows[block], near[block])
    # the reverse lists: a counting sort of the neighbour entries by neighbour (CSR)
    grouped = sparse.csr_array(
        (np.ones(n * k, dtype=np.int8), (near.ravel(), rows.ravel())), shape=(n, n)
    )
    start = grouped.indptr.astype(np.int64)
    reverse = grouped.indices.astype(np.int64)
    return Neighbours(near, time, start, reverse)


def _drop_self(near: np.ndarray, k: int, first: int = 0) -> np.ndarray:
    # The query returns each point among its own neighbours, usually first; with duplicate
    # points it may come later, so drop it wherever it is (or the last column if absent).
    # ``near`` holds the rows of locations first, first + 1, ...
    own = near == np.arange(first, first + len(near))[:, None]
    missing = ~own.any(axis=1)
    own[missing, -1] = True
    return near[~own].reshape(len(near), k)
