"""Heuristics for the orienteering problem: the paper's greedy, local search, large scale."""

from cachetraj.heuristics.greedy import greedy, greedy_added
from cachetraj.heuristics.ils import heuristic
from cachetraj.heuristics.local_search import greedy_2opt

__all__ = ["greedy", "greedy_2opt", "greedy_added", "heuristic"]
