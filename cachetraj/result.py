"""The result every method returns: a tour, its score and length, and how it was found."""

from __future__ import annotations

import dataclasses
from collections.abc import Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from cachetraj.instance import Instance

Status = Literal["optimal", "feasible", "time_limit", "interrupted", "infeasible"]
STATUSES: tuple[str, ...] = ("optimal", "feasible", "time_limit", "interrupted", "infeasible")

#: Columns of :meth:`Result.to_row`: a sweep's results file holds them after the run's key
#: and parameters (``method`` among those).
ROW_COLUMNS: tuple[str, ...] = (
    "status",
    "score",
    "bound",
    "gap",
    "length",
    "visited",
    "cache",
    "tour",
    "runtime_s",
)


@dataclass(frozen=True)
class Result:
    """Outcome of one solve.

    Parameters
    ----------
    method
        Name of the method that produced it (``"greedy"``, ``"exact"``, ...).
    status
        ``optimal`` (proven), ``feasible`` (a tour, no proof sought), ``time_limit`` (stopped
        by the time limit: best tour so far, with ``bound``), ``interrupted`` (stopped by
        Ctrl-C or SIGTERM, as by a time limit reached then) or ``infeasible`` (no tour fits).
    tour
        Location ids from start to end (a closed tour repeats the start); empty if infeasible.
    score
        Collected score (the start's and end's scores included); for a caching solve, the
        total reward.
    length
        Total travel time of the tour.
    bound
        Proven upper bound on the optimum, where the method has one.
    runtime_s
        Wall-clock time of the solve.
    stats
        Solver figures (rounds, cuts, nodes, ...).
    cache
        File ids on board, for a caching solve.
    """

    method: str
    status: Status
    tour: tuple[Hashable, ...]
    score: float
    length: float
    bound: float | None = None
    runtime_s: float = 0.0
    stats: Mapping[str, Any] = field(default_factory=dict)
    cache: tuple[Hashable, ...] | None = None

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"unknown status {self.status!r}")

    @property
    def gap(self) -> float | None:
        """Relative gap ``(bound - score) / bound`` (0 when proven optimal), if bounded."""
        return relative_gap(self.status, self.score, self.bound)

    @property
    def visited(self) -> int:
        """Number of distinct locations on the tour, start and end included."""
        return len(set(self.tour))

    def interrupted(self) -> Result:
        """This result stopped by an interrupt: status ``interrupted`` unless it is proven
        (``optimal``) or ``infeasible`` (an interrupt changes neither)."""
        if self.status in ("optimal", "infeasible", "interrupted"):
            return self
        return dataclasses.replace(self, status="interrupted")

    @classmethod
    def from_indices(
        cls,
        instance: Instance,
        tour: Sequence[int],
        *,
        method: str,
        status: Status,
        score: float | None = None,
        **fields: Any,
    ) -> Result:
        """Result for a tour given as instance indices.

        A closed tour is put in :func:`canonical_direction`, so that equal answers print
        equal. The length is summed along the tour; ``score`` defaults to the summed scores of its
        distinct locations (pass the method's own value, e.g. a caching reward, to override).
        """
        tour = canonical_direction(instance, [int(k) for k in tour])
        length = instance.tour_length(tour)
        if score is None:
            score = instance.tour_score(tour)
        return cls(
            method=method,
            status=status,
            tour=instance.ids_of(tour),
            score=score,
            length=length,
            **fields,
        )

    @classmethod
    def infeasible(cls, method: str, runtime_s: float = 0.0, **fields: Any) -> Result:
        """Result stating that no tour fits the budget."""
        return cls(
            method=method,
            status="infeasible",
            tour=(),
            score=0.0,
            length=0.0,
            runtime_s=runtime_s,
            **fields,
        )

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict (numpy scalars converted)."""
        return {
            "method": self.method,
            "status": self.status,
            "score": _plain(self.score),
            "tour": [_plain(k) for k in self.tour],
            "length": _plain(self.length),
            "visited": self.visited,
            "bound": _plain(self.bound),
            "gap": _plain(self.gap),
            "runtime_s": _plain(self.runtime_s),
            "cache": None if self.cache is None else [_plain(k) for k in self.cache],
            "stats": {key: _plain(value) for key, value in self.stats.items()},
        }

    def to_row(self) -> dict[str, Any]:
        """The result as a results-file row: the :data:`ROW_COLUMNS`, plain values."""
        return {
            "status": self.status,
            "score": float(self.score),
            "bound": None if self.bound is None else float(self.bound),
            "gap": self.gap,
            "length": float(self.length),
            "visited": self.visited,
            "cache": None if self.cache is None else list(self.cache),
            "tour": list(self.tour),
            "runtime_s": float(self.runtime_s),
        }

    @classmethod
    def from_row(cls, row: Mapping[str, Any]) -> Result:
        """The result a row records (:meth:`to_row` plus ``method``; a pandas row works, its
        NaN cells read as missing). ``stats`` are not recorded in rows."""

        def value(name: str) -> Any:
            item = row.get(name)
            return None if _missing(item) else item

        cache = value("cache")
        return cls(
            method=str(row["method"]),
            status=row["status"],
            tour=tuple(value("tour") or ()),
            score=float(row["score"]),
            length=float(row["length"]),
            bound=value("bound"),
            runtime_s=float(row.get("runtime_s", 0.0)),
            cache=None if cache is None else tuple(cache),
        )


def results_frame(results: Iterable[Result]):
    """The results as a pandas ``DataFrame``, one row each: ``method``, the
    :data:`ROW_COLUMNS` (``tour`` and ``cache`` as lists of ids) and ``stats`` (a dict).

    ``frame.to_parquet(path)`` stores it (needs the ``parquet`` extra, pyarrow);
    :meth:`Result.from_row` reads a row back.
    """
    import pandas as pd

    rows = [{"method": r.method, **r.to_row(), "stats": dict(r.stats)} for r in results]
    return pd.DataFrame(rows, columns=["method", *ROW_COLUMNS, "stats"])


def canonical_direction(instance: Instance, tour: list[int]) -> list[int]:
    """A closed tour run in the direction whose index sequence is lexicographically
    smaller, if the other direction is as long (always, for symmetric times); a path as
    it is (its direction is fixed)."""
    if len(tour) < 4 or tour[0] != tour[-1]:
        return tour
    backward = tour[::-1]
    if backward >= tour:
        return tour
    there, back = instance.tour_length(tour), instance.tour_length(backward)
    if abs(there - back) > 1e-9 * max(1.0, abs(there)):
        return tour  # asymmetric times: the direction matters
    return backward


def _missing(value: Any) -> bool:
    return value is None or (isinstance(value, float) and np.isnan(value))


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    return value


def relative_gap(status: str, score: float, bound: float | None) -> float | None:
    """``(bound - score) / bound`` of a result: 0 when proven optimal (or the bound is 0),
    ``None`` without a bound or when infeasible."""
    if status == "optimal":
        return 0.0
    if bound is None or status == "infeasible":
        return None
    if bound <= 1e-9:
        return 0.0
    return max(0.0, (bound - score) / abs(bound))
