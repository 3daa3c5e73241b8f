"""Subtour separation at fractional points: min cuts on the LP support graph.

Plain data in (arc and visit values as arrays), vertex sets out, like
:mod:`cachetraj.solvers.separation`. For a set ``S`` avoiding start and end and ``k`` in ``S``
the cut ``sum_{i in S, j not in S} x[i, j] >= y[k]`` is violated when the capacity leaving
``S`` on the support graph (capacities ``x*``) is below ``y*_k``. Because flow is conserved at
every node of ``S``, the flow entering ``S`` equals the flow leaving it, so the most violated
set for ``k`` is the sink side of a minimum cut between the source (start and end merged)
and ``k``.
"""

from __future__ import annotations

import numpy as np

from cachetraj.jit import jit
from cachetraj.solvers.maxflow import residual_network, sink_side

#: Arc values above which connected components are tried before any max-flow is run.
_THRESHOLDS = np.array([0.0, 0.3, 0.7])


def fractional_subtours(
    tails: np.ndarray,
    heads: np.ndarray,
    arc_values: np.ndarray,
    visit_values: np.ndarray,
    start: int,
    end: int,
    *,
    tolerance: float = 1e-3,
    max_flow: bool = True,
) -> list[tuple[set[int], int]]:
    """Vertex sets whose subtour cut the LP point violates by more than ``tolerance``.

    Parameters
    ----------
    tails, heads
        Arc ``a`` runs from location ``tails[a]`` to ``heads[a]`` (indices ``0 .. n-1``).
    arc_values
        LP value ``x*`` of each arc.
    visit_values
        LP value ``y*`` of each of the ``n`` locations (the start's and end's are ignored).
    start, end
        The tour's start and end indices (equal for a closed tour).
    tolerance
        Smallest violation ``y*_k - x*(delta+(S))`` reported.
    max_flow
        Search minimum cuts when no connected component gives a violated set; without it
        only the components are tried.

    Returns
    -------
    list of (set of int, int)
        Pairs ``(S, k)``: ``S`` avoids start and end, ``k`` in ``S`` has the largest ``y*`` of
        ``S``, and ``x*(delta+(S)) < y*_k - tolerance``; each set once. Components of the
        support graph (and of its heavier arcs) that miss start and end are tried first; if
        none is violated, the minimum-cut search finds a violated set whenever one exists.
    """
    n = len(visit_values)
    support = arc_values > 1e-9
    tails = np.ascontiguousarray(tails[support], dtype=np.int64)
    heads = np.ascontiguousarray(heads[support], dtype=np.int64)
    caps = np.ascontiguousarray(arc_values[support], dtype=np.float64)
    y = np.array(visit_values, dtype=float)
    y[[start, end]] = 0.0
    found: dict[frozenset[int], int] = {}

    def report(inside: np.ndarray) -> None:
        found.setdefault(frozenset(inside.tolist()), int(inside[np.argmax(y[inside])]))

    # Any vertex set may be tried, since its cut value is checked exactly.
    labels, violated = _violated_components(tails, heads, caps, y, start, end, tolerance)
    for label, roots in zip(labels, violated, strict=True):
        for root in np.flatnonzero(roots):
            report(np.flatnonzero(label == root))
    if found or not max_flow:
        return [(set(members), k) for members, k in found.items()]
    for members in _min_cut_sets(n, tails, heads, caps, y, start, end, tolerance):
        if _violated(tails, heads, caps, members, y, tolerance):
            report(np.flatnonzero(members))
    return [(set(members), k) for members, k in found.items()]


@jit
def _violated_components(tails, heads, caps, y, start, end, tolerance):
    # For each threshold of _THRESHOLDS: the weak components of the arcs above it (a label
    # per vertex: its component's root) and which roots' components avoid start and end
    # and violate their cut, x*(delta+(S)) over all support arcs < max y*_k - tolerance.
    # One compiled pass: three scipy graphs per call cost 1.8 ms, a quarter of SCIP's time
    # on st70-gen4-85.
    n = len(y)
    labels = np.empty((len(_THRESHOLDS), n), np.int64)
    violated = np.zeros((len(_THRESHOLDS), n), np.bool_)
    parent = np.empty(n, np.int64)
    for t in range(len(_THRESHOLDS)):
        parent[:] = np.arange(n)
        for a in range(len(tails)):
            if caps[a] > _THRESHOLDS[t]:
                i, j = _root(parent, tails[a]), _root(parent, heads[a])
                parent[max(i, j)] = min(i, j)
        for i in range(n):
            labels[t, i] = _root(parent, i)
        leaving = np.zeros(n)
        most = np.zeros(n)
        for a in range(len(tails)):
            if labels[t, tails[a]] != labels[t, heads[a]]:
                leaving[labels[t, tails[a]]] += caps[a]
        for i in range(n):
            most[labels[t, i]] = max(most[labels[t, i]], y[i])
        for root in range(n):
            if labels[t, root] == root and leaving[root] < most[root] - tolerance:
                violated[t, root] = True
        violated[t, labels[t, start]] = violated[t, labels[t, end]] = False
    return labels, violated


@jit
def _root(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@jit
def _violated(tails, heads, caps, members, y, tolerance):
    # x*(delta+(S)) < max_{k in S} y*_k - tolerance for the set S = members
    leaving, most = 0.0, 0.0
    for a in range(len(tails)):
        if members[tails[a]] and not members[heads[a]]:
            leaving += caps[a]
    for i in range(len(y)):
        if members[i]:
            most = max(most, y[i])
    return leaving < most - tolerance


@jit
def _min_cut_sets(n, tails, heads, caps, y, start, end, tolerance):
    # Max-flow from the source to each candidate, in decreasing y. A candidate whose cuts
    # all hold is merged into the source: every set containing it then carries at least y of
    # it >= y of any later candidate, so no violated set for a later one contains it.
    # Returns the violated sink sides found, one row each.
    first, arcs, to, capacity = residual_network(n, tails, heads, caps)
    merged = np.zeros(n, np.bool_)
    merged[start] = merged[end] = True
    sets = np.zeros((n, n), np.bool_)
    count = 0
    for k in np.argsort(-y, kind="mergesort"):
        if y[k] <= tolerance:
            break
        side = sink_side(first, arcs, to, capacity, merged, k, y[k] - tolerance)
        if side[k] and _violated(tails, heads, caps, side, y, tolerance):
            sets[count] = side
            count += 1
        else:
            merged[k] = True
    return sets[:count]
