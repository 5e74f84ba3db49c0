"""Deprecated: the Table 1 campaign is :mod:`poregrain.paper.campaign` (its planning and
workers: :mod:`poregrain.ensemble`, its claims: :mod:`poregrain.paper.claims`).

This module re-exports the names ``poregrain.campaign`` had (release 0.2.0) and warns; it will
be removed in a later release.
"""

import warnings

from poregrain.ensemble.legs import LEGS_FILE
from poregrain.ensemble.plan import FRESH, RESUME, SKIP, plan_configs, plan_run
from poregrain.paper.campaign import CAMPAIGNS, run_campaign
from poregrain.paper.claims import (
    CLAIMS,
    EQ34_TOLERANCE,
    R_GOOD,
    SLOPE_FACTOR,
    U14_FRICTION,
    U14_PRESSURE_SHARE,
    evaluate_claims,
)
from poregrain.paper.cli import register
from poregrain.paper.report import write_report

__all__ = [
    "CAMPAIGNS",
    "CLAIMS",
    "EQ34_TOLERANCE",
    "FRESH",
    "LEGS_FILE",
    "RESUME",
    "R_GOOD",
    "SKIP",
    "SLOPE_FACTOR",
    "U14_FRICTION",
    "U14_PRESSURE_SHARE",
    "evaluate_claims",
    "plan_configs",
    "plan_run",
    "register",
    "run_campaign",
    "write_report",
]

warnings.warn(
    "poregrain.campaign is deprecated: import run_campaign from poregrain.paper.campaign "
    "(the planning and workers are in poregrain.ensemble, the claims in poregrain.paper.claims)",
    DeprecationWarning,
    stacklevel=2,
)
