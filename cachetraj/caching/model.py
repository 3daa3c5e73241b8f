"""The joint tour-and-cache model: the UTD model plus cache variables and linearised rewards.

Built on :func:`cachetraj.models.build_utd_model` (same ``x``, ``y``, constraints and
``subtour_cuts``, so every subtour-cut engine solves it unchanged), with ``cached[f]``
binary (file ``f`` is on board) and ``capacity_limit``: ``sum_f size_f cached[f] <=
capacity``. The reward ``sum_{i visited} sum_{f cached} w_if`` (``w_if = demand_i P[i, f]``)
is linearised in one of two forms, both exact at integer points:

``rewards="location"`` (default)
    ``reward_at[i]`` in ``[0, rho_i]`` per location some tour can reach, where ``rho_i`` is
    the best reward any cache earns at ``i`` (an exact knapsack), with
    ``reward_visit[i]``: ``reward_at[i] <= rho_i y[i]`` and ``reward_cache[i]``:
    ``reward_at[i] <= sum_f w_if cached[f]``; objective ``reward = sum reward_at[i]``.
    ``n + F`` columns. Its relaxation is weaker than the pair form's until the engine adds
    the reward cuts of :mod:`cachetraj.caching.separation` (the branch-and-cut engine
    separates them at every LP point, which gives it the pair form's bound).
``rewards="pairs"``
    ``served[i, f]`` in [0, 1] for the pairs with ``w_if > 0`` at reachable locations, with
    ``served[i, f] <= y[i]``, ``served[i, f] <= cached[f]`` and ``served_capacity[i]``:
    ``sum_f size_f served[i, f] <= capacity * y[i]``; objective ``reward = sum w_if
    served[i, f]``. ``n F`` columns and twice as many rows: the form of the first
    releases, kept for comparison.

``served`` and ``reward_at`` may be continuous: their objective coefficients are positive
and they are bounded above only, so at an optimum they equal the reward the integral ``y``
and ``cached`` give. Start and end are always visited (their ``y`` is fixed at 1), so their
reward counts, as their score does in UTD. The UTD ``objective`` is kept but deactivated.

Delivery time
    With a link rate in the catalogue (:attr:`Catalogue.has_delivery`) a visited location
    receives every cached file it requests, which takes ``tau_if`` budget units
    (:attr:`Catalogue.delivery_minutes` times :func:`~cachetraj.caching.delivery.per_minute`:
    1 for minutes, the hover energy for Wh), and ``budget_limit`` pays it: in the pair form
    through ``served``, with ``served_lower``: ``served[i, f] >= cached[f] + y[i] - 1`` for
    the pairs with ``tau_if > 0`` (pairs of ``w_if = 0`` take no time: they request
    nothing); in the location form through ``delivery[i] >= 0`` with ``delivery_due[i]``:
    ``delivery[i] >= sum_f tau_if cached[f] - M_i (1 - y[i])``, ``M_i`` the most any cache
    within the capacity takes at ``i`` (an exact knapsack on ``tau_i``). Both are exact at
    integer points. Dominance between files ignores delivery time, so it is refused then.
    Without a rate no component is added: the model is the one without delivery time.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import pyomo.environ as pyo

from cachetraj.caching.catalogue import Catalogue, check_alignment
from cachetraj.caching.delivery import per_minute
from cachetraj.caching.dominance import file_dominance
from cachetraj.caching.knapsack import best_cache
from cachetraj.errors import InputError
from cachetraj.instance import Instance
from cachetraj.models import build_utd_model
from cachetraj.models.utd import MODEL_SLACK, require_departure

#: Reward linearisations of :func:`build_caching_model`.
REWARD_FORMS = ("location", "pairs")


def build_caching_model(
    instance: Instance,
    catalogue: Catalogue,
    *,
    rewards: Literal["location", "pairs"] = "location",
    dominance: bool = False,
    formulation: str = "lazy",
    leave_start: bool = False,
) -> pyo.ConcreteModel:
    """Build the joint model of ``instance`` and ``catalogue`` (see the module docstring).

    Parameters
    ----------
    instance, catalogue
        The problem; the catalogue's locations are the instance's.
    rewards
        ``location`` (per-location reward variables, the engines' default) or ``pairs``
        (per location-and-file variables).
    dominance
        With the location form: fix ``cached`` at 0 for files no optimal cache needs and
        add ``dominance`` rows ``cached[f] <= cached[g]``
        (:mod:`cachetraj.caching.dominance`); they keep an optimal solution, not all.
    formulation
        Subtour elimination of the underlying UTD model, passed to
        :func:`~cachetraj.models.build_utd_model`: ``"lazy"`` (the default; cuts added by an
        engine, so a plain ``SolverFactory`` solve is only a bound) or ``"flow"`` (complete:
        any MILP solver solves the model as it is).
    leave_start
        On a closed tour with a location its flights can reach, and without delivery time,
        make ``start_once`` an equality: the tour leaves its start. Valid
        there (rewards are not negative, so going out to that location and back is as good
        as staying) and stronger: with the start left by ``a < 1`` the LP visits a fraction
        ``a`` of a tour ``1 / a`` times as long and caches ``1 / a`` times as many files at
        ``a`` each (the cache row is not scaled with the tour). On the caching grid's point
        of 50 locations x 20 files, half the catalogue, a third of the locations within the
        budget and locality 1 (seed 2; ``benchmarks/bench_caching_bounds.py``'s LP), the
        pair form's root LP bound 86.3 -> 84.7 (optimum 66.5). Off by default: a fleet's
        UAVs may rightly stay home.

    Returns
    -------
    pyomo.environ.ConcreteModel
        The UTD model's components plus ``F`` (file indices), ``cached``, ``capacity_limit``
        (absent if every size is 0), the reward form's components and the active objective
        ``reward``; plain attributes ``catalogue``, ``rewards`` and, with dominance,
        ``file_dominance``. With delivery time (a catalogue with a link rate) also
        ``served_lower`` (pair form) or ``D``, ``delivery``, ``delivery_due`` (location form),
        ``budget_limit`` paying them, and the plain attribute ``tau`` (budget units per
        location-file pair).
    """
    if rewards not in REWARD_FORMS:
        choices = ", ".join(REWARD_FORMS)
        raise InputError(f"unknown reward form {rewards!r}; choose {choices}", field="rewards")
    check_alignment(instance, catalogue)
    if dominance and catalogue.has_delivery:
        raise InputError(
            "dominance between files does not account for delivery time; solve without it",
            field="dominance",
        )
    m = build_utd_model(instance, formulation=formulation)
    m.catalogue = catalogue
    m.rewards = rewards
    m.F = pyo.Set(initialize=range(catalogue.n_files), ordered=True)
    m.cached = pyo.Var(m.F, domain=pyo.Binary)
    sized = [f for f in m.F if catalogue.sizes[f] > 0]
    if sized:  # files of size 0 always fit; with none sized the knapsack row would be constant
        m.capacity_limit = pyo.Constraint(
            expr=sum(float(catalogue.sizes[f]) * m.cached[f] for f in sized) <= catalogue.capacity
        )
    rows, cols, weights = catalogue.nonzero_weights()
    live = np.array([not (m.y[int(i)].fixed and m.y[int(i)].value == 0) for i in rows], bool)
    rows, cols, weights = rows[live], cols[live], weights[live]
    if rewards == "location":
        _location_rewards(m, catalogue, rows, cols, weights)
        if dominance:
            _dominance(m, catalogue)
    else:
        _pair_rewards(m, catalogue, rows, cols, weights)
    if catalogue.has_delivery:
        _delivery(m, catalogue, rows, cols)
    elif leave_start:
        require_departure(m)
    m.objective.deactivate()
    return m


def _location_rewards(m, catalogue: Catalogue, rows, cols, weights) -> None:
    fixed_visit = {m.start, m.end}
    locations = sorted(set(rows.tolist()))
    files_at = {i: (cols[rows == i], weights[rows == i]) for i in locations}
    best = {}
    for i in locations:
        files, w = files_at[i]
        chosen = best_cache(w, catalogue.sizes[files], catalogue.capacity)
        best[i] = float(w[chosen].sum())
    m.L = pyo.Set(initialize=locations, ordered=True)
    m.reward_at = pyo.Var(m.L, bounds=lambda m, i: (0.0, best[i]))
    m.reward_visit = pyo.Constraint(
        m.L,
        rule=lambda m, i: (
            pyo.Constraint.Skip if i in fixed_visit else m.reward_at[i] <= best[i] * m.y[i]
        ),
    )

    def cache_rule(m, i):
        files, w = files_at[i]
        expr = sum(float(v) * m.cached[int(f)] for f, v in zip(files, w, strict=True))
        return m.reward_at[i] <= expr

    m.reward_cache = pyo.Constraint(m.L, rule=cache_rule)
    m.reward = pyo.Objective(expr=sum(m.reward_at[i] for i in m.L), sense=pyo.maximize)


def _dominance(m, catalogue: Catalogue) -> None:
    reduction = file_dominance(catalogue, np.array(list(m.L), dtype=np.int64))
    m.file_dominance = reduction
    for f in reduction.excluded:
        m.cached[f].fix(0)
    m.dominance = pyo.Constraint(
        range(len(reduction.rows)),
        rule=lambda m, k: m.cached[reduction.rows[k][0]] <= m.cached[reduction.rows[k][1]],
    )


def _pair_rewards(m, catalogue: Catalogue, rows, cols, weights) -> None:
    fixed_visit = {m.start, m.end}
    pairs = list(zip(rows.tolist(), cols.tolist(), strict=True))
    weight = dict(zip(pairs, weights.tolist(), strict=True))
    m.SERVED = pyo.Set(initialize=pairs, dimen=2, ordered=True)
    m.served = pyo.Var(m.SERVED, bounds=(0.0, 1.0))
    m.served_visit = pyo.Constraint(
        m.SERVED,
        rule=lambda m, i, f: pyo.Constraint.Skip if i in fixed_visit else m.served[i, f] <= m.y[i],
    )
    m.served_cache = pyo.Constraint(m.SERVED, rule=lambda m, i, f: m.served[i, f] <= m.cached[f])
    by_location: dict[int, list[int]] = {}
    for i, f in pairs:
        if catalogue.sizes[f] > 0:
            by_location.setdefault(i, []).append(f)

    def served_capacity_rule(m, i):
        if sum(catalogue.sizes[f] for f in by_location[i]) <= catalogue.capacity:
            return pyo.Constraint.Skip  # all of i's files fit: the row is implied
        load = sum(float(catalogue.sizes[f]) * m.served[i, f] for f in by_location[i])
        return load <= catalogue.capacity * m.y[i]

    m.served_capacity = pyo.Constraint(sorted(by_location), rule=served_capacity_rule)
    m.reward = pyo.Objective(
        expr=sum(weight[i, f] * m.served[i, f] for i, f in pairs), sense=pyo.maximize
    )


def _delivery(m, catalogue: Catalogue, rows, cols) -> None:
    """The delivery time of the cached files in ``budget_limit`` (module docstring)."""
    rate = per_minute(m.instance)
    minutes = catalogue.delivery_minutes
    taus = np.array([rate * float(minutes[i, f]) for i, f in zip(rows, cols, strict=True)])
    timed = taus > 0
    rows, cols, taus = rows[timed], cols[timed], taus[timed]
    if not len(taus):
        return
    m.tau = {(int(i), int(f)): float(t) for i, f, t in zip(rows, cols, taus, strict=True)}
    if m.rewards == "pairs":
        m.served_lower = pyo.Constraint(
            sorted(m.tau), rule=lambda m, i, f: m.served[i, f] >= m.cached[f] + m.y[i] - 1
        )
        due = sum(t * m.served[i, f] for (i, f), t in m.tau.items())
    else:
        files_at: dict[int, list[int]] = {}
        for i, f in m.tau:
            files_at.setdefault(i, []).append(f)
        most = {}
        for i, files in files_at.items():
            t = np.array([m.tau[i, f] for f in files])
            chosen = best_cache(t, catalogue.sizes[files], catalogue.capacity)
            most[i] = float(t[chosen].sum())
        m.D = pyo.Set(initialize=sorted(files_at), ordered=True)
        m.delivery = pyo.Var(m.D, bounds=lambda m, i: (0.0, most[i]))

        def due_rule(m, i):
            load = sum(m.tau[i, f] * m.cached[f] for f in files_at[i])
            return m.delivery[i] >= load - most[i] * (1 - m.y[i])

        m.delivery_due = pyo.Constraint(m.D, rule=due_rule)
        due = sum(m.delivery[i] for i in m.D)
    # rebuilt rather than edited: without arcs the UTD row is skipped (a constant sum)
    length = sum(m.d[a] * m.x[a] for a in m.A)
    m.del_component(m.budget_limit)
    m.budget_limit = pyo.Constraint(expr=length + due <= m.instance.budget + MODEL_SLACK)


def start_values(
    model: pyo.ConcreteModel, tour: list[int], cache: list[int]
) -> list[tuple[pyo.Var, float]]:
    """Values of the cache and reward variables for ``tour`` with ``cache`` (file indices),
    to complete a MIP start of the tour (with the model's dominance reductions, the tour's
    best cache that obeys them, of the same reward)."""
    if getattr(model, "file_dominance", None) is not None:
        cache = model.file_dominance.canonical(model.catalogue, tour)
    visited, on_board = set(tour), set(cache)
    values = [(model.cached[f], float(f in on_board)) for f in model.F]
    if hasattr(model, "delivery"):
        load = dict.fromkeys(model.D, 0.0)
        for (i, f), t in model.tau.items():
            if i in visited and f in on_board:
                load[i] += t
        # clipped: the same sum in another order may pass the bound by round-off
        values += [(model.delivery[i], min(load[i], model.delivery[i].ub)) for i in model.D]
    if model.rewards == "pairs":
        for i, f in model.SERVED:
            values.append((model.served[i, f], float(i in visited and f in on_board)))
    else:
        rewards = model.catalogue.location_rewards(sorted(on_board))
        for i in model.L:
            # clipped: the same sum in another order may pass rho_i by round-off
            value = min(float(rewards[i]), model.reward_at[i].ub) if i in visited else 0.0
            values.append((model.reward_at[i], value))
    return values
