"""Reader for OPLib orienteering instances (TSPLIB-like ``.oplib`` files) and their tours.

The conventions are those of the published OPLib values: a closed tour through the depot,
the TSPLIB95 integer distances, ``COST_LIMIT`` as the budget, and every node's score counted
as written, the depot's included. Location ids are the TSPLIB node numbers (``int``).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from cachetraj.distances import MatrixTime, Metric, TsplibDistance
from cachetraj.errors import InputError
from cachetraj.instance import Instance
from cachetraj.readers import parse_number, read_text

_KEYWORD = re.compile(r"^([A-Z][A-Z0-9_]*)\s*(:?)\s*(.*)$")
_SECTIONS = (
    "NODE_COORD_SECTION",
    "EDGE_WEIGHT_SECTION",
    "DISPLAY_DATA_SECTION",
    "NODE_SCORE_SECTION",
    "DEPOT_SECTION",
    "NODE_SEQUENCE_SECTION",
)
_COORD_TYPES = TsplibDistance.KINDS

Rows = list[tuple[int, list[str]]]


def read_oplib(path: str | Path) -> Instance:
    """Read an OPLib ``.oplib`` instance.

    Parameters
    ----------
    path
        The file. ``KEY : value`` and ``KEY: value`` specification lines are accepted; the
        travel costs come from ``NODE_COORD_SECTION`` (``EDGE_WEIGHT_TYPE`` ``EUC_2D``,
        ``CEIL_2D``, ``ATT`` or ``GEO``) or from an ``EXPLICIT`` ``EDGE_WEIGHT_SECTION``
        (``FULL_MATRIX``, ``LOWER_DIAG_ROW``, ``UPPER_ROW``, ``LOWER_ROW``, ``UPPER_DIAG_ROW``
        and their column twins; numbers may wrap lines anywhere).

    Returns
    -------
    Instance
        Ids are the node numbers, the tour is closed at the depot, the budget is
        ``COST_LIMIT``. Coordinates are the node (or display) coordinates as written (for
        ``GEO``: latitude, longitude in DDD.MM), if any.

    Raises
    ------
    InputError
        Naming the file and the problem: a missing section or key, wrong counts, a token that
        is not a number, an unknown edge weight type, no depot.
    """
    source = str(path)
    spec, sections = _parse(read_text(path), source)
    if "TYPE" in spec and spec["TYPE"].upper() != "OP":
        raise InputError(f"TYPE is {spec['TYPE']!r}, not OP", source=source)
    n = _dimension(spec, source)
    budget = _required_number(spec, "COST_LIMIT", source)
    kind = _required(spec, "EDGE_WEIGHT_TYPE", source).upper()

    coords = None
    if kind == "EXPLICIT":
        metric: Metric = MatrixTime(_explicit_matrix(spec, sections, n, source))
        # Coordinates of an explicit instance only serve plots.
        for name in ("DISPLAY_DATA_SECTION", "NODE_COORD_SECTION"):
            if name in sections:
                coords = _node_table(sections[name], n, 2, name, source)
                break
    elif kind in _COORD_TYPES:
        coords = _node_table(
            _section(sections, "NODE_COORD_SECTION", source), n, 2, "NODE_COORD_SECTION", source
        )
        metric = TsplibDistance(kind, coords)
    else:
        supported = ", ".join((*_COORD_TYPES, "EXPLICIT"))
        raise InputError(
            f"EDGE_WEIGHT_TYPE {kind!r} is not supported (supported: {supported})", source=source
        )
    scores = _node_table(
        _section(sections, "NODE_SCORE_SECTION", source), n, 1, "NODE_SCORE_SECTION", source
    )[:, 0]
    depot = _depot(sections, n, source)
    try:
        return Instance(
            ids=tuple(range(1, n + 1)),
            scores=scores,
            metric=metric,
            budget=budget,
            start=depot - 1,
            end=depot - 1,
            coords=coords,
            name=spec.get("NAME") or Path(path).stem,
        )
    except InputError as error:
        raise InputError(error.problem, source=source, field=error.field) from None


def read_oplib_tour(path: str | Path) -> list[int]:
    """Read the tour of an OPLib solution (``.sol``) file as node ids, closed at the depot.

    The file's ``NODE_SEQUENCE_SECTION`` lists the nodes from the depot and ends with ``-1``;
    the return to the depot is implicit there and explicit in the returned list.
    """
    source = str(path)
    _, sections = _parse(read_text(path), source)
    nodes = _terminated_ids(
        _section(sections, "NODE_SEQUENCE_SECTION", source), "NODE_SEQUENCE_SECTION", source
    )
    if not nodes:
        raise InputError("NODE_SEQUENCE_SECTION is empty", source=source)
    return [*nodes, nodes[0]]


# -- parsing --------------------------------------------------------------------------------
def _parse(text: str, source: str) -> tuple[dict[str, str], dict[str, Rows]]:
    """Split a TSPLIB file into its specification and its data sections (rows of tokens)."""
    spec: dict[str, str] = {}
    sections: dict[str, Rows] = {}
    rows: Rows | None = None
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        match = _KEYWORD.match(stripped)
        if match is None:
            if rows is None:
                raise InputError(
                    f"line {lineno}: data outside a section: {stripped!r}", source=source
                )
            rows.append((lineno, stripped.split()))
            continue
        key, colon, value = match.groups()
        if colon:
            spec[key] = value.strip()
            rows = None
        elif key == "EOF":
            break
        elif key in _SECTIONS and not value:
            if key in sections:
                raise InputError(f"line {lineno}: {key} appears twice", source=source)
            rows = sections[key] = []
        else:
            raise InputError(
                f"line {lineno}: unknown keyword or section {stripped!r}", source=source
            )
    return spec, sections


def _required(spec: dict[str, str], key: str, source: str) -> str:
    if not spec.get(key):
        raise InputError(f"missing {key}", source=source)
    return spec[key]


def _required_number(spec: dict[str, str], key: str, source: str) -> float:
    return parse_number(_required(spec, key, source), source=source, what=key)


def _dimension(spec: dict[str, str], source: str) -> int:
    value = _required_number(spec, "DIMENSION", source)
    if value != int(value) or value < 1:
        raise InputError(
            f"DIMENSION must be a positive integer, got {spec['DIMENSION']!r}", source=source
        )
    return int(value)


def _section(sections: dict[str, Rows], name: str, source: str) -> Rows:
    if name not in sections:
        raise InputError(f"missing {name}", source=source)
    return sections[name]


def _node_id(token: str, n: int, where: str, source: str) -> int:
    try:
        node = int(token)
    except ValueError:
        raise InputError(f"{where}: node id {token!r} is not an integer", source=source) from None
    if not 1 <= node <= n:
        raise InputError(f"{where}: node id {node} is outside 1..{n}", source=source)
    return node


def _node_table(rows: Rows, n: int, width: int, name: str, source: str) -> np.ndarray:
    """Rows ``id v1 .. v_width``, one per node 1..n, as an ``n x width`` array by node."""
    table = np.full((n, width), np.nan)
    seen = np.zeros(n, dtype=bool)
    for lineno, tokens in rows:
        where = f"{name} line {lineno}"
        if len(tokens) != width + 1:
            raise InputError(
                f"{where}: expected {width + 1} values, got {len(tokens)}", source=source
            )
        node = _node_id(tokens[0], n, where, source)
        if seen[node - 1]:
            raise InputError(f"{where}: node {node} appears twice", source=source)
        seen[node - 1] = True
        table[node - 1] = [parse_number(t, source=source, what=where) for t in tokens[1:]]
    if not seen.all():
        missing = int(np.argmin(seen)) + 1
        raise InputError(
            f"{name} has {int(seen.sum())} of {n} nodes (node {missing} missing)", source=source
        )
    return table


def _terminated_ids(rows: Rows, name: str, source: str) -> list[int]:
    """Integer ids up to the terminating ``-1``."""
    ids: list[int] = []
    for lineno, tokens in rows:
        for token in tokens:
            try:
                value = int(token)
            except ValueError:
                raise InputError(
                    f"{name} line {lineno}: {token!r} is not an integer", source=source
                ) from None
            if value == -1:
                return ids
            ids.append(value)
    raise InputError(f"{name} does not end with -1", source=source)


def _depot(sections: dict[str, Rows], n: int, source: str) -> int:
    depots = _terminated_ids(_section(sections, "DEPOT_SECTION", source), "DEPOT_SECTION", source)
    if not depots:
        raise InputError("DEPOT_SECTION names no depot", source=source)
    if len(depots) > 1:
        raise InputError(f"DEPOT_SECTION names {len(depots)} depots; an OP has one", source=source)
    return _node_id(str(depots[0]), n, "DEPOT_SECTION", source)


# -- explicit matrices ----------------------------------------------------------------------
#: format -> (triangle, diagonal included); column formats are the row formats transposed,
#: which for a symmetric matrix is the other triangle.
_TRIANGLES = {
    "LOWER_DIAG_ROW": ("lower", True),
    "UPPER_DIAG_COL": ("lower", True),
    "LOWER_ROW": ("lower", False),
    "UPPER_COL": ("lower", False),
    "UPPER_DIAG_ROW": ("upper", True),
    "LOWER_DIAG_COL": ("upper", True),
    "UPPER_ROW": ("upper", False),
    "LOWER_COL": ("upper", False),
}


def _explicit_matrix(
    spec: dict[str, str], sections: dict[str, Rows], n: int, source: str
) -> np.ndarray:
    form = _required(spec, "EDGE_WEIGHT_FORMAT", source).upper()
    if form != "FULL_MATRIX" and form not in _TRIANGLES:
        choices = ", ".join(("FULL_MATRIX", *_TRIANGLES))
        raise InputError(
            f"EDGE_WEIGHT_FORMAT {form!r} is not supported (supported: {choices})", source=source
        )
    tokens = [t for _, row in _section(sections, "EDGE_WEIGHT_SECTION", source) for t in row]
    if form == "FULL_MATRIX":
        expected = n * n
    else:
        diagonal = _TRIANGLES[form][1]
        expected = n * (n + 1) // 2 if diagonal else n * (n - 1) // 2
    if len(tokens) != expected:
        raise InputError(
            f"EDGE_WEIGHT_SECTION has {len(tokens)} numbers; {form} for DIMENSION {n} needs "
            f"{expected}",
            source=source,
        )
    values = np.array([parse_number(t, source=source, what="EDGE_WEIGHT_SECTION") for t in tokens])
    if (values < 0).any():
        raise InputError("EDGE_WEIGHT_SECTION has a negative weight", source=source)
    if form == "FULL_MATRIX":
        return values.reshape(n, n)
    triangle, diagonal = _TRIANGLES[form]
    offset = 0 if diagonal else 1
    # numpy lists triangle indices row by row, the order in which TSPLIB writes them.
    rows, cols = np.tril_indices(n, -offset) if triangle == "lower" else np.triu_indices(n, offset)
    matrix = np.zeros((n, n))
    matrix[rows, cols] = values
    matrix[cols, rows] = values
    return matrix
