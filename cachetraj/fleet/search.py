"""The fleet heuristic: per-UAV iterated local search with the other tours' locations taken.

Each UAV's tour is searched by the single-UAV ILS (:func:`cachetraj.heuristics.ils.heuristic`)
on its own instance with the scores of the locations the other UAVs visit set to 0 (the
search inserts only locations with a positive score, so the tours stay disjoint). First the
tours are built one after another; then, until the time is up, a UAV's tour is re-searched
from where it is (never worse), and now and then two tours are perturbed together.
"""

from __future__ import annotations

import time

import numpy as np

from cachetraj.fleet.fleet import Fleet
from cachetraj.fleet.result import FleetResult
from cachetraj.heuristics.ils import heuristic, warm_up
from cachetraj.instance import Instance

METHOD = "fleet-heuristic"


def fleet_heuristic(
    instance: Instance,
    fleet: Fleet,
    *,
    time_limit: float | None = None,
    seed: int = 0,
    max_rounds: int | None = None,
) -> FleetResult:
    """Best fleet tours found within ``time_limit`` seconds (default 1 s) or ``max_rounds``."""
    warm_up()
    began = time.perf_counter()
    if time_limit is None and max_rounds is None:
        time_limit = 1.0
    deadline = np.inf if time_limit is None else began + time_limit
    rng = np.random.default_rng(seed)
    singles = [fleet.instance_of(instance, k) for k in range(fleet.size)]
    ends = fleet.ends()
    K = fleet.size
    tours: list[list[int]] = [[u.start, u.end] for u in fleet.uavs]
    for k in range(K):
        if not singles[k].fits(tours[k]):
            return FleetResult.infeasible(METHOD, time.perf_counter() - began)

    def taken_by_others(k: int, tours) -> np.ndarray:
        scores = instance.scores.copy()
        for j, tour in enumerate(tours):
            if j != k:
                scores[[i for i in tour if i not in ends]] = 0.0
        scores[list(ends)] = 0.0
        return scores

    def research(k, tours, *, initial, iterations):
        single = singles[k].with_scores(taken_by_others(k, tours))
        found = heuristic(
            single,
            initial=None if initial is None else single.ids_of(initial),
            max_iterations=iterations,
            seed=int(rng.integers(2**31)),
            time_limit=max(1e-3, deadline - time.perf_counter()) if np.isfinite(deadline) else None,
        )
        return [single.index(i) for i in found.tour]

    def value(tours) -> float:
        visited = {i for tour in tours for i in tour}
        return float(instance.scores[sorted(visited)].sum())

    share = 50
    for k in range(K):
        tours[k] = research(k, tours, initial=None, iterations=share)
    best, best_value = [list(t) for t in tours], value(tours)
    rounds = 0
    while (max_rounds is None or rounds < max_rounds) and time.perf_counter() < deadline:
        rounds += 1
        current = [list(t) for t in best]
        if K > 1 and rounds % 3 == 0:
            # perturb: empty two tours partly, rebuild them in random order
            pair = rng.choice(K, size=2, replace=False)
            for k in pair:
                inner = current[k][1:-1]
                keep = [i for i in inner if rng.random() > 0.5]
                current[k] = [current[k][0], *keep, current[k][-1]]
            for k in rng.permutation(pair):
                current[k] = research(k, current, initial=current[k], iterations=share)
        else:
            k = int(rng.integers(K))
            current[k] = research(k, current, initial=current[k], iterations=share)
        if value(current) > best_value + 1e-9:
            best, best_value = current, value(current)
    result = FleetResult.from_indices(
        instance, fleet, best, method=METHOD, status="feasible", stats={"rounds": rounds}
    )
    result = FleetResult(**{**result.__dict__, "runtime_s": time.perf_counter() - began})
    return result
