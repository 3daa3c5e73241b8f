"""Geographic coordinates: WGS84 validation, geodesic lengths and the local km grid.

Every computation on the ellipsoid goes through `pyproj <https://pyproj4.github.io>`_ (a core
dependency, imported on first use so that ``import cachetraj`` stays fast): geodesic lengths
with :class:`pyproj.Geod` (Karney's algorithm on the WGS84 ellipsoid), and the planar km grid
of a scenario with the azimuthal equidistant projection centred on an origin (distances and
bearings from the origin are exact, others close to it).

Arrays of points are ``(n, 2)`` in the order ``(lat, lon)``, degrees.
"""

from __future__ import annotations

from functools import cache
from typing import Any

import numpy as np

from cachetraj.errors import InputError

#: the coordinate columns and the largest absolute value of each, degrees
LATLON_LIMITS = (("lat", 90.0), ("lon", 180.0))


@cache
def _geod() -> Any:
    from pyproj import Geod

    return Geod(ellps="WGS84")


def check_latlon(latlon: Any, *, source: str | None = None, what: str = "location") -> np.ndarray:
    """``latlon`` as a float ``(n, 2)`` array; :class:`InputError` on a value off the globe."""
    latlon = np.array(latlon, dtype=float)
    if latlon.ndim != 2 or latlon.shape[1] != 2 or not np.isfinite(latlon).all():
        raise InputError("must be finite (lat, lon) pairs", source=source, field="lat, lon")
    for column, (name, limit) in enumerate(LATLON_LIMITS):
        bad = np.abs(latlon[:, column]) > limit
        if bad.any():
            k = int(np.argmax(bad))
            raise InputError(
                f"{what} {k + 1}: {latlon[k, column]:g} is outside -{limit:g}..{limit:g} degrees",
                source=source,
                field=name,
            )
    return latlon


def geodesic_km(
    lat1: np.ndarray, lon1: np.ndarray, lat2: np.ndarray, lon2: np.ndarray
) -> np.ndarray:
    """Geodesic lengths on the WGS84 ellipsoid, km (element-wise, any common shape)."""
    arrays = np.broadcast_arrays(
        *(np.asarray(value, dtype=float) for value in (lat1, lon1, lat2, lon2))
    )
    shape = arrays[0].shape
    flat = [np.ascontiguousarray(value).ravel() for value in arrays]
    if not flat[0].size:
        return np.zeros(shape)
    _, _, metres = _geod().inv(flat[1], flat[0], flat[3], flat[2])
    return np.asarray(metres, dtype=float).reshape(shape) / 1000.0


@cache
def _grid(lat: float, lon: float) -> Any:
    from pyproj import CRS, Transformer

    grid = CRS.from_proj4(f"+proj=aeqd +lat_0={lat!r} +lon_0={lon!r} +datum=WGS84 +units=km")
    return Transformer.from_crs(CRS.from_epsg(4326), grid, always_xy=True)


def to_grid(latlon: np.ndarray, origin: tuple[float, float]) -> np.ndarray:
    """Planar km ``(x east, y north)`` of WGS84 points on the grid centred at ``origin``."""
    latlon = np.asarray(latlon, dtype=float)
    x, y = _grid(float(origin[0]), float(origin[1])).transform(latlon[:, 1], latlon[:, 0])
    return np.column_stack([x, y])


def from_grid(xy_km: np.ndarray, origin: tuple[float, float]) -> np.ndarray:
    """WGS84 ``(lat, lon)`` of planar km points on the grid centred at ``origin``."""
    xy_km = np.asarray(xy_km, dtype=float)
    lon, lat = _grid(float(origin[0]), float(origin[1])).transform(
        xy_km[:, 0], xy_km[:, 1], direction="INVERSE"
    )
    return np.column_stack([lat, lon])
