"""The heuristic for large instances: candidate lists, no dense travel-time matrix.

Only the ``k`` nearest neighbours of each location are considered (a k-d tree on the
coordinates), and travel times are computed on demand with ``metric.pairs``, so memory grows
as ``n * k``. The tour is built by ratio insertion (score over added time) into the hops next
to a location's neighbours, kept in a heap with lazy re-evaluation; then neighbour-list 2-opt
and node moves (Or-opt of one location) shorten it and insertion refills the freed budget,
until neither changes the tour or the time is up. The rest of the time goes to the iterated
local search of :mod:`.ils` on a dense sub-matrix: of the whole tour and the locations near
it while they number at most :data:`POOL_LIMIT`, else stretch by stretch along the tour.

Times are taken as symmetric (every coordinate metric is) and a path whose direct
start-to-end hop is over the budget is reported infeasible (the triangle inequality).
"""

from __future__ import annotations

import heapq
import time

import numpy as np

from cachetraj.heuristics.neighbours import Neighbours, nearest_neighbours
from cachetraj.heuristics.search import search
from cachetraj.heuristics.tour_ops import EPS, TourData
from cachetraj.instance import BUDGET_TOL, Instance
from cachetraj.interrupt import clock
from cachetraj.result import Result

#: Neighbours per location.
NEIGHBOURS = 10
#: Largest pool (tour and nearby locations) that the dense search polishes.
POOL_LIMIT = 1200
#: Tour locations per stretch when the tour is too long to polish whole.
WINDOW = 150


def large_heuristic(
    instance: Instance,
    *,
    deadline: float,
    seed: int = 0,
    max_iterations: int | None = None,
    began: float | None = None,
) -> Result:
    """Candidate-list insertion and neighbour-list shortening (see the module notes).

    ``max_iterations`` caps the refill-and-shorten rounds; ``seed`` is unused (the method is
    deterministic). Requires coordinates.
    """
    began = time.perf_counter() if began is None else began
    pair = _pair_times(instance)
    if pair(instance.start, instance.end) > instance.budget + BUDGET_TOL:
        return Result.infeasible("heuristic", runtime_s=time.perf_counter() - began)
    neighbours = nearest_neighbours(instance, NEIGHBOURS, deadline)
    if neighbours is None:  # out of time before the candidate lists were done
        return Result.from_indices(
            instance,
            [instance.start, instance.end],
            method="heuristic",
            status="feasible",
            runtime_s=time.perf_counter() - began,
            stats={"rounds": 0, "neighbours": 0, "pool": 0, "iterations": 0},
        )
    tour = _Tour(instance, neighbours)
    start, end = instance.start, instance.end
    first = np.concatenate(
        (
            neighbours.near[start],
            neighbours.near[end],
            neighbours.reverse(start),
            neighbours.reverse(end),
        )
    )
    tour.fill(tour.unvisited(np.unique(first)), via=start, deadline=deadline)
    rounds = 0
    while max_iterations is None or rounds < max_iterations:
        if clock() >= deadline:
            break
        rounds += 1
        tour.load(shorten(instance, neighbours, tour.sequence(), deadline))
        if not tour.fill(tour.unvisited(tour.near_tour()), deadline=deadline):
            break  # the budget shortening freed takes no one
    t = tour.sequence()
    polished = 0
    pool = _pool(tour, POOL_LIMIT)
    if clock() < deadline:
        if len(pool):
            t, polished = _polish(instance, pool, t, deadline, seed, max_iterations)
        else:
            t, polished = _polish_stretches(instance, tour, deadline, seed, max_iterations)
    return Result.from_indices(
        instance,
        t,
        method="heuristic",
        status="feasible",
        runtime_s=time.perf_counter() - began,
        stats={
            "rounds": rounds,
            "neighbours": neighbours.near.shape[1],
            "pool": len(pool),
            "iterations": polished,
        },
    )


def _pool(tour: _Tour, limit: int) -> np.ndarray:
    """The tour's locations and, up to ``limit`` in all, the scored ones nearest to it.

    Start first. Empty if the tour alone has ``limit`` locations or more.
    """
    on = np.flatnonzero(tour.on)
    if len(on) >= limit:
        return np.array([], dtype=np.int64)
    near = tour.unvisited(tour.near_tour())
    if len(on) + len(near) > limit:
        # keep those closest to a tour location, by their own neighbour lists
        lists = tour.neighbours.near[near]
        gap = np.where(tour.on[lists], tour.neighbours.time[near], np.inf).min(axis=1)
        near = near[np.argsort(gap, kind="stable")[: limit - len(on)]]
    nodes = np.union1d(on, near)
    start = tour.instance.start
    return np.concatenate(([start], nodes[nodes != start]))


def _polish(
    instance: Instance,
    pool: np.ndarray,
    t: np.ndarray,
    deadline: float,
    seed: int,
    max_iterations: int | None,
) -> tuple[np.ndarray, int]:
    """Iterated local search on the sub-instance of ``pool`` (a dense ``pool x pool`` matrix)."""
    times = instance.metric.pairs(pool[:, None], pool[None, :])
    np.fill_diagonal(times, 0.0)
    data = TourData.of(times, instance.scores[pool], instance.budget)
    local = np.full(instance.n, -1, dtype=np.int64)
    local[pool] = np.arange(len(pool))
    best, iterations, _ = search(
        data, local[t], np.random.default_rng(seed), deadline, max_iterations
    )
    return pool[best], iterations


def _polish_stretches(
    instance: Instance,
    tour: _Tour,
    deadline: float,
    seed: int,
    max_iterations: int | None,
) -> tuple[np.ndarray, int]:
    """Iterated local search on stretches of a tour too long to polish whole.

    A stretch of :data:`WINDOW` tour locations and the unvisited locations near it form a
    path instance from the stretch's first to its last location, with the stretch's length
    plus the tour's slack as budget; a better path replaces the stretch. Stretches go round
    the tour, each pass shifted by half a window, until the deadline (one pass when
    ``max_iterations`` caps each stretch's search).
    """
    metric, scores = instance.metric, instance.scores
    rng = np.random.default_rng(seed)
    t = tour.sequence()
    first, passes, iterations = 0, 0, 0
    while clock() < deadline:
        if first >= len(t) - 2:  # round the tour: next pass, shifted by half a window
            passes += 1
            if max_iterations is not None:
                break
            first = (passes * WINDOW // 2) % WINDOW
        last = min(first + WINDOW, len(t) - 1)
        hops = metric.pairs(t[:-1], t[1:])
        stretch = t[first : last + 1]
        length = float(hops[first:last].sum())
        # the budget the rest of the tour leaves, less the checker's tolerance: stretches
        # are judged one at a time and their round-off must not add up over the budget
        budget = length + max(0.0, instance.budget - float(hops.sum()) - BUDGET_TOL)
        tour.load(t)
        pool = np.concatenate((stretch, _nearest_unvisited(tour, stretch, WINDOW)))
        times = metric.pairs(pool[:, None], pool[None, :])
        np.fill_diagonal(times, 0.0)
        data = TourData.of(times, scores[pool], budget)
        left = max(1, int(np.ceil((len(t) - first) / WINDOW)))
        stop = time.perf_counter() + (deadline - time.perf_counter()) / left
        best, rounds, _ = search(
            data, np.arange(len(stretch)), rng, min(deadline, stop), max_iterations
        )
        iterations += rounds
        path = pool[best]
        candidate = np.concatenate((t[:first], path, t[last + 1 :]))
        gained = float(scores[path].sum() - scores[stretch].sum())
        total = float(metric.pairs(candidate[:-1], candidate[1:]).sum())
        better = gained > EPS or (gained > -EPS and total < hops.sum() - EPS)
        if better and total <= instance.budget:
            t, stretch = candidate, path
        first += len(stretch) - 1
    return t, iterations


def _nearest_unvisited(tour: _Tour, stretch: np.ndarray, limit: int) -> np.ndarray:
    """Up to ``limit`` unvisited scored neighbours of ``stretch``, nearest to it first."""
    near = tour.neighbours.near[stretch].ravel()
    order = np.argsort(tour.neighbours.time[stretch].ravel(), kind="stable")
    near = near[order]
    near = near[~tour.on[near] & (tour.scores[near] > 0)]
    _, first = np.unique(near, return_index=True)
    return near[np.sort(first)[:limit]]


def _pair_times(instance: Instance):
    metric = instance.metric

    def pair(a: int, b: int) -> float:
        return float(metric.pairs(np.array([a]), np.array([b]))[0])

    return pair


class _Tour:
    """A tour as a doubly linked list over the instance's locations."""

    def __init__(self, instance: Instance, neighbours: Neighbours):
        n = instance.n
        self.instance = instance
        self.metric = instance.metric
        self.neighbours = neighbours
        self.scores = instance.scores
        self.limit = instance.budget  # no tolerance: on-demand times may differ by round-off
        self.succ = np.full(n, -1, dtype=np.int64)
        self.pred = np.full(n, -1, dtype=np.int64)
        self.hop = np.zeros(n)  # hop[a] = d(a, succ[a])
        self.on = np.zeros(n, dtype=bool)
        self.version = np.zeros(n, dtype=np.int64)
        self.load(np.array([instance.start, instance.end]))

    def load(self, t: np.ndarray) -> None:
        """Replace the tour by the sequence ``t`` (start to end)."""
        self.succ[:] = -1
        self.pred[:] = -1
        self.on[:] = False
        self.on[t] = True
        self.succ[t[:-1]] = t[1:]
        self.pred[t[1:]] = t[:-1]
        steps = self.metric.pairs(t[:-1], t[1:])
        self.hop[t[:-1]] = steps
        self.length = float(np.sum(steps))

    def sequence(self) -> np.ndarray:
        """The tour from start to end."""
        start, end = self.instance.start, self.instance.end
        out = [start]
        here = self.succ[start]
        while here != end:
            out.append(int(here))
            here = self.succ[here]
        out.append(end)
        return np.array(out, dtype=np.int64)

    def near_tour(self) -> np.ndarray:
        """Locations next to the tour: neighbours of tour locations, and their reverse."""
        on = np.flatnonzero(self.on)
        touching = self.on[self.neighbours.near].any(axis=1)
        return np.union1d(self.neighbours.near[on].ravel(), np.flatnonzero(touching))

    def unvisited(self, nodes: np.ndarray) -> np.ndarray:
        """Those of ``nodes`` off the tour with a positive score."""
        nodes = np.asarray(nodes, dtype=np.int64)
        return nodes[~self.on[nodes] & (self.scores[nodes] > 0)]

    def fill(
        self, candidates: np.ndarray, via: int | None = None, deadline: float = np.inf
    ) -> bool:
        """Ratio insertion from a heap, starting with ``candidates``; whether any went in.

        Each candidate is priced at the hops next to its tour neighbours and, if given, next
        to the tour location ``via``. Stops at ``deadline`` (every step keeps the tour
        within the budget).
        """
        heap: list[tuple] = []
        self._push(heap, candidates, via)
        inserted = False
        steps = 0
        while heap:
            steps += 1
            if steps % 64 == 0 and clock() >= deadline:
                break
            _, _, u, version, a, b, cost = heapq.heappop(heap)
            if self.on[u] or version != self.version[u]:
                continue
            if self.succ[a] != b:  # the hop was split since: price u again around a
                self._push(heap, np.array([u]), a)
                continue
            if self.length + cost > self.limit:
                continue  # it returns to the heap if a neighbour joins the tour
            self._insert(u, a, b)
            inserted = True
            near = self.neighbours
            self._push(heap, self.unvisited(np.union1d(near.near[u], near.reverse(u))), u)
        return inserted

    def _insert(self, u: int, a: int, b: int) -> None:
        into_u, out_of_u = self.metric.pairs(np.array([a, u]), np.array([u, b]))
        self.length += float(into_u + out_of_u - self.hop[a])
        self.succ[a], self.pred[u] = u, a
        self.succ[u], self.pred[b] = b, u
        self.hop[a], self.hop[u] = into_u, out_of_u
        self.on[u] = True

    def _push(self, heap: list, nodes: np.ndarray, via: int | None = None) -> None:
        """Price each node's cheapest insertion next to a tour neighbour (or ``via``)."""
        if len(nodes) == 0:
            return
        near = self.neighbours.near[nodes]  # nodes x k
        to_near = self.neighbours.time[nodes]
        if via is not None:
            extra = np.full(len(nodes), via)
            near = np.column_stack((near, extra))
            to_near = np.column_stack((to_near, self.metric.pairs(nodes, extra)))
        rows = np.repeat(nodes[:, None], near.shape[1], axis=1)
        before, after = self.pred[near], self.succ[near]
        # hop (pred v, v) and hop (v, succ v) for every tour neighbour v
        first = self.on[near] & (before >= 0)
        second = self.on[near] & (after >= 0)
        cost = np.full((len(nodes), 2 * near.shape[1]), np.inf)
        k = near.shape[1]
        if first.any():
            cost[:, :k][first] = (
                self.metric.pairs(before[first], rows[first])
                + to_near[first]
                - self.hop[before[first]]
            )
        if second.any():
            cost[:, k:][second] = (
                to_near[second]
                + self.metric.pairs(rows[second], after[second])
                - self.hop[near[second]]
            )
        best = np.argmin(cost, axis=1)
        cheapest = cost[np.arange(len(nodes)), best]
        column = best % k
        starts_at_v = best >= k
        v = near[np.arange(len(nodes)), column]
        a = np.where(starts_at_v, v, before[np.arange(len(nodes)), column])
        b = np.where(starts_at_v, after[np.arange(len(nodes)), column], v)
        self.version[nodes] += 1
        for i in np.flatnonzero(np.isfinite(cheapest)):
            u = int(nodes[i])
            c = float(cheapest[i])
            ratio = self.scores[u] / c if c > EPS else np.inf
            entry = (-ratio, c, u, int(self.version[u]), int(a[i]), int(b[i]), c)
            heapq.heappush(heap, entry)


def shorten(
    instance: Instance, neighbours: Neighbours, t: np.ndarray, deadline: float
) -> np.ndarray:
    """Neighbour-list 2-opt and one-location moves until none shortens the tour.

    Each round prices every move at once and applies a set of improving moves that touch
    disjoint stretches of the tour (best first): such moves do not change each other's gains,
    so one pricing serves many moves.
    """
    metric = instance.metric
    near, near_time = neighbours.near, neighbours.time
    t = t.copy()
    while clock() < deadline:
        m = len(t) - 1  # hops
        if m < 3:
            return t
        position = np.full(instance.n, -1, dtype=np.int64)
        position[t[1:-1]] = np.arange(1, m)  # interior only: start and end never move
        hop = metric.pairs(t[:-1], t[1:])
        moves = _two_opt_moves(metric, near, near_time, t, position, hop)
        moves += _node_moves(metric, near, near_time, t, position, hop)
        if not moves:
            return t
        moves.sort()
        busy = np.zeros(m + 1, dtype=bool)
        for _, first, last, kind, p, q in moves:
            if busy[first : last + 1].any():
                continue
            busy[first : last + 1] = True
            if kind == 0:  # reverse t[p + 1 : q + 1]
                t[p + 1 : q + 1] = t[p + 1 : q + 1][::-1].copy()
            elif q > p:  # location at p goes into hop q, after it
                t[p : q + 1] = np.concatenate((t[p + 1 : q + 1], t[p : p + 1]))
            else:  # into hop q, before it
                t[q + 1 : p + 1] = np.concatenate((t[p : p + 1], t[q + 1 : p]))
    return t


def _two_opt_moves(metric, near, near_time, t, position, hop) -> list[tuple]:
    # hop i = (a, b), hop j = (c, d) with c a neighbour of a: (a, c), (b, d) instead
    m = len(t) - 1
    a = t[:-1]
    j = position[near[a]]  # m x k
    i = np.repeat(np.arange(m)[:, None], j.shape[1], axis=1)
    valid = (j >= 0) & (np.abs(j - i) >= 2)
    i, j = i[valid], j[valid]
    delta = near_time[a][valid] + metric.pairs(t[i + 1], t[j + 1]) - hop[i] - hop[j]
    good = delta < -EPS
    lo, hi = np.minimum(i[good], j[good]), np.maximum(i[good], j[good])
    return [
        (float(d), int(x), int(y) + 1, 0, int(x), int(y))
        for d, x, y in zip(delta[good], lo, hi, strict=True)
    ]


def _node_moves(metric, near, near_time, t, position, hop) -> list[tuple]:
    # location u at p into hop (c, succ c) or (pred c, c) of a neighbour c
    m = len(t) - 1
    p = np.arange(1, m)
    u = t[p]
    saved = hop[p - 1] + hop[p] - metric.pairs(t[p - 1], t[p + 1])
    q = position[near[u]]  # len(u) x k
    rows = np.repeat(np.arange(len(u))[:, None], q.shape[1], axis=1)
    out = []
    for target, other_at in ((q, q + 1), (q - 1, q - 1)):
        pp = p[:, None]
        valid = (q >= 0) & (target >= 0) & (target != pp - 1) & (target != pp)
        r, tg = rows[valid], target[valid]
        # the hop's end that is not the neighbour
        other = t[other_at[valid]]
        delta = near_time[u][valid] + metric.pairs(u[r], other) - hop[tg] - saved[r]
        good = delta < -EPS
        for d, row, hop_index in zip(delta[good], r[good], tg[good], strict=True):
            at = int(p[row])
            first, last = (
                (at - 1, int(hop_index) + 1) if hop_index > at else (int(hop_index), at + 1)
            )
            out.append((float(d), first, last, 1, at, int(hop_index)))
    return out
