"""Local search to a local optimum, and the paper's greedy followed by it (``greedy-2opt``)."""

from __future__ import annotations

import time

import numpy as np

from cachetraj.heuristics import tour_ops
from cachetraj.heuristics.greedy import greedy_tour
from cachetraj.heuristics.tour_ops import TourData
from cachetraj.instance import Instance
from cachetraj.result import Result


def open_mask(data: TourData, t: np.ndarray) -> np.ndarray:
    """Locations worth inserting: positive score and not on the tour."""
    mask = data.scores > 0
    mask[t] = False
    return mask


def fill_and_shorten(
    data: TourData, t: np.ndarray, open_: np.ndarray, deadline: float = np.inf
) -> np.ndarray:
    """Alternate shortening (2-opt, Or-opt) and ratio insertion until nothing more fits."""
    while True:
        t = tour_ops.shorten(data, t, deadline=deadline)
        t, changed = tour_ops.insert_greedily(data, t, open_)
        if not changed or time.perf_counter() >= deadline:
            return t


def improve(data: TourData, t: np.ndarray, deadline: float = np.inf) -> np.ndarray:
    """Local optimum for insertion, 2-opt, Or-opt and visited/unvisited exchanges.

    Each accepted move raises the score or keeps it and shortens the tour, so this ends;
    past ``deadline`` it returns the tour reached so far (still feasible).
    """
    open_ = open_mask(data, t)
    while True:
        t = fill_and_shorten(data, t, open_, deadline)
        if time.perf_counter() >= deadline:
            return t
        swap = tour_ops.best_swap(data, t, open_)
        if swap is None:
            return t
        _, (position, node, hop) = swap
        open_[t[position]] = data.scores[t[position]] > 0
        open_[node] = False
        t = tour_ops.apply_swap(t, (position, node, hop))


def greedy_2opt(instance: Instance, *, time_limit: float | None = None, seed: int = 0, **_):
    """The paper's greedy (pseudo-code utility), then 2-opt / Or-opt and re-insertion.

    The greedy tour is shortened by 2-opt and Or-opt; the freed budget is used by inserting
    locations by score over added time; both repeat until no location fits. Deterministic;
    ``time_limit`` and ``seed`` are unused.
    """
    began = time.perf_counter()
    tour = greedy_tour(instance)
    if tour is None:
        return Result.infeasible("greedy-2opt", runtime_s=time.perf_counter() - began)
    data = TourData.of(instance.times, instance.scores, instance.budget)
    t = np.array(tour)
    t = fill_and_shorten(data, t, open_mask(data, t))
    return Result.from_indices(
        instance,
        t,
        method="greedy-2opt",
        status="feasible",
        runtime_s=time.perf_counter() - began,
        stats={"greedy_inserted": len(tour) - 2, "inserted": len(t) - 2},
    )
