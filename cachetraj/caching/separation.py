"""Reward cuts of the joint model's location form: the pair form's relaxation, row by row.

In the location form (:func:`~cachetraj.caching.model.build_caching_model`, ``rewards =
"location"``) location ``i`` earns ``reward_at[i]``, bounded by ``rho_i y[i]`` and by
``sum_f w_if cached[f]``: exact at integer points, but weaker at fractional ones than the
pair form, whose ``served[i, f] <= min(y[i], cached[f])`` with
``sum_f size_f served[i, f] <= capacity y[i]`` make the reward at ``i`` a fractional
knapsack. That knapsack's LP dual is a valid row at every point: with ``mu`` the ratio of
its critical file (0 when the capacity is not binding) and ``beta_f = max(0, w_if - mu
size_f)``,

    reward_at[i] <= mu capacity y[i] + sum_{f in T} beta_f cached[f]
                    + (sum_{f not in T} beta_f) y[i]

for any set ``T`` of files (``served[i, f] <= cached[f]`` for those in ``T``,
``<= y[i]`` for the others). Taking ``T = {f : cached[f] < y[i]}`` at an LP point gives the
pair form's bound at that point, so separating these rows gives the location form the pair
form's bound with ``n + F`` columns instead of ``n F``.
"""

from __future__ import annotations

import numpy as np

from cachetraj.caching.catalogue import Catalogue


class RewardCuts:
    """Separation of the reward cuts of one catalogue (see the module docstring).

    Parameters
    ----------
    catalogue
        The catalogue.
    locations
        Location indices that have a ``reward_at`` variable, in the model's order.

    Notes
    -----
    A separated row is returned over positions of the point vector the caller builds:
    ``[reward_at[i] for i in locations] + [y[i] for i in locations] + [cached[f] for f]``.
    """

    def __init__(self, catalogue: Catalogue, locations: list[int]):
        self.capacity = catalogue.capacity
        self.n_locations = len(locations)
        self.files: list[np.ndarray] = []  # per location: its files by falling value per size
        self.values: list[np.ndarray] = []
        self.sizes: list[np.ndarray] = []
        rows, cols, weights = catalogue.nonzero_weights()
        for i in locations:
            mine = rows == i
            files, w = cols[mine], weights[mine]
            s = catalogue.sizes[files]
            with np.errstate(divide="ignore"):  # size 0: infinite ratio, first, rightly
                order = np.argsort(-(w / s), kind="stable")
            self.files.append(files[order])
            self.values.append(w[order])
            self.sizes.append(s[order])

    def separate(
        self, reward: np.ndarray, visit: np.ndarray, cached: np.ndarray, tolerance: float
    ) -> list[tuple[int, float, np.ndarray, np.ndarray]]:
        """Violated reward cuts at a point.

        Parameters
        ----------
        reward, visit
            ``reward_at[i]`` and ``y[i]`` per location, in the order of ``locations``.
        cached
            ``cached[f]`` per file.
        tolerance
            Smallest violation worth a row.

        Returns
        -------
        list of (k, y_coef, files, file_coefs)
            The row ``reward_at[i_k] <= y_coef y[i_k] + sum file_coefs cached[files]`` for the
            ``k``-th location.
        """
        found = []
        for k in range(self.n_locations):
            y = float(visit[k])
            files, w, s = self.files[k], self.values[k], self.sizes[k]
            c = cached[files]
            bound = np.minimum(c, y)
            load = np.cumsum(s * bound)
            room = self.capacity * y
            over = np.flatnonzero(load > room + 1e-12)
            mu = float(w[over[0]] / s[over[0]]) if len(over) else 0.0
            beta = np.maximum(0.0, w - mu * s)
            value = mu * room + float(beta @ bound)
            if reward[k] <= value + tolerance:
                continue
            by_cache = (c < y) & (beta > 0)
            y_coef = mu * self.capacity + float(beta[~by_cache].sum())
            found.append((k, y_coef, files[by_cache], beta[by_cache]))
        return found


class RewardSeparator:
    """The reward cuts of a location-form joint model, as rows over its variables.

    Implements the engines' separator interface
    (:class:`cachetraj.solvers.branch_and_cut.RowSeparator`): ``variables`` are
    ``reward_at[i]`` and ``y[i]`` for the model's reward locations, then ``cached[f]``.
    """

    def __init__(self, model, tolerance: float = 1e-6):
        locations = list(model.L)
        self.cuts = RewardCuts(model.catalogue, locations)
        self.n = len(locations)
        self.variables = (
            [model.reward_at[i] for i in locations]
            + [model.y[i] for i in locations]
            + [model.cached[f] for f in model.F]
        )
        self.tolerance = tolerance

    def separate(self, values: np.ndarray):
        """Violated reward cuts ``reward_at[i] - y_coef y[i] - sum beta_f cached[f] <= 0``."""
        n = self.n
        found = self.cuts.separate(values[:n], values[n : 2 * n], values[2 * n :], self.tolerance)
        for k, y_coef, files, coefs in found:
            positions = [k, n + k, *(2 * n + files).tolist()]
            yield positions, [1.0, -y_coef, *(-coefs).tolist()], 0.0
