"""Solving the joint tour-and-cache problem: one entry point for every caching method.

:func:`solve_caching` runs a method of :data:`~cachetraj.caching.methods.CACHING_METHODS` by
name: ``exact`` (:mod:`cachetraj.caching.exact`, the joint Pyomo model by an exact engine)
or a heuristic (``joint``, ``alternating``, ``most-popular``, ``greedy``). The methods'
modules load on first use, so that a heuristic solve never imports Pyomo.
"""

from __future__ import annotations

from cachetraj.caching.catalogue import Catalogue
from cachetraj.caching.methods import CACHING_METHODS
from cachetraj.errors import TooLarge
from cachetraj.instance import Instance
from cachetraj.result import Result


def solve_caching(
    instance: Instance,
    catalogue: Catalogue,
    *,
    method: str = "exact",
    time_limit: float | None = None,
    seed: int = 0,
    **options,
) -> Result:
    """Choose a tour and a cache for ``instance`` and ``catalogue``.

    Parameters
    ----------
    instance
        Locations, travel times, budget, start and end (its scores are not used: rewards
        come from the catalogue).
    catalogue
        Files, capacity, demand and popularity, rows in the instance's location order.
    method
        A name in :data:`CACHING_METHODS`: ``exact`` (the joint model by an exact engine,
        SCIP branch-and-cut by default; see the module docstring), ``joint`` (iterated cache
        perturbation with compiled tour search, the best heuristic), ``alternating``
        (tour/cache alternation), ``most-popular`` (baseline: globally most popular files,
        then the tour), ``greedy`` (the most-popular cache with the paper's greedy tour).
    time_limit
        Wall-clock seconds for the whole solve; ``None``: no limit.
    seed
        Seed of randomised steps.
    **options
        The method's own options (e.g. ``tour_method="greedy"``, ``starts=8``); one it does
        not declare is an :class:`~cachetraj.errors.InputError`.

    Returns
    -------
    Result
        ``tour`` (location ids), ``cache`` (file ids, catalogue order), ``score`` = total
        reward, ``status``, and for ``exact`` a ``bound``.
    """
    try:
        return CACHING_METHODS.call(
            method, instance, catalogue, time_limit=time_limit, seed=seed, **options
        )
    except TooLarge as error:
        raise type(error)(f"method {method!r} cannot solve it: {error}") from None
