"""Shared fixtures: small named instances and a hypothesis strategy of random tiny ones.

Test modules import the strategy and the brute-force assertion with ``from conftest import
...`` (pytest puts ``tests/`` on ``sys.path`` because the folder has no ``__init__.py``).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings
from hypothesis import strategies as st

from cachetraj import Instance, Result, check_result
from cachetraj.solvers.enumerate import solve_brute_force

# CI runs a fixed sequence of examples, so that a run's verdict does not depend on the
# random draw; a developer's run explores new examples each time.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

#: The shared benchmark folder, beside the repository (as CI lays it out).
OP_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "benchmarks" / "op"

_TINY_COORDS = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 2.0), (-1.0, 1.0), (3.0, 3.0)]
_TINY_SCORES = [0.0, 3.0, 5.0, 4.0, 2.0, 10.0]


@pytest.fixture
def tiny_closed() -> Instance:
    """Six locations, closed tour at 0; the far location 5 (score 10) does not fit.

    Optimum 14: the tour 0-1-2-3-4-0 of length 1 + 1 + sqrt 2 + sqrt 2 + sqrt 2 ~ 6.24.
    """
    return Instance.from_coordinates(_TINY_COORDS, _TINY_SCORES, budget=6.5, name="tiny_closed")


@pytest.fixture
def tiny_path() -> Instance:
    """Six locations, a path from 0 to 3 (the end's score counts); optimum 12 by 0-1-2-3."""
    return Instance.from_coordinates(
        _TINY_COORDS, _TINY_SCORES, budget=4.5, start=0, end=3, name="tiny_path"
    )


@pytest.fixture
def empty_budget() -> Instance:
    """Closed tour whose budget cannot reach any location: the optimum is ``(0, 0)``."""
    return Instance.from_coordinates(_TINY_COORDS, _TINY_SCORES, budget=1.5, name="empty_budget")


@pytest.fixture
def all_fit() -> Instance:
    """Closed tour with a budget that fits every location: optimum 24, the sum of all scores."""
    return Instance.from_coordinates(_TINY_COORDS, _TINY_SCORES, budget=100.0, name="all_fit")


@pytest.fixture
def op_dir() -> Path:
    """The shared OP benchmark folder; skips the test where it is absent."""
    if not OP_DIR.is_dir():
        pytest.skip(f"benchmark data not found at {OP_DIR}")
    return OP_DIR


def assert_matches_brute_force(instance: Instance, result: Result) -> None:
    """Check an exact method's ``result``: its tour, status and score as brute force has them,
    and a bound equal to the score when it claims optimality."""
    check_result(instance, result)
    expected = solve_brute_force(instance)
    assert result.status == expected.status
    assert result.score == pytest.approx(expected.score, abs=1e-6)
    if result.status == "optimal":
        assert result.bound == pytest.approx(result.score, abs=1e-6)


def _nearest_neighbour_length(times: np.ndarray, start: int, end: int) -> float:
    """Length of a nearest-neighbour tour through every location (an all-fit budget)."""
    todo = set(range(len(times))) - {start, end}
    here, length = start, 0.0
    while todo:
        nxt = min(todo, key=lambda k: times[here, k])
        length += times[here, nxt]
        todo.remove(nxt)
        here = nxt
    return length + times[here, end]


@st.composite
def tiny_instances(draw, closed: bool | None = None, max_n: int = 7) -> Instance:
    """Random tiny instances for exactness tests.

    Parameters
    ----------
    closed
        ``True``: start = end; ``False``: a path; ``None``: either.
    max_n
        Largest number of locations, start and end included.

    Notes
    -----
    Travel times come from integer or real coordinates (ties and zero distances occur) or
    from an explicit symmetric matrix that need not obey the triangle inequality. Scores are
    small integers (zeros and ties) or reals. The budget is drawn from 0 to beyond an
    all-fit tour, or set to the exact length of a random tour so that tight budgets occur.
    """
    closed = draw(st.booleans()) if closed is None else closed
    n = draw(st.integers(1 if closed else 2, max_n))
    start = draw(st.integers(0, n - 1))
    end = start if closed else draw(st.integers(0, n - 2))
    if not closed and end >= start:
        end += 1
    kind = draw(st.sampled_from(["grid", "plane", "matrix"]))
    if kind == "grid":
        coords = draw(
            st.lists(st.tuples(st.integers(0, 4), st.integers(0, 4)), min_size=n, max_size=n)
        )
        times = None
    elif kind == "plane":
        real = st.floats(-10, 10, allow_nan=False, allow_infinity=False)
        coords = draw(st.lists(st.tuples(real, real), min_size=n, max_size=n))
        times = None
    else:
        upper = draw(st.lists(st.integers(1, 20), min_size=n * n, max_size=n * n))
        times = np.triu(np.array(upper, dtype=float).reshape(n, n), 1)
        times = times + times.T
        coords = None
    if draw(st.booleans()):
        scores = draw(st.lists(st.integers(0, 5), min_size=n, max_size=n))
    else:
        scores = draw(st.lists(st.floats(0, 10, allow_nan=False), min_size=n, max_size=n))

    def make(budget: float) -> Instance:
        if times is not None:
            return Instance.from_matrix(times, scores, budget=budget, start=start, end=end)
        return Instance.from_coordinates(coords, scores, budget=budget, start=start, end=end)

    probe = make(0.0)
    matrix = probe.times
    if draw(st.booleans()):
        optional = [int(k) for k in probe.customers]
        chosen = draw(st.permutations(optional))[: draw(st.integers(0, len(optional)))]
        steps = [start, *chosen, end]
        budget = float(sum(matrix[a, b] for a, b in zip(steps, steps[1:], strict=False)))
    else:
        ceiling = 1.2 * _nearest_neighbour_length(matrix, start, end)
        budget = draw(st.floats(0, max(ceiling, 1e-3), allow_nan=False))
    return make(budget)
