"""The ``exact`` caching method: the joint model by one of the project's exact engines.

``exact`` solves :func:`~cachetraj.caching.model.build_caching_model` (location form by
default; ``rewards="pairs"`` for the pair form) with one of the project's subtour-cut
engines:

``scip`` (default)
    Branch-and-cut, :func:`cachetraj.solvers.branch_and_cut.solve_model`: subtour cuts
    separated at fractional points in every node, and the location form's reward cuts
    (:mod:`cachetraj.caching.separation`) at every LP point.
``highs-loop``
    The paper's loop on HiGHS, :func:`cachetraj.solvers.highs_loop.solve_model_by_cuts` (the
    UTD method's loop, with a cut per node of each subtour): solve, cut the integer
    solution's subtours off, solve again, until one tour.
    Every round restarts branch-and-bound; on the joint model this is far slower than
    ``scip`` (20 locations x 20 files: no proof in 60 s against 3 s).

Both give every tour they meet to the incumbent, which carries the best cache for it (an
exact knapsack; with delivery time, within the minutes the tour leaves too), and report the
least proven upper bound; on the time limit the best pair, the bound and the gap are
returned, as for UTD. The ``joint`` heuristic provides the first
incumbent and the solver's start.

At scale (where :func:`cachetraj.caching.large.is_large` sends the heuristics to the sparse
path, or the UTD model is over its size limit) no joint model is built: the method returns
the ``joint`` pair of its time limit with the bound of :mod:`cachetraj.caching.bounds`
(status ``time_limit``, ``stats["too_large"]`` the reason), as the UTD method does.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Sequence
from typing import Any

import pyomo.environ as pyo

from cachetraj.caching.bounds import caching_bound
from cachetraj.caching.catalogue import Catalogue, check_alignment
from cachetraj.caching.heuristics import alternating, cache_for_tour, caching_result
from cachetraj.caching.large import is_large
from cachetraj.caching.methods import ENGINES
from cachetraj.caching.model import build_caching_model, start_values
from cachetraj.caching.search import joint
from cachetraj.caching.separation import RewardSeparator
from cachetraj.errors import TooLarge
from cachetraj.heuristics.greedy import shortest_start
from cachetraj.heuristics.ils import warm_up
from cachetraj.instance import Instance
from cachetraj.models.utd import check_model_size
from cachetraj.paths import reachable
from cachetraj.result import Result
from cachetraj.solvers.conflicts import ConflictCliques, conflict_matrix
from cachetraj.solvers.exact import search_with_bound
from cachetraj.solvers.outcome import Incumbent, proven

#: Seconds of the ``joint`` heuristic that gives the exact solve its first incumbent.
START_TIME = 1.0
#: SCIP's strong-branching reliability on the joint model (its default is 5). Measured on
#: the 36 points of the 50 x 100 grid (one interleaved run): median 11.1 -> 8.9 s, the same
#: 34 proven; strong branching at the root had taken half the time of a 10 s proof.
RELIABILITY = 1.0


def solve_exact(
    instance: Instance,
    catalogue: Catalogue,
    *,
    time_limit: float | None = None,
    seed: int = 0,
    engine: str = "scip",
    warm_start: bool = True,
    start_tour_method: str | None = None,
    rewards: str = "location",
    dominance: bool = False,
    leave_start: bool = True,
    log: bool = False,
) -> Result:
    """Optimal tour and cache of the joint model (see the module docstring).

    Parameters
    ----------
    instance, catalogue
        The problem.
    time_limit
        Wall-clock seconds for everything (heuristic start and model building included).
    seed
        The solver's random seed and the starting heuristic's.
    engine
        ``scip`` (branch-and-cut, :func:`cachetraj.solvers.branch_and_cut.solve_model`) or
        ``highs-loop`` (the paper's solve-and-cut loop on HiGHS).
    warm_start
        Start from the ``joint`` heuristic's pair (:data:`START_TIME` seconds, at most a
        tenth of ``time_limit``).
    start_tour_method
        Start from the ``alternating`` heuristic with this UTD method's tours instead (e.g.
        ``greedy``, deterministic and quick on tiny instances).
    rewards
        Reward form of the joint model (:func:`~cachetraj.caching.model.build_caching_model`):
        ``location`` (reward cuts separated by ``scip``; the default) or ``pairs`` (the
        form of the first releases).
    dominance
        Reduce the location form by dominance between files
        (:mod:`cachetraj.caching.dominance`).
    leave_start
        The tour leaves its start where that is valid
        (:func:`~cachetraj.caching.model.build_caching_model`'s ``leave_start``).
    log
        Print the solver's log (and, for ``highs-loop``, a line per round).

    Returns
    -------
    Result
        ``optimal``, ``time_limit`` (best pair, least bound, gap), ``feasible`` (a solver
        tour overran the budget in exact arithmetic: no proof) or ``infeasible``; at scale
        the ``joint`` pair with a bound computed without a model (module docstring).
    """
    # the start heuristic's compiled search is loaded before the clock, as in every method
    load_s = warm_up() if warm_start else 0.0
    began = time.perf_counter()
    ENGINES.check(engine)
    method = f"exact/{engine}"
    check_alignment(instance, catalogue)
    deadline = None if time_limit is None else began + time_limit
    try:
        if is_large(instance, catalogue):  # before the size check, which builds the matrix
            raise TooLarge(
                f"{instance.n} locations x {catalogue.n_files} files take the heuristics' "
                "large path: no joint model is built"
            )
        check_model_size(instance)  # before the start heuristic's second
    except TooLarge as error:
        return _without_model(instance, catalogue, method, str(error), deadline, seed, began)
    first = shortest_start(instance)  # a detour may fit where the direct hop does not
    if first is None:
        return Result.infeasible(method, runtime_s=time.perf_counter() - began)

    incumbent = _incumbent(instance, catalogue, first)
    if warm_start:
        share = START_TIME if time_limit is None else min(START_TIME, 0.1 * time_limit)
        if start_tour_method is None:
            start = joint(instance, catalogue, time_limit=share, seed=seed)
        else:
            start = alternating(
                instance,
                catalogue,
                time_limit=share,
                seed=seed,
                tour_method=start_tour_method,
                tour_time_limit=0.1,
            )
        incumbent.offer([instance.index(location) for location in start.tour])
    model = build_caching_model(
        instance, catalogue, rewards=rewards, dominance=dominance, leave_start=leave_start
    )
    stats = {
        "build_s": time.perf_counter() - began,
        "start_reward": incumbent.value,
        "load_s": load_s,
    }
    status, bound, engine_stats = _solve_model(
        engine,
        model,
        incumbent,
        time_limit=None if deadline is None else max(0.0, deadline - time.perf_counter()),
        seed=seed,
        warm_start=warm_start,
        log=log,
    )
    stats.update(engine_stats)
    return caching_result(
        instance,
        catalogue,
        incumbent.tour,
        cache_for_tour(catalogue, incumbent.tour, instance),
        method=method,
        status=status,
        began=began,
        bound=incumbent.value if status == "optimal" else max(bound, incumbent.value),
        stats=stats,
    )


def _without_model(
    instance: Instance,
    catalogue: Catalogue,
    method: str,
    reason: str,
    deadline: float | None,
    seed: int,
    began: float,
) -> Result:
    """The ``joint`` pair of the time left with the bound of :mod:`cachetraj.caching.bounds`,
    where the joint model is not built."""
    result = search_with_bound(
        method,
        reason,
        deadline,
        began,
        lambda until: caching_bound(instance, catalogue, until),
        lambda seconds: joint(instance, catalogue, time_limit=seconds, seed=seed),
    )
    assert result is not None  # the catalogue's bound needs no pass over the pairs
    return result


def _trivial_bound(model: pyo.ConcreteModel) -> float:
    """Reward of visiting every reachable location with the whole catalogue on board."""
    catalogue = model.catalogue
    everywhere = list(reachable(model.instance).nonzero()[0])
    return catalogue.reward(everywhere, range(catalogue.n_files))


def _solve_model(
    engine: str,
    model: pyo.ConcreteModel,
    incumbent: Incumbent,
    *,
    time_limit: float | None,
    seed: int,
    warm_start: bool,
    log: bool,
) -> tuple[str, float, dict]:
    """Run an engine's model-level solve; give its tour to the incumbent; status and bound."""
    solve_model, options = ENGINES.get(engine)(model, incumbent, warm_start)
    outcome = solve_model(model, time_limit=time_limit, seed=seed, verbose=log, **options)
    if outcome.status == "infeasible":  # cannot happen with a feasible incumbent
        raise RuntimeError(f"{engine} found the joint model infeasible")
    bound = _trivial_bound(model) if outcome.bound is None else outcome.bound
    # SCIP's tour may overrun the budget within its tolerances (no proof then)
    fits = outcome.tour is None or incumbent.offer(outcome.tour)
    stats = dict(outcome.stats)
    if outcome.status == "time_limit":
        return "time_limit", bound, stats
    return ("optimal" if fits and proven(bound, incumbent.value) else "feasible"), bound, stats


def scip_adapter(model: pyo.ConcreteModel, incumbent: Incumbent, warm_start: bool):
    from cachetraj.solvers.branch_and_cut import solve_model

    options: dict[str, Any] = {
        "start_tour": incumbent.tour if warm_start else None,
        "reliability": RELIABILITY,
    }
    if warm_start:
        cache = cache_for_tour(model.catalogue, incumbent.tour, model.instance)
        options["start_values"] = start_values(model, incumbent.tour, cache)
    separators: list = [RewardSeparator(model)] if model.rewards == "location" else []
    # delivery only lengthens tours: locations in conflict by their flights stay so
    conflicts = conflict_matrix(model.instance)
    if conflicts.any():
        separators.append(ConflictCliques(model, conflicts))
    options["separators"] = separators
    return solve_model, options


def highs_loop_adapter(model: pyo.ConcreteModel, incumbent: Incumbent, warm_start: bool):
    from cachetraj.solvers.highs_loop import solve_model_by_cuts

    catalogue, instance = model.catalogue, model.instance

    @functools.cache
    def cached(key: frozenset[int] | tuple[int, ...]) -> list[int]:
        tour = sorted(key) if isinstance(key, frozenset) else list(key)
        return cache_for_tour(catalogue, tour, instance)

    def cache_of(tour: Sequence[int]) -> list[int]:
        # with delivery time the cache depends on the minutes the order leaves, not the set
        return cached(tuple(tour) if catalogue.has_delivery else frozenset(tour))

    def reward(tour: Sequence[int]) -> float:
        return catalogue.reward(tour, cache_of(tour))

    def completion(tour: Sequence[int]) -> list[tuple[Any, float]]:
        """The MIP start's cache: the tour's best."""
        return start_values(model, tour, cache_of(tour))

    return solve_model_by_cuts, {
        "start_tour": incumbent.tour,
        "objective_of": reward,
        "start_values": completion,
        "bound": _trivial_bound(model),
        "cuts_per_subtour": "all",
        "warm_start": warm_start,
    }


def _incumbent(instance: Instance, catalogue: Catalogue, tour: Sequence[int]) -> Incumbent:
    """The best feasible tour seen, valued with its best cache (an exact knapsack)."""

    def reward(tour: Sequence[int]) -> float:
        return catalogue.reward(tour, cache_for_tour(catalogue, tour, instance))

    return Incumbent(instance, reward, tour)
