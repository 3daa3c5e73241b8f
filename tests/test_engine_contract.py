"""One engine contract: a typed outcome, one incumbent, one proof tolerance, a checked model."""

from __future__ import annotations

import re
from pathlib import Path

import pyomo.environ as pyo
import pytest

from cachetraj import InputError, check
from cachetraj.models.utd import UTD_COMPONENTS, build_utd_model, check_utd_model
from cachetraj.solvers.outcome import PROVEN, EngineOutcome, Incumbent, proven

PACKAGE = Path(__file__).resolve().parents[1] / "cachetraj"


def _engines():
    from cachetraj.solvers.branch_and_cut import solve_model
    from cachetraj.solvers.highs_loop import solve_model_by_cuts

    return {"scip": solve_model, "highs-loop": solve_model_by_cuts}


@pytest.mark.parametrize("engine", ["scip", "highs-loop"])
def test_both_engines_return_the_typed_outcome(tiny_closed, engine):
    outcome = _engines()[engine](build_utd_model(tiny_closed))
    assert isinstance(outcome, EngineOutcome)
    assert outcome.status == "optimal"
    assert outcome.objective == pytest.approx(14) == outcome.bound
    assert check(tiny_closed, tiny_closed.ids_of(outcome.tour)).score == pytest.approx(14)
    assert isinstance(outcome.stats, dict)


@pytest.mark.parametrize("engine", ["scip", "highs-loop"])
@pytest.mark.parametrize("component", ["subtour_cuts", "arcs_out", "instance"])
def test_a_model_without_a_component_is_refused_by_name(tiny_closed, engine, component):
    model = build_utd_model(tiny_closed)
    delattr(model, component)
    with pytest.raises(InputError, match=f"{engine} engine needs a UTD-structured model") as e:
        _engines()[engine](model)
    assert f"no {component!r} ({UTD_COMPONENTS[component]})" in str(e.value)


def test_check_utd_model_accepts_an_extended_model(tiny_closed):
    model = build_utd_model(tiny_closed)
    model.extra = pyo.Var(domain=pyo.Binary)
    check_utd_model(model, engine="test")
    with pytest.raises(InputError, match="no 'instance'"):
        check_utd_model(pyo.ConcreteModel(), engine="test")


def test_incumbent_keeps_the_best_fitting_tour(tiny_closed):
    incumbent = Incumbent(tiny_closed, tour=[0, 1, 0])
    assert incumbent.value == 3
    assert not incumbent.offer([0, 5, 0])  # the far location does not fit
    assert incumbent.offer([0, 2, 1, 0]) and incumbent.tour == [0, 2, 1, 0]
    assert incumbent.offer([0, 1, 0]) and incumbent.tour == [0, 2, 1, 0]  # fits, not better
    custom = Incumbent(tiny_closed, lambda tour: -len(tour))
    assert custom.tour is None and custom.offer([0, 1, 2, 0]) and custom.offer([0, 1, 0])
    assert custom.tour == [0, 1, 0]


def test_proof_tolerance():
    assert proven(10 + 0.5 * PROVEN * 10, 10) and not proven(10 + 2 * PROVEN * 10, 10)
    assert proven(0.5 * PROVEN, 0.0)


def test_instance_tour_helpers_agree_with_the_checker(tiny_closed, tiny_path):
    for instance, tour in ((tiny_closed, [0, 1, 2, 3, 4, 0]), (tiny_path, [0, 1, 2, 3])):
        checked = check(instance, instance.ids_of(tour))
        assert instance.tour_length(tour) == pytest.approx(checked.length)
        assert instance.tour_score(tour) == pytest.approx(checked.score)
        assert instance.fits(tour)
    assert not tiny_closed.fits([0, 5, 0])
    assert tiny_closed.tour_length([0]) == 0.0


def test_one_incumbent_class_and_one_proof_tolerance():
    sources = {p: p.read_text(encoding="utf-8") for p in PACKAGE.rglob("*.py")}

    def defining(pattern: str) -> list[str]:
        return [p.name for p, text in sources.items() if re.search(pattern, text, re.M)]

    assert defining(r"^class \w*Incumbent") == ["outcome.py"]
    assert defining(r"^_?PROVEN\s*=") == ["outcome.py"]
