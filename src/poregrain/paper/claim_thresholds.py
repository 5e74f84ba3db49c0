"""The thresholds of :mod:`poregrain.paper.claims` and the ensemble statistics its rules
share (mean ± standard error). The claims, their measures and why each threshold has its
value are stated in :mod:`poregrain.paper.claims`, which re-exports all of these; this
leaf module exists so that :mod:`poregrain.paper.paper_claims` can read them without an
import circle.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = [
    "EQ34_TOLERANCE",
    "LARGE_SHARE",
    "LOCAL_SHARE",
    "MAGNITUDE_TOLERANCE",
    "ORDER_SE",
    "ORDER_TOLERANCE",
    "R2_PARABOLIC",
    "R_GOOD",
    "R_SOME",
    "SEVERAL",
    "SHORT_FRACTION",
    "SHORT_T0",
    "SLOPE_FACTOR",
    "STRENGTH_SHARE",
    "U14_FRICTION",
    "U14_PRESSURE_SHARE",
    "Z_ZERO",
    "mean_se",
]

#: Claim thresholds (our reading of "good correlation", "good fit").
R_GOOD = 0.5  # |r(P̄, dΦ/dt)| at least this, and above |r(P̄, Φ)|
SLOPE_FACTOR = 2.0  # Fig. 18: fitted / ηζ²/(2k0) within [1/2, 2]
EQ34_TOLERANCE = 0.10  # Figs. 15d/16c: fitted / Eq. 34 within ±10 %
U14_PRESSURE_SHARE = 0.9  # late P̄/σ_n at least this
U14_FRICTION = 0.05  # late |μ_a| at most this

#: Thresholds of :data:`PAPER_CLAIMS` (fixed before they were evaluated; see the docstring).
R_SOME = 0.3  # "some correlation": |r| at least this, with the sign of Eqs. 34/36
MAGNITUDE_TOLERANCE = 0.2  # a printed single number: ensemble mean within ±20 %
ORDER_TOLERANCE = 0.5  # "an order of magnitude": log10 within ±0.5
ORDER_SE = 2.0  # an ordering: difference of means above 2 combined standard errors
Z_ZERO = 0.5  # "around 0": |mean P̄| ≤ 0.5 std(P̄) in the window; "negative": ≤ −0.5 std
SHORT_FRACTION = 0.05  # "short events": at most 5 % of the shear time with a node > σ_n
SHORT_T0 = 10.0  # … and the median such interval at most 10 deformation times d/V_sh
LOCAL_SHARE = 0.05  # "very localized": at most 5 % of the nodes above σ_n
STRENGTH_SHARE = 0.5  # "did not affect strength": μ_a then ≥ half the run's mean μ_a
LARGE_SHARE = 0.1  # "relatively large zones": at least 10 % of the nodes above σ_n
SEVERAL = 2.0  # "several events": a mean count of at least 2 per run
R2_PARABOLIC = 0.9  # Fig. 19a "parabolic": median r² of the parabola fit at least this


def _num(value: Any) -> float:
    return (
        float(value)
        if isinstance(value, int | float) and not isinstance(value, bool)
        else (math.nan)
    )


def _g(analysis: Mapping[str, Any] | None, *path: str) -> float:
    cur: Any = analysis
    for key in path:
        if not isinstance(cur, Mapping):
            return math.nan
        cur = cur.get(key)
    return _num(cur)


def _f(x: float, spec: str = ".3g") -> str:
    return format(x, spec) if math.isfinite(x) else "n/a"


def mean_se(values: Sequence[float]) -> tuple[float, float, int]:
    """(mean, standard error of the mean, n) of the finite values (s.e. NaN for n < 2).

    Example:
        >>> mean_se([1.0, 2.0, 3.0])
        (2.0, 0.5773502691896258, 3)
    """
    vals = [float(v) for v in values if isinstance(v, int | float) and math.isfinite(v)]
    n = len(vals)
    if n == 0:
        return math.nan, math.nan, 0
    mean = sum(vals) / n
    if n < 2:
        return mean, math.nan, n
    var = sum((v - mean) ** 2 for v in vals) / (n - 1)
    return mean, math.sqrt(var / n), n


def _pm(values: Sequence[float], spec: str = ".3g", scale: float = 1.0) -> str:
    mean, se, n = mean_se([v * scale for v in values])
    if n == 0:
        return "n/a"
    if n == 1:
        return _f(mean, spec)
    return f"{_f(mean, spec)} ± {_f(se, spec)}"
