"""One entry point for every solution method, chosen by name.

Each method is a function ``f(instance, *, time_limit=None, seed=0, **options) -> Result``;
they are imported on first use so that the CLI starts fast.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from typing import Any

from cachetraj.instance import Instance
from cachetraj.result import Result

#: method name -> "module:function"
METHODS: dict[str, str] = {
    "exact": "cachetraj.solvers.exact:solve_exact",
    "highs-loop": "cachetraj.solvers.highs_loop:solve_highs_loop",
    "brute-force": "cachetraj.solvers.enumerate:solve_brute_force",
    "greedy": "cachetraj.heuristics.greedy:greedy",
    "greedy-added": "cachetraj.heuristics.greedy:greedy_added",
    "greedy-2opt": "cachetraj.heuristics.local_search:greedy_2opt",
    "heuristic": "cachetraj.heuristics.ils:heuristic",
}


def solve(
    instance: Instance,
    method: str = "exact",
    *,
    time_limit: float | None = None,
    seed: int = 0,
    **options: Any,
) -> Result:
    """Solve ``instance`` with the named method.

    Parameters
    ----------
    instance
        The instance.
    method
        A key of :data:`METHODS` (``exact``, ``greedy``, ``heuristic``, ...).
    time_limit
        Wall-clock limit in seconds for the whole solve (``None``: the method's default).
    seed
        Seed of randomised methods.
    **options
        Passed on to the method (e.g. ``engine="highs-loop"`` for ``exact``).
    """
    return method_function(method)(instance, time_limit=time_limit, seed=seed, **options)


def method_function(method: str):
    """The function behind a method name; ``ValueError`` naming the choices if unknown."""
    return load(METHODS, method, "method")


def load(registry: Mapping[str, str], key: str, kind: str):
    """Import the function ``registry[key]`` names (``"module:function"``).

    ``ValueError`` naming the ``kind`` of key and the choices if ``key`` is unknown.
    """
    try:
        target = registry[key]
    except KeyError:
        choices = ", ".join(sorted(registry))
        raise ValueError(f"unknown {kind} {key!r}; choose one of {choices}") from None
    module, name = target.split(":")
    return getattr(importlib.import_module(module), name)
