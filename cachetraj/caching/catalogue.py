"""The caching data: files with sizes, a cache capacity, demand and popularity per location.

A UAV carrying the cache ``C`` that visits location ``i`` earns ``demand_i * sum_{f in C}
P[i, f]``: the users' request rate times the share of their requests the cache can serve.
Rows of ``P`` follow the instance's location order; a row may sum to less than 1 (requests for
files outside the catalogue are never served).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Hashable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from cachetraj.errors import InputError

#: Absolute slack on the capacity when a cache's total size is compared with it (float
#: round-off only, as ``BUDGET_TOL`` for the budget).
CAPACITY_TOL = 1e-6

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
        ``(n_locations, n_files)``, entries in [0, 1], row sums at most 1.
    demand
        Request rate ``demand_i`` of each location (>= 0), in instance order.
    source
        Where the data came from, used in error messages.
    """

    files: tuple[Hashable, ...]
    sizes: np.ndarray
    capacity: float
    locations: tuple[Hashable, ...]
    popularity: np.ndarray
    demand: np.ndarray
    source: str | None = None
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
        popularity = _finite_array(self.popularity, "probability", src)
        if popularity.shape != (len(demand), len(files)):
            raise InputError(
                f"popularity has shape {popularity.shape}, expected "
                f"({len(demand)} locations, {len(files)} files)",
                source=src,
                field="probability",
            )
        outside = (popularity < 0) | (popularity > 1)
        if outside.any():
            i, f = (int(v) for v in np.argwhere(outside)[0])
            raise InputError(
                f"probability {popularity[i, f]:g} of file {files[f]!r} at location "
                f"{locations[i]!r} is outside [0, 1]",
                source=src,
                field="probability",
            )
        sums = popularity.sum(axis=1)
        if (sums > 1 + ROW_SUM_TOL).any():
            i = int(np.argmax(sums > 1 + ROW_SUM_TOL))
            raise InputError(
                f"probabilities at location {locations[i]!r} sum to {sums[i]:.9g}, above 1",
                source=src,
                field="probability",
            )
        for array in (sizes, popularity, demand):
            array.setflags(write=False)
        object.__setattr__(self, "files", files)
        object.__setattr__(self, "sizes", sizes)
        object.__setattr__(self, "capacity", float(capacity))
        object.__setattr__(self, "locations", locations)
        object.__setattr__(self, "popularity", popularity)
        object.__setattr__(self, "demand", demand)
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

    @functools.cached_property
    def weights(self) -> np.ndarray:
        """``demand_i * P[i, f]``: the reward of file ``f`` at location ``i`` (read-only)."""
        # computed once: every reward and file value of the heuristics and solvers reads it
        weights = self.demand[:, None] * self.popularity
        weights.setflags(write=False)
        return weights

    def nonzero_weights(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Locations, files and values of the positive weights, by location then file."""
        rows, cols = np.nonzero(self.weights > 0)
        return rows, cols, self.weights[rows, cols]

    def with_capacity(self, capacity: float) -> Catalogue:
        """The same catalogue with another capacity."""
        return dataclasses.replace(self, capacity=capacity)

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
        return self.weights[:, list(cache)].sum(axis=1)

    def file_values(self, visited: Sequence[int]) -> np.ndarray:
        """Value of each file for a tour visiting the given location indices (once each)."""
        return self.weights[sorted(set(int(i) for i in visited))].sum(axis=0)

    def reward(self, visited: Sequence[int], cache: Sequence[int]) -> float:
        """Total reward of visiting the given location indices with the given cache."""
        return float(self.file_values(visited)[list(cache)].sum())

    def fits(self, cache: Sequence[int]) -> bool:
        """Whether a cache (file indices) fits in the capacity."""
        return float(self.sizes[list(cache)].sum()) <= self.capacity + CAPACITY_TOL


def _finite_array(values, name: str, source: str | None) -> np.ndarray:
    try:
        array = np.array(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError("must hold numbers", source=source, field=name) from None
    if not np.isfinite(array).all():
        raise InputError("must hold finite numbers", source=source, field=name)
    return array
