"""Exact solvers: the lazy subtour-cut loop, branch-and-cut engines, separation routines."""
