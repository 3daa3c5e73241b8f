"""Shortest times and paths against scipy's Dijkstra, on matrices that break the triangle
inequality."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from cachetraj.paths import path_to, shortest_paths


@pytest.mark.parametrize("seed", range(5))
def test_matches_scipy_and_paths_add_up(seed):
    rng = np.random.default_rng(seed)
    times = rng.uniform(0.1, 10, (12, 12)) ** 2  # squared: detours are often shorter
    np.fill_diagonal(times, 0.0)
    source = int(rng.integers(12))
    dist, parent = shortest_paths(times, source)
    np.testing.assert_allclose(dist, dijkstra(times, indices=source))
    for target in range(12):
        path = path_to(parent, source, target)
        assert path[0] == source and path[-1] == target
        assert times[path[:-1], path[1:]].sum() == pytest.approx(dist[target])


def test_unreachable_locations_are_infinitely_far():
    times = np.array([[0.0, 1.0, np.inf], [1.0, 0.0, np.inf], [np.inf, np.inf, 0.0]])
    dist, _ = shortest_paths(times, 0)
    assert dist.tolist() == [0.0, 1.0, np.inf]
