"""The large-instance search polishing a tour too long for one dense pool, by stretches."""

import numpy as np
import pytest

from cachetraj import Instance, check_result, solve
from cachetraj.heuristics import large


def _scattered(n: int, budget: float, end: int) -> Instance:
    rng = np.random.default_rng(7)
    coords = rng.uniform(-1, 1, (n, 2))
    return Instance.from_coordinates(
        coords, rng.integers(0, 10, n), budget=budget, speed_kmh=70, end=end
    )


@pytest.fixture
def small_limits(monkeypatch):
    # the stretch polish on a tour of a few dozen locations instead of thousands
    monkeypatch.setattr(large, "POOL_LIMIT", 10)
    monkeypatch.setattr(large, "WINDOW", 6)


@pytest.mark.parametrize("end", [0, 1])
def test_stretches_keep_the_tour_feasible_and_deterministic(small_limits, end):
    instance = _scattered(150, 8, end)
    runs = [solve(instance, "heuristic", large=True, max_iterations=3, seed=4) for _ in range(2)]
    assert runs[0].stats["pool"] == 0 and runs[0].stats["iterations"] > 0  # stretches ran
    assert runs[0].tour == runs[1].tour
    checked = check_result(instance, runs[0])
    assert checked.length <= instance.budget  # stretches never spend the checker's tolerance


def test_stretches_never_lose_score(small_limits, monkeypatch):
    instance = _scattered(150, 8, 0)
    polished = solve(instance, "heuristic", large=True, max_iterations=3)

    def unchanged(instance, tour, deadline, seed, max_iterations):
        return tour.sequence(), 0

    monkeypatch.setattr(large, "_polish_stretches", unchanged)
    built = solve(instance, "heuristic", large=True, max_iterations=3)
    assert polished.score >= built.score - 1e-9
