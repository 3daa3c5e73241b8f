"""Scenario files: a TOML description of the UAV, its locations and (optionally) caching.

The format is documented, key by key, in ``scenarios/README.md``. In short::

    name = "demo"                       # optional; default: the file name
    description = "..."                 # optional, free text
    [uav]
    speed_kmh = 70.0                    # km/h, > 0; default 70 (the paper's)
    budget_min = 8.0                    # flight-time budget D_max in minutes, >= 0; required
    start = "depot"                     # a location id; default: the first location
    end = "depot"                       # default: start (a closed tour)
    [locations]
    file = "demo-locations.csv"         # columns id,x_km,y_km,score; relative to this file
    # or: generate = { model = "paper", n = 50, seed = 1 }
    [caching]                           # optional; read by cachetraj.caching.io

Every key is checked: an unknown (e.g. misspelt) key is an error, not ignored.
"""

from __future__ import annotations

import inspect
import tomllib
from collections.abc import Callable, Hashable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cachetraj.caching.io import load_catalogue
from cachetraj.errors import InputError, check_keys
from cachetraj.generate import paper_instance
from cachetraj.instance import Instance
from cachetraj.readers import number_column, read_table, read_text

TOP_KEYS = ("name", "description", "uav", "locations", "caching")
UAV_KEYS = ("speed_kmh", "budget_min", "start", "end")
LOCATION_KEYS = ("file", "generate")
#: ``[locations] generate`` models: name -> generator; the generator's own keyword
#: parameters (except the budget, speed and name, which come from elsewhere) are the keys.
GENERATORS: dict[str, Callable[..., Instance]] = {"paper": paper_instance}
_FROM_UAV = ("budget_min", "speed_kmh", "name")
DEFAULT_SPEED_KMH = 70.0


@dataclass(frozen=True)
class Scenario:
    """A loaded scenario.

    Parameters
    ----------
    instance
        The orienteering instance (times in minutes, budget ``budget_min``). For a caching
        scenario its scores are the locations' demand.
    path
        The scenario file.
    table
        The parsed TOML document, for readers of further keys (e.g. ``[caching]``).
    catalogue
        The :class:`cachetraj.caching.catalogue.Catalogue` of a ``[caching]`` table, else
        ``None``.
    """

    instance: Instance
    path: Path
    table: Mapping[str, Any]
    catalogue: Any = None


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario TOML file.

    Raises
    ------
    InputError
        Naming the file and the field: a missing file, a TOML syntax error (with its line),
        an unknown or missing key, a value of the wrong type or range, a bad locations table
        (missing column, duplicate id, non-numeric cell, negative or NaN score), a start or
        end that is not a location, an unknown generator model.
    """
    path = Path(path)
    source = str(path)
    try:
        document = tomllib.loads(read_text(path))
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"TOML syntax error: {error}", source=source) from None
    check_keys(document, TOP_KEYS, source=source)
    name = document.get("name", path.stem)
    if not isinstance(name, str):
        raise InputError(f"must be a string, got {name!r}", source=source, field="name")
    if not isinstance(document.get("description", ""), str):
        raise InputError("must be a string", source=source, field="description")

    uav = _table(document, "uav", source)
    check_keys(uav, UAV_KEYS, source=source, prefix="uav.")
    speed = _number(uav.get("speed_kmh", DEFAULT_SPEED_KMH), "uav.speed_kmh", source)
    if speed <= 0:
        raise InputError(f"must be positive, got {speed:g}", source=source, field="uav.speed_kmh")
    if "budget_min" not in uav:
        raise InputError(
            "missing (the flight-time budget in minutes)", source=source, field="uav.budget_min"
        )
    budget = _number(uav["budget_min"], "uav.budget_min", source)
    if budget < 0:
        raise InputError(
            f"must be non-negative, got {budget:g}", source=source, field="uav.budget_min"
        )

    caching = document.get("caching")
    if caching is not None and not isinstance(caching, dict):
        raise InputError("must be a table [caching]", source=source, field="caching")
    locations = _table(document, "locations", source)
    check_keys(locations, LOCATION_KEYS, source=source, prefix="locations.")
    if ("file" in locations) == ("generate" in locations):
        raise InputError("give exactly one of file and generate", source=source, field="locations")
    if "file" in locations:
        ids, coords, scores = _read_locations(
            locations["file"], path.parent, caching is not None, source
        )
    else:
        generated = _generate(locations["generate"], budget, speed, name, source)
        ids, coords, scores = generated.ids, generated.coords, generated.scores

    start = _location(uav.get("start", ids[0]), ids, "uav.start", source)
    end = _location(uav["end"], ids, "uav.end", source) if "end" in uav else start
    instance = Instance.from_coordinates(
        coords, scores, budget=budget, speed_kmh=speed, start=start, end=end, ids=ids, name=name
    )
    catalogue = None
    if caching is not None:
        demand = np.array(instance.scores)
        catalogue = load_catalogue(caching, path.parent, instance, demand, source)
    return Scenario(instance=instance, path=path, table=document, catalogue=catalogue)


# -- pieces ---------------------------------------------------------------------------------
def _table(document: Mapping[str, Any], key: str, source: str) -> Mapping[str, Any]:
    if key not in document:
        raise InputError(f"missing table [{key}]", source=source, field=key)
    value = document[key]
    if not isinstance(value, dict):
        raise InputError(f"must be a table [{key}], got {value!r}", source=source, field=key)
    return value


def _number(value: Any, field: str, source: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
        raise InputError(f"must be a finite number, got {value!r}", source=source, field=field)
    return float(value)


def _location(value: Any, ids: tuple[Hashable, ...], field: str, source: str) -> int:
    # CSV ids are strings, so an integer-looking TOML value `start = 1` means the id "1".
    key = str(value) if isinstance(value, int) and not isinstance(value, bool) else value
    if key in ids:
        return ids.index(key)
    shown = ", ".join(map(str, ids[:8])) + (", ..." if len(ids) > 8 else "")
    raise InputError(f"{value!r} is not a location id (ids: {shown})", source=source, field=field)


def _read_locations(
    file: Any, base_dir: Path, caching: bool, source: str
) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """Ids, coordinates (km) and scores (or, for caching, demand) of a locations CSV."""
    if not isinstance(file, str) or not file:
        raise InputError(
            f"must be a file path, got {file!r}", source=source, field="locations.file"
        )
    path = base_dir / file
    table_source = str(path)
    value_column = "demand" if caching else "score"
    frame = read_table(path, ("id", "x_km", "y_km"))
    if value_column not in frame.columns:
        why = (
            "a scenario with a [caching] table gives each location's demand"
            if caching
            else "a demand column needs a [caching] table in the scenario"
            if "demand" in frame.columns
            else "each location's reward"
        )
        raise InputError(f"missing column {value_column} ({why})", source=table_source)
    if frame.empty:
        raise InputError("no locations listed", source=table_source)
    ids = frame["id"]
    empty = ids == ""
    if empty.any():
        raise InputError(
            f"line {ids.index[int(np.argmax(empty))]}: empty id", source=table_source, field="id"
        )
    first_line: dict[str, int] = {}
    for line, location in ids.items():
        if location in first_line:
            raise InputError(
                f"line {line}: duplicate id {location!r} (first on line {first_line[location]})",
                source=table_source,
                field="id",
            )
        first_line[location] = line
    coords = np.column_stack(
        [number_column(frame, column, table_source) for column in ("x_km", "y_km")]
    )
    scores = number_column(frame, value_column, table_source, non_negative=True)
    return tuple(ids), coords, scores


def _generate(spec: Any, budget: float, speed: float, name: str, source: str) -> Instance:
    field = "locations.generate"
    if not isinstance(spec, dict):
        raise InputError(
            'must be a table such as { model = "paper", n = 50, seed = 1 }',
            source=source,
            field=field,
        )
    if "model" not in spec:
        raise InputError(
            f"missing (one of {', '.join(GENERATORS)})", source=source, field=f"{field}.model"
        )
    model = spec["model"]
    if model not in GENERATORS:
        raise InputError(
            f"unknown model {model!r}; expected one of {', '.join(GENERATORS)}",
            source=source,
            field=f"{field}.model",
        )
    generator = GENERATORS[model]
    parameters = {
        key: parameter
        for key, parameter in inspect.signature(generator).parameters.items()
        if key not in _FROM_UAV
    }
    options = {key: value for key, value in spec.items() if key != "model"}
    check_keys(options, tuple(parameters), source=source, prefix=f"{field}.")
    for key, parameter in parameters.items():
        if parameter.default is inspect.Parameter.empty and key not in options:
            raise InputError("missing", source=source, field=f"{field}.{key}")
    try:
        return generator(budget_min=budget, speed_kmh=speed, name=name, **options)
    except InputError as error:
        inner = f"{field}.{error.field}" if error.field else field
        raise InputError(error.problem, source=source, field=inner) from None
