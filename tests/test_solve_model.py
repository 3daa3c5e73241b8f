"""``cachetraj.solve_model`` on models the analyst extended, against brute force with the
same extra rows (must-visit, forbidden pair, hover time)."""

from __future__ import annotations

import itertools

import pyomo.environ as pyo
import pytest
from conftest import tiny_instances
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_caching_solve import brute_force_optimum, random_problem

import cachetraj as ct
from cachetraj import InputError, build_caching_model, build_utd_model, solve_model
from cachetraj.models.utd import MODEL_SLACK

ENGINES = ["scip", "highs-loop"]


def brute(instance, *, allowed=lambda visited: True, hover: float = 0.0) -> float | None:
    """Best score over every set of optional locations that ``allowed`` admits and whose
    shortest tour plus ``hover`` per optional location fits the budget."""
    s, e = instance.start, instance.end
    optional = [int(k) for k in instance.customers]
    best = None
    for r in range(len(optional) + 1):
        for subset in itertools.combinations(optional, r):
            if not allowed(set(subset)):
                continue
            length = min(
                instance.tour_length([s, *order, e]) for order in itertools.permutations(subset)
            )
            if length + hover * r <= instance.budget + MODEL_SLACK:
                score = instance.tour_score([s, *subset, e])
                best = score if best is None else max(best, score)
    return best


def extend(model, kind: str, data) -> None:
    """Add the analyst's rows of ``kind`` to ``model``."""
    optional = [i for i in model.N if i not in (model.start, model.end)]
    if kind == "must-visit":
        model.must_visit = pyo.Constraint(expr=model.y[data] == 1)
    elif kind == "forbidden-pair":
        a, b = data
        model.forbidden = pyo.Constraint(expr=model.y[a] + model.y[b] <= 1)
    elif kind == "hover":  # hover minutes per location, through a variable of the analyst's
        model.hover = pyo.Var(bounds=(0, None))
        model.hover_time = pyo.Constraint(
            expr=model.hover == data * sum(model.y[i] for i in optional)
        )
        model.budget_limit.deactivate()
        length = sum(model.d[a] * model.x[a] for a in model.A)
        model.budget_with_hover = pyo.Constraint(
            expr=length + model.hover <= model.instance.budget + MODEL_SLACK
        )


def expected(instance, kind: str, data) -> float | None:
    if kind == "must-visit":
        return brute(instance, allowed=lambda visited: data in visited)
    if kind == "forbidden-pair":
        return brute(instance, allowed=lambda visited: not set(data) <= visited)
    return brute(instance, hover=data)


@st.composite
def extended_problems(draw):
    instance = draw(tiny_instances(max_n=6))
    kind = draw(st.sampled_from(["must-visit", "forbidden-pair", "hover"]))
    optional = [int(k) for k in instance.customers]
    if kind == "must-visit":
        if not optional:
            kind, data = "hover", 0.5
        else:
            data = draw(st.sampled_from(optional))
    if kind == "forbidden-pair":
        if len(optional) < 2:
            kind, data = "hover", 0.5
        else:
            data = tuple(draw(st.permutations(optional))[:2])
    if kind == "hover":
        data = draw(st.sampled_from([0.0, 0.5, 1.3]))
    return instance, kind, data, draw(st.sampled_from(ENGINES))


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problem=extended_problems())
def test_extended_model_equals_brute_force_with_the_same_rows(problem):
    instance, kind, data, engine = problem
    model = build_utd_model(instance)
    extend(model, kind, data)
    best = expected(instance, kind, data)
    result = solve_model(model, engine=engine)
    if best is None:
        assert result.status == "infeasible"
        return
    assert result.status == "optimal", result
    assert result.score == pytest.approx(best, abs=1e-6)
    assert result.bound == pytest.approx(best, abs=1e-6)
    tour = [instance.index(k) for k in result.tour]
    assert instance.tour_score(tour) == pytest.approx(best, abs=1e-6)
    visited = set(tour)
    if kind == "must-visit":
        assert data in visited
    elif kind == "forbidden-pair":
        assert not set(data) <= visited
    else:
        hover = data * len(visited - {instance.start, instance.end})
        assert instance.tour_length(tour) + hover <= instance.budget + 1e-6


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**32 - 1),
    optional=st.integers(0, 4),
    files=st.integers(1, 3),
    engine=st.sampled_from(ENGINES),
)
def test_caching_model_gives_its_cache(seed, optional, files, engine):
    instance, catalogue = random_problem(seed, optional, files)
    model = build_caching_model(instance, catalogue)
    result = solve_model(model, engine=engine)
    best = brute_force_optimum(instance, catalogue)
    assert result.status == "optimal"
    assert result.score == pytest.approx(best, abs=1e-6)
    assert result.cache is not None
    tour = [instance.index(k) for k in result.tour]
    cache = [catalogue.files.index(f) for f in result.cache]
    assert catalogue.sizes[cache].sum() <= catalogue.capacity + 1e-6
    assert catalogue.reward(tour, cache) == pytest.approx(best, abs=1e-6)


@pytest.mark.parametrize("engine", ENGINES)
def test_must_visit_beyond_the_plain_optimum(tiny_closed, engine):
    # the plain optimum (14) skips 5, out of reach; 4 must go: then 0-1-2-3-0 scores 12
    model = build_utd_model(tiny_closed)
    model.must_skip = pyo.Constraint(expr=model.y[4] == 0)
    result = ct.solve(model, "exact", engine=engine)
    assert result.method == f"model/{engine}"
    assert result.status == "optimal" and result.score == pytest.approx(12)
    assert 4 not in result.tour


def test_flow_form_by_the_engines(tiny_path):
    for engine in ENGINES:
        model = build_utd_model(tiny_path, formulation="flow")
        assert solve_model(model, engine).score == pytest.approx(12)


def test_refusals(tiny_closed):
    model = build_utd_model(tiny_closed)
    with pytest.raises(InputError, match="unknown engine 'cplex'"):
        solve_model(model, "cplex")
    model.objective.sense = pyo.minimize
    with pytest.raises(InputError, match="maximises"):
        solve_model(model)
    with pytest.raises(InputError, match="UTD-structured"):
        solve_model(pyo.ConcreteModel())
    with pytest.raises(InputError, match="exact engine"):
        ct.solve(build_utd_model(tiny_closed), "greedy")
