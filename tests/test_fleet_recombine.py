"""The tour pool's recombination: the best disjoint choice, judged by enumerating every
choice of one tour (or none) per UAV."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cachetraj.fleet import recombine
from cachetraj.fleet.recombine import TourPool

N = 9  # locations 0 .. 8; 0 is every UAV's start and end


def _brute_force(pools: dict[int, list], slots: list[int]) -> float:
    best = 0.0
    options = [[None, *pools[p]] for p in slots]
    for choice in itertools.product(*options):
        used = [t for t in choice if t is not None]
        if any(a is b for a, b in itertools.combinations(used, 2)):
            continue  # one tour flown twice
        visits = [set(t[1][1:-1]) for t in used]
        if any(a & b for a, b in itertools.combinations(visits, 2)):
            continue
        best = max(best, sum(t[0] for t in used))
    return best


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    slots=st.sampled_from([[0, 0], [0, 1], [0, 0, 0], [0, 0, 1], [0, 1, 2]]),
    size=st.integers(1, 6),
)
def test_combine_is_the_best_disjoint_choice(seed, slots, size):
    rng = np.random.default_rng(seed)
    optional = np.ones(N, dtype=bool)
    optional[0] = False
    pool = TourPool(slots, optional)
    kept: dict[int, list] = {p: [] for p in slots}
    seen: dict[int, set] = {p: set() for p in slots}
    for p in sorted(set(slots)):
        uav = slots.index(p)
        for _ in range(size):
            inner = rng.choice(np.arange(1, N), size=int(rng.integers(1, 4)), replace=False)
            tour = np.array([0, *inner.tolist(), 0])
            score = float(rng.integers(1, 20))
            pool.add(uav, tour, score)
            if frozenset(inner.tolist()) not in seen[p]:  # the pool keeps one per set
                seen[p].add(frozenset(inner.tolist()))
                kept[p].append((score, tour))
    expected = _brute_force(kept, slots)
    found = pool.combine(0.0)
    if expected == 0.0:
        assert found is None
        return
    assert found is not None
    value, chosen = found
    assert value == pytest.approx(expected)
    used = [set(t[1:-1].tolist()) for t in chosen if t is not None]
    assert all(not (a & b) for a, b in itertools.combinations(used, 2))
    for uav, tour in enumerate(chosen):  # each from its own UAV's pool
        assert tour is None or any(np.array_equal(tour, t) for _, t in kept[slots[uav]])
    assert pool.combine(expected) is None  # nothing beats the best


def test_combine_stops_at_its_node_limit(monkeypatch):
    # a choice found before the limit is still returned: disjoint and above the floor
    optional = np.ones(30, dtype=bool)
    optional[0] = False
    pool = TourPool([0, 0, 0], optional)
    rng = np.random.default_rng(1)
    for _ in range(200):
        inner = rng.choice(np.arange(1, 30), size=4, replace=False)
        pool.add(0, np.array([0, *inner.tolist(), 0]), float(rng.integers(1, 100)))
    monkeypatch.setattr(recombine, "NODES", 5)
    found = pool.combine(0.0)
    assert found is not None
    used = [set(t[1:-1].tolist()) for t in found[1] if t is not None]
    assert all(not (a & b) for a, b in itertools.combinations(used, 2))


def test_pool_keeps_the_best_tours_when_full(monkeypatch):
    monkeypatch.setattr(recombine, "POOL_SIZE", 3)
    pool = TourPool([0], np.ones(6, dtype=bool))
    for location, score in [(1, 5.0), (2, 1.0), (3, 7.0), (4, 3.0), (5, 0.5)]:
        pool.add(0, np.array([0, location, 0]), score)
    assert sorted(s for s, _ in pool.tours[0].values()) == [3.0, 5.0, 7.0]
