"""The exact method, with a choice of engine (the paper's HiGHS loop, branch-and-cut, ...)."""

from __future__ import annotations

from typing import Any

from cachetraj.instance import Instance
from cachetraj.registry import Registry
from cachetraj.result import Result

#: engine name -> "module:function"; each engine has the signature of a method. Its
#: ``caching`` facet, if any, is its adapter of the joint caching model,
#: ``f(model, incumbent, warm_start) -> (model-level solve, its options)``: the engines of
#: :data:`cachetraj.caching.methods.ENGINES`. A string names it without importing the
#: caching layer.
ENGINES = Registry("exact engine")
ENGINES.register(
    "highs-loop",
    "cachetraj.solvers.highs_loop:solve_highs_loop",
    caching="cachetraj.caching.exact:highs_loop_adapter",
)
ENGINES.register(
    "scip",
    "cachetraj.solvers.branch_and_cut:solve_scip",
    caching="cachetraj.caching.exact:scip_adapter",
)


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
        The engine's own options; one it does not declare is an
        :class:`~cachetraj.errors.InputError`.

    Returns
    -------
    Result
        The engine's result; its ``method`` reads ``exact/<engine>``.
    """
    function = ENGINES.get(engine)
    ENGINES.check_options(engine, options, also=("engine",))
    return function(instance, time_limit=time_limit, seed=seed, **options)
