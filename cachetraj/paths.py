"""Shortest travel times and paths over a dense time matrix (Dijkstra).

They differ from the direct times where the times break the triangle inequality (an explicit
matrix), and only they give valid lower bounds on a tour's length.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from cachetraj.instance import BUDGET_TOL

if TYPE_CHECKING:
    from cachetraj.instance import Instance


def shortest_paths(times: np.ndarray, source: int) -> tuple[np.ndarray, np.ndarray]:
    """Shortest travel times from ``source`` to every location, and the paths' last hops.

    Parameters
    ----------
    times
        Square matrix of non-negative travel times, ``times[i, j]`` from ``i`` to ``j``
        (pass ``times.T`` for the times *to* ``source``).
    source
        Index of the location the paths start from.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``dist[j]``, the shortest time from ``source`` to ``j`` (``inf`` if none), and
        ``parent[j]``, the location before ``j`` on such a path (``source`` itself for
        ``source`` and for the locations it reaches best directly).
    """
    dist = np.array(times[source], dtype=float)
    dist[source] = 0.0
    parent = np.full(len(dist), source)
    done = np.zeros(len(dist), dtype=bool)
    done[source] = True
    for _ in range(len(dist) - 1):
        k = int(np.argmin(np.where(done, np.inf, dist)))
        done[k] = True
        through = dist[k] + times[k]
        better = through < dist
        dist[better] = through[better]
        parent[better] = k
    return dist, parent


def path_to(parent: np.ndarray, source: int, target: int) -> list[int]:
    """The path ``[source, ..., target]`` of the last hops of :func:`shortest_paths`."""
    path = [target]
    while path[-1] != source:
        path.append(int(parent[path[-1]]))
    return path[::-1]


def detours(instance: Instance) -> tuple[np.ndarray, np.ndarray]:
    """Shortest times from the start to each location and from each location to the end."""
    times = instance.times
    return shortest_paths(times, instance.start)[0], shortest_paths(times.T, instance.end)[0]


def reachable(instance: Instance) -> np.ndarray:
    """Boolean mask of the locations that some feasible tour can visit."""
    return reachable_within(instance, *detours(instance))


def reachable_within(instance: Instance, to: np.ndarray, back: np.ndarray) -> np.ndarray:
    """:func:`reachable` from the :func:`detours` ``to`` and ``back``."""
    mask = to + back <= instance.budget + BUDGET_TOL
    mask[[instance.start, instance.end]] = True
    return mask
