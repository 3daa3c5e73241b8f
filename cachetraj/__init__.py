"""cachetraj: UAV trajectory design jointly with content caching.

Data (:class:`Instance`) -> Pyomo model (:func:`build_utd_model`) or heuristic ->
:class:`Result` -> :func:`check` and reports; :func:`solve_model` for a model you extended.

The names below are imported on first use (PEP 562), so that ``import cachetraj`` and the
command line start without loading Pyomo, SCIP or numba.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

# ``check`` is also the name of a submodule: imported now, so that the function, not the
# module, is what ``cachetraj.check`` names (numpy only, no heavy library)
from cachetraj.check import Checked, check, check_result
from cachetraj.version import __version__

#: public name -> the module that defines it
_EXPORTS: dict[str, str] = {
    "Catalogue": "cachetraj.caching",
    "build_caching_model": "cachetraj.caching",
    "check_cache": "cachetraj.caching",
    "load_catalogue": "cachetraj.caching",
    "solve_caching": "cachetraj.caching",
    "zipf_catalogue": "cachetraj.caching",
    "EuclideanTime": "cachetraj.distances",
    "GeodesicTime": "cachetraj.distances",
    "MatrixTime": "cachetraj.distances",
    "MissionCost": "cachetraj.distances",
    "RotaryWing": "cachetraj.energy",
    "Metric": "cachetraj.distances",
    "TsplibDistance": "cachetraj.distances",
    "InputError": "cachetraj.errors",
    "TourError": "cachetraj.errors",
    "paper_instance": "cachetraj.generate",
    "greedy": "cachetraj.heuristics",
    "greedy_2opt": "cachetraj.heuristics",
    "greedy_added": "cachetraj.heuristics",
    "heuristic": "cachetraj.heuristics",
    "BUDGET_TOL": "cachetraj.instance",
    "Instance": "cachetraj.instance",
    "Scenario": "cachetraj.io",
    "load_scenario": "cachetraj.io",
    "read_instance": "cachetraj.io",
    "read_kul": "cachetraj.io",
    "read_oplib": "cachetraj.io",
    "METHODS": "cachetraj.methods",
    "solve": "cachetraj.methods",
    "add_subtour_cut": "cachetraj.models",
    "build_utd_model": "cachetraj.models",
    "Result": "cachetraj.result",
    "results_frame": "cachetraj.result",
    "solve_model": "cachetraj.solvers.extended",
}

if TYPE_CHECKING:  # for type checkers and editors; at run time see __getattr__
    from cachetraj.caching import (
        Catalogue,
        build_caching_model,
        check_cache,
        load_catalogue,
        solve_caching,
        zipf_catalogue,
    )
    from cachetraj.distances import (
        EuclideanTime,
        GeodesicTime,
        MatrixTime,
        Metric,
        MissionCost,
        TsplibDistance,
    )
    from cachetraj.energy import RotaryWing
    from cachetraj.errors import InputError, TourError
    from cachetraj.generate import paper_instance
    from cachetraj.heuristics import greedy, greedy_2opt, greedy_added, heuristic
    from cachetraj.instance import BUDGET_TOL, Instance
    from cachetraj.io import Scenario, load_scenario, read_instance, read_kul, read_oplib
    from cachetraj.methods import METHODS, solve
    from cachetraj.models import add_subtour_cut, build_utd_model
    from cachetraj.result import Result, results_frame
    from cachetraj.solvers.extended import solve_model


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'cachetraj' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # once: later lookups do not come here
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_EXPORTS])


__all__ = [
    "BUDGET_TOL",
    "Catalogue",
    "Checked",
    "EuclideanTime",
    "GeodesicTime",
    "InputError",
    "Instance",
    "METHODS",
    "MatrixTime",
    "Metric",
    "MissionCost",
    "Result",
    "RotaryWing",
    "Scenario",
    "TourError",
    "TsplibDistance",
    "__version__",
    "add_subtour_cut",
    "build_caching_model",
    "build_utd_model",
    "check",
    "check_cache",
    "check_result",
    "greedy",
    "greedy_2opt",
    "greedy_added",
    "heuristic",
    "load_catalogue",
    "load_scenario",
    "paper_instance",
    "read_instance",
    "read_kul",
    "read_oplib",
    "results_frame",
    "solve",
    "solve_caching",
    "solve_model",
    "zipf_catalogue",
]
