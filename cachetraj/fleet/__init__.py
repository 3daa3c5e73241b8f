"""Fleets: several UAVs, each with its own tour (and, later, its own cache).

With ``K`` UAVs the plain problem is the Team Orienteering Problem (TOP, Chao, Golden & Wasil
1996): every UAV flies its own tour within its own budget, a location is served by at most one
UAV, and the score is that of the union of the visited locations. This package is its own
layer between :mod:`cachetraj.caching` and :mod:`cachetraj.io`:

* :mod:`.fleet` -- :class:`UAV` and :class:`Fleet` (identical UAVs or per-UAV budget, start,
  end, speed);
* :mod:`.result` -- :class:`FleetResult` (one tour per UAV; JSON ``tours``, ``caches``);
* :mod:`.check` -- the independent fleet checker;
* :mod:`.enumerate` -- brute force on tiny instances, the reference of the tests;
* :mod:`.model` / :mod:`.exact` -- the Pyomo fleet model and its SCIP branch-and-cut;
* :mod:`.search` -- the fleet local search.
"""

from cachetraj.fleet.check import FleetChecked, check_fleet, check_fleet_result
from cachetraj.fleet.fleet import UAV, Fleet
from cachetraj.fleet.result import FleetResult

__all__ = ["UAV", "Fleet", "FleetChecked", "FleetResult", "check_fleet", "check_fleet_result"]
