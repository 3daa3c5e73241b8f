"""Conflict cliques: locations that no tour within the budget visits together.

Two optional locations ``i`` and ``j`` conflict when every tour through both is longer than
the budget: ``min(to[i] + d(i, j) + back[j], to[j] + d(j, i) + back[i]) > budget``, with
``to`` and ``back`` the shortest times from the start and to the end and ``d`` the shortest
times between locations (which a tour's legs can only exceed). A set of pairwise
conflicting locations (a clique of the conflict graph) is visited once at most:
``sum y[k] <= 1``. Tours never break these rows, but LP points do: with a small budget
the LP visits many far-apart locations a little each. On gr202-gen4-15 (OPLib, a budget
of 15 % of the tour through all) the root LP with every subtour cut bounds 2 129 against
the optimum 1 071; with the cliques, 1 494.

Kept on plain data (an instance in, a boolean matrix and index lists out), like the subtour
separation, so that the root LP and SCIP's separator cut with the same routines.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from scipy.sparse.csgraph import csgraph_from_dense, floyd_warshall

from cachetraj.instance import BUDGET_TOL, Instance
from cachetraj.paths import detours

#: Most locations whose all-pairs shortest times are computed (Floyd-Warshall, 0.7 s at
#: 1 000): beyond it no conflicts are looked for.
MAX_LOCATIONS = 1500


def conflict_matrix(instance: Instance, candidates: np.ndarray | None = None) -> np.ndarray:
    """Which pairs of optional locations no tour within the budget visits together.

    Parameters
    ----------
    instance
        The instance.
    candidates
        Mask of the locations to consider (default: every location some tour can visit);
        the start and the end are never in a conflict.

    Returns
    -------
    numpy.ndarray
        Symmetric boolean ``n x n`` matrix, ``True`` at conflicting pairs (all ``False``
        beyond :data:`MAX_LOCATIONS` candidates).
    """
    n = instance.n
    conflicts = np.zeros((n, n), dtype=bool)
    to, back = detours(instance)
    limit = instance.budget + BUDGET_TOL
    ok = (to + back <= limit) if candidates is None else np.asarray(candidates, dtype=bool)
    ok = ok.copy()
    ok[[instance.start, instance.end]] = False
    members = np.flatnonzero(ok)
    if len(members) < 2 or len(members) > MAX_LOCATIONS:
        return conflicts
    times = instance.times[np.ix_(members, members)]
    to, back = to[members], back[members]

    def too_long(between: np.ndarray) -> np.ndarray:
        once = to[:, None] + between + back[None, :]  # i before j
        return np.minimum(once, once.T) > limit

    # the direct times bound the shortest ones from above: no pair conflicts by them, none
    # conflicts at all (and the all-pairs search is not needed)
    if not too_long(times).any():
        return conflicts
    # zero times are arcs (co-located points), not missing ones
    graph = csgraph_from_dense(times, null_value=np.inf)
    pair = too_long(floyd_warshall(graph, directed=True))
    np.fill_diagonal(pair, False)
    conflicts[np.ix_(members, members)] = pair
    return conflicts


def violated_cliques(
    y: np.ndarray, conflicts: np.ndarray, *, tolerance: float = 0.05
) -> list[list[int]]:
    """Cliques of the conflict graph whose visits sum to more than ``1 + tolerance`` at ``y``.

    Each location with a positive visit (most first) seeds a clique, grown greedily by the
    largest visits among the locations that conflict with all its members, then made
    maximal by the remaining ones (the cut is then as strong as it can be elsewhere too).

    Parameters
    ----------
    y
        Visit values at an LP point (one per location).
    conflicts
        :func:`conflict_matrix`.
    tolerance
        Smallest violation worth a cut.

    Returns
    -------
    list of list of int
        Distinct cliques (location indices, sorted).
    """
    y = np.clip(np.asarray(y, dtype=float), 0.0, 1.0)
    # a clique through i sums to y[i] + its neighbours' visits at most
    reach = y + conflicts @ y
    seeds = np.flatnonzero((y > 1e-6) & (reach > 1.0 + tolerance))
    found: dict[tuple[int, ...], None] = {}
    degree = conflicts.sum(axis=1)
    for i in seeds[np.argsort(-y[seeds], kind="stable")].tolist():
        clique, common = [i], conflicts[i].copy()
        while True:  # the largest visit among the common neighbours first
            weights = np.where(common, y, -1.0)
            j = int(np.argmax(weights))
            if weights[j] <= 1e-6:
                break
            clique.append(j)
            common &= conflicts[j]
        if y[clique].sum() <= 1.0 + tolerance:
            continue
        while common.any():  # then maximal, by the most conflicts
            j = int(np.argmax(np.where(common, degree, -1)))
            clique.append(j)
            common &= conflicts[j]
        found.setdefault(tuple(sorted(clique)), None)
    return [list(clique) for clique in found]


class ConflictCliques:
    """Clique rows ``sum y[k] <= 1`` of a UTD-structured model, separated at LP points (a
    :class:`~cachetraj.solvers.branch_and_cut.RowSeparator`).

    Parameters
    ----------
    model
        A UTD-structured Pyomo model (``y`` over ``N``), or a UAV's block of one.
    conflicts
        :func:`conflict_matrix` of the instance the block's tour is of.
    tolerance
        Smallest violation worth a cut.
    """

    def __init__(self, model: Any, conflicts: np.ndarray, *, tolerance: float = 0.05):
        locations = list(model.N)
        self.variables = [model.y[k] for k in locations]
        self.conflicts = conflicts[np.ix_(locations, locations)]
        self.tolerance = tolerance

    def separate(
        self, values: np.ndarray
    ) -> Iterable[tuple[Sequence[int], Sequence[float], float]]:
        """Violated clique rows at the visit ``values``."""
        for clique in violated_cliques(values, self.conflicts, tolerance=self.tolerance):
            yield clique, [1.0] * len(clique), 1.0
