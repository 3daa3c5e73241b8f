"""Experiments: sweeps over scenario parameters, executors, a resumable store, the paper's runs."""
