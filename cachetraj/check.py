"""The one independent tour checker: recomputes everything from the instance alone."""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass

import numpy as np

from cachetraj.errors import TourError
from cachetraj.instance import BUDGET_TOL, Instance
from cachetraj.result import Result


@dataclass(frozen=True)
class Checked:
    """Length and score of a tour, recomputed by :func:`check`.

    ``length`` is what the tour takes of the budget (the instance's unit: minutes, or Wh
    for an energy budget); ``flight`` and ``hover`` are its flight and hover time (the
    metric's time unit), ``energy`` its energy in Wh (``None`` without an energy model).
    """

    length: float
    score: float
    flight: float = 0.0
    hover: float = 0.0
    energy: float | None = None


def check(instance: Instance, tour: Sequence[Hashable]) -> Checked:
    """Verify a tour (location ids, start to end) and recompute its length and score.

    Raises
    ------
    TourError
        On an unknown id, a wrong start or end, a repeated location or a budget overrun.
    """
    positions = {location: k for k, location in enumerate(instance.ids)}
    if len(tour) < 2:
        raise TourError(f"a tour runs from start to end, got {list(tour)!r}")
    unknown = [location for location in tour if location not in positions]
    if unknown:
        raise TourError(f"unknown location id {unknown[0]!r}")
    steps = [positions[location] for location in tour]
    if steps[0] != instance.start:
        raise TourError(f"tour starts at {tour[0]!r}, not at {instance.ids[instance.start]!r}")
    if steps[-1] != instance.end:
        raise TourError(f"tour ends at {tour[-1]!r}, not at {instance.ids[instance.end]!r}")
    inner = steps[1:-1] if instance.closed else steps
    seen: set[int] = set()
    for k in inner:
        if k in seen:
            raise TourError(f"location {instance.ids[k]!r} is visited twice")
        seen.add(k)
    if instance.closed and instance.start in seen:
        raise TourError(f"start {instance.ids[instance.start]!r} is visited in the middle")
    # Flight and hover from the raw data, never from the folded arc costs the engines see.
    metric = instance.metric
    flight = 0.0
    for a, b in zip(steps, steps[1:], strict=False):
        flight += float(metric.flight.pairs(np.array([a]), np.array([b]))[0])
    hover_times = getattr(metric, "hover", None)
    hover = 0.0
    if hover_times is not None:
        for k in seen - {instance.start, instance.end}:
            hover += float(hover_times[k])
    energy = None
    model = getattr(metric, "energy", None)
    if model is not None:
        speed_ms = metric.flight.speed_kmh / 3.6
        energy = (model.power(speed_ms) * flight + (model.P0 + model.Pi) * hover) / 60.0
        length = energy
    else:
        length = flight + hover
    if length > instance.budget + BUDGET_TOL:
        raise TourError(f"tour takes {length:.6f}, over the budget {instance.budget:.6f}")
    score = 0.0
    for k in set(steps):
        score += float(instance.scores[k])
    return Checked(length=length, score=score, flight=flight, hover=hover, energy=energy)


def check_result(instance: Instance, result: Result, *, rel_tol: float = 1e-6) -> Checked:
    """Check a result's tour and that its reported length, score and bound agree with it.

    For results with a ``cache`` (caching solves) the score is a reward and is checked by
    the caching checker instead; here only the tour is.
    """
    if result.status == "infeasible":
        if result.tour:
            raise TourError("an infeasible result carries a tour")
        return Checked(length=0.0, score=0.0)
    checked = check(instance, result.tour)
    scale = max(1.0, abs(checked.length))
    if abs(checked.length - result.length) > rel_tol * scale:
        raise TourError(f"reported length {result.length} but the tour takes {checked.length}")
    if result.cache is None:
        scale = max(1.0, abs(checked.score))
        if abs(checked.score - result.score) > rel_tol * scale:
            raise TourError(f"reported score {result.score} but the tour scores {checked.score}")
    if result.bound is not None and result.score > result.bound + rel_tol * max(1.0, result.bound):
        raise TourError(f"score {result.score} above the reported bound {result.bound}")
    return checked
