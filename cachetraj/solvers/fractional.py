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
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

#: Arc values above which connected components are tried before any max-flow is run.
_THRESHOLDS = (0.0, 0.3, 0.7)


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
    tails, heads, caps = tails[support], heads[support], arc_values[support]
    y = np.array(visit_values, dtype=float)
    y[[start, end]] = 0.0
    source = [start, end]
    found: dict[frozenset[int], int] = {}

    def report(members: np.ndarray) -> bool:
        inside = np.flatnonzero(members)
        k = int(inside[np.argmax(y[inside])])
        if caps[members[tails] & ~members[heads]].sum() >= y[k] - tolerance:
            return False
        found.setdefault(frozenset(inside.tolist()), k)
        return True

    # Any vertex set may be tried, since its cut value is checked exactly.
    for threshold in _THRESHOLDS:
        heavy = caps > threshold
        graph = csr_matrix((np.ones(int(heavy.sum())), (tails[heavy], heads[heavy])), (n, n))
        _, label = connected_components(graph, directed=True, connection="weak")
        for component in set(label.tolist()) - {label[start], label[end]}:
            members = label == component
            if y[members].max() > tolerance:
                report(members)
    if found or not max_flow:
        return [(set(members), k) for members, k in found.items()]

    # Max-flow from the source to each candidate, in decreasing y. A candidate whose cuts
    # all hold is merged into the source: every set containing it then carries at least y of
    # it >= y of any later candidate, so no violated set for a later one contains it.
    network = _Network(n, tails.tolist(), heads.tolist(), caps.tolist())
    merged = np.zeros(n, dtype=bool)
    merged[source] = True
    for k in np.argsort(-y, kind="stable"):
        if y[k] <= tolerance:
            break
        sink_side = network.sink_side(merged, int(k), float(y[k]) - tolerance)
        if sink_side is None or not report(sink_side):
            merged[k] = True
    return [(set(members), k) for members, k in found.items()]


class _Network:
    """A small residual network for repeated max-flows (augmenting shortest paths).

    The flows here are at most 1 and the support graphs of LP points are sparse, so a few
    breadth-first augmentations settle each one; the search stops as soon as the flow
    reaches the value that rules out a violated cut.
    """

    def __init__(self, n: int, tails: list[int], heads: list[int], caps: list[float]):
        self.n = n
        self.heads: list[int] = []
        self.caps: list[float] = []
        self.out: list[list[int]] = [[] for _ in range(n)]
        for i, j, c in zip(tails, heads, caps, strict=True):
            # arc 2e runs i -> j with capacity c, its twin 2e + 1 is the residual j -> i
            self.out[i].append(len(self.heads))
            self.heads.append(j)
            self.caps.append(c)
            self.out[j].append(len(self.heads))
            self.heads.append(i)
            self.caps.append(0.0)

    def sink_side(self, sources: np.ndarray, sink: int, enough: float) -> np.ndarray | None:
        """Nodes the sources cannot reach once a maximum flow to ``sink`` is sent.

        Returns ``None`` if the flow reaches ``enough`` (then no cut below it exists).
        """
        residual = list(self.caps)
        heads, out = self.heads, self.out
        roots = np.flatnonzero(sources).tolist()
        flow = 0.0
        while True:
            via = [-1] * self.n
            seen = [False] * self.n
            for r in roots:
                seen[r] = True
            queue = list(roots)
            for i in queue:
                if seen[sink]:
                    break
                for arc in out[i]:
                    j = heads[arc]
                    if not seen[j] and residual[arc] > 1e-12:
                        seen[j] = True
                        via[j] = arc
                        queue.append(j)
            if not seen[sink]:
                return ~np.array(seen)
            bottleneck, j = float("inf"), sink
            while via[j] >= 0:
                bottleneck = min(bottleneck, residual[via[j]])
                j = heads[via[j] ^ 1]
            j = sink
            while via[j] >= 0:
                residual[via[j]] -= bottleneck
                residual[via[j] ^ 1] += bottleneck
                j = heads[via[j] ^ 1]
            flow += bottleneck
            if flow >= enough:
                return None
