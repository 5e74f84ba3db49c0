"""Law layer of the pore fluid (style rule 4): scalar ``@njit(inline="always")`` functions —
`carman_kozeny` (Goren et al. 2011, Eq. 24, the one Carman–Kozeny function of the package),
`harmonic_mean`, `log_odds` (the exact integral of Eq. 18's porosity-rate forcing),
`log1p_series`, `clip`."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(inline="always")
def carman_kozeny(phi, kc):
    """Carman–Kozeny permeability [m²], Goren et al. (2011) Eq. 24 — the package's one
    definition: Python code calls it as ``carman_kozeny.py_func`` (no compilation), e.g.
    :meth:`poregrain.fluid.PoreFluid.permeability` and
    :func:`poregrain.analysis.regime.carman_kozeny`.

    .. math:: k = k_c \\frac{(1 + 2\\Phi)^3}{(1 - \\Phi)^2}

    Args:
        phi: 2D porosity Φ [-].
        kc: prefactor k_c [m²].
    """
    return kc * (1.0 + 2.0 * phi) ** 3 / ((1.0 - phi) * (1.0 - phi))


@njit(inline="always")
def harmonic_mean(a, b):
    """Harmonic mean 2ab/(a+b) (face permeability between two nodes) [unit of a]."""
    s = a + b
    if s <= 0.0:
        return 0.0
    return 2.0 * a * b / s


@njit(inline="always")
def log_odds(phi):
    """ln(Φ/(1−Φ)) [-]: d/dΦ of it is 1/(Φ(1−Φ)), the factor of Eq. 18's forcing."""
    return np.log(phi / (1.0 - phi))


@njit(inline="always")
def log1p_series(u):
    """ln(1+u) by its Taylor polynomial to u⁷ [-]; accurate to < 2e-22 relative for
    |u| < `LOG1P_SERIES_MAX` (and, unlike ``log(1+u)``, not limited by the rounding of 1+u)."""
    q = 1.0 / 6.0 - u * (1.0 / 7.0)
    q = 0.2 - u * q
    q = 0.25 - u * q
    q = 1.0 / 3.0 - u * q
    q = 0.5 - u * q
    return u * (1.0 - u * q)


@njit(inline="always")
def clip(v, lo, hi):
    if v < lo:
        return lo
    if v > hi:
        return hi
    return v


@njit(inline="always")
def _permeability(phi, kc, use_floor, k_floor, use_cap, k_cap):
    k = carman_kozeny(phi, kc)
    if use_floor and k < k_floor:
        k = k_floor
    if use_cap and k > k_cap:
        k = k_cap
    return k
