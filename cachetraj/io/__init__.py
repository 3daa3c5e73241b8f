"""Reading instances: OPLib and KU Leuven benchmark files, scenario TOML files."""

from __future__ import annotations

from pathlib import Path

from cachetraj.errors import InputError
from cachetraj.instance import Instance
from cachetraj.io.kul import read_kul
from cachetraj.io.oplib import read_oplib, read_oplib_tour

#: file suffix -> what it holds, for messages
FORMATS = {".oplib": "OPLib instance", ".txt": "KU Leuven OP instance"}


def read_instance(path: str | Path) -> Instance:
    """Read an instance, choosing the reader by the file's extension.

    ``.oplib``: :func:`read_oplib`; ``.txt``: :func:`read_kul`.
    """
    suffix = Path(path).suffix.lower()
    if suffix == ".oplib":
        return read_oplib(path)
    if suffix == ".txt":
        return read_kul(path)
    known = ", ".join(f"{ext} ({what})" for ext, what in FORMATS.items())
    raise InputError(
        f"unknown file type {suffix or '(none)'!r}; expected {known}", source=str(path)
    )


__all__ = ["FORMATS", "read_instance", "read_kul", "read_oplib", "read_oplib_tour"]
