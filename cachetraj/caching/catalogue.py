"""The caching data: files with sizes, a cache capacity, demand and popularity per location.

A UAV carrying the cache ``C`` that visits location ``i`` earns ``demand_i * sum_{f in C}
P[i, f]``: the users' request rate times the share of their requests the cache can serve.
Rows of ``P`` follow the instance's location order; a row may sum to less than 1 (requests for
files outside the catalogue are never served).

Storage
-------
``P`` is kept as it is given: a dense array, or a ``scipy.sparse`` matrix or array, which is
stored as a read-only canonical CSR array (``scipy.sparse.csr_array``: sorted column
indices, no duplicates; explicit zeros are kept but never matter). Every method
(:attr:`Catalogue.weights`, :meth:`~Catalogue.location_rewards`,
:meth:`~Catalogue.file_values`, :meth:`~Catalogue.reward`, :meth:`~Catalogue.nonzero_weights`)
and the validation work on both without densifying, and give the same numbers (up to float
round-off in the order of summation). Who stores sparse: :func:`cachetraj.caching.io.
read_popularity` above :data:`~cachetraj.caching.io.SPARSE_CELLS` cells, and
:func:`cachetraj.caching.zipf.zipf_catalogue` when a location requests only some files
(``requests=``); a 10 000 x 100 000 catalogue with 200 requests per location then takes
about 30 MB instead of 8 GB.

Delivery time
-------------
With a link rate (``rate``, Mbit/s per location) a visit also takes the time of delivering
the cached files the location requests: every cached file ``f`` with ``P[i, f] > 0`` is sent
to each of the ``demand_i`` requests at ``i`` (``demand_i`` counts the requests a visit
serves), so ``i`` takes ``sum_{f cached} demand_i P[i, f] size_f m / (60 rate_i)`` minutes,
where ``m`` is the megabits of one size unit (:data:`SIZE_UNITS`: 8 for the default ``MB``,
decimal: 1 MB = 10^6 bytes). :attr:`Catalogue.delivery_minutes` holds the per-pair minutes.
An infinite rate means instant delivery; no rate (``None``) means no delivery time at all.
"""

from __future__ import annotations

import dataclasses
import functools
import sys
from collections.abc import Hashable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from cachetraj.errors import InputError

if TYPE_CHECKING:
    from cachetraj.instance import Instance

#: Absolute slack on the capacity when a cache's total size is compared with it (float
#: round-off only, as ``BUDGET_TOL`` for the budget).
CAPACITY_TOL = 1e-6

#: Megabits in one unit of the file sizes (decimal units, as link rates are).
SIZE_UNITS = {"Mbit": 1.0, "Gbit": 1000.0, "MB": 8.0, "GB": 8000.0}

#: Slack on a popularity row sum above 1 (tables written with rounded probabilities).
ROW_SUM_TOL = 1e-9


@dataclass(frozen=True, eq=False)
class Catalogue:
    """Files, cache capacity, and per-location demand and popularity; immutable.

    Parameters
    ----------
    files
        File ids, distinct.
    sizes
        Size of each file (>= 0), in the unit of ``capacity``.
    capacity
        Cache capacity (>= 0).
    locations
        Location ids, in the order of the instance the catalogue belongs to.
    popularity
        ``P[i, f]``: probability that a request at location ``i`` asks for file ``f``; shape
        ``(n_locations, n_files)``, entries in [0, 1], row sums at most 1. A dense array, or
        a ``scipy.sparse`` matrix (stored as a read-only CSR array; see the module notes).
    demand
        Request rate ``demand_i`` of each location (>= 0), in instance order.
    source
        Where the data came from, used in error messages.
    rate
        Link rate to each location in Mbit/s (> 0, ``inf`` allowed: instant), in instance
        order, or one number for all; ``None`` (the default): delivery takes no time.
    size_unit
        Unit of ``sizes`` and ``capacity`` for the delivery time, a key of
        :data:`SIZE_UNITS` (default ``"MB"``).
    """

    files: tuple[Hashable, ...]
    sizes: np.ndarray
    capacity: float
    locations: tuple[Hashable, ...]
    popularity: Any
    demand: np.ndarray
    source: str | None = None
    rate: Any = None
    size_unit: str = "MB"
    _index: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        src = self.source
        files = tuple(self.files)
        index: dict = {}
        for position, file in enumerate(files):
            if file in index:
                raise InputError(f"duplicate file id {file!r}", source=src, field="file")
            index[file] = position
        if not files:
            raise InputError("a catalogue needs at least one file", source=src, field="file")
        sizes = _finite_array(self.sizes, "size", src)
        if sizes.shape != (len(files),):
            raise InputError(f"{sizes.size} sizes for {len(files)} files", source=src, field="size")
        if (sizes < 0).any():
            k = int(np.argmax(sizes < 0))
            raise InputError(
                f"file {files[k]!r} has a negative size {sizes[k]:g}", source=src, field="size"
            )
        capacity = _finite_array(self.capacity, "capacity", src)
        if capacity.ndim != 0 or capacity < 0:
            problem = f"must be a non-negative number, got {self.capacity!r}"
            raise InputError(problem, source=src, field="capacity")
        locations = tuple(self.locations)
        demand = _finite_array(self.demand, "demand", src)
        if demand.shape != (len(locations),):
            raise InputError(
                f"{demand.size} demands for {len(locations)} locations", source=src, field="demand"
            )
        if (demand < 0).any():
            k = int(np.argmax(demand < 0))
            raise InputError(
                f"location {locations[k]!r} has a negative demand {demand[k]:g}",
                source=src,
                field="demand",
            )
        if _is_sparse(self.popularity):
            popularity = _sparse_popularity(self.popularity, files, locations, src)
        else:
            popularity = _dense_popularity(self.popularity, files, locations, src)
        rate = None if self.rate is None else _rate(self.rate, locations, src)
        if self.size_unit not in SIZE_UNITS:
            choices = ", ".join(SIZE_UNITS)
            raise InputError(
                f"unknown size unit {self.size_unit!r}; choose {choices}",
                source=src,
                field="size_unit",
            )
        for array in (sizes, demand):
            array.setflags(write=False)
        object.__setattr__(self, "files", files)
        object.__setattr__(self, "sizes", sizes)
        object.__setattr__(self, "capacity", float(capacity))
        object.__setattr__(self, "locations", locations)
        object.__setattr__(self, "popularity", popularity)
        object.__setattr__(self, "demand", demand)
        object.__setattr__(self, "rate", rate)
        object.__setattr__(self, "_index", index)

    @property
    def n_files(self) -> int:
        """Number of files."""
        return len(self.files)

    @property
    def n_locations(self) -> int:
        """Number of locations (rows of the popularity matrix)."""
        return len(self.demand)

    @property
    def total_size(self) -> float:
        """Size of the whole catalogue."""
        return float(self.sizes.sum())

    @property
    def is_sparse(self) -> bool:
        """Whether the popularity is stored sparse (a CSR array)."""
        return not isinstance(self.popularity, np.ndarray)

    @functools.cached_property
    def weights(self):
        """``demand_i * P[i, f]``: the reward of file ``f`` at location ``i`` (read-only).

        Dense or CSR, as the popularity is stored.
        """
        # computed once: every reward and file value of the heuristics and solvers reads it
        if self.is_sparse:
            p = self.popularity
            rows = np.repeat(np.arange(self.n_locations), np.diff(p.indptr))
            weights = _csr(self.demand[rows] * p.data, p.indices, p.indptr, p.shape)
            _freeze(weights)
            return weights
        weights = self.demand[:, None] * self.popularity
        weights.setflags(write=False)
        return weights

    @property
    def has_delivery(self) -> bool:
        """Whether some location-file pair takes delivery time (a finite rate is given)."""
        return self.rate is not None and bool(np.isfinite(self.rate).any())

    @functools.cached_property
    def delivery_minutes(self):
        """Minutes to deliver file ``f`` at location ``i`` (see the module notes; read-only).

        Dense or CSR, as the popularity is stored; ``None`` without :attr:`has_delivery`.
        """
        if not self.has_delivery:
            return None
        per_location = SIZE_UNITS[self.size_unit] / (60.0 * self.rate)  # min per size unit
        weights = self.weights
        if self.is_sparse:
            rows = np.repeat(np.arange(self.n_locations), np.diff(weights.indptr))
            data = weights.data * self.sizes[weights.indices] * per_location[rows]
            minutes = _csr(data, weights.indices, weights.indptr, weights.shape)
            _freeze(minutes)
            return minutes
        minutes = weights * self.sizes[None, :] * per_location[:, None]
        minutes.setflags(write=False)
        return minutes

    def nonzero_weights(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(rows, cols, values)`` of the positive weights, row by row, columns ascending.

        What a model builder enumerates instead of scanning a dense matrix.
        """
        weights = self.weights
        if self.is_sparse:
            rows = np.repeat(np.arange(self.n_locations), np.diff(weights.indptr))
            keep = weights.data > 0
            return rows[keep], weights.indices[keep].astype(np.int64), weights.data[keep]
        rows, cols = np.nonzero(weights > 0)
        return rows, cols, weights[rows, cols]

    def file_mass(self) -> np.ndarray:
        """``sum_i demand_i P[i, f]`` of each file: its request mass over all locations."""
        return np.asarray(self.weights.sum(axis=0), dtype=float).ravel()

    def with_capacity(self, capacity: float) -> Catalogue:
        """The same catalogue with another capacity."""
        return dataclasses.replace(self, capacity=capacity)

    def with_rate(self, rate, size_unit: str | None = None) -> Catalogue:
        """The same catalogue with another link rate (Mbit/s; ``None``: no delivery time)."""
        unit = self.size_unit if size_unit is None else size_unit
        return dataclasses.replace(self, rate=rate, size_unit=unit)

    def file_index(self, file: Hashable) -> int:
        """Index of a file id; raises :class:`InputError` for an unknown id."""
        try:
            return self._index[file]
        except KeyError:
            raise InputError(f"{file!r} is not a file id", field="file") from None

    def files_of(self, indices: Iterable[int]) -> tuple[Hashable, ...]:
        """File ids of file indices, in catalogue order."""
        return tuple(self.files[k] for k in sorted(int(k) for k in indices))

    def location_rewards(self, cache: Sequence[int]) -> np.ndarray:
        """Reward of each location for the cache given as file indices."""
        if self.is_sparse:
            on_board = np.bincount(np.asarray(list(cache), dtype=np.int64), minlength=self.n_files)
            return self.weights @ on_board.astype(float)
        return self.weights[:, list(cache)].sum(axis=1)

    def file_values(self, visited: Sequence[int]) -> np.ndarray:
        """Value of each file for a tour visiting the given location indices (once each)."""
        rows = sorted(set(int(i) for i in visited))
        if self.is_sparse:
            return np.asarray(self.weights[rows].sum(axis=0), dtype=float).ravel()
        return self.weights[rows].sum(axis=0)

    def reward(self, visited: Sequence[int], cache: Sequence[int]) -> float:
        """Total reward of visiting the given location indices with the given cache."""
        return float(self.file_values(visited)[list(cache)].sum())

    def fits(self, cache: Sequence[int]) -> bool:
        """Whether a cache (file indices) fits in the capacity."""
        return float(self.sizes[list(cache)].sum()) <= self.capacity + CAPACITY_TOL


def _is_sparse(values) -> bool:
    # scipy.sparse is imported by whoever built a sparse matrix, never here for dense data
    sparse = sys.modules.get("scipy.sparse")
    return sparse is not None and bool(sparse.issparse(values))


def _csr(data, indices, indptr, shape):
    from scipy.sparse import csr_array

    return csr_array((data, indices, indptr), shape=shape)


def _freeze(matrix) -> None:
    for array in (matrix.data, matrix.indices, matrix.indptr):
        array.setflags(write=False)


def _dense_popularity(values, files: tuple, locations: tuple, src: str | None) -> np.ndarray:
    popularity = _finite_array(values, "probability", src)
    _check_shape(popularity.shape, files, locations, src)
    outside = (popularity < 0) | (popularity > 1)
    if outside.any():
        i, f = (int(v) for v in np.argwhere(outside)[0])
        _outside(popularity[i, f], files[f], locations[i], src)
    _check_row_sums(popularity.sum(axis=1), locations, src)
    popularity.setflags(write=False)
    return popularity


def _sparse_popularity(values, files: tuple, locations: tuple, src: str | None):
    """A canonical read-only float CSR array, validated as the dense matrix is."""
    from scipy.sparse import csr_array

    _check_shape(values.shape, files, locations, src)
    try:
        matrix = csr_array(values, dtype=float, copy=True)
    except (TypeError, ValueError):
        raise InputError("must hold numbers", source=src, field="probability") from None
    matrix.sum_duplicates()  # sorts the column indices too: row-major order below
    if not np.isfinite(matrix.data).all():
        raise InputError("must hold finite numbers", source=src, field="probability")
    outside = (matrix.data < 0) | (matrix.data > 1)
    if outside.any():
        k = int(np.argmax(outside))
        i = int(np.searchsorted(matrix.indptr, k, side="right")) - 1
        _outside(matrix.data[k], files[int(matrix.indices[k])], locations[i], src)
    _check_row_sums(np.asarray(matrix.sum(axis=1), dtype=float).ravel(), locations, src)
    _freeze(matrix)
    return matrix


def _check_shape(shape, files: tuple, locations: tuple, src: str | None) -> None:
    if tuple(shape) != (len(locations), len(files)):
        raise InputError(
            f"popularity has shape {tuple(shape)}, expected "
            f"({len(locations)} locations, {len(files)} files)",
            source=src,
            field="probability",
        )


def _outside(value: float, file, location, src: str | None) -> None:
    raise InputError(
        f"probability {value:g} of file {file!r} at location {location!r} is outside [0, 1]",
        source=src,
        field="probability",
    )


def _check_row_sums(sums: np.ndarray, locations: tuple, src: str | None) -> None:
    if (sums > 1 + ROW_SUM_TOL).any():
        i = int(np.argmax(sums > 1 + ROW_SUM_TOL))
        raise InputError(
            f"probabilities at location {locations[i]!r} sum to {sums[i]:.9g}, above 1",
            source=src,
            field="probability",
        )


def _rate(values, locations: tuple, src: str | None) -> np.ndarray:
    """Link rates per location: positive numbers (``inf`` allowed), one number broadcast."""
    try:
        rate = np.array(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError("must hold numbers", source=src, field="rate_mbps") from None
    if rate.ndim == 0:
        rate = np.full(len(locations), float(rate))
    if rate.shape != (len(locations),):
        problem = f"{rate.size} rates for {len(locations)} locations"
        raise InputError(problem, source=src, field="rate_mbps")
    bad = np.isnan(rate) | (rate <= 0)
    if bad.any():
        k = int(np.argmax(bad))
        raise InputError(
            f"location {locations[k]!r}: must be a positive rate in Mbit/s, got {rate[k]:g}",
            source=src,
            field="rate_mbps",
        )
    rate.setflags(write=False)
    return rate


def _finite_array(values, name: str, source: str | None) -> np.ndarray:
    try:
        array = np.array(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError("must hold numbers", source=source, field=name) from None
    if not np.isfinite(array).all():
        raise InputError("must hold finite numbers", source=source, field=name)
    return array


def check_alignment(instance: Instance, catalogue: Catalogue) -> None:
    """Raise :class:`InputError` unless the catalogue's locations are the instance's."""
    if tuple(catalogue.locations) != tuple(instance.ids):
        raise InputError(
            "the catalogue's locations are not the instance's locations (same ids, same order)",
            source=catalogue.source,
            field="location",
        )
