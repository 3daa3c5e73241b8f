"""Experiments: sweeps over scenario parameters, executors, a resumable store, the paper's runs.

A sweep file (:func:`load_sweep`) expands into runs; :func:`run_sweep` executes those not yet
in its results file on an executor (local processes or Dask) and appends one row per run.
"""

from cachetraj.experiments.analysis import marginal_values, method_gain, result_from_row
from cachetraj.experiments.executors import DaskExecutor, Executor, LocalExecutor, make_executor
from cachetraj.experiments.paper import fig2_summary, paper_sweep, table1
from cachetraj.experiments.store import ResultStore, read_results
from cachetraj.experiments.sweep import Sweep, execute_run, load_sweep, run_sweep, sweep_from_dict

__all__ = [
    "DaskExecutor",
    "Executor",
    "LocalExecutor",
    "ResultStore",
    "Sweep",
    "execute_run",
    "fig2_summary",
    "load_sweep",
    "make_executor",
    "marginal_values",
    "method_gain",
    "paper_sweep",
    "read_results",
    "result_from_row",
    "run_sweep",
    "sweep_from_dict",
    "table1",
]
