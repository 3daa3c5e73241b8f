"""Caching co-design: choose the UAV's tour and the files it carries, jointly.

Data (:class:`Catalogue`, :func:`load_catalogue`, :func:`zipf_catalogue`) -> joint Pyomo model
(:func:`build_caching_model`) or heuristics -> :func:`solve_caching` -> :func:`check_cache`.

The names are imported on first use (PEP 562): reading a scenario needs the catalogue and
its readers only, not Pyomo or the compiled search, so the command line starts at once.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

#: public name -> the module that defines it
_EXPORTS: dict[str, str] = {
    "CACHING_METHODS": "cachetraj.caching.methods",
    "CAPACITY_TOL": "cachetraj.caching.catalogue",
    "Catalogue": "cachetraj.caching.catalogue",
    "build_caching_model": "cachetraj.caching.model",
    "check_cache": "cachetraj.caching.check",
    "load_catalogue": "cachetraj.caching.io",
    "read_files": "cachetraj.caching.io",
    "read_popularity": "cachetraj.caching.io",
    "solve_caching": "cachetraj.caching.solve",
    "zipf_catalogue": "cachetraj.caching.zipf",
}

if TYPE_CHECKING:  # for type checkers and editors; at run time see __getattr__
    from cachetraj.caching.catalogue import CAPACITY_TOL, Catalogue
    from cachetraj.caching.check import check_cache
    from cachetraj.caching.io import load_catalogue, read_files, read_popularity
    from cachetraj.caching.methods import CACHING_METHODS
    from cachetraj.caching.model import build_caching_model
    from cachetraj.caching.solve import solve_caching
    from cachetraj.caching.zipf import zipf_catalogue


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'cachetraj.caching' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # once: later lookups do not come here
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_EXPORTS])


__all__ = [
    "CACHING_METHODS",
    "CAPACITY_TOL",
    "Catalogue",
    "build_caching_model",
    "check_cache",
    "load_catalogue",
    "read_files",
    "read_popularity",
    "solve_caching",
    "zipf_catalogue",
]
