"""Pyomo model -> SCIP model, generically: the Pyomo model stays the one definition.

Every active constraint and the active objective are read with
:func:`pyomo.repn.generate_standard_repn`; fixed variables enter as constants. Nothing here
knows about tours: the branch-and-cut engine adds its subtour handler on top, through the map
from Pyomo variables to SCIP variables.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import pyomo.environ as pyo
from pyomo.common.collections import ComponentMap
from pyomo.repn import generate_standard_repn
from pyscipopt import Model, quicksum
from pyscipopt.scip import ExprCons


@dataclass
class Translation:
    """A SCIP model built from a Pyomo model.

    Attributes
    ----------
    scip
        The SCIP model (not yet solved).
    variables
        Pyomo variable -> SCIP variable, for every unfixed variable the model uses.
    objective_constant
        Constant part of the objective (fixed variables, constants), left out of SCIP.
    maximize
        Whether the Pyomo objective is maximised.
    infeasible
        A constraint whose variables are all fixed is violated: the model has no solution.
    largest_side
        Largest absolute finite constraint side (SCIP's feasibility test is relative to it).
    complete
        Every constraint was translated (``False``: the deadline came first; the SCIP model
        is then partial and must not be solved).
    """

    scip: Model
    variables: ComponentMap
    objective_constant: float
    maximize: bool
    infeasible: bool = False
    largest_side: float = 0.0
    complete: bool = True

    def scip_var(self, var):
        """The SCIP variable of a Pyomo variable, or ``None`` if it is fixed."""
        return None if var.fixed else self.variables[var]


def translate(
    model: pyo.ConcreteModel, *, tolerance: float = 1e-9, deadline: float | None = None
) -> Translation:
    """Build a SCIP model with the variables, constraints and objective of ``model``.

    Parameters
    ----------
    model
        A linear (mixed-integer) Pyomo model with exactly one active objective.
    tolerance
        Slack allowed when a constraint over fixed variables only is checked.
    deadline
        ``time.perf_counter()`` value at which the translation stops, partial
        (``complete=False``); ``None``: none.

    Raises
    ------
    ValueError
        If a constraint or the objective is not linear, or there is not one active objective.
    """
    scip = Model(model.name or "pyomo")
    variables = ComponentMap()
    translation = Translation(scip, variables, 0.0, True)

    def linear(expr, what: str):
        repn = generate_standard_repn(expr, compute_values=True, quadratic=False)
        if not repn.is_linear():
            raise ValueError(f"{what} is not linear")
        terms = []
        for var, coef in zip(repn.linear_vars, repn.linear_coefs, strict=True):
            if coef == 0:
                continue
            if var not in variables:
                variables[var] = _add_variable(scip, var)
            terms.append((variables[var], float(coef)))
        return terms, float(pyo.value(repn.constant))

    for count, con in enumerate(
        model.component_data_objects(pyo.Constraint, active=True, descend_into=True)
    ):
        if deadline is not None and count % 64 == 0 and time.perf_counter() >= deadline:
            translation.complete = False
            return translation
        terms, constant = linear(con.body, f"constraint {con.name}")
        lower = None if con.lower is None else float(pyo.value(con.lower)) - constant
        upper = None if con.upper is None else float(pyo.value(con.upper)) - constant
        if not terms:
            too_low = lower is not None and lower > tolerance
            too_high = upper is not None and upper < -tolerance
            translation.infeasible |= too_low or too_high
            continue
        for side in (lower, upper):
            if side is not None:
                translation.largest_side = max(translation.largest_side, abs(side))
        add_linear(scip, terms, lower, upper, name=con.name)

    objectives = list(model.component_data_objects(pyo.Objective, active=True, descend_into=True))
    if len(objectives) != 1:
        raise ValueError(f"the model needs one active objective, it has {len(objectives)}")
    (objective,) = objectives
    terms, constant = linear(objective.expr, f"objective {objective.name}")
    translation.objective_constant = constant
    translation.maximize = objective.sense == pyo.maximize
    scip.setObjective(
        quicksum(coef * var for var, coef in terms),
        sense="maximize" if translation.maximize else "minimize",
    )
    return translation


def add_linear(
    scip: Model,
    terms: list[tuple[Any, float]],
    lower: float | None,
    upper: float | None,
    **options: Any,
):
    """Add the row ``lower <= sum coef var <= upper`` (``terms``: ``(SCIP variable, coef)``,
    at least one; a side ``None``: none) with ``addCons`` ``options``; the constraint.

    The row is created on its first term and completed coefficient by coefficient: building
    a pyscipopt expression of the whole sum first took 3-4 times as long (a subtour cut of
    5 000 arcs: 5 ms against 1.4 ms), seconds over the rows of a 300-node model.
    """
    (first, coef), rest = terms[0], terms[1:]
    constraint = scip.addCons(ExprCons(coef * first, lhs=lower, rhs=upper), **options)
    for var, coef in rest:
        scip.addCoefLinear(constraint, var, coef)
    return constraint


def _add_variable(scip: Model, var):
    if var.is_binary():
        vtype = "B"
    elif var.is_integer():
        vtype = "I"
    else:
        vtype = "C"
    lb = None if var.lb is None else float(var.lb)
    ub = None if var.ub is None else float(var.ub)
    return scip.addVar(name=var.name, vtype=vtype, lb=lb, ub=ub)
