"""Closed tours come back in one direction (the lexicographically smaller), so equal answers
print equal; paths and asymmetric tours keep theirs."""

from __future__ import annotations

import pytest

from cachetraj import Instance, Result, solve
from cachetraj.result import canonical_direction

COORDS = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 2.0), (-1.0, 1.0)]


def test_a_closed_tour_takes_the_smaller_direction():
    instance = Instance.from_coordinates(COORDS, [0, 1, 1, 1, 1], budget=100.0)
    assert canonical_direction(instance, [0, 4, 3, 2, 1, 0]) == [0, 1, 2, 3, 4, 0]
    assert canonical_direction(instance, [0, 1, 2, 3, 4, 0]) == [0, 1, 2, 3, 4, 0]
    result = Result.from_indices(instance, [0, 4, 3, 2, 1, 0], method="m", status="feasible")
    assert result.tour == (0, 1, 2, 3, 4, 0)


def test_paths_and_asymmetric_tours_keep_their_direction():
    path = Instance.from_coordinates(COORDS, [0, 1, 1, 1, 1], budget=100.0, start=0, end=4)
    assert canonical_direction(path, [0, 3, 2, 1, 4]) == [0, 3, 2, 1, 4]
    times = [[0, 1, 9], [9, 0, 1], [1, 9, 0]]
    one_way = Instance.from_matrix(times, [0, 1, 1], budget=100.0)
    assert canonical_direction(one_way, [0, 2, 1, 0]) == [0, 2, 1, 0]


@pytest.mark.parametrize("method", ["exact", "highs-loop", "brute-force"])
def test_exact_tours_print_equal(method):
    instance = Instance.from_coordinates(COORDS, [0, 3, 5, 4, 2], budget=6.5)
    tours = {solve(instance, method, seed=seed).tour for seed in range(3)}
    assert len(tours) == 1
    (tour,) = tours
    assert list(tour) <= list(tour[::-1])
