"""Subtour separation on plain data: arc values in, vertex sets to cut off out.

Kept apart from the solvers so that every engine (the HiGHS re-solve loop, branch-and-cut
callbacks, the caching model) cuts with the same routines.
"""

from __future__ import annotations

from collections.abc import Mapping


def integer_subtours(
    arc_values: Mapping[tuple[int, int], float], start: int, end: int
) -> list[set[int]]:
    """Cycles of an integer solution that avoid the start and the end.

    Parameters
    ----------
    arc_values
        Value of each arc variable; arcs with value > 0.5 are taken as used.
    start, end
        The tour's start and end indices.

    Returns
    -------
    list of set of int
        One vertex set per subtour (connected component of the used arcs that contains
        neither start nor end).
    """
    parent: dict[int, int] = {}

    def root(k: int) -> int:
        while parent.setdefault(k, k) != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    for (i, j), value in arc_values.items():
        if value > 0.5:
            parent[root(i)] = root(j)
    components: dict[int, set[int]] = {}
    for k in list(parent):
        components.setdefault(root(k), set()).add(k)
    return [c for c in components.values() if start not in c and end not in c]
