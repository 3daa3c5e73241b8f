"""Maximum flow on small sparse networks of real capacities, compiled: the minimum cuts of
the separation routines (:mod:`cachetraj.solvers.fractional`,
:mod:`cachetraj.solvers.arrival_cuts`)."""

from __future__ import annotations

import numpy as np

from cachetraj.jit import jit


@jit
def residual_network(n, tails, heads, caps):
    """The residual network of ``n`` nodes and arcs ``tails -> heads`` of capacities ``caps``:
    ``(first, arcs, to, capacity)``."""
    # arc 2e runs tails[e] -> heads[e] with capacity caps[e], its twin 2e + 1 is the residual
    # arc back with none; arcs[first[i] : first[i + 1]] are the arcs leaving i
    to = np.empty(2 * len(tails), np.int64)
    capacity = np.zeros(2 * len(tails))
    first = np.zeros(n + 1, np.int64)
    for e in range(len(tails)):
        to[2 * e], to[2 * e + 1] = heads[e], tails[e]
        capacity[2 * e] = caps[e]
        first[tails[e] + 1] += 1
        first[heads[e] + 1] += 1
    first = np.cumsum(first)
    arcs = np.empty(2 * len(tails), np.int64)
    filled = first[:-1].copy()
    for arc in range(2 * len(tails)):
        tail = to[arc ^ 1]
        arcs[filled[tail]] = arc
        filled[tail] += 1
    return first, arcs, to, capacity


@jit
def sink_side(first, arcs, to, capacity, sources, sink, enough):
    """Mask of the nodes on the sink's side of a minimum cut between the ``sources`` (a mask)
    and ``sink`` of a :func:`residual_network`, or all False once ``enough`` flow gets
    through."""
    # the nodes the sources cannot reach once a maximum flow to sink is sent (augmenting
    # shortest paths, polynomial whatever the capacities; the networks here are sparse, so
    # a few augmentations settle each); all False once the flow reaches enough (no cut
    # below it)
    n = len(sources)
    residual = capacity.copy()
    via = np.empty(n, np.int64)
    seen = np.empty(n, np.bool_)
    queue = np.empty(n, np.int64)
    flow = 0.0
    while True:
        via[:] = -1
        seen[:] = sources
        tail = 0
        for i in range(n):
            if sources[i]:
                queue[tail] = i
                tail += 1
        head = 0
        while head < tail and not seen[sink]:
            i = queue[head]
            head += 1
            for arc in arcs[first[i] : first[i + 1]]:
                j = to[arc]
                if not seen[j] and residual[arc] > 1e-12:
                    seen[j] = True
                    via[j] = arc
                    queue[tail] = j
                    tail += 1
        if not seen[sink]:
            return ~seen
        bottleneck, j = np.inf, sink
        while via[j] >= 0:
            bottleneck = min(bottleneck, residual[via[j]])
            j = to[via[j] ^ 1]
        j = sink
        while via[j] >= 0:
            residual[via[j]] -= bottleneck
            residual[via[j] ^ 1] += bottleneck
            j = to[via[j] ^ 1]
        flow += bottleneck
        if flow >= enough:
            return np.zeros(n, np.bool_)
