"""The contract of the model-level exact engines, in code.

An engine (:func:`cachetraj.solvers.branch_and_cut.solve_model`,
:func:`cachetraj.solvers.highs_loop.solve_model_by_cuts`) takes a *UTD-structured model*
(the components :data:`cachetraj.models.utd.UTD_COMPONENTS`, checked on entry by
:func:`cachetraj.models.utd.check_utd_model`), which may add its own variables, constraints
and objective (the caching model does), and returns an :class:`EngineOutcome`. Both engines
and the method front ends keep the best tour within the budget in an :class:`Incumbent` and
call a bound met within :data:`PROVEN` a proof.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

from cachetraj.instance import Instance

#: Relative objective-to-bound distance accepted as a proof of optimality.
PROVEN = 1e-6

EngineStatus = Literal["optimal", "feasible", "time_limit", "infeasible"]


def proven(bound: float, value: float) -> bool:
    """Whether ``bound`` is within :data:`PROVEN` (relative, at least absolute) of ``value``."""
    return bound - value <= PROVEN * max(1.0, abs(value))


@dataclass(frozen=True)
class EngineOutcome:
    """What a model-level engine found.

    Parameters
    ----------
    status
        ``optimal`` (proven), ``feasible`` (a tour, not proven), ``time_limit`` (stopped by
        the limit) or ``infeasible`` (the model has no solution).
    tour
        The engine's tour (instance indices, start to end), or ``None``.
    objective
        Its objective value (the model's sense), or ``None`` without a tour.
    bound
        The least upper bound proven (``None``: none recorded).
    stats
        Solver figures (rounds, nodes, cuts, times, ...).
    """

    status: EngineStatus
    tour: list[int] | None = None
    objective: float | None = None
    bound: float | None = None
    stats: dict[str, Any] = field(default_factory=dict)


class Incumbent:
    """The best tour seen within the budget and its exact objective value.

    Parameters
    ----------
    instance
        The instance whose budget a tour must fit (:meth:`Instance.fits`).
    objective_of
        A tour's exact value (default: :meth:`Instance.tour_score`, the UTD score).
    tour
        A first tour within the budget, or ``None``.
    """

    def __init__(
        self,
        instance: Instance,
        objective_of: Callable[[Sequence[int]], float] | None = None,
        tour: Sequence[int] | None = None,
    ):
        self.instance = instance
        self.objective_of = objective_of or instance.tour_score
        self.tour = None if tour is None else list(tour)
        self.value = -math.inf if tour is None else self.objective_of(tour)

    def accept(self, tour: Sequence[int], value: float) -> bool:
        """Keep ``tour`` with ``value`` (checked by the caller) if it beats the incumbent."""
        if self.tour is None or value > self.value:
            self.tour, self.value = list(tour), value
            return True
        return False

    def offer(self, tour: Sequence[int]) -> bool:
        """Keep ``tour`` if it fits the budget and beats the incumbent; say if it fits."""
        if not self.instance.fits(tour):
            return False
        value = self.objective_of(tour)
        if self.tour is None or value > self.value:
            self.tour, self.value = list(tour), value
        return True
