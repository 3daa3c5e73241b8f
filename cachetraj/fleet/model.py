"""The fleet (Team Orienteering) model: one UTD model per UAV, linked, as a Pyomo model.

Built on :func:`cachetraj.models.utd.build_utd_model`, the single definition of a tour: UAV
``k``'s tour is the sub-block ``model.uav[k]`` (attribute ``uav{k}``), the UTD model of its
single-UAV instance (:meth:`Fleet.instance_of`: its start, end and budget at its speed), with
its arc variables ``x`` and visit variables ``y``, its flow and budget rows, and its own empty
``subtour_cuts`` that the engine's per-UAV subtour handlers fill. Across the UAVs:

* ``visit_once[i]``: ``sum_k y[k, i] = z[i]`` for each optional location (no UAV's start or
  end), with a binary ``z[i]``: whether the fleet visits ``i`` at all (branched on first);
* ``objective``: ``sum_k sum_i score[i] y[k, i]`` over the optional locations, plus the
  (constant) scores of the starts and ends, each once; the blocks' own objectives are off;
* ``incompatible`` (optional, valid inequalities): ``y[k, i] + y[k, j] <= 1`` for two
  locations that no tour of UAV ``k`` visits together (both orders over its budget);
* ``symmetry``: between interchangeable UAVs ``k < l`` of a group (same budget, start, end,
  speed, capacity), the collected scores are ordered, ``score . y[k] >= score . y[l]``;
  with ``symmetry="lowest"`` instead, the lowest-index optional location a UAV visits orders
  them (``y[l, i] <= sum_{j < i} y[k, j]``, an orbitope-like rule; ties on an empty tour are
  allowed as ``y[l, i] = 0``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pyomo.environ as pyo

from cachetraj.errors import InputError
from cachetraj.fleet.fleet import Fleet
from cachetraj.instance import Instance
from cachetraj.models.utd import build_utd_model
from cachetraj.solvers.conflicts import conflict_matrix

SYMMETRY = ("score", "lowest", "none")


def build_fleet_model(
    instance: Instance,
    fleet: Fleet,
    *,
    symmetry: str = "lowest",
    prune: bool = True,
    incompatible: bool = True,
    blocks: list[pyo.ConcreteModel] | None = None,
    objective: Callable[[pyo.ConcreteModel], Any] | None = None,
) -> pyo.ConcreteModel:
    """Build the fleet model of ``instance`` for ``fleet`` (see the module's description).

    Returns
    -------
    pyomo.environ.ConcreteModel
        With ``blocks`` (the UAVs' UTD sub-models, in the fleet's order), ``optional``,
        ``visit_once``, ``symmetry`` (a ConstraintList), ``objective``; plain attributes
        ``instance`` and ``fleet``.

    ``blocks`` and ``objective`` let a model that extends the UTD model per UAV (the
    co-design model: :func:`cachetraj.caching.model.build_caching_model` per UAV) be linked
    the same way: ``blocks`` are the UAVs' models, their own objectives already deactivated
    (``None``: the UTD models), and ``objective`` a function ``(model) -> expression`` of
    the fleet objective (``None``: the summed scores).
    """
    if symmetry not in SYMMETRY:
        raise InputError(
            f"unknown symmetry rule {symmetry!r}; choose one of {', '.join(SYMMETRY)}",
            field="symmetry",
        )
    m = pyo.ConcreteModel(name=f"fleet {instance.name}".strip())
    m.instance, m.fleet = instance, fleet
    objective_of = objective
    if blocks is None:
        blocks = []
        for k in range(fleet.size):
            block = build_utd_model(fleet.instance_of(instance, k), prune=prune)
            block.objective.deactivate()
            blocks.append(block)
    for k, block in enumerate(blocks):
        m.add_component(f"uav{k}", block)
    m.blocks = blocks
    m.conflicts = uav_conflicts(instance, fleet)
    m.incompatible = pyo.ConstraintList()
    if incompatible:
        for conflicts, block in zip(m.conflicts, blocks, strict=True):
            for i, j in incompatible_pairs(conflicts, block):
                m.incompatible.add(block.y[i] + block.y[j] <= 1)
    optional = [int(i) for i in fleet.optional(instance)]
    m.optional = pyo.Set(initialize=optional, ordered=True)
    scores = instance.scores

    # z[i]: whether any UAV visits i (branched on first: it has no symmetry)
    m.z = pyo.Var(m.optional, domain=pyo.Binary)

    def once(m, i):
        visits = [b.y[i] for b in blocks if not b.y[i].fixed or pyo.value(b.y[i]) > 0.5]
        if not visits:
            m.z[i].fix(0)
            return pyo.Constraint.Skip
        return sum(visits) == m.z[i]

    m.visit_once = pyo.Constraint(m.optional, rule=once)
    m.symmetry = pyo.ConstraintList()
    for group in fleet.identical_groups():
        for k, later in zip(group, group[1:], strict=False):
            first, second = blocks[k], blocks[later]
            if symmetry == "score":
                m.symmetry.add(
                    sum(scores[i] * first.y[i] for i in optional)
                    >= sum(scores[i] * second.y[i] for i in optional)
                )
            elif symmetry == "lowest":
                for position, i in enumerate(optional):
                    if second.y[i].fixed:
                        continue
                    earlier = sum(first.y[j] for j in optional[: position + 1])
                    m.symmetry.add(second.y[i] <= earlier)
    if objective_of is None:
        collected = sum(float(scores[i]) * b.y[i] for b in blocks for i in optional)
        expression = collected + fleet.fixed_score(instance)
    else:
        expression = objective_of(m)
    m.objective = pyo.Objective(expr=expression, sense=pyo.maximize)
    return m


def uav_conflicts(instance: Instance, fleet: Fleet) -> list:
    """Each UAV's :func:`~cachetraj.solvers.conflicts.conflict_matrix` on its own instance
    (one matrix per group of interchangeable UAVs, shared by the group)."""
    matrices: list = [None] * fleet.size
    for group in fleet.identical_groups():
        matrix = conflict_matrix(fleet.instance_of(instance, group[0]))
        for k in group:
            matrices[k] = matrix
    return matrices


def incompatible_pairs(conflicts, block: pyo.ConcreteModel) -> list[tuple[int, int]]:
    """Pairs of free visits ``i < j`` of a UAV's ``block`` that no tour of that UAV holds
    together, by its :func:`uav_conflicts` matrix (shortest times, which a tour's legs can
    only exceed)."""
    free = [i for i in block.N if not block.y[i].fixed]
    return [(i, j) for a, i in enumerate(free) for j in free[a + 1 :] if conflicts[i, j]]


def tours_from_model(model: pyo.ConcreteModel) -> list[list[int]]:
    """Each UAV's tour (instance indices) from the values loaded into the model."""
    from cachetraj.models.utd import tour_from_values

    return [
        tour_from_values(block, {arc: pyo.value(block.x[arc]) for arc in block.A})
        for block in model.blocks
    ]
