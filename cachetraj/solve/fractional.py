"""Subtour separation at fractional points: min cuts on the LP support graph.

Plain data in (arc and visit values), vertex sets out, like :mod:`cachetraj.solve.separation`.
For a set ``S`` avoiding start and end and ``k`` in ``S`` the cut
``sum_{i in S, j not in S} x[i, j] >= y[k]`` is violated when the capacity leaving ``S`` on the
support graph (capacities ``x*``) is below ``y*_k``. Because flow is conserved at every node of
``S``, the flow entering ``S`` equals the flow leaving it, so the most violated set for ``k`` is
the sink side of a minimum cut between the source (start and end merged) and ``k``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components, maximum_flow

#: Capacities are scaled to integers for scipy's max-flow; the cut values are recomputed in
#: floating point before a set is returned, so the rounding only steers the search.
_SCALE = 1_000_000


def fractional_subtours(
    arc_values: Mapping[tuple[int, int], float],
    visit_values: Mapping[int, float],
    start: int,
    end: int,
    *,
    tolerance: float = 1e-3,
) -> list[tuple[set[int], int]]:
    """Vertex sets whose subtour cut the LP point violates by more than ``tolerance``.

    Parameters
    ----------
    arc_values
        LP value of each arc variable ``x[i, j]``.
    visit_values
        LP value of each visit variable ``y[k]`` of an optional location.
    start, end
        The tour's start and end indices (equal for a closed tour).
    tolerance
        Smallest violation ``y*_k - x*(delta+(S))`` reported.

    Returns
    -------
    list of (set of int, int)
        Pairs ``(S, k)``: ``S`` avoids start and end, ``k`` in ``S`` has the largest ``y*`` of
        ``S``, and ``x*(delta+(S)) < y*_k - tolerance``. Cheap connected-component sets come
        first; max-flow sets follow for the locations they leave unseparated.
    """
    nodes = sorted({start, end, *visit_values} | {v for arc in arc_values for v in arc})
    position = {v: p for p, v in enumerate(nodes)}
    n = len(nodes)
    tails, heads, caps = [], [], []
    for (i, j), value in arc_values.items():
        if value > 1e-9:
            tails.append(position[i])
            heads.append(position[j])
            caps.append(value)
    tails = np.array(tails, dtype=np.int64)
    heads = np.array(heads, dtype=np.int64)
    caps = np.array(caps, dtype=float)
    y = np.zeros(n)
    for k, value in visit_values.items():
        y[position[k]] = value
    source = {position[start], position[end]}

    def leaving(members: np.ndarray) -> float:
        return float(caps[members[tails] & ~members[heads]].sum())

    found: list[tuple[set[int], int]] = []
    separated = np.zeros(n, dtype=bool)

    def report(members: np.ndarray) -> None:
        inside = np.flatnonzero(members)
        k = int(inside[np.argmax(y[inside])])
        if leaving(members) < y[k] - tolerance:
            found.append(({nodes[p] for p in inside}, nodes[k]))
            separated[inside] = True

    # Components of the support graph that miss start and end: violated by y_k whole.
    graph = csr_matrix((np.ones(len(caps)), (tails, heads)), shape=(n, n))
    _, label = connected_components(graph, directed=True, connection="weak")
    for component in set(label.tolist()) - {label[p] for p in source}:
        report(label == component)

    # Max-flow from the source to each remaining candidate, in decreasing y. A candidate whose
    # cuts all hold is merged into the source: every set containing it then carries at least
    # y of it >= y of any later candidate, so no violated set for a later one contains it.
    merged = np.zeros(n, dtype=bool)
    merged[list(source)] = True
    order = [int(p) for p in np.argsort(-y, kind="stable") if y[p] > tolerance]
    for k in order:
        if separated[k] or merged[k]:
            continue
        report(_min_cut_sink_side(tails, heads, caps, merged, k))
        if not separated[k]:
            merged[k] = True
    return found


def _min_cut_sink_side(
    tails: np.ndarray,
    heads: np.ndarray,
    caps: np.ndarray,
    merged: np.ndarray,
    sink: int,
) -> np.ndarray:
    """Sink side of a minimum cut between the merged source nodes and ``sink``.

    Returns the mask of original nodes (merged ones excluded) that the source cannot reach in
    the residual graph of a maximum flow; it contains ``sink``.
    """
    # Contract the merged nodes into node 0 of a relabelled graph; drop arcs inside it.
    label = np.cumsum(~merged) * (~merged)
    src_t, dst_t = label[tails], label[heads]
    keep = src_t != dst_t
    src_t, dst_t = src_t[keep], dst_t[keep]
    capacity = np.maximum(1, np.round(caps[keep] * _SCALE)).astype(np.int32)
    size = int(label.max()) + 1
    # Parallel arcs (several merged tails to one head) add up in the sparse constructor.
    graph = csr_matrix((capacity, (src_t, dst_t)), shape=(size, size))
    graph.sum_duplicates()
    target = int(label[sink])
    flow = maximum_flow(graph, 0, target).flow
    # scipy's flow is skew-symmetric, so this also opens the backward residual arcs.
    residual = (graph - flow).tocsr()
    residual.data[residual.data < 0] = 0
    residual.eliminate_zeros()
    reached = breadth_first_order(residual, 0, directed=True, return_predecessors=False)
    side = np.ones(size, dtype=bool)
    side[reached] = False
    return side[label] & ~merged
