"""The independent fleet checker: every tour by :func:`cachetraj.check.check` on its UAV's
instance, the tours disjoint in the optional locations, the score recomputed."""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass

from cachetraj.check import check
from cachetraj.errors import TourError
from cachetraj.fleet.fleet import Fleet
from cachetraj.fleet.result import FleetResult
from cachetraj.instance import Instance


@dataclass(frozen=True)
class FleetChecked:
    """Flight time of each tour (in its UAV's own time) and the fleet's score, recomputed."""

    lengths: tuple[float, ...]
    score: float


def check_fleet(
    instance: Instance, fleet: Fleet, tours: Sequence[Sequence[Hashable]]
) -> FleetChecked:
    """Verify one tour per UAV (location ids, start to end) and recompute lengths and score.

    Each tour must be a feasible tour of its UAV (its start, end and budget at its speed:
    :func:`cachetraj.check.check` on :meth:`Fleet.instance_of`); a location that is no UAV's
    start or end may be on one tour only. The score is that of the union of the tours'
    locations, each counted once.

    Raises
    ------
    TourError
        Naming the UAV: a wrong number of tours, an infeasible tour, a location on two tours.
    """
    if len(tours) != fleet.size:
        raise TourError(f"{len(tours)} tours for {fleet.size} UAVs")
    ends = {instance.ids[i] for i in fleet.ends()}
    owner: dict[Hashable, int] = {}
    lengths = []
    for k, tour in enumerate(tours):
        try:
            checked = check(fleet.instance_of(instance, k), list(tour))
        except TourError as error:
            raise TourError(f"UAV {k + 1}: {error}") from None
        lengths.append(checked.length / fleet.uavs[k].speed)
        for location in set(tour):
            if location in ends:
                continue
            if location in owner:
                first = owner[location] + 1
                raise TourError(f"location {location!r} is on the tours of UAV {first} and {k + 1}")
            owner[location] = k
    visited = {location for tour in tours for location in tour}
    score = 0.0
    for location in visited:
        score += float(instance.scores[instance.index(location)])
    return FleetChecked(lengths=tuple(lengths), score=score)


def check_fleet_result(
    instance: Instance, fleet: Fleet, result: FleetResult, *, rel_tol: float = 1e-6
) -> FleetChecked:
    """Check a fleet result's tours and that its lengths, score and bound agree with them.

    With ``caches`` (co-design) the score is a reward: only the tours are checked here.
    """
    if result.status == "infeasible":
        if result.tours:
            raise TourError("an infeasible result carries tours")
        return FleetChecked(lengths=(), score=0.0)
    checked = check_fleet(instance, fleet, result.tours)
    for k, (mine, theirs) in enumerate(zip(checked.lengths, result.lengths, strict=True)):
        if abs(mine - theirs) > rel_tol * max(1.0, abs(mine)):
            raise TourError(f"UAV {k + 1}: reported length {theirs} but the tour takes {mine}")
    if result.caches is None:
        scale = max(1.0, abs(checked.score))
        if abs(checked.score - result.score) > rel_tol * scale:
            raise TourError(f"reported score {result.score} but the tours score {checked.score}")
    if result.bound is not None and result.score > result.bound + rel_tol * max(1.0, result.bound):
        raise TourError(f"score {result.score} above the reported bound {result.bound}")
    return checked
