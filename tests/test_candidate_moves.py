"""Neighbour-restricted moves of the dense search, judged by brute force.

With neighbour lists of every location the restricted moves are the full ones; with short
lists they search the hops next to a location's neighbours, no more and no less.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import tiny_instances
from hypothesis import given, settings
from hypothesis import strategies as st

from cachetraj import Instance, check_result
from cachetraj.heuristics import tour_ops
from cachetraj.heuristics.tour_ops import TourData
from cachetraj.methods import solve


def _scattered(n: int, seed: int, *, end: int = 0, budget: float = 3.0) -> Instance:
    rng = np.random.default_rng(seed)
    coords = rng.uniform(-1, 1, (n, 2))
    return Instance.from_coordinates(coords, rng.integers(0, 10, n), budget=budget, end=end)


def _random_tour(instance: Instance, rng: np.random.Generator, share: float) -> np.ndarray:
    inner = [int(k) for k in instance.customers]
    rng.shuffle(inner)
    return np.array([instance.start, *inner[: int(len(inner) * share)], instance.end])


def _hops_near(near: np.ndarray, t: np.ndarray, c: int) -> set[int]:
    # brute force: every hop with an end among c's neighbours
    hops = set()
    for h in range(len(t) - 1):
        if t[h] in near[c] or t[h + 1] in near[c]:
            hops.add(h)
    return hops


@settings(max_examples=60, deadline=None)
@given(st.integers(15, 60), st.integers(0, 10_000), st.booleans(), st.integers(1, 8))
def test_near_hops_are_the_hops_next_to_the_neighbours(n, seed, closed, k):
    instance = _scattered(n, seed, end=0 if closed else 1)
    rng = np.random.default_rng(seed)
    near = tour_ops.nearest(instance.times, k)
    t = _random_tour(instance, rng, rng.uniform(0.1, 1.0))
    buf = tour_ops.buffer(t, n)
    pos = tour_ops.positions(buf, len(t), n)
    out = np.empty(2 * k, np.int64)
    for c in range(n):
        if c in t:
            continue
        count = tour_ops.near_hops(near, buf, len(t), pos, c, out)
        assert set(out[:count].tolist()) == _hops_near(near, t, c)
        cost, hop = tour_ops.cheapest_near_hop(instance.times, near, buf, len(t), pos, c, out)
        hops = _hops_near(near, t, c)
        if hops:
            costs = {h: tour_ops.detour(instance.times, t[h], c, t[h + 1]) for h in hops}
            assert cost == pytest.approx(min(costs.values()))
            assert hop == min(h for h in hops if costs[h] == cost)
        elif len(t) - 1 <= tour_ops.SCAN_ALL:
            assert (cost, hop) == tour_ops.cheapest_hop(instance.times, buf, len(t), c)
        else:
            assert (cost, hop) == (np.inf, -1)


@settings(max_examples=150, deadline=None)
@given(tiny_instances(max_n=10))
def test_cheapest_near_hop_with_full_lists_is_the_cheapest_hop(instance):
    data = TourData.of(instance.times, instance.scores, instance.budget)
    t = _random_tour(instance, np.random.default_rng(instance.n), 0.6)
    buf = tour_ops.buffer(t, instance.n)
    pos = tour_ops.positions(buf, len(t), instance.n)
    out = np.empty(2 * data.near.shape[1], np.int64)
    for c in set(range(instance.n)) - set(t.tolist()):
        near = tour_ops.cheapest_near_hop(data.times, data.near, buf, len(t), pos, c, out)
        assert near == tour_ops.cheapest_hop(data.times, buf, len(t), c)


def _swaps(times, scores, t, open_, budget):
    # brute force: (gain, change) of every exchange within the budget that loses no score
    # and raises it or shortens the tour
    base = tour_ops.length(times, t, len(t))
    for p in range(1, len(t) - 1):
        rest = np.delete(t, p)
        for c in np.flatnonzero(open_):
            for h in range(len(rest) - 1):
                moved = np.insert(rest, h + 1, c)
                change = tour_ops.length(times, moved, len(moved)) - base
                gain = scores[c] - scores[t[p]]
                if base + change <= budget and gain >= -1e-9 and (gain > 1e-9 or change < -1e-9):
                    yield gain, change


@settings(max_examples=200, deadline=None)
@given(tiny_instances(max_n=9))
def test_best_swap_is_the_best_exchange(instance):
    # lists of every location: the best gain, then the largest saving among those moves
    data = TourData.of(instance.times, instance.scores, instance.budget)
    t = _random_tour(instance, np.random.default_rng(instance.n), 0.5)
    buf = tour_ops.buffer(t, instance.n)
    open_ = data.scores > 0
    open_[t] = False
    limit = instance.budget + 1e-6
    found, _, _, _, gain, change = tour_ops.best_swap(
        data.times, data.near, data.scores, buf, len(t), open_, limit
    )
    moves = list(_swaps(data.times, data.scores, t, open_, limit))
    assert found == bool(moves)
    if moves:
        top = max(g for g, _ in moves)
        assert gain == pytest.approx(top, abs=1e-9)
        assert change <= min(c for g, c in moves if g >= gain - 1e-9) + 1e-9


@pytest.mark.parametrize("seed", range(4))
def test_shortening_with_short_lists_keeps_the_tour(seed):
    # lists shorter than the tour: a permutation with the same ends, never longer
    instance = _scattered(80, seed, end=seed % 2)
    data = TourData.of(instance.times, instance.scores, np.inf)
    rng = np.random.default_rng(seed)
    work = tour_ops.workspace(instance.n)
    t = _random_tour(instance, rng, 0.8)
    for _ in range(3):
        buf = tour_ops.buffer(t, instance.n)
        tour_ops.shorten(data.times, data.near, buf, len(t), data.symmetric, work, np.inf)
        short = buf[: len(t)]
        assert sorted(short.tolist()) == sorted(t.tolist())
        assert (short[0], short[-1]) == (t[0], t[-1])
        assert (
            tour_ops.length(data.times, short, len(t))
            <= tour_ops.length(data.times, t, len(t)) + 1e-9
        )
        inner = short[1:-1].copy()
        rng.shuffle(inner[: len(inner) // 4])  # scramble a stretch, shorten again
        t = np.array([short[0], *inner, short[-1]])


@pytest.mark.parametrize(("n", "budget"), [(120, 2.0), (200, 6.0)])
def test_tours_beyond_the_lists_are_checked_and_reproducible(n, budget):
    instance = _scattered(n, n, budget=budget)
    first = solve(instance, "heuristic", seed=3, max_iterations=40)
    again = solve(instance, "heuristic", seed=3, max_iterations=40)
    check_result(instance, first)
    assert first.tour == again.tour
    assert first.score > 0


def _or_opt_moves(times, near, t):
    # brute force: the length change of every segment move the neighbour lists allow
    # (a segment of 1 to 3 into a hop with an end among its ends' neighbours), both ways
    m = len(t)
    for size in range(1, 4):
        for p in range(1, m - size):
            f, last = t[p], t[p + size - 1]
            allowed = set(near[f]) | set(near[last])
            rest = np.concatenate([t[:p], t[p + size :]])
            for h in range(len(rest) - 1):
                if rest[h] not in allowed and rest[h + 1] not in allowed:
                    continue
                if h == p - 1:
                    continue  # back where it was
                for piece in (t[p : p + size], t[p : p + size][::-1]):
                    moved = np.concatenate([rest[: h + 1], piece, rest[h + 1 :]])
                    yield tour_ops.length(times, moved, m) - tour_ops.length(times, t, m)


@pytest.mark.parametrize("seed", range(6))
def test_shortening_with_short_lists_leaves_no_or_opt_move(seed):
    # every tour shorten returns, also after changes in a few places (where only those
    # are looked at again), has no improving segment move along the neighbour lists
    instance = _scattered(60, seed, end=seed % 2)
    data = TourData.of(instance.times, instance.scores, np.inf)
    rng = np.random.default_rng(seed)
    work = tour_ops.workspace(instance.n)
    t = _random_tour(instance, rng, 0.7)
    for _ in range(6):
        buf = tour_ops.buffer(t, instance.n)
        tour_ops.shorten(data.times, data.near, buf, len(t), data.symmetric, work, np.inf)
        short = buf[: len(t)].copy()
        assert min(_or_opt_moves(data.times, data.near, short)) > -1e-9
        # a stretch out of the tour and the locations off it in at random hops: new hops
        # that far segments may now move into
        inner = short[1:-1].tolist()
        first = int(rng.integers(0, len(inner) - 4))
        off = [v for v in range(instance.n) if v not in short]
        del inner[first : first + 4]
        for v in off:
            inner.insert(int(rng.integers(0, len(inner) + 1)), v)
        t = np.array([short[0], *inner, short[-1]])
