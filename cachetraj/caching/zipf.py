"""Seeded Zipf catalogues with location-dependent popularity.

Popularity model
----------------
Files ``f1 .. fF`` are listed in global popularity order. Each location ranks the files by
the key ``(1 - locality) * g_f + locality * u_if`` (ascending), where ``g_f = k / F`` is file
``f``'s global position (``k = 0`` for the most popular) and ``u_if`` is uniform on [0, 1),
drawn independently per location and file. The file of rank ``r`` (1-based) at that location
is requested with probability ``r ** -exponent / H(F, exponent)``, so every row is an exact
Zipf distribution summing to 1.

``locality = 0`` gives every location the global ranking; ``locality = 1`` gives each an
independent uniformly random ranking; in between, files whose global positions differ by less
than about ``locality / (1 - locality)`` of the catalogue may swap ranks at a location.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cachetraj.caching.catalogue import Catalogue
from cachetraj.errors import InputError
from cachetraj.instance import Instance

#: Size distributions by name: "equal" (every file has size 1) and "uniform" (integer sizes
#: drawn uniformly from 1 to 10, so that cache knapsacks are solved by dynamic programming).
SIZE_KINDS = ("equal", "uniform")


def zipf_popularity(
    n_locations: int, files: int, exponent: float, locality: float, rng: np.random.Generator
) -> np.ndarray:
    """Popularity matrix ``(n_locations, files)`` of the model in the module docstring."""
    weights = np.arange(1, files + 1, dtype=float) ** -exponent
    weights /= weights.sum()
    position = np.arange(files) / files
    keys = (1.0 - locality) * position + locality * rng.random((n_locations, files))
    # ranks[i, f] = 0-based rank of file f at location i (argsort of argsort)
    ranks = np.argsort(np.argsort(keys, axis=1, kind="stable"), axis=1, kind="stable")
    return weights[ranks]


def zipf_catalogue(
    instance: Instance,
    *,
    files: int,
    exponent: float = 0.8,
    locality: float = 0.0,
    sizes: str | Sequence[float] = "equal",
    capacity: float | None = None,
    capacity_fraction: float = 0.2,
    seed: int = 0,
    demand: Sequence[float] | None = None,
) -> Catalogue:
    """A seeded Zipf catalogue for ``instance``.

    Parameters
    ----------
    instance
        The locations (popularity rows follow its order).
    files
        Number of files (>= 1), with ids ``f1 .. f<files>`` in global popularity order.
    exponent
        Zipf exponent (>= 0; 0.6-1.2 is the range reported for content requests).
    locality
        From 0 (all locations share the global ranking) to 1 (independent rankings); see
        the module docstring.
    sizes
        ``"equal"``, ``"uniform"`` (see :data:`SIZE_KINDS`) or one size per file.
    capacity
        Cache capacity in size units; if ``None``, ``capacity_fraction`` of the catalogue.
    capacity_fraction
        Capacity as a fraction of the total size (used only when ``capacity`` is ``None``).
    seed
        Seed of the rankings and sizes.
    demand
        Demand per location; defaults to the instance's scores.
    """
    if isinstance(files, bool) or not isinstance(files, int | np.integer) or files < 1:
        raise InputError(f"must be a positive integer, got {files!r}", field="zipf.files")
    if not _number(exponent) or exponent < 0:
        raise InputError(f"must be a non-negative number, got {exponent!r}", field="zipf.exponent")
    if not _number(locality) or not 0 <= locality <= 1:
        raise InputError(f"must be a number in [0, 1], got {locality!r}", field="zipf.locality")
    rng = np.random.default_rng(seed)
    popularity = zipf_popularity(instance.n, int(files), float(exponent), float(locality), rng)
    if isinstance(sizes, str):
        if sizes == "equal":
            size_values = np.ones(files)
        elif sizes == "uniform":
            size_values = rng.integers(1, 11, size=files).astype(float)
        else:
            choices = ", ".join(SIZE_KINDS)
            raise InputError(f"unknown size kind {sizes!r}; choose {choices}", field="zipf.sizes")
    else:
        size_values = np.asarray(sizes, dtype=float)
    if capacity is None:
        if not _number(capacity_fraction) or not 0 <= capacity_fraction <= 1:
            raise InputError(
                f"must be a number in [0, 1], got {capacity_fraction!r}", field="capacity_fraction"
            )
        capacity = float(capacity_fraction) * float(np.sum(size_values))
    return Catalogue(
        files=tuple(f"f{k + 1}" for k in range(files)),
        sizes=size_values,
        capacity=capacity,
        locations=instance.ids,
        popularity=popularity,
        demand=instance.scores if demand is None else demand,
        source=f"zipf(files={files}, exponent={exponent}, locality={locality}, seed={seed})",
    )


def _number(value) -> bool:
    return (
        isinstance(value, int | float | np.number)
        and not isinstance(value, bool)
        and np.isfinite(value)
    )
