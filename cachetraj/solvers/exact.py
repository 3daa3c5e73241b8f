"""The exact method, with a choice of engine (the paper's HiGHS loop, branch-and-cut, ...).

Where the exact model is over its size limit (:func:`cachetraj.models.utd.check_model_size`)
or the dense matrix over its own (:func:`cachetraj.distances.check_matrix_size`), no engine
can start; the method then returns the ``heuristic`` tour of the time left with the bound of
:mod:`cachetraj.solvers.degree_bound`, which needs neither, and says so in ``stats``.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable
from typing import Any

from cachetraj.errors import TooLarge
from cachetraj.heuristics.ils import heuristic
from cachetraj.instance import Instance
from cachetraj.registry import Registry
from cachetraj.result import Result
from cachetraj.solvers.degree_bound import degree_bound

log = logging.getLogger(__name__)

#: Seconds of the tour search beyond the model's size limit when the solve has no time limit.
SEARCH_WITHOUT_LIMIT = 10.0
#: Largest share of the time left for the bound's pass over all pairs (without a time limit:
#: :data:`BOUND_WITHOUT_LIMIT` seconds); an instance whose pass would take longer is refused.
BOUND_SHARE = 0.5
BOUND_WITHOUT_LIMIT = 60.0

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
        The engine's result; its ``method`` reads ``exact/<engine>``. Beyond the model's
        size limit: the ``heuristic`` tour with the degree bound (module docstring), status
        ``time_limit`` (``feasible`` without a time limit: the search then takes
        :data:`SEARCH_WITHOUT_LIMIT` seconds), ``stats["too_large"]`` the reason.
    """
    function = ENGINES.get(engine)
    ENGINES.check_options(engine, options, also=("engine",))
    # here, not at the top: the engine registry is read on paths that never load Pyomo
    from cachetraj.models.utd import check_model_size

    began = time.perf_counter()
    try:
        check_model_size(instance)  # before the engine, whose clock starts after its loading
    except TooLarge as error:
        deadline = None if time_limit is None else began + time_limit
        return _without_model(instance, f"exact/{engine}", error, deadline, seed, began)
    return function(instance, time_limit=time_limit, seed=seed, **options)


def _without_model(
    instance: Instance,
    method: str,
    error: TooLarge,
    deadline: float | None,
    seed: int,
    began: float,
) -> Result:
    """The heuristic's tour and the degree bound, for an instance no engine can take;
    ``error`` again if even the bound's pass over all pairs would not end in time."""

    def bound_of(until: float) -> tuple[float, str] | None:
        bound = degree_bound(instance, deadline=until)
        return None if bound is None else (bound, "degree")

    def search(seconds: float) -> Result:
        try:
            return heuristic(instance, time_limit=seconds, seed=seed)
        except TooLarge:  # no coordinates for the search without a matrix: the direct hop
            hop = [instance.start, instance.end]
            if not instance.fits(hop):
                return Result.infeasible(method)
            return Result.from_indices(instance, hop, method=method, status="feasible")

    result = search_with_bound(method, str(error), deadline, began, bound_of, search)
    if result is None:
        raise error
    return result


def search_with_bound(
    method: str,
    reason: str,
    deadline: float | None,
    began: float,
    bound_of: Callable[[float], tuple[float, str] | None],
    search: Callable[[float], Result],
) -> Result | None:
    """A heuristic's answer and a bound computed without a model, as an exact result.

    ``bound_of(until)`` gives ``(bound, kind)``, or ``None`` if it cannot end by ``until``
    (:data:`BOUND_SHARE` of the time left; then this returns ``None``); ``search(seconds)``
    the heuristic's result in the time left (:data:`SEARCH_WITHOUT_LIMIT` seconds without a
    ``deadline``). Status ``optimal`` if the answer meets the bound, else ``time_limit``
    (``feasible`` without a deadline); ``stats["too_large"]`` is ``reason``.
    """
    now = time.perf_counter()
    allowed = BOUND_WITHOUT_LIMIT if deadline is None else BOUND_SHARE * (deadline - now)
    bounded = bound_of(now + max(0.0, allowed))
    if bounded is None:
        return None
    bound, kind = bounded
    log.warning(
        "%s. No model is built: the answer is the heuristic's, with the %s bound", reason, kind
    )
    stats = {"too_large": reason, "bound_kind": kind, "bound_s": time.perf_counter() - now}
    left = SEARCH_WITHOUT_LIMIT if deadline is None else deadline - time.perf_counter()
    found = search(max(0.0, left))
    stats.update({f"search_{key}": value for key, value in found.stats.items()})
    runtime_s = time.perf_counter() - began
    if found.status == "infeasible":
        return dataclasses.replace(found, method=method, runtime_s=runtime_s, stats=stats)
    proven = found.score >= bound - 1e-9 * max(1.0, abs(bound))
    status = "optimal" if proven else ("feasible" if deadline is None else "time_limit")
    return dataclasses.replace(
        found,
        method=method,
        status=status,
        bound=found.score if proven else max(bound, found.score),
        runtime_s=runtime_s,
        stats=stats,
    )
