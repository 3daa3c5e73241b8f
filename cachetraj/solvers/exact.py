"""The exact method, with a choice of engine (the paper's HiGHS loop, branch-and-cut, ...)."""

from __future__ import annotations

import importlib
from typing import Any

from cachetraj.instance import Instance
from cachetraj.result import Result

#: engine name -> "module:function"; each engine has the signature of a method.
ENGINES: dict[str, str] = {
    "highs-loop": "cachetraj.solvers.highs_loop:solve_highs_loop",
    "scip": "cachetraj.solvers.branch_and_cut:solve_scip",
}


def solve_exact(
    instance: Instance,
    *,
    time_limit: float | None = None,
    seed: int = 0,
    engine: str = "scip",
    **options: Any,
) -> Result:
    """Solve ``instance`` to proven optimality (or until ``time_limit``) with ``engine``.

    Parameters
    ----------
    instance
        The instance.
    time_limit
        Wall-clock seconds for the whole solve; ``None``: no limit.
    seed
        Seed of the engine's solver.
    engine
        A key of :data:`ENGINES`: ``scip`` (branch-and-cut, the default) or ``highs-loop``
        (the paper's lazy re-solve loop).
    **options
        Passed on to the engine.

    Returns
    -------
    Result
        The engine's result; its ``method`` reads ``exact/<engine>``.
    """
    try:
        target = ENGINES[engine]
    except KeyError:
        choices = ", ".join(sorted(ENGINES))
        raise ValueError(f"unknown exact engine {engine!r}; choose one of {choices}") from None
    module, name = target.split(":")
    function = getattr(importlib.import_module(module), name)
    return function(instance, time_limit=time_limit, seed=seed, **options)
