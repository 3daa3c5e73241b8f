"""One entry point for the fleet methods, chosen by name (as :mod:`cachetraj.methods` for one
UAV). A one-UAV fleet is solved by the single-UAV method of the same name, so its result is
today's, tour for tour."""

from __future__ import annotations

from typing import Any

from cachetraj.fleet.fleet import Fleet
from cachetraj.fleet.result import FleetResult
from cachetraj.instance import Instance
from cachetraj.registry import Registry

#: fleet method name -> "module:function", each ``f(instance, fleet, *, time_limit, seed, ...)``
FLEET_METHODS = Registry(
    "fleet method",
    {
        "exact": "cachetraj.fleet.exact:solve_fleet_exact",
        "heuristic": "cachetraj.fleet.search:fleet_heuristic",
        "brute-force": "cachetraj.fleet.enumerate:solve_fleet_brute_force",
    },
)

#: fleet method -> the single-UAV method a one-UAV fleet is given to
SINGLE = {"exact": "exact", "heuristic": "heuristic", "brute-force": "brute-force"}


def solve_fleet(
    instance: Instance,
    fleet: Fleet,
    method: str = "exact",
    *,
    time_limit: float | None = None,
    seed: int = 0,
    **options: Any,
) -> FleetResult:
    """Solve ``instance`` for ``fleet`` with the named method (see :data:`FLEET_METHODS`).

    Raises
    ------
    InputError
        For an unknown method or an option the method does not take.
    """
    FLEET_METHODS.check(method)
    if fleet.size == 1:
        from cachetraj.methods import solve

        uav = fleet.uavs[0]
        own = (uav.budget, uav.start, uav.end, uav.speed) == (
            instance.budget,
            instance.start,
            instance.end,
            1.0,
        )
        single = instance if own else fleet.instance_of(instance, 0)
        result = solve(single, SINGLE[method], time_limit=time_limit, seed=seed, **options)
        return FleetResult.from_result(result, speed=uav.speed)
    return FLEET_METHODS.call(method, instance, fleet, time_limit=time_limit, seed=seed, **options)
