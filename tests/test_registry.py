"""One registry type: unknown names and options give the same error from every entry point."""

from __future__ import annotations

import inspect
import textwrap
from pathlib import Path

import pytest

import cachetraj as ct
from cachetraj.caching.methods import CACHING_METHODS
from cachetraj.caching.methods import ENGINES as CACHING_ENGINES
from cachetraj.cli import main
from cachetraj.errors import InputError
from cachetraj.experiments.sweep import load_sweep
from cachetraj.methods import METHODS
from cachetraj.registry import Registry
from cachetraj.solvers.exact import ENGINES, solve_exact

REGISTRIES = [METHODS, ENGINES, CACHING_METHODS]
DEMO = Path(__file__).resolve().parents[1] / "scenarios" / "demo.toml"


def test_registry_lookup_hint_and_choices():
    registry = Registry("widget", {"round": "math:floor", "square": abs})
    assert registry.names == ("round", "square")
    assert registry.get("round").__name__ == "floor"
    assert registry.get("square") is abs
    with pytest.raises(InputError, match="unknown widget 'rond'; did you mean 'round'") as error:
        registry.get("rond", field="--widget")
    assert str(error.value).endswith("choose one of round, square")
    assert error.value.field == "--widget"
    registry.register("cube", "math:pow")
    assert "cube" in registry and registry.names[-1] == "cube"
    with pytest.raises(ValueError, match="module:function"):
        registry.register("bad", "math.floor")


def test_defaults_are_the_declared_keyword_defaults():
    def widget(instance, *, size: int = 3, name: str = "w", needed: float):
        return instance

    registry = Registry("widget", {"w": widget})
    assert registry.defaults("w") == {"size": 3, "name": "w", "needed": inspect.Parameter.empty}
    assert registry.defaults("w") is registry.defaults("w")  # worked out once


def test_an_engine_registers_its_caching_adapter_with_it():
    engines = Registry("engine")
    engines.register("a", "math:floor", caching="math:ceil")
    engines.register("b", "math:floor")
    caching = engines.facet_view("caching")
    assert caching.names == ("a",) and caching.get("a").__name__ == "ceil"
    with pytest.raises(InputError, match="unknown engine 'b'; choose one of a"):
        caching.get("b")
    engines.register("c", abs, caching=round)  # registered later: in the view too
    assert caching.get("c") is round
    with pytest.raises(TypeError, match="register 'd' in the registry"):
        caching.register("d", abs)
    with pytest.raises(ValueError, match="module:function"):
        engines.register("e", abs, caching="math.ceil")
    assert CACHING_ENGINES.names == ENGINES.names


@pytest.mark.parametrize("registry", REGISTRIES, ids=lambda r: r.kind)
def test_every_function_declares_its_options(registry):
    """No ``**_`` that swallows options: only ``exact`` forwards ``**options`` (to its engine,
    whose registry checks them)."""
    for name in registry:
        parameters = inspect.signature(registry.get(name)).parameters.values()
        forwards = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters)
        assert forwards == (registry is METHODS and name == "exact"), name
        if not forwards:
            assert {"time_limit", "seed"} <= set(registry.options(name)), name
    for name in ENGINES:
        assert ENGINES.options(name) is not None


def test_python_api_refuses_unknown_names(tiny_closed):
    with pytest.raises(InputError, match="unknown method 'gredy'; did you mean 'greedy'"):
        ct.solve(tiny_closed, "gredy")
    with pytest.raises(InputError, match="unknown exact engine 'scpi'; did you mean 'scip'"):
        ct.solve(tiny_closed, "exact", engine="scpi")
    with pytest.raises(InputError, match="unknown exact engine 'scpi'"):
        solve_exact(tiny_closed, engine="scpi")


@pytest.mark.parametrize("method", [m for m in METHODS if m != "exact"])
def test_python_api_refuses_an_unknown_option_of_every_method(tiny_closed, method):
    with pytest.raises(InputError, match=f"method '{method}' takes no option 'time_limt'") as e:
        ct.solve(tiny_closed, method, time_limt=1.0)
    assert "did you mean 'time_limit'?" in str(e.value)


@pytest.mark.parametrize("engine", list(ENGINES))
def test_exact_refuses_an_unknown_engine_option(tiny_closed, engine):
    with pytest.raises(InputError, match=f"exact engine '{engine}' takes no option 'lgo'"):
        ct.solve(tiny_closed, "exact", engine=engine, lgo=True)
    with pytest.raises(InputError, match="no option 'engin'; did you mean 'engine'?") as e:
        ct.solve(tiny_closed, "exact", engin=engine)
    assert "its options: engine, time_limit, seed" in str(e.value)


def _codesign():
    instance = ct.Instance.from_coordinates([(0, 0), (1, 0), (0, 1)], [0, 3, 2], budget=5.0)
    catalogue = ct.Catalogue(
        files=("a", "b"),
        sizes=[1.0, 1.0],
        capacity=1.0,
        locations=instance.ids,
        popularity=[[0.0, 0.0], [0.5, 0.5], [1.0, 0.0]],
        demand=[0.0, 3.0, 2.0],
    )
    return instance, catalogue


def test_caching_api_refuses_unknown_names_and_options():
    instance, catalogue = _codesign()
    with pytest.raises(InputError, match="unknown caching method 'alternatng'; did you mean"):
        ct.solve_caching(instance, catalogue, method="alternatng")
    with pytest.raises(InputError, match="caching method 'alternating' takes no option 'strts'"):
        ct.solve_caching(instance, catalogue, method="alternating", strts=3)
    with pytest.raises(InputError, match="unknown exact engine 'gurobi'"):
        ct.solve_caching(instance, catalogue, engine="gurobi")
    assert set(CACHING_ENGINES) == set(ENGINES)


def test_cli_and_sweep_give_the_api_message(tmp_path, capsys, tiny_closed):
    with pytest.raises(InputError) as error:
        ct.solve(tiny_closed, "gredy")
    api = error.value.problem
    status = main(["solve", str(DEMO), "--method", "gredy"])
    assert status == 2 and f"--method: {api}" in capsys.readouterr().err
    path = tmp_path / "s.toml"
    path.write_text(textwrap.dedent("[generator]\nn = 5\n[grid]\nmethod = ['gredy']\n"))
    with pytest.raises(InputError) as error:
        load_sweep(path)
    assert error.value.problem == api and error.value.field == "grid.method"


def test_sweep_takes_an_engine_for_caching_runs_as_the_cli_does(tmp_path):
    text = """
    [generator]
    n = 5
    [caching]
    capacity = 2
    zipf = { files = 4 }
    [grid]
    method = ["exact", "alternating"]
    engine = ["scip", "highs-loop"]
    """
    path = tmp_path / "s.toml"
    path.write_text(textwrap.dedent(text))
    sweep = load_sweep(path)
    assert len(sweep.runs) == 3  # the engine applies to exact only
    path.write_text(textwrap.dedent(text.replace('"highs-loop"', '"warp"')))
    with pytest.raises(InputError, match="grid.engine: unknown exact engine 'warp'"):
        load_sweep(path)
