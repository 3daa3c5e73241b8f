"""The UTD model in Pyomo, the one definition of the problem every exact engine takes.

The caching model (:mod:`cachetraj.caching.model`) extends it with cache variables.
"""

from cachetraj.models.utd import add_subtour_cut, build_utd_model

__all__ = ["add_subtour_cut", "build_utd_model"]
