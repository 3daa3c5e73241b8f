"""Random instances of the paper's experiment (Section IV).

The paper draws locations "from a normal distribution restricted to [-1, 1]" (km) and scores
"from a normal distribution restricted to [0, 10]" without giving means or deviations; the
defaults here are coordinates N(0, 1) per axis and scores N(5, 2.5), all kept as parameters.

"Restricted" is read as a truncated normal, sampled by rejection (``restrict="resample"``, the
default): clipping instead (``restrict="clip"``) puts every out-of-range draw exactly on the
bound, so about 32 % of the coordinates at N(0, 1) land on the box's edges (10 % of the points
in its corners) and about 4.6 % of the scores are exactly 0 or 10.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from cachetraj.errors import InputError
from cachetraj.instance import Instance

#: Rejection sampling gives up below this acceptance probability (a mean far off the bounds).
_MIN_ACCEPTANCE = 1e-6


def paper_instance(
    n: int,
    budget_min: float,
    *,
    seed: int,
    speed_kmh: float = 70.0,
    coord_mean: float = 0.0,
    coord_std: float = 1.0,
    coord_bounds: Sequence[float] = (-1.0, 1.0),
    score_mean: float = 5.0,
    score_std: float = 2.5,
    score_bounds: Sequence[float] = (0.0, 10.0),
    restrict: str = "resample",
    name: str | None = None,
) -> Instance:
    """A random instance of the paper's model: a depot at (0, 0) and ``n`` scored locations.

    Parameters
    ----------
    n
        Number of locations *besides* the depot, so the instance has ``n + 1`` locations (the
        paper's "50 nodes" is ``n = 50``: 50 places to serve, and the depot).
    budget_min
        Flight-time budget ``D_max`` in minutes.
    seed
        Seed of :func:`numpy.random.default_rng`; the same arguments give the same instance.
    speed_kmh
        UAV speed; travel times are unrounded Euclidean km / speed, in minutes.
    coord_mean, coord_std, coord_bounds
        Normal distribution of each coordinate (km) and the interval it is restricted to.
    score_mean, score_std, score_bounds
        Normal distribution of the scores and the interval they are restricted to.
    restrict
        ``"resample"`` (truncated normal, by rejection) or ``"clip"`` (clip to the bounds).
    name
        Label of the instance; default ``paper-n<n>-seed<seed>``.

    Returns
    -------
    Instance
        Location 0 is the depot (id ``"depot"``, score 0, start and end of a closed tour);
        locations ``1..n`` have ids ``"L1"`` .. ``"Ln"``. Coordinates are drawn first (x then y
        of each location), then scores, from one generator.
    """
    n = _count(n, "n")
    if restrict not in ("resample", "clip"):
        raise InputError(f"must be 'resample' or 'clip', got {restrict!r}", field="restrict")
    seed = _count(seed, "seed")
    rng = np.random.default_rng(seed)
    coords = _restricted_normal(rng, (n, 2), coord_mean, coord_std, coord_bounds, restrict, "coord")
    scores = _restricted_normal(rng, n, score_mean, score_std, score_bounds, restrict, "score")
    return Instance.from_coordinates(
        np.vstack([np.zeros((1, 2)), coords]),
        np.concatenate([[0.0], scores]),
        budget=budget_min,
        speed_kmh=speed_kmh,
        start=0,
        ids=("depot", *(f"L{k}" for k in range(1, n + 1))),
        name=f"paper-n{n}-seed{seed}" if name is None else name,
    )


def _restricted_normal(
    rng: np.random.Generator,
    shape: int | tuple[int, ...],
    mean: float,
    std: float,
    bounds: Sequence[float],
    restrict: str,
    field: str,
) -> np.ndarray:
    """Normal draws restricted to ``bounds`` by rejection or by clipping."""
    low, high = _bounds(bounds, f"{field}_bounds")
    mean = _number(mean, f"{field}_mean")
    std = _number(std, f"{field}_std")
    if std < 0:
        raise InputError(f"must be non-negative, got {std!r}", field=f"{field}_std")
    values = rng.normal(mean, std, size=shape)
    if restrict == "clip":
        return np.clip(values, low, high)
    if _acceptance(mean, std, low, high) < _MIN_ACCEPTANCE:
        raise InputError(
            f"N({mean:g}, {std:g}) almost never falls in [{low:g}, {high:g}]; "
            "move the mean or use restrict = 'clip'",
            field=f"{field}_mean",
        )
    flat = values.reshape(-1)
    outside = np.flatnonzero((flat < low) | (flat > high))
    while outside.size:
        flat[outside] = rng.normal(mean, std, size=outside.size)
        outside = outside[(flat[outside] < low) | (flat[outside] > high)]
    return values


def _count(value: object, field: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
        raise InputError(f"must be a non-negative integer, got {value!r}", field=field)
    return int(value)


def _number(value: object, field: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(f"must be a number, got {value!r}", field=field) from None
    if not math.isfinite(number) or isinstance(value, bool):
        raise InputError(f"must be a finite number, got {value!r}", field=field)
    return number


def _bounds(bounds: Sequence[float], field: str) -> tuple[float, float]:
    if isinstance(bounds, str) or not isinstance(bounds, Sequence) or len(bounds) != 2:
        raise InputError(f"must be two numbers [low, high], got {bounds!r}", field=field)
    low, high = (_number(b, field) for b in bounds)
    if low > high:
        raise InputError(f"needs low <= high, got {bounds!r}", field=field)
    return low, high


def _acceptance(mean: float, std: float, low: float, high: float) -> float:
    """Probability that N(mean, std) falls in [low, high]."""
    if std == 0:
        return 1.0 if low <= mean <= high else 0.0

    def cdf(x: float) -> float:
        return 0.5 * (1.0 + math.erf((x - mean) / (std * math.sqrt(2.0))))

    return cdf(high) - cdf(low)
