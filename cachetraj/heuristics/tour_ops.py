"""Tour neighbourhoods on a dense travel-time matrix, each evaluated in one numpy pass.

A tour is an int array ``t`` of instance indices from start to end (``t[0] = t[-1]`` for a
closed tour); hop ``h`` is ``(t[h], t[h + 1])``. Each neighbourhood is priced whole in a
few vector operations on ``hops x hops`` or ``candidates x hops`` arrays instead of a Python
loop over pairs. The matrix need not be
symmetric: reversing a segment is priced with prefix sums of both directions.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from cachetraj.instance import BUDGET_TOL

#: Smallest length change that counts as an improvement (guards against float cycling).
EPS = 1e-9


@dataclass
class TourData:
    """The matrix and scores a search works on, plus facts derived once."""

    times: np.ndarray
    scores: np.ndarray
    budget: float
    symmetric: bool

    @classmethod
    def of(cls, times: np.ndarray, scores: np.ndarray, budget: float) -> TourData:
        """Wrap a matrix, noting whether it is symmetric (then reversals cost nothing)."""
        return cls(times, scores, budget, bool(np.allclose(times, times.T, rtol=0, atol=1e-12)))


def length(data: TourData, t: np.ndarray) -> float:
    """Total travel time of a tour."""
    return float(data.times[t[:-1], t[1:]].sum())


def _two_opt_deltas(data: TourData, t: np.ndarray, sub: np.ndarray) -> np.ndarray:
    # delta[i, j]: length change of reversing t[i + 1 : j + 1]; inf where j < i + 2
    hops = len(t) - 1
    w = np.diagonal(sub, 1)
    delta = sub[:-1, :-1] + sub[1:, 1:] - w[:, None] - w[None, :]
    if not data.symmetric:
        forward, backward = _prefix_sums(sub)
        delta += backward[None, :-1] - backward[1:, None]
        delta -= forward[None, :-1] - forward[1:, None]
    delta[~_upper(hops, 2)] = np.inf
    return delta


def apply_two_opt(t: np.ndarray, i: int, j: int) -> np.ndarray:
    """The tour with ``t[i + 1 : j + 1]`` reversed."""
    out = t.copy()
    out[i + 1 : j + 1] = t[i + 1 : j + 1][::-1]
    return out


def _or_opt_deltas(data: TourData, t: np.ndarray, sub: np.ndarray, max_segment: int):
    # (delta, size, reverse) per segment size and direction; delta[k, j]: length change
    # of moving t[k + 1 : k + 1 + size] between t[j] and t[j + 1] (inf where it overlaps)
    hops = len(t) - 1
    w = np.diagonal(sub, 1)
    if not data.symmetric:
        forward, backward = _prefix_sums(sub)
    for size in range(1, max_segment + 1):
        count = hops - size  # segments t[k + 1 : k + 1 + size], k = 0 .. count - 1
        if count < 1:
            break
        # removing the segment joins t[k] to t[k + size + 1]
        gain = w[:count] + w[size:hops] - np.diagonal(sub, size + 1)
        blocked = _band(count, hops, size)
        delta = sub[:hops, 1 : count + 1].T + sub[size:hops, 1:] - w[None, :] - gain[:, None]
        delta[blocked] = np.inf
        yield delta, size, False
        if size > 1:
            delta = sub[:hops, size:hops].T + sub[1 : count + 1, 1:] - w[None, :] - gain[:, None]
            if not data.symmetric:
                first = np.arange(1, count + 1)
                last = first + size - 1
                inner = (backward[last] - backward[first]) - (forward[last] - forward[first])
                delta += inner[:, None]
            delta[blocked] = np.inf
            yield delta, size, True


def apply_or_opt(t: np.ndarray, move: tuple) -> np.ndarray:
    """The tour after an Or-opt move ``(i, size, j, reverse)`` of :func:`improving_moves`."""
    i, size, j, reverse = move
    segment = t[i : i + size]
    if reverse:
        segment = segment[::-1]
    rest = np.concatenate((t[:i], t[i + size :]))
    # hop j of the old tour is hop j of ``rest`` if it lies before the segment, else j - size
    at = j + 1 if j < i else j + 1 - size
    return np.concatenate((rest[:at], segment, rest[at:]))


def shorten(
    data: TourData, t: np.ndarray, max_segment: int = 3, deadline: float = np.inf
) -> np.ndarray:
    """2-opt and Or-opt until neither shortens the tour (or the deadline).

    Each pass prices both neighbourhoods once and applies, best first, every improving
    move among the :data:`MOVES_PER_PASS` best of each kind that touches no hop another
    applied move touches; such moves do not interact, so their deltas add up.
    """
    while time.perf_counter() < deadline:
        moves = improving_moves(data, t, max_segment)
        if not moves:
            return t
        taken: list[tuple[int, int]] = []
        for _, low, high, move in moves:
            if all(high < a or low > b for a, b in taken):
                taken.append((low, high))
                t = apply_two_opt(t, *move) if len(move) == 2 else apply_or_opt(t, move)
    return t


#: Improving moves of each neighbourhood (and segment size) considered per shortening pass.
MOVES_PER_PASS = 6


def improving_moves(data: TourData, t: np.ndarray, max_segment: int = 3) -> list[tuple]:
    """Improving 2-opt and Or-opt moves, best first: ``(delta, first hop, last hop, move)``.

    ``move`` is ``(i, j)`` for :func:`apply_two_opt` or ``(i, size, j, reverse)`` for
    :func:`apply_or_opt`; a move changes only the hops ``first .. last`` and permutes the
    locations between them. At most :data:`MOVES_PER_PASS` per neighbourhood.
    """
    hops = len(t) - 1
    if hops < 3:
        return []
    sub = data.times[t][:, t]
    moves = []
    delta = _two_opt_deltas(data, t, sub)
    for flat in _smallest(delta):
        i, j = divmod(flat, hops)
        moves.append((float(delta[i, j]), i, j, (i, j)))
    for delta, size, reverse in _or_opt_deltas(data, t, sub, max_segment):
        for flat in _smallest(delta):
            k, j = divmod(flat, hops)
            low, high = min(j, k), max(j, k + size)
            moves.append((float(delta[k, j]), low, high, (k + 1, size, j, reverse)))
    moves.sort(key=lambda move: move[0])
    return moves


def _smallest(delta: np.ndarray) -> list[int]:
    # flat indices of the (at most MOVES_PER_PASS) most negative entries below -EPS
    flat = delta.ravel()
    if flat.min() >= -EPS:
        return []
    if flat.size > MOVES_PER_PASS:
        flat_index = np.argpartition(flat, MOVES_PER_PASS)[:MOVES_PER_PASS]
    else:
        flat_index = np.arange(flat.size)
    return [int(f) for f in flat_index if flat[f] < -EPS]


def insertion_costs(data: TourData, t: np.ndarray, candidates: np.ndarray) -> np.ndarray:
    """``cost[c, h]``: added time of inserting ``candidates[c]`` into hop ``h``."""
    times = data.times
    head, tail = t[:-1], t[1:]
    return times[head][:, candidates].T + times[candidates][:, tail] - times[head, tail][None, :]


def insert_greedily(
    data: TourData,
    t: np.ndarray,
    open_: np.ndarray,
    *,
    noise: float = 0.0,
    rng: np.random.Generator | None = None,
) -> tuple[np.ndarray, bool]:
    """Insert locations by best ratio score / added time (at its cheapest hop) while any fits.

    ``open_`` is a boolean mask of the locations that may be inserted (updated in place). With
    ``noise > 0`` each ratio is multiplied by a uniform factor in ``[1 - noise, 1 + noise]``
    (drawn from ``rng``), for diversification. Returns the tour and whether it changed.
    """
    candidates = np.flatnonzero(open_)
    if len(candidates) == 0:
        return t, False
    times = data.times
    slack = data.budget - length(data, t) + BUDGET_TOL
    cost = insertion_costs(data, t, candidates)
    scores = data.scores[candidates]
    changed = False
    while len(candidates):
        hop = cost.argmin(axis=1)
        cheapest = cost[np.arange(len(candidates)), hop]
        fits = cheapest <= slack
        if not fits.any():
            break
        ratio = scores / np.maximum(cheapest, EPS)
        ratio[cheapest <= EPS] = np.inf
        if noise > 0:
            ratio = ratio * rng.uniform(1 - noise, 1 + noise, len(ratio))
        ratio[~fits] = -np.inf
        c = int(ratio.argmax())
        node, h = int(candidates[c]), int(hop[c])
        a, b = t[h], t[h + 1]
        t = np.concatenate((t[: h + 1], [node], t[h + 1 :]))
        slack -= float(cheapest[c])
        open_[node] = False
        changed = True
        # only hop h changed: it became (a, node) and (node, b)
        keep = np.arange(len(candidates)) != c
        candidates, scores, cost = candidates[keep], scores[keep], cost[keep]
        left = times[a, candidates] + times[candidates, node] - times[a, node]
        right = times[node, candidates] + times[candidates, b] - times[node, b]
        cost = np.concatenate((cost[:, :h], left[:, None], right[:, None], cost[:, h + 1 :]), 1)
    return t, changed


def drop_until_fits(data: TourData, t: np.ndarray) -> np.ndarray:
    """Remove the location of lowest score per saved time until the tour fits the budget."""
    total = length(data, t)
    times, scores = data.times, data.scores
    while total > data.budget + BUDGET_TOL and len(t) > 2:
        before, inner, after = t[:-2], t[1:-1], t[2:]
        saved = times[before, inner] + times[inner, after] - times[before, after]
        p = int((scores[inner] / np.maximum(saved, EPS)).argmin())
        t = np.concatenate((t[: p + 1], t[p + 2 :]))
        total -= float(saved[p])
    return t


def best_swap(
    data: TourData, t: np.ndarray, open_: np.ndarray
) -> tuple[tuple[float, float], tuple[int, int, int]] | None:
    """Best exchange of a tour location for an open one that fits.

    A move improves if it raises the score, or keeps it and shortens the tour. Returns
    ``((score gain, length change), (position, node, hop))`` of the best one or ``None``:
    the location at ``position`` leaves, ``node`` enters hop ``hop`` of the tour without it
    (numbered as in the tour without it).
    """
    hops = len(t) - 1
    candidates = np.flatnonzero(open_)
    if hops < 2 or len(candidates) == 0:
        return None
    times, scores = data.times, data.scores
    total = length(data, t)
    positions = np.arange(1, hops)
    leaving = t[positions]
    before, after = t[positions - 1], t[positions + 1]
    w = times[t[:-1], t[1:]]
    saved = w[positions - 1] + w[positions] - times[before, after]  # per position
    cost = insertion_costs(data, t, candidates)  # c x hops
    # the cheapest hop not touching the leaving location: one of the three cheapest hops
    k = min(3, hops)
    top = np.argpartition(cost, k - 1, axis=1)[:, :k] if hops > k else np.argsort(cost, axis=1)
    top_cost = np.take_along_axis(cost, top, axis=1)  # c x k
    touching = (top[:, None, :] == positions[None, :, None] - 1) | (
        top[:, None, :] == positions[None, :, None]
    )  # c x positions x k
    masked = np.where(touching, np.inf, top_cost[:, None, :])
    choice = np.argmin(masked, axis=2)
    elsewhere = np.take_along_axis(masked, choice[..., None], axis=2)[..., 0]
    bridge = times[before][:, candidates].T + times[candidates][:, after]
    bridge = bridge - times[before, after][None, :]  # into the new hop (before, after)
    use_bridge = bridge < elsewhere
    added = np.where(use_bridge, bridge, elsewhere)
    change = added - saved[None, :]
    gain = scores[candidates][:, None] - scores[leaving][None, :]
    fits = total + change <= data.budget + BUDGET_TOL
    improving = fits & ((gain > EPS) | ((np.abs(gain) <= EPS) & (change < -EPS)))
    if not improving.any():
        return None
    # highest gain first, then the largest saving
    key = np.where(improving, gain, -np.inf)
    top_gain = key.max()
    tied = improving & (gain >= top_gain - EPS)
    c, p = np.unravel_index(np.argmin(np.where(tied, change, np.inf)), change.shape)
    position = int(positions[p])
    if use_bridge[c, p]:
        hop = position - 1
    else:
        hop = int(top[c, choice[c, p]])
        if hop > position:
            hop -= 1
    return (float(gain[c, p]), float(change[c, p])), (position, int(candidates[c]), hop)


def apply_swap(t: np.ndarray, move: tuple[int, int, int]) -> np.ndarray:
    """The tour after a :func:`best_swap` move."""
    position, node, hop = move
    rest = np.concatenate((t[:position], t[position + 1 :]))
    return np.concatenate((rest[: hop + 1], [node], rest[hop + 1 :]))


def _prefix_sums(sub: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    # cumulative hop times along the tour, forwards and against its direction
    forward = np.concatenate(([0.0], np.cumsum(np.diagonal(sub, 1))))
    backward = np.concatenate(([0.0], np.cumsum(np.diagonal(sub, -1))))
    return forward, backward


_UPPER: dict[tuple[int, int], np.ndarray] = {}
_BAND: dict[tuple[int, int, int], np.ndarray] = {}


def _band(count: int, hops: int, size: int) -> np.ndarray:
    # hops j touching segment k (t[k + 1 : k + 1 + size]): k <= j <= k + size
    key = (count, hops, size)
    if key not in _BAND:
        offset = np.arange(hops)[None, :] - np.arange(count)[:, None]
        _BAND[key] = (offset >= 0) & (offset <= size)
    return _BAND[key]


def _upper(size: int, k: int) -> np.ndarray:
    key = (size, k)
    if key not in _UPPER:
        _UPPER[key] = np.triu(np.ones((size, size), dtype=bool), k)
    return _UPPER[key]
