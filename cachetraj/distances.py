"""Travel-time functions: how an instance turns locations into times.

Every metric answers ``pairs(i, j)`` (element-wise times for index arrays) so that large
instances can compute times on demand; ``matrix()`` builds, once, the dense matrix that the
exact models and small-instance heuristics use. The rounding policy of each metric is part of
its name and documented on the class, as in TSPLIB:

=============  ===========================================================================
``euclidean``  planar Euclidean distance divided by a speed, unrounded (minutes from km, km/h)
``geodesic``   WGS84 geodesic distance (pyproj) divided by a speed, unrounded (minutes)
``EUC_2D``     TSPLIB: Euclidean distance rounded to the nearest integer
``ATT``        TSPLIB: pseudo-Euclidean distance, rounded up
``GEO``        TSPLIB: geographical distance in km on the idealised sphere, truncated + 1
``explicit``   a given matrix, used as it is
``mission``    another metric's flight plus hover time (or their energy), see
               :class:`MissionCost`
=============  ===========================================================================
"""

from __future__ import annotations

import math
import os
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING

import numpy as np

from cachetraj.errors import InputError, TooLarge

if TYPE_CHECKING:
    from cachetraj.energy import RotaryWing

#: Environment variable capping the dense travel-time matrix, in bytes (``4G``, ``500M``).
MATRIX_LIMIT_VARIABLE = "CACHETRAJ_MATRIX_LIMIT"
#: Default cap: 2 GiB, a matrix of 16 384 locations.
DEFAULT_MATRIX_LIMIT = 2 * 2**30
#: Methods that work without the dense matrix (candidate lists on coordinates).
WITHOUT_MATRIX = ("heuristic",)


class MatrixTooLarge(TooLarge):
    """The dense travel-time matrix would exceed :func:`matrix_limit`."""


def matrix_limit() -> int:
    """The largest dense matrix built, in bytes: ``$CACHETRAJ_MATRIX_LIMIT`` or 2 GiB."""
    text = os.environ.get(MATRIX_LIMIT_VARIABLE, "").strip()
    if not text:
        return DEFAULT_MATRIX_LIMIT
    units = {"K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}
    scale = units.get(text[-1].upper(), 1)
    number = text[:-1] if text[-1].upper() in units else text
    try:
        value = float(number.removesuffix("i").removesuffix("B"))
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0):
        raise InputError(
            f"must be a size in bytes such as 4G or 500M, got {text!r}",
            field=MATRIX_LIMIT_VARIABLE,
        )
    return int(value * scale)


def matrix_bytes(n: int) -> int:
    """Bytes of a dense ``n x n`` matrix of floats."""
    return 8 * n * n


def check_matrix_size(n: int) -> None:
    """Refuse (:class:`MatrixTooLarge`) a dense matrix of ``n`` locations over the cap."""
    limit = matrix_limit()
    if matrix_bytes(n) > limit:
        raise MatrixTooLarge(
            f"{n} locations need a dense travel-time matrix of {_size(matrix_bytes(n))}, "
            f"over the limit of {_size(limit)} (set {MATRIX_LIMIT_VARIABLE} to change it); "
            f"method {' or '.join(map(repr, WITHOUT_MATRIX))} works without it"
        )


def _size(count: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if count < 1024:
            return f"{count:.3g} {unit}"
        count /= 1024
    return f"{count:.3g} TiB"


class Metric(ABC):
    """Travel times between the locations of one instance."""

    kind: str
    #: Whether no direct time is longer than a path through other locations (so the direct
    #: times are the shortest, and pruning by the budget needs no dense matrix).
    triangle: bool = False

    def __init__(self, n: int):
        self.n = n
        self._matrix: np.ndarray | None = None

    @abstractmethod
    def pairs(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        """Travel times from ``i[k]`` to ``j[k]`` for index arrays of one shape."""

    def matrix(self) -> np.ndarray:
        """The dense ``n x n`` travel-time matrix (computed once, read-only).

        Raises
        ------
        MatrixTooLarge
            If it would take more than :func:`matrix_limit` bytes (checked before any of it
            is allocated).
        """
        if self._matrix is None:
            check_matrix_size(self.n)
            matrix = np.empty((self.n, self.n))
            for rows in self.row_blocks():
                matrix[rows[0] : rows[-1] + 1] = self.block(rows)
            matrix.setflags(write=False)
            self._matrix = matrix
        return self._matrix

    def row_blocks(self) -> list[np.ndarray]:
        """The locations in consecutive blocks of rows of about a million times each."""
        step = max(1, (1 << 20) // max(1, self.n))  # ~8 MB temporaries
        return [np.arange(first, min(self.n, first + step)) for first in range(0, self.n, step)]

    def block(self, rows: np.ndarray, columns: np.ndarray | None = None) -> np.ndarray:
        """Times from each location of ``rows`` to each of ``columns`` (default every
        location; 0 from a location to itself): the dense matrix's if it is built, else
        computed from :meth:`pairs`, so that a pass over all pairs needs no matrix."""
        columns = np.arange(self.n) if columns is None else np.asarray(columns)
        if self._matrix is not None:
            return self._matrix[np.ix_(rows, columns)]
        tails, heads = np.broadcast_arrays(rows[:, None], columns[None, :])
        times = np.array(self.pairs(tails, heads), dtype=float)
        times[tails == heads] = 0.0
        return times

    def describe(self) -> str:
        """A one-line statement of the distance and rounding policy."""
        return self.kind

    @property
    def flight(self) -> Metric:
        """The metric of the flight alone (this one, except for :class:`MissionCost`)."""
        return self

    @property
    def has_matrix(self) -> bool:
        """Whether the dense matrix is built (:meth:`matrix` then costs nothing)."""
        return self._matrix is not None


class EuclideanTime(Metric):
    """Unrounded planar Euclidean distance divided by a speed.

    With coordinates in km and ``speed`` in km/h the times are minutes
    (``60 * distance / speed``); with ``speed=None`` the distance itself is the time, as in
    the KU Leuven orienteering benchmarks.
    """

    kind = "euclidean"
    triangle = True

    def __init__(self, coords: np.ndarray, speed_kmh: float | None = None):
        super().__init__(len(coords))
        self.coords = np.asarray(coords, dtype=float)
        self.speed_kmh = speed_kmh
        self._factor = 1.0 if speed_kmh is None else 60.0 / speed_kmh

    def pairs(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        delta = self.coords[i] - self.coords[j]
        return self._factor * np.sqrt((delta**2).sum(axis=-1))

    def describe(self) -> str:
        if self.speed_kmh is None:
            return "euclidean distance, unrounded"
        return f"euclidean km / {self.speed_kmh:g} km/h, minutes, unrounded"


class GeodesicTime(Metric):
    """Geodesic distance on the WGS84 ellipsoid divided by a speed, unrounded.

    ``latlon`` holds ``(lat, lon)`` in degrees; the lengths are pyproj's (``Geod.inv``, km),
    the times ``60 * km / speed_kmh`` minutes.
    """

    kind = "geodesic"
    triangle = True

    def __init__(self, latlon: np.ndarray, speed_kmh: float):
        from cachetraj.geo import check_latlon

        latlon = check_latlon(latlon)
        super().__init__(len(latlon))
        latlon.setflags(write=False)
        self.latlon = latlon
        self.speed_kmh = speed_kmh
        self._factor = 60.0 / speed_kmh

    def pairs(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        from cachetraj.geo import geodesic_km

        a, b = self.latlon[i], self.latlon[j]
        return self._factor * geodesic_km(a[..., 0], a[..., 1], b[..., 0], b[..., 1])

    def describe(self) -> str:
        return f"WGS84 geodesic km / {self.speed_kmh:g} km/h, minutes, unrounded"


class MissionCost(Metric):
    """Flight and hover folded into one arc cost, so every engine sees a plain metric.

    With flight times ``t`` (minutes, from ``flight``) and hover times ``h`` (minutes per
    location, ``h = 0`` at the start and the end: the UAV takes off and lands there)::

        c(i, j) = a t(i, j) + b (h(i) + h(j)) / 2      (i != j),      c(i, i) = 0

    where ``a = b = 1`` for a time budget (minutes) and, with an ``energy`` model flying at
    ``V = flight.speed_kmh / 3.6`` m/s, ``a = P(V) / 60`` and ``b = P(0) / 60`` (Wh).

    **Every tour keeps its cost.** A tour ``v_0 = s, v_1, ..., v_k = e`` (``e = s`` for a
    closed tour; the inner ``v_1 .. v_{k-1}`` distinct and neither ``s`` nor ``e``) costs
    ``sum_m c(v_{m-1}, v_m) = a sum_m t(v_{m-1}, v_m)
    + b/2 (h(v_0) + h(v_k) + 2 sum_{m=1}^{k-1} h(v_m))``: each inner location is entered once
    and left once and so collects its hover twice by halves, the ends once by half each, and
    ``h(s) = h(e) = 0``. That is ``a * flight + b * hover of the visited locations``, for a
    path as for a closed tour; the empty tour ``(s, s)`` costs ``c(s, s) = 0``. The split in
    halves keeps a symmetric ``t`` symmetric, and the triangle inequality survives:
    ``c(i, k) <= c(i, j) + c(j, k)`` whenever it holds for ``t``, since the right side gains
    ``b h(j) >= 0``. The checker does not rely on any of this: it sums flight and hover from
    ``flight`` and ``hover`` separately (:func:`cachetraj.check.check`).
    """

    kind = "mission"

    def __init__(
        self,
        flight: Metric,
        hover: np.ndarray | None = None,
        *,
        energy: RotaryWing | None = None,
    ):
        super().__init__(flight.n)
        hover = np.zeros(flight.n) if hover is None else np.array(hover, dtype=float)
        if hover.shape != (flight.n,):
            raise InputError(
                f"needs one value per location, got shape {hover.shape}", field="hover"
            )
        bad = ~np.isfinite(hover) | (hover < 0)
        if bad.any():
            k = int(np.argmax(bad))
            raise InputError(
                f"location {k + 1}: must be a non-negative number of minutes, got {hover[k]:g}",
                field="hover_min",
            )
        hover.setflags(write=False)
        self.triangle = flight.triangle  # the halves of the hovers keep it (docstring)
        self._flight = flight
        self.hover = hover
        self.energy = energy
        if energy is None:
            self.flight_rate = self.hover_rate = 1.0
            self.unit = "min"
        else:
            speed_kmh = getattr(flight, "speed_kmh", None)
            if speed_kmh is None:
                raise InputError("an energy budget needs a flight at a known speed", field="energy")
            self.speed_ms = speed_kmh / 3.6
            self.flight_rate = energy.power(self.speed_ms) / 60.0
            self.hover_rate = energy.hover_power / 60.0
            self.unit = "Wh"
        self._half = 0.5 * self.hover_rate * hover

    @property
    def flight(self) -> Metric:
        return self._flight

    def pairs(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        i, j = np.asarray(i), np.asarray(j)
        cost = self.flight_rate * self._flight.pairs(i, j) + (self._half[i] + self._half[j])
        return np.where(i == j, 0.0, cost)

    def describe(self) -> str:
        text = self._flight.describe()
        held = self.hover[self.hover > 0]
        if held.size:
            low, high = held.min(), held.max()
            span = f"{low:.3g}" if low == high else f"{low:.3g}-{high:.3g}"
            text += f", hover {span} min at {held.size} locations"
        if self.energy is not None:
            text += (
                f"; energy in Wh: P(V) = {self.energy.power(self.speed_ms):.4g} W at "
                f"{self.speed_ms:.4g} m/s, hover P(0) = {self.energy.hover_power:.4g} W"
            )
        return text


class TsplibDistance(Metric):
    """The TSPLIB95 integer distance functions ``EUC_2D``, ``CEIL_2D``, ``ATT`` and ``GEO``."""

    KINDS = ("EUC_2D", "CEIL_2D", "ATT", "GEO")

    def __init__(self, kind: str, coords: np.ndarray):
        if kind not in self.KINDS:
            raise ValueError(f"unknown TSPLIB edge weight type {kind!r}")
        super().__init__(len(coords))
        self.kind = kind
        self.coords = np.asarray(coords, dtype=float)
        if kind == "GEO":
            self._latlon = _geo_radians(self.coords)

    def pairs(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        if self.kind == "GEO":
            lat_i, lon_i = self._latlon[i, 0], self._latlon[i, 1]
            lat_j, lon_j = self._latlon[j, 0], self._latlon[j, 1]
            q1 = np.cos(lon_i - lon_j)
            q2 = np.cos(lat_i - lat_j)
            q3 = np.cos(lat_i + lat_j)
            arg = np.clip(0.5 * ((1.0 + q1) * q2 - (1.0 - q1) * q3), -1.0, 1.0)
            dist = np.floor(6378.388 * np.arccos(arg) + 1.0)
            return np.where(np.asarray(i) == np.asarray(j), 0.0, dist)
        delta = self.coords[i] - self.coords[j]
        squared = (delta**2).sum(axis=-1)
        if self.kind == "EUC_2D":
            return np.floor(np.sqrt(squared) + 0.5)
        if self.kind == "CEIL_2D":
            return np.ceil(np.sqrt(squared))
        r = np.sqrt(squared / 10.0)
        t = np.floor(r)
        return np.where(t < r, t + 1.0, t)

    def describe(self) -> str:
        return f"TSPLIB {self.kind} integer distances"


def _geo_radians(coords: np.ndarray) -> np.ndarray:
    # TSPLIB's DDD.MM convention with its own truncated value of pi.
    pi = 3.141592
    degrees = np.trunc(coords)
    minutes = coords - degrees
    return pi * (degrees + 5.0 * minutes / 3.0) / 180.0


class MatrixTime(Metric):
    """An explicit travel-time matrix, used as given (it must be square and non-negative)."""

    kind = "explicit"

    def __init__(self, matrix: np.ndarray):
        matrix = np.array(matrix, dtype=float)
        super().__init__(len(matrix))
        np.fill_diagonal(matrix, 0.0)
        matrix.setflags(write=False)
        self._matrix = matrix

    def pairs(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        return self._matrix[i, j]

    def describe(self) -> str:
        return "explicit matrix"
