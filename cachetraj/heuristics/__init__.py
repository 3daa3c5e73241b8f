"""Heuristics for the orienteering problem: the paper's greedy, local search, large scale."""

from cachetraj.heuristics.greedy import greedy, greedy_added

__all__ = ["greedy", "greedy_added"]
