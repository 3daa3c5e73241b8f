"""The fleet heuristic: the compiled single-UAV iterated local search per tour, and moves
between tours.

A fleet solution is one tour per UAV, disjoint in the optional locations. Every tour is
searched by the single-UAV ILS of :mod:`cachetraj.heuristics.search` (insertion, 2-opt, Or-opt,
visited/unvisited exchanges, perturbation and repair: compiled) on its UAV's travel times with
the scores of the locations the *other* tours visit set to 0 -- the search inserts only
locations with a positive score, so the tours stay disjoint and a re-search from a tour
never returns a worse one. The tours are first built one after another; then, until the
time is up, each round applies one of:

* ``research``: a tour is searched again from where it is (never worse);
* ``relocate``: between two tours ``A`` and ``B``, a location of ``A`` that fits into ``B``
  (cheapest insertion) moves to ``B`` -- the one whose removal frees most of ``A``'s budget,
  or in half the rounds a random one; then
  ``A`` (with the freed budget) and ``B`` are searched again (never worse: the move keeps
  the score);
* ``exchange``: the two tours swap one location each where that shortens them (in total)
  within their budgets -- the most, or in half the rounds a random such swap -- then both
  are searched again (never worse);
* ``perturb``: two tours lose a random share of their locations and are rebuilt in random
  order (may be worse; accepted if within :data:`ACCEPT` of the best, record-to-record).

After :data:`RESTART_AFTER` rounds without a new best the search returns to the best
solution, and one of its tours, in turn, gets a *deep* search (the others fixed) of
``ITERATIONS * 2**n`` iterations in the ``n``-th turn of the tours since the last new best
(``n`` up to :data:`DEEP_MAX`), while deep searches have taken at most :data:`DEEP_SHARE` of
all the iterations: the single-UAV search's own diversification (perturbations that grow with its
staleness, fresh starts) needs more than :data:`ITERATIONS` iterations to act, and without it
a tour boxed in by the others can stay at a poor local optimum (Chao's p6.2.f: the second of
two mirror-image paths, 534 instead of 588). It stops early once every location some UAV can
reach is visited.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from cachetraj import interrupt
from cachetraj.fleet.fleet import Fleet
from cachetraj.fleet.result import FleetResult
from cachetraj.heuristics.ils import warm_up, work_budget
from cachetraj.heuristics.search import search
from cachetraj.heuristics.tour_ops import TourData, nearest
from cachetraj.instance import BUDGET_TOL, Instance
from cachetraj.paths import reachable

METHOD = "fleet-heuristic"
#: ILS iterations of each tour search within a round (10 and ACCEPT 0.95: no miss in 10
#: runs of 2 s on p3.3.m/s/t, p3.4.n, p1.3.m, against 6 misses, mean gap 0.93 %, with 30
#: and 0.98).
ITERATIONS = 10
#: Record-to-record acceptance of perturbed solutions.
ACCEPT = 0.95
#: Rounds without a new best before the search returns to the best solution.
RESTART_AFTER = 30
#: Shares of the rounds given to relocate, exchange and perturb (the rest: research).
MOVES = {"relocate": 0.3, "exchange": 0.2, "perturb": 0.25}
#: At a restart one tour of the best, in turn, is searched with ``ITERATIONS * 2**min(n,
#: DEEP_MAX)`` iterations in the n-th turn since the last new best (the others fixed) ...
DEEP_MAX = 5
#: ... while such deep searches have run at most this share of all tour-search iterations.
DEEP_SHARE = 0.1


class _Fleet:
    """What the rounds share: each UAV's matrix, neighbour lists and budget, the scores."""

    def __init__(self, instance: Instance, fleet: Fleet, seed: int, scores=None):
        self.instance, self.fleet = instance, fleet
        self.times = TourData.of(instance.times, instance.scores, 0.0).times
        self.near = nearest(self.times)
        self.symmetric = bool(np.allclose(self.times, self.times.T, rtol=0, atol=1e-12))
        self.limits = [u.budget * u.speed + BUDGET_TOL for u in fleet.uavs]
        self.ends = np.zeros(instance.n, dtype=bool)
        self.ends[list(fleet.ends())] = True
        # each UAV's score of each location (one row per UAV; the ends' are constants)
        rows = np.broadcast_to(
            instance.scores if scores is None else scores, (fleet.size, instance.n)
        )
        self.scores = np.where(self.ends[None, :], 0.0, np.asarray(rows, dtype=float))
        self.rng = np.random.default_rng(seed)
        self.iterations = 0  # of the single-tour searches so far, deep ones included
        reach = np.zeros(instance.n, dtype=bool)
        for k in range(fleet.size):
            reach |= reachable(fleet.instance_of(instance, k))
        self.ceiling = float(self.scores.max(axis=0)[reach].sum())

    def value(self, tours) -> float:
        """The tours' summed score (each UAV's own scores; the tours are disjoint)."""
        return float(sum(self.scores[k][np.unique(tour)].sum() for k, tour in enumerate(tours)))

    def length(self, tour) -> float:
        t = np.asarray(tour)
        return float(self.times[t[:-1], t[1:]].sum())

    def research(
        self, k: int, tours: list[np.ndarray], deadline: float, iterations: int = ITERATIONS
    ) -> np.ndarray:
        """Tour ``k`` searched again with the others' locations worth nothing."""
        scores = self.scores[k].copy()
        for j, tour in enumerate(tours):
            if j != k:
                scores[tour] = 0.0
        scores.setflags(write=False)
        data = TourData(self.times, scores, self.limits[k] - BUDGET_TOL, self.symmetric, self.near)
        best, run, _ = search(data, np.asarray(tours[k]), self.rng, deadline, iterations)
        self.iterations += run
        return best

    def relocate(self, a: int, b: int, tours: list[np.ndarray]) -> bool:
        """Move the location of tour ``a`` that frees most of its budget into tour ``b``."""
        A, B = tours[a], tours[b]
        if len(A) <= 2:
            return False
        t = self.times
        inner = A[1:-1]
        freed = t[A[:-2], inner] + t[inner, A[2:]] - t[A[:-2], A[2:]]
        cost = t[B[:-1, None], inner[None, :]] + t[inner[None, :], B[1:, None]]
        cost -= t[B[:-1], B[1:]][:, None]
        hop = np.argmin(cost, axis=0)
        fits = self.length(B) + cost[hop, np.arange(len(inner))] <= self.limits[b]
        if not fits.any():
            return False
        options = np.flatnonzero(fits)
        if self.rng.random() < 0.5:
            choice = options[np.argmax(freed[options])]
        else:
            choice = options[int(self.rng.integers(len(options)))]
        node = inner[choice]
        tours[a] = np.delete(A, choice + 1)
        tours[b] = np.insert(B, hop[choice] + 1, node)
        return True

    def exchange(self, a: int, b: int, tours: list[np.ndarray]) -> bool:
        """Swap one location of ``a`` for one of ``b`` where it shortens both, within budget."""
        A, B = tours[a], tours[b]
        if len(A) <= 2 or len(B) <= 2:
            return False
        t = self.times
        ia, ib = A[1:-1], B[1:-1]
        # in place of one another: the neighbours of the swapped location stay
        pa, na, pb, nb = A[:-2], A[2:], B[:-2], B[2:]
        old_a = t[pa, ia] + t[ia, na]
        old_b = t[pb, ib] + t[ib, nb]
        new_a = t[pa[:, None], ib[None, :]] + t[ib[None, :], na[:, None]]  # b's node into A
        new_b = t[pb[None, :], ia[:, None]] + t[ia[:, None], nb[None, :]]  # a's node into B
        delta_a = new_a - old_a[:, None]
        delta_b = new_b - old_b[None, :]
        ok = (self.length(A) + delta_a <= self.limits[a]) & (
            self.length(B) + delta_b <= self.limits[b]
        )
        gain = -(delta_a + delta_b)
        gain[~ok] = -np.inf
        better = np.argwhere(gain > 1e-9)
        if not len(better):
            return False
        if self.rng.random() < 0.5:
            p, q = np.unravel_index(np.argmax(gain), gain.shape)
        else:
            p, q = better[int(self.rng.integers(len(better)))]
        A, B = A.copy(), B.copy()
        A[p + 1], B[q + 1] = ib[q], ia[p]
        tours[a], tours[b] = A, B
        return True

    def perturb(self, pair, tours: list[np.ndarray], share: float) -> None:
        for k in pair:
            inner = tours[k][1:-1]
            keep = inner[self.rng.random(len(inner)) > share]
            tours[k] = np.concatenate([tours[k][:1], keep, tours[k][-1:]])


def fleet_heuristic(
    instance: Instance,
    fleet: Fleet,
    *,
    time_limit: float | None = None,
    seed: int = 0,
    max_rounds: int | None = None,
    scores=None,
    initial=None,
) -> FleetResult:
    """Best fleet tours found within ``time_limit`` seconds (default 1 s) or ``max_rounds``.

    ``max_rounds`` (``None``: until the time limit, or as many as the enclosing
    :func:`cachetraj.heuristics.ils.work_limit` allows, which then replaces the time limit):
    rounds of moves; every tour search in them runs a fixed number of iterations, so that
    the tours then depend on the seed alone, not on the machine or its load.

    ``scores``: one row of scores per UAV (a UAV's own value of each location, e.g. the
    reward its cache earns there; default the instance's scores for all) -- the result's
    ``score`` is then their sum over each UAV's visits plus the ends' instance scores.
    ``initial``: tours (instance indices, one per UAV, disjoint, within budget) to start from.

    Returns ``feasible`` tours (no bound), or ``infeasible`` if a UAV cannot even fly from
    its start to its end; ``stats`` holds the rounds run and the moves that found a new best.
    """
    warm_up()
    began = time.perf_counter()
    if max_rounds is None and work_budget() is not None:
        # a work limit (--max-iterations): rounds instead of wall time, as for one UAV
        max_rounds, time_limit = work_budget(), None
    if time_limit is None and max_rounds is None:
        time_limit = 1.0
    deadline = np.inf if time_limit is None else began + time_limit
    f = _Fleet(instance, fleet, seed, scores)
    K = fleet.size
    tours = [np.array([u.start, u.end]) for u in fleet.uavs]
    for k in range(K):
        if f.length(tours[k]) > f.limits[k]:
            return FleetResult.infeasible(METHOD, time.perf_counter() - began)
    if initial is not None:
        tours = [np.asarray(t, dtype=np.int64) for t in initial]
    for k in range(K):
        tours[k] = f.research(k, tours, deadline)
    best, best_value = [t.copy() for t in tours], f.value(tours)
    current = [t.copy() for t in tours]
    rounds, stale = 0, 0
    deep, deeps = 0, 0  # iterations of deep searches; deep searches since the last best
    found: dict[str, int] = {}
    names, weights = list(MOVES), np.array(list(MOVES.values()))
    # the interrupt clock: Ctrl-C / SIGTERM is the deadline reached now (cachetraj.interrupt)
    while (max_rounds is None or rounds < max_rounds) and interrupt.clock() < deadline:
        if best_value >= f.ceiling - 1e-9:
            break
        rounds += 1
        trial = [t.copy() for t in current]
        draw = f.rng.random()
        move = "research"
        if K > 1 and draw < weights.sum():
            move = names[int(np.searchsorted(np.cumsum(weights), draw, side="right"))]
        if move == "research":
            k = int(f.rng.integers(K))
            trial[k] = f.research(k, trial, deadline)
        else:
            a, b = (int(v) for v in f.rng.choice(K, size=2, replace=False))
            if move == "relocate":
                f.relocate(a, b, trial)
            elif move == "exchange":
                f.exchange(a, b, trial)
            else:
                f.perturb((a, b), trial, f.rng.uniform(0.2, 0.7))
            order = (a, b) if f.rng.random() < 0.5 else (b, a)
            for k in order:
                trial[k] = f.research(k, trial, deadline)
        value = f.value(trial)
        if value >= ACCEPT * best_value - 1e-9 and (move != "perturb" or value > 0):
            current = trial
        if value > best_value + 1e-9:
            best, best_value, stale, deeps = [t.copy() for t in trial], value, 0, 0
            found[move] = found.get(move, 0) + 1
        else:
            stale += 1
            if stale % RESTART_AFTER == 0:
                current = [t.copy() for t in best]
                # a deep search of one tour of the best, the others fixed, the tours in
                # turn: its iterations double with every turn of the tours without a new
                # best (up to DEEP_MAX times), so the single-UAV search's own
                # diversification (perturbations that grow with its staleness, fresh
                # starts), which ITERATIONS never reach, comes into play (p6.2.f: the second
                # of two mirror paths); capped at DEEP_SHARE of the search effort (counted
                # in iterations: reproducible per seed)
                if deep <= DEEP_SHARE * f.iterations:
                    k, level = deeps % K, min(1 + deeps // K, DEEP_MAX)
                    deeps += 1
                    before = f.iterations
                    current[k] = f.research(k, current, deadline, ITERATIONS << level)
                    deep += f.iterations - before
                    value = f.value(current)
                    if value > best_value + 1e-9:
                        best, best_value, stale, deeps = [t.copy() for t in current], value, 0, 0
                        found["deep"] = found.get("deep", 0) + 1
    result = FleetResult.from_indices(
        instance,
        fleet,
        [t.tolist() for t in best],
        method=METHOD,
        status="feasible",
        score=None if scores is None else best_value + fleet.fixed_score(instance),
        stats={"rounds": rounds, **{f"best_by_{k}": v for k, v in found.items()}},
    )
    return dataclasses.replace(result, runtime_s=time.perf_counter() - began)
