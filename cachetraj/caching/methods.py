"""The caching methods and the exact engines' adapters for the joint model, by name.

Targets are ``"module:function"`` strings, imported on first use: checking a name (the
command line, a sweep file) loads neither Pyomo nor the compiled search.

A caching method is ``f(instance, catalogue, *, time_limit, seed, <declared options>)``
returning a :class:`~cachetraj.result.Result`. An engine adapter is ``f(model, incumbent,
warm_start)`` giving the engine's model-level solve and its options for the joint model;
it is registered with its engine, as its ``caching`` facet (:mod:`cachetraj.solvers.exact`).
"""

from __future__ import annotations

from cachetraj.registry import Registry
from cachetraj.solvers.exact import ENGINES as EXACT_ENGINES

CACHING_METHODS = Registry(
    "caching method",
    {
        "exact": "cachetraj.caching.exact:solve_exact",
        "joint": "cachetraj.caching.search:joint",
        "alternating": "cachetraj.caching.heuristics:alternating",
        "most-popular": "cachetraj.caching.heuristics:most_popular",
        "greedy": "cachetraj.caching.heuristics:greedy_baseline",
    },
)

#: The exact engines that take the joint caching model: engine -> its adapter.
ENGINES = EXACT_ENGINES.facet_view("caching")
