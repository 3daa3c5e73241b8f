"""The joint tour-and-cache model: the UTD model plus cache variables and linearised rewards.

Built on :func:`cachetraj.models.build_utd_model` (same ``x``, ``y``, constraints and
``subtour_cuts``, so every subtour-cut engine solves it unchanged), with:

* ``cached[f]`` binary: file ``f`` is on board;
* ``capacity_limit``: ``sum_f size_f cached[f] <= capacity``;
* ``served[i, f]`` in [0, 1], for the pairs with ``w_if = demand_i P[i, f] > 0`` at locations
  some tour can reach, with ``served[i, f] <= y[i]`` and ``served[i, f] <= cached[f]``;
* objective ``reward``: maximise ``sum w_if served[i, f]`` (the UTD ``objective`` is kept but
  deactivated).

Valid inequalities tighten the relaxation: ``served_capacity[i]``:
``sum_f size_f served[i, f] <= capacity * y[i]`` (the files served at ``i`` are on board, and
none is served unless ``i`` is visited).

``served`` may be continuous: its objective coefficient is positive and it is bounded only by
``y[i]`` and ``cached[f]``, so at an optimum ``served = min(y[i], cached[f])``, which is 0 or 1
once ``y`` and ``cached`` are integral. Start and end are always visited (their ``y`` is fixed
at 1), so their reward counts, as their score does in UTD; they need no ``served <= y`` row.
"""

from __future__ import annotations

import pyomo.environ as pyo

from cachetraj.caching.catalogue import Catalogue
from cachetraj.errors import InputError
from cachetraj.instance import Instance
from cachetraj.models import build_utd_model


def check_alignment(instance: Instance, catalogue: Catalogue) -> None:
    """Raise :class:`InputError` unless the catalogue's locations are the instance's."""
    if tuple(catalogue.locations) != tuple(instance.ids):
        raise InputError(
            "the catalogue's locations are not the instance's locations (same ids, same order)",
            source=catalogue.source,
            field="location",
        )


def build_caching_model(instance: Instance, catalogue: Catalogue) -> pyo.ConcreteModel:
    """Build the joint model of ``instance`` and ``catalogue`` (see the module docstring).

    Returns
    -------
    pyomo.environ.ConcreteModel
        The UTD model's components plus ``F`` (file indices), ``cached``, ``capacity_limit``
        (absent if every size is 0), ``SERVED`` (pairs), ``served``, ``served_visit``,
        ``served_cache``, ``served_capacity`` and the active objective ``reward``; plain
        attribute ``catalogue``.
    """
    check_alignment(instance, catalogue)
    m = build_utd_model(instance)
    m.catalogue = catalogue
    rows, cols, values = catalogue.nonzero_weights()
    weights = {(int(i), int(f)): float(w) for i, f, w in zip(rows, cols, values, strict=True)}
    fixed_visit = {instance.start, instance.end}
    pairs = [(i, f) for i, f in weights if not (m.y[i].fixed and m.y[i].value == 0)]
    m.F = pyo.Set(initialize=range(catalogue.n_files), ordered=True)
    m.cached = pyo.Var(m.F, domain=pyo.Binary)
    sized = [f for f in m.F if catalogue.sizes[f] > 0]
    if sized:  # files of size 0 always fit; with none sized the knapsack row would be constant
        m.capacity_limit = pyo.Constraint(
            expr=sum(float(catalogue.sizes[f]) * m.cached[f] for f in sized) <= catalogue.capacity
        )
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
    m.objective.deactivate()
    m.reward = pyo.Objective(
        expr=sum(weights[i, f] * m.served[i, f] for i, f in pairs), sense=pyo.maximize
    )
    return m
