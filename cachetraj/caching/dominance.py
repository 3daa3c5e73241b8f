"""Dominance between files: which files an optimal cache can do without.

File ``g`` dominates file ``f`` when it is no larger and earns at least as much at every
location a tour can reach (``w_ig >= w_if``; identical files are ordered by index). Swapping
a cached ``f`` for an uncached dominator keeps the cache within capacity and the reward at
least as high, and repeated swaps end (each moves up the dominance order), so some optimal
cache holds, with each file it holds, all of that file's dominators. Hence two reductions,
both keeping an optimal solution:

* ``cached[f] <= cached[g]`` for ``g`` dominating ``f``;
* ``cached[f] = 0`` when ``f`` has more dominators than files fit beside it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cachetraj.caching.catalogue import CAPACITY_TOL, Catalogue
from cachetraj.caching.knapsack import best_cache

#: Dominance rows kept per file (the closest dominators): a few suffice to propagate.
ROWS_PER_FILE = 2


@dataclass(frozen=True)
class Dominance:
    """Files no optimal cache needs, and rows ``cached[f] <= cached[g]`` as ``(f, g)``."""

    excluded: tuple[int, ...]
    rows: tuple[tuple[int, int], ...]

    def canonical(self, catalogue: Catalogue, tour: list[int]) -> list[int]:
        """A best cache for ``tour`` that obeys the reductions (a MIP start they accept)."""
        values = catalogue.file_values(tour).copy()
        values[list(self.excluded)] = 0.0
        cache = set(best_cache(values, catalogue.sizes, catalogue.capacity))
        changed = True
        while changed:  # each swap moves up the dominance order, so this ends
            changed = False
            for f, g in self.rows:
                if f in cache and g not in cache:
                    cache.remove(f)
                    cache.add(g)
                    changed = True
        return sorted(cache)


def file_dominance(catalogue: Catalogue, locations: np.ndarray) -> Dominance:
    """The dominance reductions of ``catalogue`` over the given location indices."""
    weights = np.asarray(_dense_rows(catalogue, locations))
    sizes = catalogue.sizes
    n_files = catalogue.n_files
    order = np.argsort(sizes, kind="stable")
    sorted_sizes = sizes[order]
    excluded, rows = [], []
    for f in range(n_files):
        at_least = (weights >= weights[:, [f]]).all(axis=0) & (sizes <= sizes[f])
        at_least[f] = False
        identical = at_least & (weights <= weights[:, [f]]).all(axis=0) & (sizes == sizes[f])
        dominators = np.flatnonzero(at_least & ~(identical & (np.arange(n_files) > f)))
        if len(dominators) == 0:
            continue
        if len(dominators) > _beside(sorted_sizes, order, f, catalogue.capacity):
            excluded.append(f)
            continue
        margin = weights[:, dominators].sum(axis=0) - weights[:, f].sum()
        closest = dominators[np.argsort(margin, kind="stable")[:ROWS_PER_FILE]]
        rows += [(f, int(g)) for g in closest]
    return Dominance(tuple(excluded), tuple(rows))


def _beside(sorted_sizes: np.ndarray, order: np.ndarray, f: int, capacity: float) -> int:
    """Most files other than ``f`` that fit in the capacity together with ``f``."""
    others = sorted_sizes[order != f]
    room = capacity + CAPACITY_TOL - float(sorted_sizes[np.flatnonzero(order == f)[0]])
    return int(np.searchsorted(np.cumsum(others), room, side="right"))


def _dense_rows(catalogue: Catalogue, locations: np.ndarray) -> np.ndarray:
    weights = catalogue.weights
    if catalogue.is_sparse:
        return weights[locations].toarray()
    return weights[locations]
