"""Caching co-design: choose the UAV's tour and the files it carries, jointly.

Data (:class:`Catalogue`, :func:`load_catalogue`, :func:`zipf_catalogue`) -> joint Pyomo model
(:func:`build_caching_model`) or heuristics -> :func:`solve_caching` -> :func:`check_cache`.
"""

from cachetraj.caching.catalogue import CAPACITY_TOL, Catalogue
from cachetraj.caching.check import check_cache
from cachetraj.caching.io import load_catalogue, read_files, read_popularity
from cachetraj.caching.model import build_caching_model
from cachetraj.caching.solve import CACHING_METHODS, solve_caching
from cachetraj.caching.zipf import zipf_catalogue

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
