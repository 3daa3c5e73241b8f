"""Propulsion power of a rotary-wing UAV and the speeds it implies.

The model is eq. (12) of Y. Zeng, J. Xu and R. Zhang, "Energy Minimization for Wireless
Communication With Rotary-Wing UAV", IEEE Trans. Wireless Commun. 18(4), 2019::

    P(V) = P0 (1 + 3 V^2 / U_tip^2)                              blade profile
         + Pi (sqrt(1 + V^4 / (4 v0^4)) - V^2 / (2 v0^2))^(1/2)   induced
         + 1/2 d0 rho s A V^3                                     parasite

with ``V`` the forward speed (m/s). Hovering (``V = 0``) takes ``P(0) = P0 + Pi``. The
defaults are the paper's Table I values. Two speeds follow from the curve: the
*maximum-endurance* speed minimises ``P(V)`` (the longest time aloft per Wh), the
*maximum-range* speed minimises ``P(V) / V`` (the most km per Wh).

In a scenario, a flight of ``t`` minutes at speed ``V`` costs ``P(V) t / 60`` Wh and ``h``
minutes of hover ``P(0) h / 60`` Wh.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from cachetraj.errors import InputError

#: ``speed_kmh`` values that ask for a speed computed from the power model
SPEED_RULES = ("max-range", "max-endurance")
#: the upper end of the speed search, m/s (far above any rotary-wing UAV's optimum)
MAX_SEARCH_SPEED = 100.0


@dataclass(frozen=True)
class RotaryWing:
    """Parameters of the Zeng-Xu-Zhang power model (defaults: the paper's Table I).

    Parameters
    ----------
    P0
        Blade profile power in hover, W.
    Pi
        Induced power in hover, W.
    U_tip
        Tip speed of the rotor blade, m/s.
    v0
        Mean rotor induced velocity in hover, m/s.
    d0
        Fuselage drag ratio (dimensionless, >= 0).
    rho
        Air density, kg/m^3.
    s
        Rotor solidity (dimensionless).
    A
        Rotor disc area, m^2.
    """

    P0: float = 79.86
    Pi: float = 88.63
    U_tip: float = 120.0
    v0: float = 4.03
    d0: float = 0.6
    rho: float = 1.225
    s: float = 0.05
    A: float = 0.503

    def __post_init__(self) -> None:
        for spec in dataclasses.fields(self):
            value = getattr(self, spec.name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InputError(f"must be a number, got {value!r}", field=spec.name)
            low_ok = value >= 0 if spec.name == "d0" else value > 0
            if not (math.isfinite(value) and low_ok):
                bound = "non-negative" if spec.name == "d0" else "positive"
                raise InputError(f"must be a {bound} number, got {value!r}", field=spec.name)
            object.__setattr__(self, spec.name, float(value))

    def power(self, speed_ms: float | np.ndarray) -> float | np.ndarray:
        """Propulsion power ``P(V)`` in W at forward speed ``V`` (m/s; scalar or array)."""
        v = np.asarray(speed_ms, dtype=float)
        blade = self.P0 * (1.0 + 3.0 * v**2 / self.U_tip**2)
        ratio = v**2 / (2.0 * self.v0**2)
        # sqrt(1 + r^2) - r, written as 1 / (sqrt(1 + r^2) + r) to keep precision at high V
        induced = self.Pi * np.sqrt(1.0 / (np.sqrt(1.0 + ratio**2) + ratio))
        parasite = 0.5 * self.d0 * self.rho * self.s * self.A * v**3
        total = blade + induced + parasite
        return float(total) if total.ndim == 0 else total

    @property
    def hover_power(self) -> float:
        """``P(0) = P0 + Pi``, W."""
        return self.P0 + self.Pi

    def max_endurance_speed(self) -> float:
        """The speed (m/s) minimising ``P(V)``: the longest flight time per Wh."""
        return _minimise(self.power)

    def max_range_speed(self) -> float:
        """The speed (m/s) minimising ``P(V) / V``: the longest distance per Wh."""
        return _minimise(lambda v: self.power(v) / v)

    def speed_ms(self, rule: str) -> float:
        """The speed of ``rule``, one of :data:`SPEED_RULES`, in m/s."""
        if rule == "max-range":
            return self.max_range_speed()
        if rule == "max-endurance":
            return self.max_endurance_speed()
        raise InputError(f"unknown speed rule {rule!r}; use one of {', '.join(SPEED_RULES)}")

    def energy_wh(self, speed_ms: float, flight_min: float, hover_min: float = 0.0) -> float:
        """Energy of ``flight_min`` minutes at ``speed_ms`` and ``hover_min`` in hover, Wh."""
        return (self.power(speed_ms) * flight_min + self.hover_power * hover_min) / 60.0


def _minimise(function) -> float:
    from scipy.optimize import minimize_scalar

    found = minimize_scalar(
        function, bounds=(1e-3, MAX_SEARCH_SPEED), method="bounded", options={"xatol": 1e-9}
    )
    return float(found.x)
