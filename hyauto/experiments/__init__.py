"""Experiments: parameter sweeps of simulations, and the figures drawn from their results."""

from hyauto.experiments.sweep import Sweep, load_results, sweep

__all__ = ["Sweep", "load_results", "sweep"]
