"""cachetraj: UAV trajectory design jointly with content caching.

Data (:class:`Instance`) -> Pyomo model (:func:`build_utd_model`) or heuristic ->
:class:`Result` -> :func:`check` and reports.
"""

from cachetraj.caching import (
    Catalogue,
    build_caching_model,
    check_cache,
    load_catalogue,
    solve_caching,
    zipf_catalogue,
)
from cachetraj.check import Checked, check, check_result
from cachetraj.distances import EuclideanTime, MatrixTime, Metric, TsplibDistance
from cachetraj.errors import InputError, TourError
from cachetraj.generate import paper_instance
from cachetraj.heuristics import greedy, greedy_2opt, greedy_added, heuristic
from cachetraj.instance import BUDGET_TOL, Instance
from cachetraj.io import Scenario, load_scenario, read_instance, read_kul, read_oplib
from cachetraj.methods import METHODS, solve
from cachetraj.models import add_subtour_cut, build_utd_model
from cachetraj.result import Result
from cachetraj.solvers.extended import solve_model
from cachetraj.version import __version__

__all__ = [
    "BUDGET_TOL",
    "METHODS",
    "Catalogue",
    "Checked",
    "EuclideanTime",
    "InputError",
    "Instance",
    "MatrixTime",
    "Metric",
    "Result",
    "Scenario",
    "TourError",
    "TsplibDistance",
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
    "solve",
    "solve_caching",
    "solve_model",
    "__version__",
    "zipf_catalogue",
]
