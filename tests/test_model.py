"""The UTD Pyomo model as an analyst sees it: components, pruning, and use with any solver."""

from __future__ import annotations

import pyomo.environ as pyo
import pytest
from pyomo.opt import TerminationCondition

from cachetraj import Instance, add_subtour_cut, build_utd_model, solve
from cachetraj.models.utd import model_arcs, require_departure, tour_from_values
from cachetraj.paths import reachable
from cachetraj.solvers.separation import integer_subtours


def appsi_highs():
    return pyo.SolverFactory("appsi_highs")


def arc_values(model) -> dict:
    return {a: pyo.value(model.x[a]) for a in model.A}


def solve_with_cuts(model) -> float:
    """The lazy loop written by hand, as a user extending the model would."""
    solver = appsi_highs()
    while True:
        solver.solve(model)
        subtours = integer_subtours(arc_values(model), model.start, model.end)
        if not subtours:
            return pyo.value(model.objective)
        for subset in subtours:
            for k in subset:
                add_subtour_cut(model, subset, k)


def test_sizes_without_pruning(all_fit):
    n = all_fit.n
    model = build_utd_model(all_fit, prune=False)
    assert len(model.x) == n * (n - 1)  # every ordered pair
    assert len(model.y) == n
    assert len(model.subtour_cuts) == 0
    path = Instance.from_coordinates(all_fit.coords, all_fit.scores, budget=100, end=3)
    model = build_utd_model(path, prune=False)
    # nothing enters the start or leaves the end
    assert len(model.x) == (n - 1) * (n - 2) + 1
    assert all(j != 0 and i != 3 for i, j in model.A)


def test_model_on_an_arc_subset(tiny_closed):
    arcs = model_arcs(tiny_closed)
    assert arcs == list(build_utd_model(tiny_closed).A)
    chosen = arcs[::2] + [(99, 98)]  # an arc the instance does not have is ignored
    model = build_utd_model(tiny_closed, arcs=chosen)
    assert list(model.A) == arcs[::2]
    assert all(j in model.arcs_out[i] for i, j in model.A)


def test_unreachable_locations_are_fixed(tiny_closed):
    model = build_utd_model(tiny_closed)
    assert model.y[5].fixed and pyo.value(model.y[5]) == 0
    assert all(5 not in arc for arc in model.A)
    assert model.y[0].fixed and pyo.value(model.y[0]) == 1
    assert not any(model.y[i].fixed for i in range(1, 5))
    assert list(reachable(tiny_closed)) == [True] * 5 + [False]


def test_detours_count_when_times_break_the_triangle_inequality():
    # location 2 is 3 away directly but 2 away through location 1: 0-2-0 takes 6, 0-1-2-0 5
    times = [[0, 1, 3], [1, 0, 1], [3, 1, 0]]
    instance = Instance.from_matrix(times, [0, 0, 5], budget=5)
    model = build_utd_model(instance)
    assert not model.y[2].fixed
    assert solve(instance, "highs-loop").score == 5


def test_relaxation_bounds_the_optimum(tiny_closed):
    model = build_utd_model(tiny_closed)
    result = appsi_highs().solve(model)
    assert result.solver.termination_condition == TerminationCondition.optimal
    assert pyo.value(model.objective) >= solve(tiny_closed, "brute-force").score - 1e-9


def test_extended_model_with_cuts(tiny_closed):
    model = build_utd_model(tiny_closed)
    assert solve_with_cuts(model) == pytest.approx(14)
    # a side rule of the analyst's: locations 2 and 3 exclude each other
    model.exclusive = pyo.Constraint(expr=model.y[2] + model.y[3] <= 1)
    expected = max(
        solve(tiny_closed.with_scores([0, 3, 0, 4, 2, 10]), "brute-force").score,
        solve(tiny_closed.with_scores([0, 3, 5, 0, 2, 10]), "brute-force").score,
    )
    assert solve_with_cuts(model) == pytest.approx(expected)
    tour = tour_from_values(model, arc_values(model))
    assert tour[0] == tour[-1] == 0 and not {2, 3} <= set(tour)


def test_scores_are_mutable(tiny_closed):
    model = build_utd_model(tiny_closed)
    model.score[2] = 0.0
    assert solve_with_cuts(model) == pytest.approx(
        solve(tiny_closed.with_scores([0, 3, 0, 4, 2, 10]), "brute-force").score
    )


def test_nothing_in_reach(empty_budget):
    model = build_utd_model(empty_budget)
    assert len(model.A) == 0
    assert tour_from_values(model, {}) == [0, 0]


def departs(model) -> bool:
    row = model.start_once
    return len(row) == 1 and row.equality and row.lower == 1 and row.upper == 1


def test_require_departure_only_where_a_round_trip_fits(tiny_closed, tiny_path, empty_budget):
    model = build_utd_model(tiny_closed)
    assert not departs(model)  # the builder allows the empty tour
    assert require_departure(model) and departs(model)
    assert appsi_highs().solve(model).solver.termination_condition == TerminationCondition.optimal
    for instance in (tiny_path, empty_budget):  # a path always leaves; nowhere to go and back
        model = build_utd_model(instance)
        assert not require_departure(model)
        assert departs(model) == (instance is tiny_path)
    model = build_utd_model(tiny_closed)
    for i in model.N:  # no location left to visit: staying home is the only tour
        if i != model.start:
            model.y[i].fix(0)
    assert not require_departure(model) and not departs(model)


def test_path_out_of_budget_is_an_infeasible_model():
    instance = Instance.from_coordinates([(0, 0), (5, 0), (1, 0)], [1, 2, 3], budget=4, end=1)
    model = build_utd_model(instance)
    result = appsi_highs().solve(model, load_solutions=False)
    assert result.solver.termination_condition == TerminationCondition.infeasible


def test_subtour_cut_must_avoid_start_and_end(tiny_path):
    model = build_utd_model(tiny_path)
    with pytest.raises(ValueError, match="avoid start and end"):
        add_subtour_cut(model, {0, 1}, 1)
    with pytest.raises(ValueError):
        add_subtour_cut(model, {1, 2}, 4)
    add_subtour_cut(model, {1, 2}, 2)
    assert len(model.subtour_cuts) == 1
