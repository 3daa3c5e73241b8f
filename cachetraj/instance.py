"""The instance: locations with scores, a start and an end, travel times and a budget."""

from __future__ import annotations

import dataclasses
import numbers
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from cachetraj.distances import EuclideanTime, GeodesicTime, MatrixTime, Metric, MissionCost
from cachetraj.errors import InputError

if TYPE_CHECKING:
    from cachetraj.energy import RotaryWing

#: Absolute slack on the budget when a tour's length is compared with it. The benchmark
#: optima do not move for budget changes of 1e-3, so this only absorbs float round-off.
BUDGET_TOL = 1e-6
#: The largest coordinate magnitude: the sum of two squared differences stays finite.
COORDINATE_LIMIT = 1e150


@dataclass(frozen=True, eq=False)
class Instance:
    """An orienteering (UTD) instance; immutable.

    Parameters
    ----------
    ids
        Location ids as the input names them (scenario ids, OPLib node numbers, ...).
    scores
        Score ``lambda_i`` of each location; the scores of start and end count once each.
    metric
        Travel times between locations (see :mod:`cachetraj.distances`).
    budget
        Flight-time budget ``D_max``, in the metric's unit (minutes, or Wh for an energy
        budget: see :class:`~cachetraj.distances.MissionCost`).
    start, end
        Indices (not ids) of the start and end location. ``end == start`` is a closed tour,
        the paper's case; otherwise the UAV flies a path from start to end.
    coords
        Planar coordinates for plots and spatial heuristics, if known (km; for locations
        given in degrees, their azimuthal equidistant grid centred on the start).
    name
        A label used in reports.
    latlon
        WGS84 ``(lat, lon)`` of the locations in degrees, if known: given, or placed from a
        km grid with a declared origin. Mission exports need it.
    """

    ids: tuple[Hashable, ...]
    scores: np.ndarray
    metric: Metric
    budget: float
    start: int = 0
    end: int = 0
    coords: np.ndarray | None = None
    name: str = ""
    latlon: np.ndarray | None = None
    _index: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        scores = np.array(self.scores, dtype=float)
        n = len(scores)
        if len(self.ids) != n:
            raise InputError(f"{len(self.ids)} ids for {n} scores", field="ids")
        if n == 0:
            raise InputError("an instance needs at least one location", field="ids")
        index = {}
        for position, location in enumerate(self.ids):
            if location in index:
                raise InputError(f"duplicate location id {location!r}", field="ids")
            index[location] = position
        bad = ~np.isfinite(scores)
        if bad.any():
            raise InputError(
                f"location {self.ids[int(np.argmax(bad))]!r} has a score that is not a number",
                field="score",
            )
        if (scores < 0).any():
            first = int(np.argmax(scores < 0))
            raise InputError(
                f"location {self.ids[first]!r} has a negative score {scores[first]:g}",
                field="score",
            )
        if self.metric.n != n:
            raise InputError(f"travel times for {self.metric.n} locations, not {n}", field="times")
        if not np.isfinite(self.budget) or self.budget < 0:
            raise InputError(f"must be a non-negative number, got {self.budget!r}", field="budget")
        for name in ("start", "end"):
            value = getattr(self, name)
            if not 0 <= value < n:
                raise InputError(f"index {value} is not a location", field=name)
        hover = getattr(self.metric, "hover", None)
        if hover is not None:
            for name in ("start", "end"):
                k = getattr(self, name)
                if hover[k] != 0:
                    raise InputError(
                        f"the UAV takes off and lands at the {name} {self.ids[k]!r}: its hover "
                        f"time must be 0, got {hover[k]:g}",
                        field="hover_min",
                    )
        scores.setflags(write=False)
        object.__setattr__(self, "scores", scores)
        object.__setattr__(self, "budget", float(self.budget))
        object.__setattr__(self, "_index", index)
        if self.coords is not None:
            coords = np.array(self.coords, dtype=float)
            large = np.abs(coords) > COORDINATE_LIMIT  # NaN is the metrics' to refuse
            if large.any():
                raise InputError(
                    f"{coords[large][0]:g} is beyond +-{COORDINATE_LIMIT:g}: the squares "
                    "of the distances would overflow",
                    field="coordinates",
                )
            coords.setflags(write=False)
            object.__setattr__(self, "coords", coords)
        if self.latlon is not None:
            from cachetraj.geo import check_latlon

            latlon = check_latlon(self.latlon)
            if len(latlon) != n:
                raise InputError(f"{len(latlon)} positions for {n} locations", field="latlon")
            latlon.setflags(write=False)
            object.__setattr__(self, "latlon", latlon)

    # -- constructors -------------------------------------------------------------------
    @classmethod
    def from_coordinates(
        cls,
        coords: np.ndarray | Sequence[Sequence[float]],
        scores: Sequence[float],
        *,
        budget: float,
        speed_kmh: float | None = None,
        start: int = 0,
        end: int | None = None,
        ids: Sequence[Hashable] | None = None,
        name: str = "",
        hover: Sequence[float] | None = None,
        energy: RotaryWing | None = None,
        latlon: np.ndarray | None = None,
    ) -> Instance:
        """Instance with unrounded Euclidean travel times (km and km/h give minutes).

        With ``speed_kmh=None`` the distance itself is the travel time. ``hover`` (minutes
        per location, 0 at start and end) adds service time; with ``energy`` (a
        :class:`~cachetraj.energy.RotaryWing`) the budget is in Wh; either makes the metric
        a :class:`~cachetraj.distances.MissionCost`. ``latlon`` places the km grid on the
        map (see :func:`cachetraj.geo.from_grid`).
        """
        coords = np.asarray(coords, dtype=float)
        if coords.ndim != 2 or coords.shape[1] != 2 or not np.isfinite(coords).all():
            raise InputError("coordinates must be finite (x, y) pairs", field="coords")
        if speed_kmh is not None:
            _check_speed(speed_kmh)
        return cls(
            ids=tuple(range(len(coords))) if ids is None else tuple(ids),
            scores=np.asarray(scores, dtype=float),
            metric=_mission(EuclideanTime(coords, speed_kmh), hover, energy),
            budget=budget,
            start=start,
            end=start if end is None else end,
            coords=coords,
            name=name,
            latlon=latlon,
        )

    @classmethod
    def from_latlon(
        cls,
        latlon: np.ndarray | Sequence[Sequence[float]],
        scores: Sequence[float],
        *,
        budget: float,
        speed_kmh: float,
        start: int = 0,
        end: int | None = None,
        ids: Sequence[Hashable] | None = None,
        name: str = "",
        hover: Sequence[float] | None = None,
        energy: RotaryWing | None = None,
    ) -> Instance:
        """Instance on the globe: WGS84 ``(lat, lon)`` degrees, geodesic travel times.

        Times are minutes (:class:`~cachetraj.distances.GeodesicTime`); ``hover`` and
        ``energy`` as in :meth:`from_coordinates`. ``coords`` become the km grid centred on
        the start (for plots in km and the spatial heuristics).
        """
        from cachetraj.geo import check_latlon, to_grid

        latlon = check_latlon(latlon)
        _check_speed(speed_kmh)
        if not 0 <= start < len(latlon):
            raise InputError(f"index {start} is not a location", field="start")
        return cls(
            ids=tuple(range(len(latlon))) if ids is None else tuple(ids),
            scores=np.asarray(scores, dtype=float),
            metric=_mission(GeodesicTime(latlon, speed_kmh), hover, energy),
            budget=budget,
            start=start,
            end=start if end is None else end,
            coords=to_grid(latlon, tuple(latlon[start])),
            name=name,
            latlon=latlon,
        )

    @classmethod
    def from_matrix(
        cls,
        times: np.ndarray | Sequence[Sequence[float]],
        scores: Sequence[float],
        *,
        budget: float,
        start: int = 0,
        end: int | None = None,
        ids: Sequence[Hashable] | None = None,
        coords: np.ndarray | None = None,
        name: str = "",
    ) -> Instance:
        """Instance with an explicit (square, finite, non-negative) travel-time matrix."""
        times = np.asarray(times, dtype=float)
        if times.ndim != 2 or times.shape[0] != times.shape[1]:
            raise InputError(f"must be a square matrix, got shape {times.shape}", field="times")
        if not np.isfinite(times).all() or (times < 0).any():
            raise InputError("must hold finite non-negative numbers", field="times")
        return cls(
            ids=tuple(range(len(times))) if ids is None else tuple(ids),
            scores=np.asarray(scores, dtype=float),
            metric=MatrixTime(times),
            budget=budget,
            start=start,
            end=start if end is None else end,
            coords=coords,
            name=name,
        )

    # -- derived ------------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of locations, start and end included."""
        return len(self.ids)

    @property
    def closed(self) -> bool:
        """Whether the tour returns to its start (``start == end``)."""
        return self.start == self.end

    @property
    def times(self) -> np.ndarray:
        """Dense travel-time matrix (built on first use; avoid for very large instances)."""
        return self.metric.matrix()

    @property
    def fixed_score(self) -> float:
        """Score every tour collects: that of the start and (if different) the end."""
        if self.closed:
            return float(self.scores[self.start])
        return float(self.scores[self.start] + self.scores[self.end])

    @property
    def integer_scores(self) -> bool:
        """Whether every score is an integer (then so is every tour's score, and a bound
        may be rounded down)."""
        return bool(np.all(self.scores == np.round(self.scores)))

    @property
    def customers(self) -> np.ndarray:
        """Indices of the optional locations (all but start and end)."""
        mask = np.ones(self.n, dtype=bool)
        mask[[self.start, self.end]] = False
        return np.flatnonzero(mask)

    def index(self, location: Hashable) -> int:
        """Index of a location id; raises :class:`InputError` for an unknown id."""
        try:
            return self._index[location]
        except KeyError:
            raise InputError(f"{location!r} is not a location id", field="location") from None

    def ids_of(self, indices: Sequence[int]) -> tuple[Hashable, ...]:
        """Location ids of a sequence of indices."""
        return tuple(self.ids[int(k)] for k in indices)

    # -- tours (instance indices); the checker (cachetraj.check) recomputes on its own ---
    def tour_length(self, tour: Sequence[int]) -> float:
        """Total travel time along ``tour`` (no dense matrix needed)."""
        if len(tour) < 2:
            return 0.0
        stops = np.asarray(tour, dtype=int)
        return float(np.sum(self.metric.pairs(stops[:-1], stops[1:])))

    def fits(self, tour: Sequence[int]) -> bool:
        """Whether ``tour`` is within the budget (up to :data:`BUDGET_TOL`)."""
        return self.tour_length(tour) <= self.budget + BUDGET_TOL

    def tour_score(self, tour: Sequence[int]) -> float:
        """Summed score of the distinct locations of ``tour`` (each counted once)."""
        return float(self.scores[sorted(set(tour))].sum()) if len(tour) else 0.0

    def with_budget(self, budget: float) -> Instance:
        """The same instance with another budget (the travel-time matrix is shared)."""
        return dataclasses.replace(self, budget=budget)

    def with_hover(self, hover: float | Sequence[float]) -> Instance:
        """The same instance with other hover times (minutes; the flight times are shared).

        A number applies to every location but the start and the end; a sequence gives one
        value per location (0 at the start and the end). An energy model is kept.
        """
        if np.ndim(hover) == 0:
            hover = np.full(self.n, float(hover))
            hover[[self.start, self.end]] = 0.0
        energy = getattr(self.metric, "energy", None)
        return dataclasses.replace(self, metric=_mission(self.metric.flight, hover, energy))

    def with_scores(self, scores: Sequence[float]) -> Instance:
        """The same instance with other scores (the travel-time matrix is shared)."""
        return dataclasses.replace(self, scores=np.asarray(scores, dtype=float))


def _check_speed(speed_kmh: float) -> None:
    if (
        isinstance(speed_kmh, bool)
        or not isinstance(speed_kmh, numbers.Real)
        or not np.isfinite(speed_kmh)
        or speed_kmh <= 0
    ):
        raise InputError(f"must be a positive number, got {speed_kmh!r}", field="speed_kmh")


def _mission(flight: Metric, hover: Sequence[float] | None, energy: RotaryWing | None) -> Metric:
    """``flight`` itself without hover and energy (results stay bit for bit), else folded."""
    if energy is None and (hover is None or not np.any(np.asarray(hover, dtype=float))):
        return flight
    return MissionCost(flight, hover, energy=energy)
