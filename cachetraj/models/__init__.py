"""Pyomo model builders: the one definition of each optimisation problem."""

from cachetraj.models.utd import add_subtour_cut, build_utd_model, reachable

__all__ = ["add_subtour_cut", "build_utd_model", "reachable"]
