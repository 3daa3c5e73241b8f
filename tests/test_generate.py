"""The paper's instance generator: layout, determinism, bounds and bad parameters."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cachetraj import InputError
from cachetraj.generate import paper_instance


def test_layout():
    instance = paper_instance(50, 8.0, seed=1)
    assert instance.n == 51
    assert instance.ids[:3] == ("depot", "L1", "L2") and instance.ids[-1] == "L50"
    assert instance.closed and instance.start == 0
    assert instance.coords[0].tolist() == [0.0, 0.0] and instance.scores[0] == 0.0
    assert instance.budget == 8.0
    assert instance.name == "paper-n50-seed1"
    # 70 km/h: one km takes 60/70 minutes.
    distance = np.hypot(*instance.coords[1])
    assert instance.times[0, 1] == pytest.approx(distance * 60 / 70)


def test_deterministic_per_seed():
    first = paper_instance(30, 5.0, seed=7)
    again = paper_instance(30, 5.0, seed=7)
    other = paper_instance(30, 5.0, seed=8)
    np.testing.assert_array_equal(first.coords, again.coords)
    np.testing.assert_array_equal(first.scores, again.scores)
    assert not np.array_equal(first.coords, other.coords)
    # The budget does not enter the draws, so a budget sweep shares one topology.
    np.testing.assert_array_equal(paper_instance(30, 9.0, seed=7).coords, first.coords)


def test_resampling_is_a_truncated_normal_and_clipping_piles_on_the_bounds():
    resampled = paper_instance(20_000, 8.0, seed=3)
    clipped = paper_instance(20_000, 8.0, seed=3, restrict="clip")
    xy = resampled.coords[1:]
    assert not np.isin(xy, [-1.0, 1.0]).any()
    # N(0, 1) truncated to [-1, 1]: mean 0, standard deviation 0.5379.
    assert abs(xy.mean()) < 0.01
    assert xy.std() == pytest.approx(0.5379, abs=0.01)
    on_edge = np.isin(clipped.coords[1:], [-1.0, 1.0]).mean()
    assert on_edge == pytest.approx(0.3173, abs=0.01)
    assert np.isin(clipped.scores[1:], [0.0, 10.0]).mean() == pytest.approx(0.0455, abs=0.005)


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(0, 60),
    seed=st.integers(0, 2**32),
    mean=st.floats(-1.5, 0.5),
    std=st.floats(0.0, 4.0),
    restrict=st.sampled_from(["resample", "clip"]),
)
def test_draws_stay_in_bounds(n, seed, mean, std, restrict):
    instance = paper_instance(
        n,
        4.0,
        seed=seed,
        coord_mean=mean,
        coord_std=std,
        coord_bounds=(-1.5, 0.5),
        score_mean=mean + 5,
        score_std=std,
        score_bounds=(2.0, 6.0),
        restrict=restrict,
    )
    assert instance.n == n + 1
    assert ((instance.coords[1:] >= -1.5) & (instance.coords[1:] <= 0.5)).all()
    assert ((instance.scores[1:] >= 2.0) & (instance.scores[1:] <= 6.0)).all()


def test_empty_instance():
    instance = paper_instance(0, 3.0, seed=0)
    assert instance.ids == ("depot",)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n": -1}, "n: must be a non-negative integer"),
        ({"n": 2.5}, "n: must be a non-negative integer"),
        ({"seed": -3}, "seed: must be a non-negative integer"),
        ({"budget_min": -1.0}, "budget: must be a non-negative number"),
        ({"speed_kmh": 0.0}, "speed_kmh: must be a positive number"),
        ({"restrict": "fold"}, "restrict: must be 'resample' or 'clip'"),
        ({"coord_std": -1.0}, "coord_std: must be non-negative"),
        ({"score_mean": "five"}, "score_mean: must be a number"),
        ({"coord_bounds": (1.0, -1.0)}, "coord_bounds: needs low <= high"),
        ({"score_bounds": (0.0,)}, "score_bounds: must be two numbers"),
        ({"coord_mean": 40.0}, "almost never falls in [-1, 1]"),
    ],
)
def test_bad_parameters(kwargs, message):
    arguments = {"n": 5, "budget_min": 8.0, "seed": 0, **kwargs}
    with pytest.raises(InputError) as error:
        paper_instance(**arguments)
    assert message in str(error.value)
