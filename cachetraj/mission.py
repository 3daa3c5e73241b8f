"""Flyable missions and maps of a solved tour, or of a fleet's tours: QGroundControl,
MAVLink, GeoJSON and KML.

:func:`export_mission` (one UAV) and :func:`export_fleet_mission` (a fleet) pick the format
by the file's extension:

==============  ==========================================================================
``.plan``       QGroundControl plan (JSON, ``fileType: "Plan"``): take-off at the start,
                the cruise speed, one waypoint per visited location (hold time: its hover
                and delivery, seconds), then return to launch (closed tour) or land
``.waypoints``  the same items as a MAVLink waypoint list (``QGC WPL 110``, tab-separated,
                item 0 the home position), as Mission Planner and MAVProxy read it
``.geojson``    RFC 7946 ``FeatureCollection``: every location as a ``Point`` (score or
                demand, visited, order, hover, stop), the tour as a ``LineString`` (score,
                length, budget, cache)
``.kml``        KML 2.2: the locations as placemarks, the tour as a line at the altitude
==============  ==========================================================================

A fleet: a ``.plan`` or ``.waypoints`` file holds one vehicle's mission, so ``NAME.plan``
becomes one file per UAV, ``NAME.uav1.plan``, ``NAME.uav2.plan``, ... (:func:`fleet_paths`;
``k`` is the UAV's place in the fleet, the order of ``tours`` in ``--json``), each the
complete mission of that UAV: its start and end, its speed, its hold times (hover and the
delivery of its own cache). A UAV whose closed tour visits nothing stays on the ground: its
mission has the home position and no items. A ``.geojson`` or ``.kml`` file holds the whole
fleet: one line per UAV (``uav``: 1-based, with its own score, length, budget and cache; an
idle UAV's line is its start and end) and every location with the ``uav`` that visits it
and its ``order`` on that tour (``null`` / empty if unvisited; a start or end shared by
several UAVs names the first of them, the one credited with its score).

Every format needs WGS84 positions (:attr:`Instance.latlon`): locations given as ``lat, lon``,
or a planar scenario with ``[locations] origin = { lat = ..., lon = ... }``. Coordinates are
written at full double precision. Altitudes are metres above the take-off point.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any
from xml.etree import ElementTree

import numpy as np

from cachetraj.errors import InputError
from cachetraj.instance import Instance
from cachetraj.outputs import json_safe, open_output
from cachetraj.result import Result

DEFAULT_ALTITUDE_M = 50.0

# MAVLink ids (common.xml)
MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_LAND = 21
MAV_CMD_NAV_TAKEOFF = 22
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_FRAME_GLOBAL = 0
MAV_FRAME_MISSION = 2
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3
MAV_TYPE_QUADROTOR = 2
MAV_AUTOPILOT_GENERIC = 0


@dataclass(frozen=True)
class MissionItem:
    """One MAVLink mission item: command, frame and its seven parameters."""

    command: int
    frame: int
    params: tuple[float | None, ...]  # None: "unset" (NaN in MAVLink, null in a QGC plan)


@dataclass(frozen=True)
class Flight:
    """One UAV's tour as the writers need it (built by :func:`flight_of` or
    :func:`fleet_flights`)."""

    stops: tuple[int, ...]  # instance indices, start to end
    hold_min: np.ndarray  # minutes it stays at each location it visits
    speed_kmh: float | None  # its cruise speed (None: the instance has none)
    closed: bool  # returns to its start
    home: int  # index of its take-off location
    line: dict[str, Any]  # properties of its tour line on a map
    grounded: bool = False  # a fleet's UAV with nothing to visit: no mission items


@dataclass(frozen=True)
class MapData:
    """What a GeoJSON or KML map shows: the flights and who visits each location."""

    title: str
    description: str
    value: str  # "score" or "demand": what a location's score is
    flights: tuple[Flight, ...]
    visits: dict[int, tuple[int, int]]  # location index -> (flight, position on its tour)
    idle_hold_min: np.ndarray  # stop minutes shown at a location no flight visits
    starts: frozenset[int]
    ends: frozenset[int]
    numbered: bool = False  # a fleet's map: the 1-based ``uav`` on points and lines


def stop_minutes(instance: Instance, result: Result, catalogue: Any = None) -> np.ndarray:
    """Minutes the UAV stays at each location when it visits: its hover time, plus the
    delivery of the cached files it requests when the catalogue has a link rate."""
    return hold_minutes(instance, result.cache, catalogue)


def hold_minutes(instance: Instance, cache: Any, catalogue: Any = None) -> np.ndarray:
    """Minutes a UAV carrying ``cache`` (file ids, or ``None``) stays at each location it
    visits: the hover time, plus the delivery of the cached files the location requests
    when the catalogue has a link rate."""
    hover = getattr(instance.metric, "hover", None)
    minutes = np.zeros(instance.n) if hover is None else np.asarray(hover, dtype=float).copy()
    if catalogue is not None and catalogue.has_delivery and cache:
        on_board = np.zeros(catalogue.n_files)
        on_board[[catalogue.file_index(file) for file in cache]] = 1.0
        minutes += np.asarray(catalogue.delivery_minutes @ on_board, dtype=float).ravel()
    return minutes


def flight_of(instance: Instance, result: Result, catalogue: Any = None, **line: Any) -> Flight:
    """The flight of a single-UAV result; ``line`` adds to its map line's properties."""
    head = {
        "name": instance.name,
        "method": result.method,
        "status": result.status,
        "score": result.score,
        "length": result.length,
        "budget": instance.budget,
    }
    properties = _line_properties(head, result.tour, result.cache, line)
    return Flight(
        stops=tuple(instance.index(location) for location in result.tour),
        hold_min=stop_minutes(instance, result, catalogue),
        speed_kmh=_speed_kmh(instance),
        closed=instance.closed,
        home=instance.start,
        line=properties,
    )


def fleet_flights(
    instance: Instance, fleet: Any, result: Any, catalogue: Any = None, **line: Any
) -> tuple[Flight, ...]:
    """One flight per UAV of a fleet result (:class:`cachetraj.fleet.FleetResult`; ``fleet``
    a :class:`cachetraj.fleet.Fleet`): the UAV's own start, end, speed and hold times (its
    own cache); ``line`` adds to every map line's properties."""
    visits = fleet_visits(instance, result.tours)
    flights = []
    for k, (uav, tour) in enumerate(zip(fleet.uavs, result.tours, strict=False)):
        cache = None if result.caches is None else result.caches[k]
        head = {
            "uav": k + 1,
            "name": uav.name or f"uav{k + 1}",
            "instance": instance.name,
            "method": result.method,
            "status": result.status,
            "score": _credited_score(instance, visits, k, cache, catalogue),
            "length": result.lengths[k],
            "budget": uav.budget,
        }
        properties = _line_properties(head, tour, cache, line)
        speed = _speed_kmh(instance)
        stops = tuple(instance.index(location) for location in tour)
        flights.append(
            Flight(
                stops=stops,
                hold_min=hold_minutes(instance, cache, catalogue),
                speed_kmh=None if speed is None else speed * uav.speed,
                closed=uav.closed,
                home=uav.start,
                line=properties,
                # nothing to visit and back where it started: it need not take off
                grounded=uav.closed and len(stops) <= 2,
            )
        )
    return tuple(flights)


def fleet_visits(instance: Instance, tours: Sequence[Sequence[Any]]) -> dict[int, tuple[int, int]]:
    """Location index -> (UAV, position on its tour) of the first UAV (fleet order) whose
    tour passes there: the one visiting it, or, for a shared start or end, the one credited
    with its score."""
    visits: dict[int, tuple[int, int]] = {}
    for k, tour in enumerate(tours):
        for position, location in enumerate(tour):
            visits.setdefault(instance.index(location), (k, position))
    return visits


def mission_items(
    instance: Instance, result: Result, altitude_m: float, catalogue: Any = None
) -> list[MissionItem]:
    """The mission of a tour: take-off, cruise speed, the visited locations (each held for
    its :func:`stop_minutes`), return or land."""
    return flight_items(_latlon(instance), flight_of(instance, result, catalogue), altitude_m)


def flight_items(latlon: np.ndarray, flight: Flight, altitude_m: float) -> list[MissionItem]:
    """The mission of one flight (none for a grounded one)."""
    stops = flight.stops
    if len(stops) < 2:
        raise _no_tour()
    if flight.grounded:
        return []
    start, end = latlon[stops[0]], latlon[stops[-1]]
    items = [
        MissionItem(
            MAV_CMD_NAV_TAKEOFF,
            MAV_FRAME_GLOBAL_RELATIVE_ALT,
            (0.0, 0.0, 0.0, None, start[0], start[1], altitude_m),
        )
    ]
    if flight.speed_kmh is not None:
        # param1 1: ground speed; param3 -1: throttle unchanged
        speed = (1.0, flight.speed_kmh / 3.6, -1.0, 0.0, 0.0, 0.0, 0.0)
        items.append(MissionItem(MAV_CMD_DO_CHANGE_SPEED, MAV_FRAME_MISSION, speed))
    for k in stops[1:-1]:
        hold_s = 60.0 * float(flight.hold_min[k])
        items.append(
            MissionItem(
                MAV_CMD_NAV_WAYPOINT,
                MAV_FRAME_GLOBAL_RELATIVE_ALT,
                (hold_s, 0.0, 0.0, None, latlon[k][0], latlon[k][1], altitude_m),
            )
        )
    if flight.closed:
        items.append(MissionItem(MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV_FRAME_MISSION, (0.0,) * 7))
    else:
        items.append(
            MissionItem(
                MAV_CMD_NAV_LAND,
                MAV_FRAME_GLOBAL_RELATIVE_ALT,
                (0.0, 0.0, 0.0, None, end[0], end[1], 0.0),
            )
        )
    return items


# -- missions: one flight per file ----------------------------------------------------------
def write_plan(handle: IO[str], instance: Instance, result: Result, **options: Any) -> None:
    """A QGroundControl ``.plan`` file (JSON, ``fileType: "Plan"``, mission version 2)."""
    flight = flight_of(instance, result, options.get("catalogue"))
    plan_flight(handle, _latlon(instance), flight, options["altitude_m"])


def plan_flight(handle: IO[str], latlon: np.ndarray, flight: Flight, altitude_m: float) -> None:
    """One flight as a QGroundControl ``.plan`` file."""
    items = []
    for number, item in enumerate(flight_items(latlon, flight, altitude_m), start=1):
        entry: dict[str, Any] = {
            "autoContinue": True,
            "command": item.command,
            "doJumpId": number,
            "frame": item.frame,
            "params": list(item.params),
            "type": "SimpleItem",
        }
        if item.frame == MAV_FRAME_GLOBAL_RELATIVE_ALT:
            entry.update({"AMSLAltAboveTerrain": None, "Altitude": item.params[6]})
            entry["AltitudeMode"] = 1  # relative to home
        items.append(entry)
    home = latlon[flight.home]
    cruise = 15.0 if flight.speed_kmh is None else flight.speed_kmh / 3.6
    plan = {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": cruise,
            "firmwareType": MAV_AUTOPILOT_GENERIC,
            "globalPlanAltitudeMode": 1,
            "hoverSpeed": cruise,
            "items": items,
            "plannedHomePosition": [float(home[0]), float(home[1]), 0.0],
            "vehicleType": MAV_TYPE_QUADROTOR,
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }
    json.dump(json_safe(plan), handle, indent=4, allow_nan=False)
    handle.write("\n")


def write_waypoints(handle: IO[str], instance: Instance, result: Result, **options: Any) -> None:
    """A MAVLink waypoint list, ``QGC WPL 110``: item 0 is the home position."""
    flight = flight_of(instance, result, options.get("catalogue"))
    waypoints_flight(handle, _latlon(instance), flight, options["altitude_m"])


def waypoints_flight(
    handle: IO[str], latlon: np.ndarray, flight: Flight, altitude_m: float
) -> None:
    """One flight as a MAVLink waypoint list (``QGC WPL 110``)."""
    home = latlon[flight.home]
    rows = [(1, MissionItem(MAV_CMD_NAV_WAYPOINT, MAV_FRAME_GLOBAL, (0, 0, 0, 0, *home, 0)))]
    rows += [(0, item) for item in flight_items(latlon, flight, altitude_m)]
    handle.write("QGC WPL 110\n")
    for seq, (current, item) in enumerate(rows):
        params = [0.0 if value is None else float(value) for value in item.params]
        fields = [seq, current, item.frame, item.command, *map(repr, params), 1]
        handle.write("\t".join(map(str, fields)) + "\n")


# -- maps: every flight in one file ---------------------------------------------------------
def map_of(instance: Instance, result: Result, catalogue: Any = None, **line: Any) -> MapData:
    """The map of a single-UAV result."""
    flight = flight_of(instance, result, catalogue, **line)
    visits = {k: (0, position) for k, position in _order(instance, result).items()}
    return MapData(
        title=instance.name or "cachetraj tour",
        description=f"{result.method}: score {result.score:.6g}, length {result.length:.6g} "
        f"of {instance.budget:.6g} ({result.status})",
        value="demand" if result.cache is not None or catalogue is not None else "score",
        flights=(flight,),
        visits=visits,
        idle_hold_min=flight.hold_min,  # as if it visited, with its cache
        starts=frozenset({instance.start}),
        ends=frozenset({instance.end}),
    )


def fleet_map(
    instance: Instance, fleet: Any, result: Any, catalogue: Any = None, **line: Any
) -> MapData:
    """The map of a fleet result: one line per UAV."""
    flights = fleet_flights(instance, fleet, result, catalogue, **line)
    return MapData(
        title=instance.name or "cachetraj tours",
        description=f"{result.method}: score {result.score:.6g}, {fleet.size} UAVs "
        f"({result.status})",
        value="demand" if result.caches is not None or catalogue is not None else "score",
        flights=flights,
        visits=fleet_visits(instance, result.tours),
        idle_hold_min=hold_minutes(instance, None, catalogue),  # no UAV's cache
        starts=frozenset(uav.start for uav in fleet.uavs),
        ends=frozenset(uav.end for uav in fleet.uavs),
        numbered=True,
    )


def write_geojson(handle: IO[str], instance: Instance, result: Result, **options: Any) -> None:
    """An RFC 7946 ``FeatureCollection``: the locations as points, the tour as a line."""
    altitude = options["altitude_m"]
    drawn = map_of(instance, result, options.get("catalogue"), altitude_m=altitude)
    geojson_map(handle, instance, drawn)


def geojson_map(handle: IO[str], instance: Instance, drawn: MapData) -> None:
    """A map as an RFC 7946 ``FeatureCollection``."""
    latlon = _latlon(instance)
    hover = getattr(instance.metric, "hover", None)
    features = []
    for k, location in enumerate(instance.ids):
        flight, order = drawn.visits.get(k, (None, None))
        properties = {
            "id": _json_id(location),
            drawn.value: float(instance.scores[k]),
            "visited": flight is not None,
        }
        if drawn.numbered:
            properties["uav"] = None if flight is None else flight + 1
        properties.update(
            {
                "order": order,
                "role": _role(drawn, k),
                "hover_min": 0.0 if hover is None else float(hover[k]),
                # hover, plus delivery of the cached files requested
                "stop_min": float(_hold(drawn, k)),
            }
        )
        features.append(_feature("Point", _lonlat(latlon[k]), properties))
    for flight in drawn.flights:
        if len(flight.stops) >= 2:
            line = [_lonlat(latlon[k]) for k in flight.stops]
            features.append(_feature("LineString", line, flight.line))
    collection = {"type": "FeatureCollection", "features": features}
    json.dump(json_safe(collection), handle, indent=1, allow_nan=False)
    handle.write("\n")


def write_kml(handle: IO[str], instance: Instance, result: Result, **options: Any) -> None:
    """KML 2.2: a placemark per location (with its data), the tour as a ``LineString``."""
    drawn = map_of(instance, result, options.get("catalogue"))
    kml_map(handle, instance, drawn, options["altitude_m"])


#: Properties of a fleet's tour line that its KML placemark carries as data.
KML_LINE_DATA = ("uav", "score", "length", "budget", "cache")


def kml_map(handle: IO[str], instance: Instance, drawn: MapData, altitude_m: float) -> None:
    """A map as KML 2.2: a placemark per location (with its data), a line per flight."""
    latlon = _latlon(instance)
    namespace = "http://www.opengis.net/kml/2.2"
    ElementTree.register_namespace("", namespace)

    def element(parent, tag, text=None):
        node = ElementTree.SubElement(parent, f"{{{namespace}}}{tag}")
        if text is not None:
            node.text = str(text)
        return node

    def data(parent, pairs):
        block = element(parent, "ExtendedData")
        for key, value in pairs:
            entry = element(block, "Data")
            entry.set("name", key)
            element(entry, "value", value)

    root = ElementTree.Element(f"{{{namespace}}}kml")
    document = element(root, "Document")
    element(document, "name", drawn.title)
    element(document, "description", drawn.description)
    for k, location in enumerate(instance.ids):
        placemark = element(document, "Placemark")
        element(placemark, "name", location)
        flight, order = drawn.visits.get(k, (None, ""))
        pairs = [
            ("score", f"{float(instance.scores[k]):.10g}"),
            ("visited", "false" if flight is None else "true"),
        ]
        if drawn.numbered:
            pairs.append(("uav", "" if flight is None else flight + 1))
        data(placemark, [*pairs, ("order", order)])
        point = element(placemark, "Point")
        element(point, "coordinates", _kml_point(latlon[k], 0.0))
    for flight in drawn.flights:
        if len(flight.stops) < 2:
            continue
        placemark = element(document, "Placemark")
        element(placemark, "name", flight.line["name"] if drawn.numbered else "tour")
        if drawn.numbered:
            data(placemark, [(key, _kml_value(flight.line.get(key))) for key in KML_LINE_DATA])
        line = element(placemark, "LineString")
        element(line, "altitudeMode", "relativeToGround")
        points = " ".join(_kml_point(latlon[k], altitude_m) for k in flight.stops)
        element(line, "coordinates", points)
    ElementTree.indent(root)
    handle.write('<?xml version="1.0" encoding="UTF-8"?>\n')
    handle.write(ElementTree.tostring(root, encoding="unicode"))
    handle.write("\n")


#: file extension -> writer(handle, instance, result, altitude_m=..., catalogue=...)
EXPORTS: dict[str, Callable[..., None]] = {
    ".plan": write_plan,
    ".waypoints": write_waypoints,
    ".geojson": write_geojson,
    ".kml": write_kml,
}

#: Formats that hold one vehicle's mission: a fleet writes one file per UAV.
ONE_VEHICLE = (".plan", ".waypoints")


def check_export(path: str | Path, instance: Instance, *, source: str | None = None) -> None:
    """Refuse, before any solve, an export of unknown format or without WGS84 positions.

    ``source`` names the instance's file in the message.
    """
    path = Path(path)
    if path.suffix.lower() not in EXPORTS:
        raise InputError(
            f"unknown export format {path.suffix or '(none)'!r}; use one of {', '.join(EXPORTS)}",
            source=str(path),
        )
    _latlon(instance, source)


def fleet_paths(path: str | Path, size: int) -> list[Path]:
    """The files a fleet of ``size`` UAVs writes for ``path``: ``NAME.uav1.plan``, ...,
    ``NAME.uavK.plan`` beside ``NAME.plan`` (and so for ``.waypoints``: one vehicle's
    mission per file); ``path`` itself for a map (``.geojson``, ``.kml``)."""
    path = Path(path)
    if path.suffix.lower() not in ONE_VEHICLE:
        return [path]
    return [path.with_name(f"{path.stem}.uav{k}{path.suffix}") for k in range(1, size + 1)]


def export_mission(
    path: str | Path,
    instance: Instance,
    result: Result,
    *,
    altitude_m: float = DEFAULT_ALTITUDE_M,
    catalogue: Any = None,
    force: bool = False,
) -> Path:
    """Write ``result``'s tour as a mission or map, the format chosen by ``path``'s extension.

    Raises
    ------
    InputError
        For an unknown extension, an instance without WGS84 positions, an empty tour, a
        non-positive altitude, or an existing file without ``force``.
    """
    path = Path(path)
    check_export(path, instance)
    _check_altitude(altitude_m)
    writer = EXPORTS[path.suffix.lower()]
    with open_output(path, force) as handle:
        writer(handle, instance, result, altitude_m=altitude_m, catalogue=catalogue)
    return path


def export_fleet_mission(
    path: str | Path,
    instance: Instance,
    fleet: Any,
    result: Any,
    *,
    altitude_m: float = DEFAULT_ALTITUDE_M,
    catalogue: Any = None,
    force: bool = False,
) -> list[Path]:
    """Write a fleet result's tours (``fleet``: a :class:`cachetraj.fleet.Fleet`,
    ``result``: its :class:`cachetraj.fleet.FleetResult`) as missions or a map, the format
    chosen by ``path``'s extension: one ``.plan`` or ``.waypoints`` file per UAV
    (:func:`fleet_paths`), or one ``.geojson`` or ``.kml`` file of every UAV.

    Returns
    -------
    list of Path
        The files written.

    Raises
    ------
    InputError
        For an unknown extension, an instance without WGS84 positions, no tours (an
        infeasible result) for a mission, a non-positive altitude, or an existing file
        without ``force``.
    """
    path = Path(path)
    check_export(path, instance)
    _check_altitude(altitude_m)
    suffix = path.suffix.lower()
    if suffix == ".geojson" or suffix == ".kml":
        drawn = fleet_map(instance, fleet, result, catalogue, altitude_m=altitude_m)
        with open_output(path, force) as handle:
            if suffix == ".geojson":
                geojson_map(handle, instance, drawn)
            else:
                kml_map(handle, instance, drawn, altitude_m)
        return [path]
    if not result.tours:
        raise _no_tour()
    writer = plan_flight if suffix == ".plan" else waypoints_flight
    latlon = _latlon(instance)
    paths = fleet_paths(path, fleet.size)
    flights = fleet_flights(instance, fleet, result, catalogue)
    for target, flight in zip(paths, flights, strict=True):
        with open_output(target, force) as handle:
            writer(handle, latlon, flight, altitude_m)
    return paths


# -- pieces ---------------------------------------------------------------------------------
def _latlon(instance: Instance, source: str | None = None) -> np.ndarray:
    if instance.latlon is None:
        raise InputError(
            "the locations have no map position: give lat, lon columns, or place the km grid "
            "with [locations] origin = { lat = ..., lon = ... }",
            source=source or instance.name or None,
            field="--export",
        )
    return instance.latlon


def _line_properties(
    head: dict[str, Any], tour: Sequence[Any], cache: Any, line: dict[str, Any]
) -> dict[str, Any]:
    """A tour line's properties: ``kind``, ``head``, ``line`` (e.g. the altitude), the tour's
    ids and, with a cache, its file ids."""
    properties = {"kind": "tour", **head, **line, "tour": [_json_id(i) for i in tour]}
    if cache is not None:
        properties["cache"] = [_json_id(item) for item in cache]
    return properties


def _no_tour() -> InputError:
    return InputError("no tour to export (nothing fits the budget)", field="--export")


def _check_altitude(altitude_m: float) -> None:
    if not (math.isfinite(altitude_m) and altitude_m > 0):
        raise InputError(f"must be a positive number, got {altitude_m!r}", field="altitude_m")


def _speed_kmh(instance: Instance) -> float | None:
    return getattr(instance.metric.flight, "speed_kmh", None)


def _credited_score(
    instance: Instance, visits: dict[int, tuple[int, int]], k: int, cache: Any, catalogue: Any
) -> float:
    """UAV ``k``'s share of the fleet's score: the locations credited to it, each worth its
    score, or with a cache the reward that cache earns there (the shares sum to the fleet's
    score)."""
    credited = [index for index, (uav, _) in visits.items() if uav == k]
    values = np.asarray(instance.scores, dtype=float)
    if cache is not None and catalogue is not None:
        files = [catalogue.file_index(file) for file in cache]
        values = np.asarray(catalogue.location_rewards(files), dtype=float).ravel()
    return float(values[credited].sum()) if credited else 0.0


def _role(drawn: MapData, k: int) -> str:
    return "start" if k in drawn.starts else "end" if k in drawn.ends else "location"


def _hold(drawn: MapData, k: int) -> float:
    """Minutes at location ``k``: those of the flight that visits it."""
    flight = drawn.visits.get(k, (None, 0))[0]
    hold = drawn.idle_hold_min if flight is None else drawn.flights[flight].hold_min
    return hold[k]


def _kml_value(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, list):
        return ", ".join(map(str, value))
    return f"{value:.10g}" if isinstance(value, float) else str(value)


def _order(instance: Instance, result: Result) -> dict[int, int]:
    """Index -> position of its first visit on the tour."""
    order: dict[int, int] = {}
    for position, location in enumerate(result.tour):
        order.setdefault(instance.index(location), position)
    return order


def _lonlat(point: Sequence[float]) -> list[float]:
    return [float(point[1]), float(point[0])]  # RFC 7946: longitude first


def _kml_point(point: Sequence[float], altitude: float) -> str:
    return f"{float(point[1])!r},{float(point[0])!r},{float(altitude)!r}"


def _feature(kind: str, coordinates: Any, properties: dict[str, Any]) -> dict[str, Any]:
    geometry = {"type": kind, "coordinates": coordinates}
    return {"type": "Feature", "geometry": geometry, "properties": properties}


def _json_id(value: Any) -> Any:
    return value if isinstance(value, str | int) and not isinstance(value, bool) else str(value)
