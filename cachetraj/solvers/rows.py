"""Every active row of a model, checked at the values its variables hold.

The engines' own subtour rows (``subtour_cuts``, ``budget_nogoods``) are left out: they hold
for every tour without a detached cycle, which the engines test directly.
"""

from __future__ import annotations

from collections.abc import Sequence

import pyomo.environ as pyo
from pyomo.core.expr.visitor import identify_variables

#: Relative tolerance of :func:`violated_rows` (at least absolute).
ROW_TOL = 1e-6

#: Constraint lists an engine fills with valid cuts; not checked.
ENGINE_ROWS = ("subtour_cuts", "budget_nogoods")


def model_rows(model: pyo.ConcreteModel) -> list:
    """The active constraints of ``model`` other than the engines' cut lists."""
    skip = [getattr(model, name) for name in ENGINE_ROWS if hasattr(model, name)]
    return [
        con
        for con in model.component_data_objects(pyo.Constraint, active=True, descend_into=True)
        if not any(con.parent_component() is block for block in skip)
    ]


def violated_rows(rows: Sequence, *, tolerance: float = ROW_TOL) -> list[str]:
    """Names of the ``rows`` their variables' values violate (a variable without a value
    violates its rows)."""
    bad = []
    for con in rows:
        body = pyo.value(con.body, exception=False)
        if body is None:
            bad.append(con.name)
            continue
        for side, sign in ((con.lower, 1.0), (con.upper, -1.0)):
            if side is None:
                continue
            limit = float(pyo.value(side))
            if sign * (body - limit) < -tolerance * max(1.0, abs(limit)):
                bad.append(con.name)
                break
    return bad


def tour_determined(model: pyo.ConcreteModel, rows: Sequence) -> bool:
    """Whether a tour's arcs and visits fix every variable of ``rows`` and of the active
    objective (no variables of the analyst's own beside ``x`` and ``y``)."""
    tour_vars = {id(v) for v in model.x.values()} | {id(v) for v in model.y.values()}
    objectives = model.component_data_objects(pyo.Objective, active=True, descend_into=True)
    expressions = [con.body for con in rows] + [obj.expr for obj in objectives]
    return all(
        id(var) in tour_vars or var.fixed
        for expr in expressions
        for var in identify_variables(expr, include_fixed=False)
    )


def set_tour(model: pyo.ConcreteModel, tour: Sequence[int]) -> None:
    """Give ``x`` and the free ``y`` the values of ``tour`` (instance indices)."""
    used = set(zip(tour, tour[1:], strict=False))
    for arc in model.A:
        model.x[arc].set_value(1.0 if arc in used else 0.0)
    visited = set(tour)
    for i in model.N:
        if not model.y[i].fixed:
            model.y[i].set_value(1.0 if i in visited else 0.0)


def objective_value(model: pyo.ConcreteModel) -> float:
    """The active objective at the variables' values."""
    (objective,) = model.component_data_objects(pyo.Objective, active=True, descend_into=True)
    return float(pyo.value(objective))
