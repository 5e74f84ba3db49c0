"""Deprecated: the sweep is :mod:`poregrain.ensemble.sweep`.

This module re-exports the names ``poregrain.sweep`` had (release 0.2.0) and warns; it will be
removed in a later release.
"""

import warnings

from poregrain.ensemble.sweep import SWEEP_FILE, Sweep, SweepRun, load_sweep, register, run_sweep

__all__ = ["SWEEP_FILE", "Sweep", "SweepRun", "load_sweep", "register", "run_sweep"]

warnings.warn(
    "poregrain.sweep is deprecated: import run_sweep from poregrain.ensemble.sweep",
    DeprecationWarning,
    stacklevel=2,
)
