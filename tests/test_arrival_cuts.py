"""Arrival-time cuts: valid for every tour, and exactly the projection of the time flow."""

from __future__ import annotations

import itertools

import highspy
import numpy as np
import pytest
from conftest import tiny_instances
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cachetraj import paper_instance, solve
from cachetraj.heuristics.greedy import greedy_tour
from cachetraj.instance import BUDGET_TOL
from cachetraj.models.utd import model_arcs, round_trip_fits
from cachetraj.paths import reachable
from cachetraj.solvers.arrival_cuts import ArrivalWindows, violated_arrival_set
from cachetraj.solvers.root_fixing import root_fixing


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


@pytest.mark.parametrize("seed", [4, 6, 9, 20])
def test_root_fixing_with_arrival_cuts_bounds_tighter_and_keeps_the_optimum(seed):
    rng = np.random.default_rng(seed)  # paper instances whose root LP violates arrival cuts
    instance = paper_instance(int(rng.integers(6, 11)), float(1 + 3 * rng.random()), seed=seed)
    arcs, visits = model_arcs(instance), reachable(instance)
    start = greedy_tour(instance)
    leave = round_trip_fits(instance, arcs, visits)
    plain = root_fixing(instance, arcs, visits, start, leave_start=leave)
    timed = root_fixing(instance, arcs, visits, start, leave_start=leave, arrival_cuts=True)
    optimum = solve(instance, "brute-force")
    assert timed.stats["arrival_cuts"] >= 1 and timed.stats["converged"]
    assert optimum.score - 1e-6 <= timed.bound < plain.bound - 1e-3
    tour = [instance.index(location) for location in optimum.tour]
    kept = set(itertools.compress(arcs, timed.keep_arcs))
    if optimum.score > instance.tour_score(start) + 1e-9:
        assert all(hop in kept for hop in zip(tour[:-1], tour[1:], strict=True))
        assert timed.keep_visits[tour].all()
    for coefs in timed.arrival_cuts:  # every tour satisfies the cuts given to SCIP
        assert coefs @ arc_point(arcs, tour) <= 1e-9
