"""Tour neighbourhoods on a dense travel-time matrix, compiled (:mod:`cachetraj.jit`).

A tour lives in an int64 buffer ``t`` with room for every location plus one; its first ``m``
entries run from start to end (``t[0] == t[m - 1]`` for a closed tour) and hop ``h`` is
``(t[h], t[h + 1])``. The functions change ``t`` in place and return the new ``m``. The
matrix need not be symmetric: reversing a segment is priced with the reversed hops.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cachetraj.jit import jit, jit_inline, now, uniform

#: Smallest length change that counts as an improvement (guards against float cycling).
EPS = 1e-9


@dataclass
class TourData:
    """The matrix and scores a search works on, plus facts derived once."""

    times: np.ndarray
    scores: np.ndarray
    budget: float
    symmetric: bool
    #: ``near[i]``: the :data:`NEIGHBOURS` locations nearest to ``i``, nearest first.
    near: np.ndarray

    @classmethod
    def of(cls, times: np.ndarray, scores: np.ndarray, budget: float) -> TourData:
        """Wrap a matrix (as contiguous floats), noting whether it is symmetric.

        Both arrays are handed on read-only (an instance's are): numba compiles one machine
        code per array type, and a writable one would compile a second search.
        """
        times, scores = (_read_only(values) for values in (times, scores))
        symmetric = bool(np.allclose(times, times.T, rtol=0, atol=1e-12))
        return cls(times, scores, float(budget), symmetric, nearest(times))

    def problem(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        """``(times, near, scores, symmetric)``: what the compiled search is handed."""
        return self.times, self.near, self.scores, self.symmetric


def _read_only(values: np.ndarray) -> np.ndarray:
    array = np.ascontiguousarray(values, dtype=np.float64)
    if array.flags.writeable:
        array = array.copy()
        array.setflags(write=False)
    return array


#: Length of the neighbour lists that 2-opt, Or-opt and insertion try their moves along.
NEIGHBOURS = 12
#: Tours of at most this many hops price a location with no tour neighbour at every hop.
SCAN_ALL = 4 * NEIGHBOURS


def nearest(times: np.ndarray, k: int = NEIGHBOURS) -> np.ndarray:
    """The ``k`` locations nearest to each one (both directions' times summed), nearest first."""
    n = len(times)
    k = min(k, n - 1)
    both = times + times.T
    np.fill_diagonal(both, np.inf)
    if k < n - 1:
        part = np.argpartition(both, k, axis=1)[:, :k]
    else:
        part = np.tile(np.arange(n), (n, 1))[~np.eye(n, dtype=bool)].reshape(n, n - 1)
    order = np.argsort(np.take_along_axis(both, part, axis=1), axis=1, kind="stable")
    return np.ascontiguousarray(np.take_along_axis(part, order, axis=1), dtype=np.int64)


def buffer(t: np.ndarray, n: int) -> np.ndarray:
    """A tour buffer for ``n`` locations holding tour ``t``."""
    out = np.zeros(n + 1, dtype=np.int64)
    out[: len(t)] = t
    return out


@jit
def length(times, t, m):
    """Total travel time of the tour ``t[:m]``."""
    total = 0.0
    for h in range(m - 1):
        total += times[t[h], t[h + 1]]
    return total


@jit
def score(scores, t, m):
    """Score of the tour ``t[:m]`` (the start of a closed tour counted once)."""
    last = m - 1 if t[0] == t[m - 1] else m
    total = 0.0
    for p in range(last):
        total += scores[t[p]]
    return total


@jit
def _reverse(t, first, last):
    while first < last:
        t[first], t[last] = t[last], t[first]
        first += 1
        last -= 1


@jit
def two_opt_sweep(times, t, m, symmetric):
    """Apply every improving 2-opt move met in one sweep (first improvement); any applied?

    Reversing ``t[i + 1 .. j]`` replaces hops ``i`` and ``j`` by ``(t[i], t[j])`` and
    ``(t[i + 1], t[j + 1])``; on an asymmetric matrix the hops between change direction.
    """
    improved = False
    i = 0
    while i < m - 3:
        a, b = t[i], t[i + 1]
        inner = 0.0
        moved = False
        for j in range(i + 2, m - 1):
            c, d = t[j], t[j + 1]
            if not symmetric:
                inner += times[c, t[j - 1]] - times[t[j - 1], c]
            if times[a, c] + times[b, d] - times[a, b] - times[c, d] + inner < -EPS:
                _reverse(t, i + 1, j)
                improved = moved = True
                break
        if not moved:
            i += 1
    return improved


@jit
def _reversal(times, t, first, last):
    # length change of running t[first .. last] backwards (its inner hops only)
    change = 0.0
    for h in range(first, last):
        change += times[t[h + 1], t[h]] - times[t[h], t[h + 1]]
    return change


@jit
def move_segment(t, m, p, size, q, reverse, scratch):
    """Move ``t[p : p + size]`` (reversed if ``reverse``) into hop ``q`` (old numbering)."""
    k = 0
    for h in range(m):
        if p <= h < p + size:
            continue
        scratch[k] = t[h]
        k += 1
        if h == q:
            for s in range(size):
                scratch[k] = t[p + size - 1 - s] if reverse else t[p + s]
                k += 1
    t[:m] = scratch[:m]


@jit
def _near_dirty(near, t, m, dirty):
    # the tour locations with a neighbour (near lists) at either end of a hop with a dirty
    # end: the segments that end at no such location have no move to try
    beside = np.zeros(len(dirty), np.bool_)
    for h in range(m - 1):
        if dirty[t[h]] or dirty[t[h + 1]]:
            beside[t[h]] = beside[t[h + 1]] = True
    found = np.zeros(len(dirty), np.bool_)
    for p in range(m):
        v = t[p]
        for r in range(near.shape[1]):
            if beside[near[v, r]]:
                found[v] = True
                break
    return found


@jit
def or_opt_sweep(times, near, t, m, symmetric, max_segment, scratch, dirty):
    """Move each segment of up to ``max_segment`` locations to its best other hop, if shorter.

    Segments are tried in both directions, at the hops next to the locations on the
    neighbour lists ``near`` of their two ends. Only moves that involve a ``dirty``
    location are tried: a segment with a dirty location in it or next to it goes to any
    of those hops, any other segment only to those with a dirty end. The ends of every
    applied move become dirty. Returns whether any move was applied.
    """
    improved = False
    candidates = np.empty(4 * near.shape[1], np.int64)
    pos = _positions(t, m, len(near))
    near_dirty = _near_dirty(near, t, m, dirty)
    for size in range(1, max_segment + 1):
        p = 1
        while p + size <= m - 1:
            touched = False
            for k in range(p - 1, p + size + 1):
                touched = touched or dirty[t[k]]
            f, last = t[p], t[p + size - 1]
            if not (touched or near_dirty[f] or near_dirty[last]):
                p += 1
                continue  # no hop near the segment has a dirty end
            before, after = t[p - 1], t[p + size]
            gain = times[before, f] + times[last, after] - times[before, after]
            turned = 0.0 if symmetric or size == 1 else _reversal(times, t, p, p + size - 1)
            best, best_q, best_reverse = -EPS, -1, False
            tried = near_hops(near, t, m, pos, f, candidates)
            tried = near_hops(near, t, m, pos, last, candidates, tried)
            for r in range(tried):
                q = candidates[r]
                if p - 1 <= q <= p + size - 1:
                    continue
                x, y = t[q], t[q + 1]
                if not (touched or dirty[x] or dirty[y]):
                    continue
                forward = times[x, f] + times[last, y] - times[x, y] - gain
                if forward < best:
                    best, best_q, best_reverse = forward, q, False
                if size > 1:
                    backward = times[x, last] + times[f, y] - times[x, y] + turned - gain
                    if backward < best:
                        best, best_q, best_reverse = backward, q, True
            if best_q >= 0:
                for v in (before, after, f, last, t[best_q], t[best_q + 1]):
                    dirty[v] = True
                move_segment(t, m, p, size, best_q, best_reverse, scratch)
                pos = _positions(t, m, len(near))
                near_dirty = _near_dirty(near, t, m, dirty)
                improved = True
            else:
                p += 1
    return improved


@jit
def _positions(t, m, n):
    # position of each tour location (the start of a closed tour at 0), -1 off the tour
    pos = np.full(n, -1, np.int64)
    for h in range(m - 1, -1, -1):
        pos[t[h]] = h
    return pos


@jit
def _reverse_marked(t, low, high, dirty):
    # the 2-opt move on hops low and high, marking the ends of the two new hops
    _reverse(t, low + 1, high)
    for v in (t[low], t[low + 1], t[high], t[high + 1]):
        dirty[v] = True


@jit
def _succ_hop(pos, m, c):
    # the hop leaving c, or -1 (the end of a path)
    return pos[c] if pos[c] <= m - 2 else -1


@jit
def _pred_hop(pos, m, c, closed):
    # the hop entering c (the last one for the start of a closed tour), or -1
    if pos[c] >= 1:
        return pos[c] - 1
    return m - 2 if closed else -1


@jit
def two_opt_near(times, near, t, m, dirty):
    """Improving 2-opt moves along the neighbour lists (symmetric matrix); any applied?

    A move joining ``a`` to ``c`` and their successors (or predecessors) improves only if
    one new hop is shorter than the hop it replaces at its end, so each location tries the
    neighbours nearer than its own successor or predecessor; with lists of every location
    this finds every improving move. The four ends of every applied move become dirty.
    """
    closed = t[0] == t[m - 1]
    pos = _positions(t, m, len(near))
    improved = False
    i = 0
    while i < m - 1:
        a = t[i]
        hs = i
        hp = _pred_hop(pos, m, a, closed)
        moved = False
        for k in range(near.shape[1]):
            c = near[a, k]
            if pos[c] < 0:
                continue
            ac = times[a, c]
            succ_gain = times[a, t[hs + 1]] - ac
            pred_gain = times[t[hp], a] - ac if hp >= 0 else -1.0
            if succ_gain <= 0 and pred_gain <= 0:
                break
            if succ_gain > 0:
                hc = _succ_hop(pos, m, c)
                if hc >= 0 and abs(hc - hs) >= 2:
                    delta = times[t[hs + 1], t[hc + 1]] - times[c, t[hc + 1]] - succ_gain
                    if delta < -EPS:
                        _reverse_marked(t, min(hs, hc), max(hs, hc), dirty)
                        moved = True
                        break
            if pred_gain > 0:
                hc = _pred_hop(pos, m, c, closed)
                if hc >= 0 and abs(hc - hp) >= 2:
                    delta = times[t[hp], t[hc]] - times[t[hc], c] - pred_gain
                    if delta < -EPS:
                        _reverse_marked(t, min(hp, hc), max(hp, hc), dirty)
                        moved = True
                        break
        if moved:
            improved = True
            pos = _positions(t, m, len(near))
        else:
            i += 1
    return improved


@jit
def workspace(n):
    """Buffers :func:`shorten` needs for ``n`` locations: a scratch tour, and the tour
    neighbours of each location in the last local optimum (none yet)."""
    return np.zeros(n + 1, dtype=np.int64), np.full((n, 2), -1, dtype=np.int64)


@jit
def _tour_neighbours(t, m, p, closed):
    # (predecessor, successor) of the location at position p, -1 past the ends of a path
    pred = t[p - 1] if p > 0 else (t[m - 2] if closed else -1)
    return pred, (t[p + 1] if p < m - 1 else -1)


@jit
def _mark_changed(t, m, links, dirty):
    # dirty: the locations whose tour neighbours are not those of the last local optimum
    closed = t[0] == t[m - 1]
    for p in range(m - 1 if closed else m):
        pred, succ = _tour_neighbours(t, m, p, closed)
        a, b = links[t[p], 0], links[t[p], 1]
        if not ((a == pred and b == succ) or (a == succ and b == pred)):
            dirty[t[p]] = True


@jit
def _remember(t, m, links):
    closed = t[0] == t[m - 1]
    links[:] = -1
    for p in range(m - 1 if closed else m):
        links[t[p], 0], links[t[p], 1] = _tour_neighbours(t, m, p, closed)


@jit
def shorten(times, near, t, m, symmetric, work, deadline):
    """2-opt and Or-opt (segments of 1 to 3) until neither shortens the tour (or the deadline).

    2-opt tries its moves along the neighbour lists ``near`` (every pair of hops on an
    asymmetric matrix, where a reversal changes the length of every hop between). Or-opt
    moves a segment next to its ends' neighbours, and tries only moves that involve a
    location whose tour neighbours differ
    from those in the last local optimum this ``work`` (:func:`workspace`) saw: on a
    symmetric matrix every other move has the length change it had there, where it did not
    improve. So a tour changed in a few places is re-optimised at the cost of those places.
    """
    scratch, links = work
    dirty = np.zeros(len(near), np.bool_)
    if symmetric:
        _mark_changed(t, m, links, dirty)
    else:
        dirty[:] = True
    while now() < deadline:
        if symmetric:
            while two_opt_near(times, near, t, m, dirty):
                pass
        else:
            while two_opt_sweep(times, t, m, symmetric):
                pass
        if not or_opt_sweep(times, near, t, m, symmetric, 3, scratch, dirty):
            _remember(t, m, links)
            return


@jit
def detour(times, a, c, b):
    """Time added by visiting ``c`` between ``a`` and ``b`` (saved by leaving it out)."""
    return times[a, c] + times[c, b] - times[a, b]


@jit
def cheapest_hop(times, t, m, c):
    """``(added time, hop)`` of inserting ``c`` at its cheapest hop (the first of equals)."""
    best, hop = np.inf, -1
    for h in range(m - 1):
        cost = detour(times, t[h], c, t[h + 1])
        if cost < best:
            best, hop = cost, h
    return best, hop


@jit_inline
def near_hops(near, t, m, pos, c, out, count=0):
    """The hops next to the tour locations among ``near[c]``, into ``out[count:]``; the
    new count.

    A hop may come twice; ``pos`` is :func:`positions` of the tour. (The loop is written
    out: a call per neighbour that writes ``out`` costs more than the whole loop.)
    """
    closed = t[0] == t[m - 1]
    for r in range(near.shape[1]):
        p = pos[near[c, r]]
        if p < 0:
            continue
        if p >= 1:
            out[count] = p - 1
            count += 1
        elif closed:
            out[count] = m - 2  # the hop back into the start of a closed tour
            count += 1
        if p <= m - 2:
            out[count] = p
            count += 1
    return count


@jit
def cheapest_near_hop(times, near, t, m, pos, c, out):
    """:func:`cheapest_hop` among the hops next to ``c``'s tour neighbours (``near[c]``).

    If none of them is on the tour: every hop of a tour of at most :data:`SCAN_ALL` hops,
    else ``(inf, -1)`` (a location that far from a long tour waits until the tour comes
    near). With neighbour lists of every location this is :func:`cheapest_hop` (ties to
    the first hop). ``out`` is scratch of ``2 * near.shape[1]`` entries.
    """
    count = near_hops(near, t, m, pos, c, out)
    if count == 0:
        return cheapest_hop(times, t, m, c) if m - 1 <= SCAN_ALL else (np.inf, -1)
    best, hop = np.inf, -1
    for r in range(count):
        h = out[r]
        cost = detour(times, t[h], c, t[h + 1])
        if cost < best or (cost == best and h < hop):
            best, hop = cost, h
    return best, hop


@jit
def positions(t, m, n):
    """Position of each location on the tour ``t[:m]`` (a closed tour's start at 0), or -1."""
    return _positions(t, m, n)


@jit
def _shift_positions(t, m, first, pos):
    # positions from first on after an insertion at first (a closed tour's start stays 0)
    last = m - 1 if t[0] == t[m - 1] else m
    for s in range(first, last):
        pos[t[s]] = s


@jit
def insert_greedily(times, near, scores, t, m, open_, slack, noise, state):
    """Insert locations by best ratio score / added time while any fits in ``slack``.

    ``open_`` marks the locations that may enter (updated in place). Each is priced at
    its cheapest hop next to its neighbours (:func:`cheapest_near_hop`). With
    ``noise > 0`` each ratio is multiplied by a uniform factor in
    ``[1 - noise, 1 + noise]``. Only the split hop is re-priced after an insertion.
    Returns ``(m, whether it changed)``.
    """
    n = len(scores)
    candidates = np.empty(n, np.int64)
    cost = np.empty(n)
    hop = np.empty(n, np.int64)
    scratch = np.empty(2 * near.shape[1], np.int64)
    pos = _positions(t, m, n)
    u = 0
    for c in range(n):
        if open_[c]:
            candidates[u] = c
            cost[u], hop[u] = cheapest_near_hop(times, near, t, m, pos, c, scratch)
            u += 1
    changed = False
    while u > 0:
        pick, best = -1, -np.inf
        for k in range(u):
            if hop[k] >= 0 and cost[k] <= slack:
                ratio = np.inf if cost[k] <= EPS else scores[candidates[k]] / cost[k]
                if noise > 0:
                    ratio *= 1 - noise + 2 * noise * uniform(state)
                if ratio > best:
                    pick, best = k, ratio
        if pick < 0:
            break
        node, h = candidates[pick], hop[pick]
        slack -= cost[pick]
        m = insert_at(t, m, h, node)
        _shift_positions(t, m, h + 1, pos)
        open_[node] = False
        changed = True
        # candidates stay in their order: ties keep going to the first candidate
        for k in range(pick, u - 1):
            candidates[k], cost[k], hop[k] = candidates[k + 1], cost[k + 1], hop[k + 1]
        u -= 1
        a, b = t[h], t[h + 2]
        for k in range(u):
            c = candidates[k]
            if hop[k] == h:
                cost[k], hop[k] = cheapest_near_hop(times, near, t, m, pos, c, scratch)
                continue
            if hop[k] > h:
                hop[k] += 1
            left = detour(times, a, c, node)
            if left < cost[k] or (left == cost[k] and h < hop[k]):
                cost[k], hop[k] = left, h
            right = detour(times, node, c, b)
            if right < cost[k] or (right == cost[k] and h + 1 < hop[k]):
                cost[k], hop[k] = right, h + 1
    return m, changed


@jit
def insert_at(t, m, h, node):
    """Insert ``node`` into hop ``h``; returns the new ``m``."""
    for s in range(m, h + 1, -1):
        t[s] = t[s - 1]
    t[h + 1] = node
    return m + 1


@jit
def remove_at(t, m, p):
    """Remove the location at position ``p``; returns the new ``m``."""
    for s in range(p, m - 1):
        t[s] = t[s + 1]
    return m - 1


@jit
def drop_until_fits(times, scores, t, m, budget):
    """Remove the location of lowest score per saved time until the tour fits ``budget``."""
    total = length(times, t, m)
    while total > budget and m > 2:
        worst, at, freed = np.inf, -1, 0.0
        for p in range(1, m - 1):
            saved = detour(times, t[p - 1], t[p], t[p + 1])
            ratio = scores[t[p]] / max(saved, EPS)
            if ratio < worst:
                worst, at, freed = ratio, p, saved
        if at < 0:
            break
        m = remove_at(t, m, at)
        total -= freed
    return m


@jit
def drop_cheapest_stretch(times, scores, t, m, budget):
    """Remove the run of consecutive locations of least score whose shortcut fits ``budget``.

    Of the runs whose removal brings the tour within ``budget``, the one that loses the
    least score (the first of equals); the tour is unchanged if it fits already or no run
    makes it fit. Scores are not negative, so for each first location the shortest run
    that fits loses the least: a scan of the first locations, each ended at its first
    fitting run.
    """
    lengths = np.zeros(m)  # along the tour, to each position
    gathered = np.zeros(m)  # score of the locations after the start, up to each position
    for h in range(1, m):
        lengths[h] = lengths[h - 1] + times[t[h - 1], t[h]]
        gathered[h] = gathered[h - 1] + scores[t[h]]
    excess = lengths[m - 1] - budget
    if excess <= 0:
        return m
    least, first, last = np.inf, -1, -1
    for a in range(1, m - 1):
        for b in range(a, m - 1):
            if lengths[b + 1] - lengths[a - 1] - times[t[a - 1], t[b + 1]] >= excess:
                lost = gathered[b] - gathered[a - 1]
                if lost < least:
                    least, first, last = lost, a, b
                break
    if first < 0:
        return m
    size = last - first + 1
    for p in range(first, m - size):
        t[p] = t[p + size]
    return m - size


@jit
def _three_cheapest(times, near, t, m, pos, c, scratch, top_cost, top_hop):
    # the three cheapest distinct hops for c among those next to its tour neighbours
    # (every hop if none is on the tour): one of them does not touch a leaving location
    count = near_hops(near, t, m, pos, c, scratch)
    full = count == 0 and m - 1 <= SCAN_ALL
    top_cost[:] = np.inf
    top_hop[:] = -1
    for r in range(m - 1 if full else count):
        h = r if full else scratch[r]
        if h == top_hop[0] or h == top_hop[1] or h == top_hop[2]:
            continue
        cost = detour(times, t[h], c, t[h + 1])
        if cost < top_cost[2]:
            k = 2
            while k > 0 and cost < top_cost[k - 1]:
                top_cost[k], top_hop[k] = top_cost[k - 1], top_hop[k - 1]
                k -= 1
            top_cost[k], top_hop[k] = cost, h


@jit
def best_swap(times, near, scores, t, m, open_, budget):
    """Best exchange of a tour location for an open one that fits ``budget``.

    A move improves if it raises the score, or keeps it and shortens the tour; the highest
    gain wins, then the largest saving. The entering location goes where the leaving one
    was, or into one of its three cheapest hops next to its neighbours (``near``).
    Returns ``(found, position, node, hop, gain, change)``: the location at ``position``
    leaves and ``node`` enters hop ``hop`` of the tour without it (numbered as in that
    tour).

    A location entering at one of its hops costs at least the cheapest, so it fits only
    where the leaving location saves that much less the slack: the leaving locations are
    scanned by saved time, largest first, until none can fit, and those next to the
    entering one's neighbours are tried in its place. With lists of every location this is
    every exchange.
    """
    hops = m - 1
    if hops < 2:
        return False, 0, 0, 0, 0.0, 0.0
    slack = budget - length(times, t, m)
    closed = t[0] == t[m - 1]
    saved = np.empty(m)
    for p in range(1, m - 1):
        saved[p] = detour(times, t[p - 1], t[p], t[p + 1])
    order = np.argsort(-saved[1 : m - 1], kind="mergesort") + 1
    pos = _positions(t, m, len(scores))
    scratch = np.empty(2 * near.shape[1], np.int64)
    tried = np.empty(m + 2 * near.shape[1], np.int64)
    top_cost = np.empty(3)
    top_hop = np.empty(3, np.int64)
    found, best_gain, best_change = False, -np.inf, np.inf
    position, node, hop = 0, 0, 0
    for c in range(len(scores)):
        if not open_[c]:
            continue
        _three_cheapest(times, near, t, m, pos, c, scratch, top_cost, top_hop)
        if top_hop[0] < 0:
            continue  # far from a long tour (see cheapest_near_hop)
        # the leaving locations to try: those that save enough, then those beside c's
        # neighbours (where c may take their place)
        count = 0
        for r in range(m - 2):
            if saved[order[r]] < top_cost[0] - slack - EPS:
                break  # it and every later one save too little
            tried[count] = order[r]
            count += 1
        for r in range(near.shape[1]):
            q = pos[near[c, r]]
            if q < 0:
                continue
            if q >= 2:
                tried[count] = q - 1
                count += 1
            if q + 1 <= m - 2:
                tried[count] = q + 1
                count += 1
            if closed and q == 0:
                tried[count] = m - 2
                count += 1
        for r in range(count):
            p = tried[r]
            gain = scores[c] - scores[t[p]]
            if gain < best_gain - EPS or gain < -EPS:
                continue
            # c goes where the leaving one was, or into the cheapest of its three hops
            # that does not touch it (numbered as in the tour without it)
            added, into = np.inf, -1
            for k in range(3):
                if top_hop[k] >= 0 and top_hop[k] != p - 1 and top_hop[k] != p:
                    added, into = top_cost[k], top_hop[k]
                    if into > p:
                        into -= 1
                    break
            bridge = detour(times, t[p - 1], c, t[p + 1])
            if bridge < added:
                added, into = bridge, p - 1
            change = added - saved[p]
            if change > slack or not (gain > EPS or change < -EPS):
                continue
            if gain > best_gain + EPS or change < best_change:
                found, best_gain, best_change = True, gain, change
                position, node, hop = p, c, into
    return found, position, node, hop, best_gain, best_change


@jit
def apply_swap(t, m, position, node, hop):
    """The tour after a :func:`best_swap` move (``m`` is unchanged)."""
    insert_at(t, remove_at(t, m, position), hop, node)
