"""The complete formulations: a plain Pyomo solver, as built, gives the true optimum."""

from __future__ import annotations

import pyomo.environ as pyo
import pytest
from conftest import tiny_instances
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_caching_solve import brute_force_optimum, random_problem

from cachetraj import InputError, build_caching_model, build_utd_model, solve
from cachetraj.models.utd import tour_from_values


def plain_solve(model) -> str:
    """``SolverFactory('appsi_highs').solve(model)`` as a user writes it; the condition."""
    results = pyo.SolverFactory("appsi_highs").solve(model, load_solutions=False)
    condition = str(results.solver.termination_condition)
    if condition == "optimal":
        model.solutions.load_from(results)
    return condition


def scip_optimum(model, tmp_path) -> float | None:
    """The model's optimum by SCIP, read from the LP file Pyomo writes; None if infeasible.

    The formulation's exactness is judged by a second MILP solver: HiGHS 1.16 itself can
    stop below the optimum and call it optimal: after a feasibility-jump solution it logs
    "inactive integer columns, restarting" and proves that solution (the flow form of a
    5-location matrix instance, closed at 3, budget 9: 6.653 against 7.153; with
    ``mip_allow_restart=False`` or presolve off it finds 7.153).
    """
    from pyscipopt import Model

    path = tmp_path / "model.lp"
    model.write(str(path), io_options={"symbolic_solver_labels": True})
    scip = Model()
    scip.hideOutput()
    scip.readProblem(str(path))
    scip.optimize()
    if scip.getStatus() == "infeasible":
        return None
    assert scip.getStatus() == "optimal"
    return scip.getObjVal()


#: The formulations that need no engine.
COMPLETE = ("flow", "time")


@pytest.mark.parametrize("formulation", COMPLETE)
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(instance=tiny_instances(max_n=6))
def test_complete_form_equals_brute_force(formulation, instance, tmp_path_factory):
    expected = solve(instance, "brute-force")
    model = build_utd_model(instance, formulation=formulation)
    optimum = scip_optimum(model, tmp_path_factory.mktemp(formulation))
    condition = plain_solve(model)
    if expected.status == "infeasible":
        assert optimum is None and condition == "infeasible"
        return
    assert optimum == pytest.approx(expected.score, abs=1e-6)
    # what a user's plain HiGHS returns is one tour, no cycle beside it, within the budget
    assert condition == "optimal"
    tour = tour_from_values(model, {a: pyo.value(model.x[a]) for a in model.A})
    assert instance.tour_score(tour) == pytest.approx(pyo.value(model.objective), abs=1e-6)
    assert instance.tour_score(tour) <= expected.score + 1e-6
    assert instance.tour_length(tour) <= instance.budget + 1e-6


@pytest.mark.parametrize("formulation", COMPLETE)
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    optional=st.integers(0, 4),
    files=st.integers(1, 3),
    closed=st.booleans(),
    rewards=st.sampled_from(["location", "pairs"]),
)
def test_complete_caching_model_equals_brute_force(
    formulation, seed, optional, files, closed, rewards, tmp_path_factory
):
    instance, catalogue = random_problem(seed, optional, files, closed=closed)
    expected = brute_force_optimum(instance, catalogue)
    model = build_caching_model(instance, catalogue, rewards=rewards, formulation=formulation)
    optimum = scip_optimum(model, tmp_path_factory.mktemp(formulation))
    condition = plain_solve(model)
    if expected is None:
        assert optimum is None and condition == "infeasible"
        return
    assert optimum == pytest.approx(expected, abs=1e-6)
    assert condition == "optimal"
    assert pyo.value(model.reward) <= expected + 1e-6


def test_the_lazy_form_alone_is_only_a_bound(tiny_closed):
    # what the issue saw: handed to a solver as built, the lazy form overstates the optimum
    lazy = build_utd_model(tiny_closed)
    flow = build_utd_model(tiny_closed, formulation="flow")
    assert lazy.formulation == "lazy" and flow.formulation == "flow"
    assert plain_solve(lazy) == plain_solve(flow) == "optimal"
    assert pyo.value(flow.objective) == pytest.approx(14)
    assert pyo.value(lazy.objective) >= 14 - 1e-9


def test_unknown_formulation():
    from cachetraj import paper_instance

    with pytest.raises(InputError, match="unknown formulation 'mtz'"):
        build_utd_model(paper_instance(5, 2, seed=0), formulation="mtz")
