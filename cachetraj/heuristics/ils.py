"""``heuristic``: iterated local search for the orienteering problem (closed tours and paths).

This module is the method's front door: the dense-matrix search of
:mod:`~cachetraj.heuristics.search`, or the candidate-list search of :mod:`.large` for
large instances. The search starts from the better of two local optima: the start tour
filled by ratio insertion, and the same for budgets that come down to the real one in a few
steps (cut back by lowest score per saved time at each), which lets valuable far locations
in before the budget is tight. Each iteration perturbs the current tour (removes a random segment or
random locations, then repairs it by noisy ratio insertion that keeps the removed locations
out; or, in a share ``LOOSEN`` of the iterations, fills it up to a randomly loosened budget
and cuts it back, one location at a time or first by its cheapest run of consecutive
locations; or, in a share ``CHAIN``, inserts an unvisited location with its nearest
unvisited neighbours as one path and cuts the tour back) and descends to a local optimum of
:func:`~cachetraj.heuristics.local_search.improve` (insertion, 2-opt, Or-opt, exchanges).
A tour replaces the current one if its score is within ``ACCEPT`` of the best since the
last restart (record-to-record travel); after a run of iterations without a new best the
search restarts, alternately from the best tour and from a noisy construction. Perturbations grow
with the number of iterations since the last new best, up to the whole tour or
:data:`~cachetraj.heuristics.search.PERTURB_MAX` locations, whichever is less. The search is
compiled (:mod:`cachetraj.jit`): an iteration at 80 locations costs tens of microseconds.
Insertion, exchanges and Or-opt look at the hops next to a location's nearest neighbours
(:data:`~cachetraj.heuristics.tour_ops.NEIGHBOURS`), so an iteration at 400 locations costs
about a millisecond.

Determinism: every random choice comes from a generator seeded by ``seed``, so the same seed
and the same number of iterations give the same tour. A wall-clock limit makes the
number of iterations depend on the machine; pass ``max_iterations`` (tests do) for a result
that depends on the seed alone.
"""

from __future__ import annotations

import contextlib
import contextvars
import functools
import logging
import time
from collections.abc import Hashable, Iterator, Sequence
from pathlib import Path

import numpy as np

from cachetraj.check import check
from cachetraj.errors import InputError, TourError, check_positive_integer
from cachetraj.heuristics.greedy import shortest_start
from cachetraj.heuristics.large import large_heuristic
from cachetraj.heuristics.search import search
from cachetraj.heuristics.tour_ops import TourData
from cachetraj.instance import Instance
from cachetraj.result import Result

log = logging.getLogger(__name__)

#: Time limit when none is given (and no iteration budget either).
DEFAULT_TIME_LIMIT = 0.5
#: Above this many locations the dense-matrix search gives way to :mod:`.large`.
DENSE_LIMIT = 1500


def heuristic(
    instance: Instance,
    *,
    time_limit: float | None = None,
    seed: int = 0,
    max_iterations: int | None = None,
    initial: Sequence[Hashable] | None = None,
    large: bool | None = None,
    workers: int = 1,
) -> Result:
    """Best tour found by iterated local search within the time or iteration budget.

    Parameters
    ----------
    instance
        The instance (closed tour or path).
    time_limit
        Wall-clock seconds of the search. Loading the compiled search (or compiling it, the
        first time after an installation) comes before the clock starts and is reported as
        ``stats["load_s"]``. ``None``: :data:`DEFAULT_TIME_LIMIT`, or no limit if
        ``max_iterations`` is given.
    seed
        Seed of every random choice.
    max_iterations
        Number of perturbation rounds (``None``: until the time limit).
    initial
        A feasible tour (location ids, start to end) to start from, e.g. the tour of an
        earlier solve with other scores; by default the empty tour, which the first descent fills
        by ratio insertion as the paper's greedy (added-time utility) does, and improves.
        Not used by the large-instance search.
    large
        Use the candidate-list search of :mod:`.large` (no dense matrix; needs coordinates).
        ``None``: when the instance has coordinates and more than :data:`DENSE_LIMIT`
        locations.
    workers
        Searches run side by side in threads, one per core, each with its own seed drawn
        from ``seed`` and the whole time limit (and ``max_iterations``); the best tour is
        returned. Not used by the large-instance search.

    Returns
    -------
    Result
        Status ``feasible`` (no bound), or ``infeasible`` if even ``(start, end)`` is over the
        budget. ``stats`` holds the iterations run (summed over the workers), the one that
        found the best tour, ``workers`` and ``load_s``.
    """
    check_positive_integer(workers, field="workers")
    if large is None:
        large = instance.n > DENSE_LIMIT and instance.coords is not None
    load_s = 0.0 if large else warm_up()
    return _heuristic(
        instance,
        time_limit=time_limit,
        seed=seed,
        max_iterations=max_iterations,
        initial=initial,
        large=large,
        load_s=load_s,
        workers=workers,
    )


def _heuristic(
    instance: Instance,
    *,
    time_limit: float | None,
    seed: int,
    max_iterations: int | None,
    initial: Sequence[Hashable] | None,
    large: bool,
    load_s: float = 0.0,
    workers: int = 1,
) -> Result:
    began = time.perf_counter()
    if max_iterations is None and _WORK_LIMIT.get() is not None:
        max_iterations, time_limit = _WORK_LIMIT.get(), None  # iterations, not wall time
    if time_limit is None and max_iterations is None:
        time_limit = DEFAULT_TIME_LIMIT
    deadline = np.inf if time_limit is None else began + time_limit
    if large:
        return large_heuristic(
            instance, deadline=deadline, seed=seed, max_iterations=max_iterations, began=began
        )
    t = _initial_tour(instance, initial)
    if t is None:
        return Result.infeasible("heuristic", runtime_s=time.perf_counter() - began)
    data = TourData.of(instance.times, instance.scores, instance.budget)
    best, iterations, found = search(
        data, t, np.random.default_rng(seed), deadline, max_iterations, workers
    )
    return Result.from_indices(
        instance,
        best,
        method="heuristic",
        status="feasible",
        runtime_s=time.perf_counter() - began,
        stats={
            "iterations": iterations,
            "best_iteration": found,
            "workers": workers,
            "load_s": load_s,
        },
    )


#: The iteration budget of :func:`work_limit`, if one is in force.
_WORK_LIMIT: contextvars.ContextVar[int | None] = contextvars.ContextVar(
    "cachetraj_work_limit", default=None
)


@contextlib.contextmanager
def work_limit(iterations: int | None) -> Iterator[None]:
    """Within the block, every ``heuristic`` search not given ``max_iterations`` runs
    ``iterations`` perturbation rounds and ignores its time limit, also when a caching
    method or an exact engine's start calls it: the result then depends on the seed alone,
    not on the machine or its load (``None``: no change).
    """
    if iterations is None:
        yield
        return
    check_positive_integer(iterations, field="max_iterations")
    token = _WORK_LIMIT.set(iterations)
    try:
        yield
    finally:
        _WORK_LIMIT.reset(token)


def work_budget() -> int | None:
    """The iteration budget of the enclosing :func:`work_limit` block, if any."""
    return _WORK_LIMIT.get()


def _initial_tour(instance: Instance, initial: Sequence[Hashable] | None) -> np.ndarray | None:
    if initial is None:
        tour = shortest_start(instance)
        return None if tour is None else np.array(tour)
    try:
        check(instance, list(initial))
    except TourError as error:
        raise InputError(f"the initial tour is not feasible: {error}", field="initial") from None
    return np.array([instance.index(location) for location in initial])


def _compiled() -> bool:
    """Whether the search's machine code is on disk (else the next call compiles it)."""
    return any((Path(__file__).parent / "__pycache__").glob("search.*.nbi"))


@functools.cache
def warm_up() -> float:
    """Load (or compile) the search's machine code; seconds it took, the first time per
    process (0 after). Callers with a time limit call it before their clock starts. A
    compilation (the first run after an installation or a change of the sources) is
    announced on the ``cachetraj`` logger (INFO; the CLI shows it on stderr) with its
    duration."""
    compiling = not _compiled()
    if compiling:
        log.info("compiling the local search (once per installation, about 20 s) ...")
    began = time.perf_counter()
    # enough locations, and a budget tight enough, that every move and repair runs
    angles = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
    coords = np.column_stack([np.cos(angles), np.sin(angles)]) * np.linspace(0.2, 1.0, 16)[:, None]
    tiny = Instance.from_coordinates(coords, np.linspace(1.0, 2.0, 16), budget=3.0)
    _heuristic(tiny, time_limit=None, seed=0, max_iterations=50, initial=None, large=False)
    seconds = time.perf_counter() - began
    if compiling:
        log.info("compiled the local search in %.1f s", seconds)
    else:
        log.debug("loaded the compiled local search in %.2f s", seconds)
    return seconds
