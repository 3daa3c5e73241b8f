"""The independent caching checker: recomputes a (tour, cache) pair's reward from the tables.

Deliberately shares no code with the model or the heuristics: the tour goes through
:func:`cachetraj.check.check`, the reward is summed with plain loops. A sparse (CSR)
popularity is read entry by entry from its own arrays (``indptr``, ``indices``, ``data``),
never densified: the loop runs over the stored entries of the visited locations' rows.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence

import numpy as np

from cachetraj.caching.catalogue import CAPACITY_TOL, Catalogue
from cachetraj.check import check
from cachetraj.errors import TourError
from cachetraj.instance import Instance
from cachetraj.result import Result


def check_cache(
    instance: Instance,
    catalogue: Catalogue,
    tour: Sequence[Hashable],
    cache: Sequence[Hashable],
) -> float:
    """Verify a tour (location ids) and a cache (file ids); return the recomputed reward.

    Raises
    ------
    TourError
        On an invalid tour (see :func:`cachetraj.check.check`), an unknown or repeated file
        id, a cache over the capacity, or a catalogue for other locations.
    """
    if tuple(catalogue.locations) != tuple(instance.ids):
        raise TourError("the catalogue belongs to other locations")
    check(instance, tour)
    column = {file: f for f, file in enumerate(catalogue.files)}
    files: list[int] = []
    seen: set[int] = set()
    for file in cache:
        if file not in column:
            raise TourError(f"unknown file id {file!r}")
        if column[file] in seen:
            raise TourError(f"file {file!r} is cached twice")
        files.append(column[file])
        seen.add(column[file])
    size = 0.0
    for f in files:
        size += float(catalogue.sizes[f])
    if size > catalogue.capacity + CAPACITY_TOL:
        raise TourError(f"cache holds {size:g}, over the capacity {catalogue.capacity:g}")
    row = {location: i for i, location in enumerate(instance.ids)}
    popularity = catalogue.popularity
    reward = 0.0
    if isinstance(popularity, np.ndarray):
        for location in set(tour):
            i = row[location]
            for f in files:
                reward += float(catalogue.demand[i]) * float(popularity[i, f])
        return reward
    indptr = popularity.indptr
    for location in set(tour):
        i = row[location]
        first, last = int(indptr[i]), int(indptr[i + 1])
        columns = popularity.indices[first:last].tolist()
        values = popularity.data[first:last].tolist()
        for f, p in zip(columns, values, strict=True):
            if f in seen:
                reward += float(catalogue.demand[i]) * p
    return reward


def check_caching_result(
    instance: Instance, catalogue: Catalogue, result: Result, *, rel_tol: float = 1e-6
) -> float:
    """Check a caching result: its tour and cache, and that its score is their reward."""
    if result.status == "infeasible":
        if result.tour or result.cache:
            raise TourError("an infeasible result carries a tour or a cache")
        return 0.0
    if result.cache is None:
        raise TourError("a caching result carries no cache")
    reward = check_cache(instance, catalogue, result.tour, result.cache)
    if abs(reward - result.score) > rel_tol * max(1.0, abs(reward)):
        raise TourError(f"reported reward {result.score} but the pair earns {reward}")
    if result.bound is not None and result.score > result.bound + rel_tol * max(1.0, result.bound):
        raise TourError(f"reward {result.score} above the reported bound {result.bound}")
    return reward
