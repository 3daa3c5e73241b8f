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

Limited requests
----------------
With ``requests = R`` each location requests only the ``R`` files of lowest key (its first
``R`` in the ranking above), with the Zipf probabilities of ranks ``1 .. R``
(``r ** -exponent / H(R, exponent)``, again summing to 1), and the matrix is stored sparse
(a CSR array of ``n_locations * R`` entries). The keys are never drawn for the whole
catalogue: a file at global position ``g`` has a key of at least ``(1 - locality) * g``, so
only the first files (about ``sqrt(2 R F locality (1 - locality)) / (1 - locality)`` of
them) can be among a location's ``R`` lowest, and a location whose ``R``-th key is not
below the least possible key of the first file not drawn gets further files drawn until it
is. ``locality = 1`` draws ``R`` distinct files uniformly (in random order), which is the
same distribution. The sizes are then drawn from the same generator, so a catalogue with
``requests`` differs in its random sizes from one without.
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


#: Largest block of keys (locations x files) drawn at once by :func:`zipf_requests`.
BLOCK_CELLS = 4_000_000


def zipf_requests(
    n_locations: int,
    files: int,
    requests: int,
    exponent: float,
    locality: float,
    rng: np.random.Generator,
):
    """Sparse popularity (CSR array): each location's ``requests`` first files, Zipf over them.

    See the module notes; memory and time grow with the files that can rank among a
    location's first ``requests``, not with the whole catalogue.
    """
    from scipy.sparse import csr_array

    r = requests
    weights = np.arange(1, r + 1, dtype=float) ** -exponent
    weights /= weights.sum()
    if locality == 0:
        chosen = np.tile(np.arange(r, dtype=np.int64), (n_locations, 1))
    elif locality == 1 and r * r <= 4 * files:
        chosen = _uniform_requests(n_locations, files, r, rng)
    else:
        chosen = _lowest_keys(n_locations, files, r, locality, rng)
    # chosen[i, k]: file of rank k + 1 at location i; CSR wants each row's columns ascending
    order = np.argsort(chosen, axis=1, kind="stable")
    indices = np.take_along_axis(chosen, order, axis=1)
    data = weights[order]
    indptr = np.arange(0, n_locations * r + 1, r, dtype=np.int64)
    shape = (n_locations, files)
    return csr_array((data.ravel(), indices.ravel().astype(np.int32), indptr), shape=shape)


def _uniform_requests(n: int, files: int, r: int, rng: np.random.Generator) -> np.ndarray:
    """``r`` distinct files per row, uniformly in random order (rows redrawn on a repeat)."""
    chosen = rng.integers(0, files, size=(n, r))
    while True:
        ordered = np.sort(chosen, axis=1)
        again = np.flatnonzero((ordered[:, 1:] == ordered[:, :-1]).any(axis=1))
        if len(again) == 0:
            return chosen
        chosen[again] = rng.integers(0, files, size=(len(again), r))


def _lowest_keys(
    n: int, files: int, r: int, locality: float, rng: np.random.Generator
) -> np.ndarray:
    """Per row, the ``r`` files of lowest key, ordered by key (keys of the module notes)."""
    slope = 1.0 - locality
    position = np.arange(files) / files
    first = _candidates(files, r, locality)
    rows_per_block = max(1, BLOCK_CELLS // first)
    out = np.empty((n, r), dtype=np.int64)
    for begin in range(0, n, rows_per_block):
        rows = np.arange(begin, min(n, begin + rows_per_block))
        u = rng.random((len(rows), first))
        m = first
        while len(rows):
            keys = slope * position[:m] + locality * u
            part = np.argpartition(keys, r - 1, axis=1)[:, :r]
            lowest = np.take_along_axis(keys, part, axis=1)
            # files from m on have keys >= slope * m / files: the rows below that are done
            done = (m == files) | (lowest.max(axis=1) < slope * m / files)
            order = np.argsort(lowest[done], axis=1, kind="stable")
            out[rows[done]] = np.take_along_axis(part[done], order, axis=1)
            rows, u = rows[~done], u[~done]
            if len(rows):
                more = min(files, 2 * m)
                u = np.hstack((u, rng.random((len(rows), more - m))))
                m = more
    return out


def _candidates(files: int, r: int, locality: float) -> int:
    """How many of the first files to draw keys for: 20 % more than the expected need."""
    slope = 1.0 - locality
    position = np.arange(files) / files

    def expected(t: float) -> float:  # expected number of keys below t at one location
        return float(np.clip((t - slope * position) / locality, 0.0, 1.0).sum())

    low, high = 0.0, 1.0
    for _ in range(50):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if expected(mid) < r else (low, mid)
    need = files if slope <= 0 else int(np.ceil(high / slope * files))
    return int(min(files, max(2 * r, np.ceil(1.2 * need) + 10)))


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
    requests: int | None = None,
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
    requests
        Files each location requests (1 to ``files``): the popularity is then sparse (see
        the module notes). ``None``: every location requests every file (dense).
    """
    if isinstance(files, bool) or not isinstance(files, int | np.integer) or files < 1:
        raise InputError(f"must be a positive integer, got {files!r}", field="zipf.files")
    if not _number(exponent) or exponent < 0:
        raise InputError(f"must be a non-negative number, got {exponent!r}", field="zipf.exponent")
    if not _number(locality) or not 0 <= locality <= 1:
        raise InputError(f"must be a number in [0, 1], got {locality!r}", field="zipf.locality")
    if requests is not None and (
        isinstance(requests, bool)
        or not isinstance(requests, int | np.integer)
        or not 1 <= requests <= files
    ):
        problem = f"must be an integer from 1 to the number of files ({files}), got {requests!r}"
        raise InputError(problem, field="zipf.requests")
    rng = np.random.default_rng(seed)
    if requests is None:
        popularity = zipf_popularity(instance.n, int(files), float(exponent), float(locality), rng)
    else:
        popularity = zipf_requests(
            instance.n, int(files), int(requests), float(exponent), float(locality), rng
        )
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
        source=f"zipf(files={files}, exponent={exponent}, locality={locality}, seed={seed}"
        + ("" if requests is None else f", requests={requests}")
        + ")",
    )


def _number(value) -> bool:
    return (
        isinstance(value, int | float | np.number)
        and not isinstance(value, bool)
        and np.isfinite(value)
    )
