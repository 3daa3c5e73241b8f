"""Arrival-time cuts: the arrival-time flow of the UTD model, projected onto the arcs.

The ``"time"`` formulation (:mod:`cachetraj.models.utd`) gives each used arc ``a = (i, j)``
the time ``g_a`` the tour reaches ``j`` by it, within ``[early_a, late_a] x_a``
(``early_a = to_i + d_a`` with ``to`` the shortest times from the start, ``late_a =
budget - back_j`` with ``back`` those to the end; ``g_a = d_a x_a`` on the arcs out of the
start), and every location but the end passes on what it received plus its hop,
``g(out of i) - g(into i) = sum_{a out of i} d_a x_a``. Its LP forbids a fraction of a tour
longer than the budget beside a shorter one, which the budget row alone lets through; it
doubles the columns, and SCIP's LP on it is slow (gr137-gen3-50: one node in 60 s).

By Hoffman's circulation theorem such ``g`` exists for an arc point ``x`` exactly when, for
every set ``X`` of nodes (the end, or a closed tour's return to the start, a node of its
own that receives ``-sum_a d_a x_a``),

    sum_{i in X} b_i(x) - sum_{a leaving X} late_a x_a + sum_{a entering X} early_a x_a <= 0,

``b_i(x) = sum_{a out of i} d_a x_a``. These rows are valid for every tour and need no new
column; the most violated one at a point is a minimum cut of a flow network with the
point's windows as capacities (:func:`violated_arrival_set`), so separating them gives the
projection of the time formulation's LP bound on the arcs alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cachetraj.instance import Instance
from cachetraj.models.utd import arrival_windows
from cachetraj.solvers.maxflow import residual_network, sink_side


@dataclass(frozen=True)
class ArrivalWindows:
    """Per arc of a UTD graph: its time, earliest and latest arrival at its head per unit
    of ``x`` (equal on the arcs out of the start), its head in the network of the cuts (a
    closed tour's return to the start is node ``n``), that node and the network's size."""

    tails: np.ndarray
    heads: np.ndarray
    times: np.ndarray
    early: np.ndarray
    late: np.ndarray
    sink: int
    nodes: int

    @classmethod
    def of(cls, instance: Instance, tails: np.ndarray, heads: np.ndarray) -> ArrivalWindows:
        """The windows of the arcs ``tails -> heads`` of ``instance``."""
        s, e, n = instance.start, instance.end, instance.n
        tails, heads = np.asarray(tails, dtype=np.int64), np.asarray(heads, dtype=np.int64)
        times, early, late = arrival_windows(instance, tails, heads)
        # the network's capacities late - early must not be negative: an arc no tour uses
        # gets an empty window (its coefficient does not matter, no tour has it)
        late = np.where(tails == s, times, np.maximum(late, early))
        sink = n if instance.closed else e
        heads = np.where(heads == e, sink, heads) if instance.closed else heads
        return cls(tails, heads, times, early, late, sink, n + 1 if instance.closed else n)

    def coefficients(self, inside: np.ndarray) -> np.ndarray:
        """Per arc, its coefficient in the cut of the node set ``inside`` (a mask over the
        :attr:`nodes` of the network), whose right-hand side is 0."""
        tail_in, head_in = inside[self.tails], inside[self.heads]
        coefs = np.where(tail_in, self.times, 0.0)
        if inside[self.sink]:
            coefs = coefs - self.times
        coefs = coefs - np.where(tail_in & ~head_in, self.late, 0.0)
        return coefs + np.where(~tail_in & head_in, self.early, 0.0)


def violated_arrival_set(
    windows: ArrivalWindows, arc_values: np.ndarray, tolerance: float
) -> np.ndarray | None:
    """The node set (a mask over the network's nodes) of the most violated arrival cut at the arc
    point ``arc_values``, if it is violated by more than ``tolerance`` (in time units), else
    ``None``."""
    w, x = windows, np.asarray(arc_values, dtype=float)
    nodes = w.nodes
    low, high = w.early * x, w.late * x
    # node balances after sending the lower bounds: b_i - l(out of i) + l(into i)
    balance = np.bincount(w.tails, weights=w.times * x - low, minlength=nodes)
    balance += np.bincount(w.heads, weights=low, minlength=nodes)
    balance[w.sink] -= float(w.times @ x)
    source, target = nodes, nodes + 1
    supply = np.flatnonzero(balance > 0)
    demand = np.flatnonzero(balance < 0)
    free = (high - low) > 1e-12
    tails = np.concatenate([w.tails[free], np.full(len(supply), source), demand])
    heads = np.concatenate([w.heads[free], supply, np.full(len(demand), target)])
    caps = np.concatenate([(high - low)[free], balance[supply], -balance[demand]])
    needed = float(balance[supply].sum())
    if needed <= tolerance:
        return None
    network = residual_network(nodes + 2, tails, heads, caps)
    sources = np.zeros(nodes + 2, dtype=np.bool_)
    sources[source] = True
    side = sink_side(*network, sources, target, needed - tolerance)
    if not side.any():
        return None
    return ~side[:nodes]
