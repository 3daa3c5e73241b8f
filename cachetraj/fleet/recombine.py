"""A pool of the tours a fleet search met, and the best disjoint choice of them per UAV.

Each UAV draws from one pool; UAVs that could fly each other's tours with the same scores
(identical UAVs without per-UAV scores) share it. :meth:`TourPool.combine` picks at most
one tour per UAV, pairwise disjoint in the locations they visit, of the highest summed score
-- the set-packing recombination of the team-orienteering heuristics (the tours of different
local optima put together) -- by a depth-first search over the pools sorted by score, cut
where even the best tour of every UAV still to choose cannot beat the best choice found.
It counts its nodes, not seconds, so that a search with a round limit stays reproducible.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

#: Most tours kept per pool (the lowest-scoring one makes room).
POOL_SIZE = 500
#: Most search nodes (tours tried) of one :meth:`TourPool.combine`.
NODES = 20_000


class TourPool:
    """Distinct tours per pool, each with its score and the set of locations it visits.

    Parameters
    ----------
    slots
        The pool of each UAV (UAVs with the same value share one pool).
    optional
        Mask of the locations that count for disjointness (the fleet's ends do not).
    """

    def __init__(self, slots: Sequence[int], optional: np.ndarray):
        self.slots = list(slots)
        self.optional = np.asarray(optional, dtype=bool)
        self.tours: dict[int, dict[int, tuple[float, np.ndarray]]] = {p: {} for p in self.slots}

    def add(self, uav: int, tour: np.ndarray, score: float) -> None:
        """Keep ``tour`` (instance indices) of ``uav`` worth ``score``, unless its pool holds
        a tour of the same locations already."""
        pool = self.tours[self.slots[uav]]
        visits = np.zeros(len(self.optional), dtype=bool)
        visits[tour] = True
        key = int.from_bytes(np.packbits(visits & self.optional).tobytes(), "big")
        if key in pool:
            return
        if len(pool) >= POOL_SIZE:
            worst = min(pool, key=lambda k: pool[k][0])
            if pool[worst][0] >= score:
                return
            del pool[worst]
        pool[key] = (float(score), np.array(tour))

    def combine(self, floor: float) -> tuple[float, list[np.ndarray | None]] | None:
        """The best choice of at most one tour per UAV, disjoint, worth more than ``floor``:
        ``(value, tour or None per UAV)``, or ``None`` if none was found within
        :data:`NODES` nodes."""
        slots = self.slots
        ranked = {
            p: sorted(((s, key, t) for key, (s, t) in pool.items()), key=lambda e: -e[0])
            for p, pool in self.tours.items()
        }
        top = [ranked[p][0][0] if ranked[p] else 0.0 for p in slots]
        rest = np.concatenate([np.cumsum(top[::-1])[::-1], [0.0]])  # best of the UAVs from k
        best: list = [floor, None]
        nodes = 0

        def dfs(k: int, used: int, value: float, chosen: list, first: int) -> bool:
            nonlocal nodes
            if k == len(slots):
                if value > best[0] + 1e-9:
                    best[0], best[1] = value, list(chosen)
                return True
            options = ranked[slots[k]]
            # UAVs sharing a pool take its tours in rising order (no permutation twice)
            start = first if k and slots[k - 1] == slots[k] else 0
            for index in range(start, len(options)):
                score, key, tour = options[index]
                if value + score + rest[k + 1] <= best[0] + 1e-9:
                    break  # sorted: no later tour of this pool does better
                if key & used:
                    continue
                nodes += 1
                if nodes > NODES:
                    return False
                chosen.append(tour)
                going = dfs(k + 1, used | key, value + score, chosen, index + 1)
                chosen.pop()
                if not going:
                    return False
            # this UAV flies no tour of the pool (nor do the later ones sharing it)
            if value + rest[k + 1] > best[0] + 1e-9:
                chosen.append(None)
                going = dfs(k + 1, used, value, chosen, len(options))
                chosen.pop()
                return going
            return True

        dfs(0, 0, 0.0, [], 0)
        if best[1] is None:
            return None
        return best[0], best[1]
