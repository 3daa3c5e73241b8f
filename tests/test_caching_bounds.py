"""Caching bounds without a model: above every pair (brute force), per-location rewards
above every cache's, sparse = dense; the caching ``exact`` method falls back on them at scale."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_caching_solve import brute_force_optimum, checked, random_problem

from cachetraj import paper_instance
from cachetraj.caching import solve_caching
from cachetraj.caching.bounds import (
    caching_bound,
    fractional_cache_value,
    location_reward_bounds,
)
from cachetraj.caching.zipf import zipf_catalogue


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    optional=st.integers(1, 5),
    files=st.integers(1, 4),
    closed=st.booleans(),
    integral=st.booleans(),
)
def test_the_bound_is_above_every_pair(seed, optional, files, closed, integral):
    instance, catalogue = random_problem(seed, optional, files, closed=closed, integral=integral)
    optimum = brute_force_optimum(instance, catalogue)
    if optimum is not None:
        assert caching_bound(instance, catalogue)[0] >= optimum - 1e-9


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), files=st.integers(1, 6), integral=st.booleans())
def test_each_location_earns_at_most_its_bound(seed, files, integral):
    instance, catalogue = random_problem(seed, 4, files, integral=integral)
    bounds = location_reward_bounds(catalogue)
    for r in range(files + 1):
        for cache in itertools.combinations(range(files), r):
            if catalogue.fits(cache):
                assert np.all(catalogue.location_rewards(cache) <= bounds + 1e-9)
    for i in range(catalogue.n_locations):  # each is that location's own fractional knapsack
        own = fractional_cache_value(catalogue.weights[i], catalogue.sizes, catalogue.capacity)
        assert bounds[i] == pytest.approx(own)


def test_sparse_and_dense_bounds_agree():
    instance = paper_instance(60, budget_min=4.0, seed=2)
    kwargs = dict(files=40, exponent=0.8, locality=0.5, capacity_fraction=0.1, seed=2)
    dense = zipf_catalogue(instance, **kwargs)
    sparse = zipf_catalogue(instance, requests=40, **kwargs)
    assert sparse.is_sparse and not dense.is_sparse
    assert np.allclose(location_reward_bounds(sparse), location_reward_bounds(dense))
    assert caching_bound(instance, sparse)[0] == pytest.approx(caching_bound(instance, dense)[0])


def test_at_scale_exact_returns_the_joint_pair_with_a_bound():
    instance = paper_instance(500, budget_min=4.0, seed=1)  # 2.5 million location-file cells
    catalogue = zipf_catalogue(
        instance, files=5000, requests=50, exponent=0.8, locality=0.5, capacity_fraction=0.02
    )
    result = solve_caching(instance, catalogue, time_limit=3.0, seed=1)
    assert checked(instance, catalogue, result) == pytest.approx(result.score)
    assert result.status == "time_limit" and result.method == "exact/scip"
    assert "large path" in result.stats["too_large"]
    assert result.score <= result.bound == pytest.approx(caching_bound(instance, catalogue)[0])
