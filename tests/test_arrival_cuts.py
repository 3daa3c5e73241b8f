"""Arrival-time cuts: valid for every tour, and exactly the projection of the time flow."""

from __future__ import annotations

import itertools

import highspy
import numpy as np
import pytest
from conftest import tiny_instances
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cachetraj import build_utd_model, paper_instance
from cachetraj.instance import BUDGET_TOL
from cachetraj.models.utd import model_arcs
from cachetraj.solvers.arrival_cuts import ArrivalCuts, ArrivalWindows, violated_arrival_set


def tours(instance, most: int = 4):
    """Every tour through at most ``most`` optional locations, in every order."""
    optional = [int(k) for k in instance.customers]
    for size in range(min(most, len(optional)) + 1):
        for order in itertools.permutations(optional, size):
            yield [instance.start, *order, instance.end]


def arc_point(arcs, tour) -> np.ndarray:
    used = set(zip(tour[:-1], tour[1:], strict=True))
    return np.array([float(a in used) for a in arcs])


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(instance=tiny_instances(max_n=6))
def test_no_tour_within_the_budget_is_cut_and_every_longer_one_is(instance):
    arcs = model_arcs(instance)
    if not arcs:
        return
    tails, heads = np.array(arcs).T
    windows = ArrivalWindows.of(instance, tails, heads)
    arc_set = set(arcs)
    for tour in tours(instance):
        hops = list(zip(tour[:-1], tour[1:], strict=True))
        if len(tour) == 2 and instance.closed or not all(hop in arc_set for hop in hops):
            continue  # the empty closed tour uses no arc; pruned arcs fit in no tour
        x = arc_point(arcs, tour)
        inside = violated_arrival_set(windows, x, 1e-9)
        if instance.tour_length(tour) <= instance.budget + BUDGET_TOL / 2:
            assert inside is None, tour
        elif instance.tour_length(tour) > instance.budget + 2 * BUDGET_TOL:
            assert inside is not None, tour
            assert windows.coefficients(inside) @ x > 1e-9


def time_flow_feasible(windows: ArrivalWindows, x: np.ndarray) -> bool:
    """Whether arrival times ``g`` exist for the arc point ``x`` (the formulation's rows)."""
    w, m = windows, len(x)
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.addVars(m, w.early * x, w.late * x)
    for i in range(w.nodes):
        if i == w.sink:
            continue
        out, into = np.flatnonzero(w.tails == i), np.flatnonzero(w.heads == i)
        need = float(w.times[out] @ x[out])
        index = np.r_[out, into].astype(np.int32)
        h.addRow(need, need, len(index), index, np.r_[np.ones(len(out)), -np.ones(len(into))])
    h.run()
    return h.getModelStatus() == highspy.HighsModelStatus.kOptimal


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(instance=tiny_instances(max_n=7), seed=st.integers(0, 2**32 - 1))
def test_a_cut_is_found_exactly_when_no_arrival_times_exist(instance, seed):
    arcs = model_arcs(instance)
    if not arcs:
        return
    rng = np.random.default_rng(seed)
    tails, heads = np.array(arcs).T
    windows = ArrivalWindows.of(instance, tails, heads)
    x = rng.random(len(arcs)) * (rng.random(len(arcs)) < 0.6)
    inside = violated_arrival_set(windows, x, 1e-6)
    if inside is None:
        assert time_flow_feasible(windows, x)
    else:
        assert windows.coefficients(inside) @ x > 1e-6
        assert not time_flow_feasible(windows, x)


def test_the_separator_cuts_a_tour_over_the_budget_only():
    instance = paper_instance(8, 1.0, seed=3)
    model = build_utd_model(instance, prune=False)
    separator = ArrivalCuts(model, tolerance=1e-9)
    arcs = list(model.A)
    assert len(separator.variables) == len(arcs)
    everywhere = [instance.start, *map(int, instance.customers), instance.end]
    assert instance.tour_length(everywhere) > instance.budget
    x = arc_point(arcs, everywhere)
    (positions, coefficients, rhs), *others = list(separator.separate(x))
    assert not others and rhs == 0.0
    assert np.dot(coefficients, x[positions]) > 0
    assert list(separator.separate(np.zeros(len(arcs)))) == []  # the empty tour takes no time
