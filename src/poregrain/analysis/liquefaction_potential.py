"""Pore-pressure estimates and liquefaction potentials, Goren et al. (2011), section 6.3.

Each regime's pressure estimate (drained Eq. 38, mixed Eq. 42, undrained Eq. 34, the drained
profile Eq. 36), its liquefaction potential LP (Eqs. 40, 43, 41) and the critical shear
velocity or porosity change at which LP = 1. SI units throughout.

Example:
    >>> f"{lp_drained(1e-3, 0.76, 0.035, 1.97225e-14, 2.4e6):.2g}"
    '2.8'
"""

from __future__ import annotations

import math

from poregrain.analysis.regime import (
    DEFAULT_LAMBDA,
    _check,
    _porosity,
    _positive,
)

__all__ = [
    "critical_delta_porosity",
    "critical_v_sh_drained",
    "critical_v_sh_mixed",
    "drained_pressure",
    "lp_drained",
    "lp_mixed",
    "lp_undrained",
    "mixed_pressure",
    "pressure_profile",
    "undrained_pressure_change",
]


# ---------------------------------------------------------------- pressure estimates


def drained_pressure(eta: float, v_sh: float, zeta: float, k0: float) -> float:
    """Drained (De ≪ 1) peak pore pressure P_d = η V_sh ζ / (2 k0) [Pa], Eq. 38.

    Eq. 36 at z = 0 with d⟨Φ⟩/dt ≈ −V_sh/ζ. k0 = 0 gives ∞.

    Example:
        >>> f"{drained_pressure(1e-3, 0.76, 0.035, 1.97225e-14) / 2.4e6:.1f}"
        '281.0'
    """
    eta = _positive("eta", eta, "Pa s")
    v_sh = _positive("v_sh", v_sh, "m/s")
    zeta = _positive("zeta", zeta, "m")
    k0 = _check("k0", k0, low=0.0, low_open=False, unit="m^2")
    if k0 == 0.0:
        return math.inf
    return eta * v_sh * zeta / (2.0 * k0)


def mixed_pressure(eta: float, phi: float, v_sh: float, d: float, beta: float, k0: float) -> float:
    """Mixed-mode (De ≈ 1) pore pressure P_m = √(ηΦV_sh d/(πβk0)) [Pa], Eq. 42.

    Example:
        >>> f"{mixed_pressure(1e-3, 0.2, 7.6, 1e-3, 4.5e-10, 1.97225e-14) / 1e6:.0f}"
        '233'
    """
    eta = _positive("eta", eta, "Pa s")
    phi = _porosity("phi", phi)
    v_sh = _positive("v_sh", v_sh, "m/s")
    d = _positive("d", d, "m")
    beta = _positive("beta", beta, "1/Pa")
    k0 = _check("k0", k0, low=0.0, low_open=False, unit="m^2")
    if k0 == 0.0:
        return math.inf
    return math.sqrt(eta * phi * v_sh * d / (math.pi * beta * k0))


def undrained_pressure_change(delta_phi: float, beta: float, phi: float) -> float:
    """Undrained (De ≫ 1) mean pressure change ΔP̄ = −ΔΦ/(βΦ(1−Φ)) [Pa], Eq. 34.

    Args:
        delta_phi: porosity change ΔΦ (negative = compaction), |ΔΦ| < 1.
        beta: fluid compressibility [Pa⁻¹].
        phi: porosity Φ, in (0, 1).

    Example:
        >>> f"{undrained_pressure_change(-2e-4, 4.5e-10, 0.2385) / 1e6:.2f}"
        '2.45'
    """
    delta_phi = _check("delta_phi", delta_phi, low=-1.0, high=1.0)
    beta = _positive("beta", beta, "1/Pa")
    phi = _porosity("phi", phi)
    return -delta_phi / (beta * phi * (1.0 - phi))


def pressure_profile(z: float, zeta: float, k0: float, dphi_dt: float, eta: float) -> float:
    """Drained pressure profile P(z) = −(η/2k0) d⟨Φ⟩/dt (ζ² − z²) [Pa], Eqs. 36 / 51.

    Args:
        z: distance from the layer centre [m], |z| ≤ ζ.
        zeta: half thickness ζ [m].
        k0: permeability scale factor [m²], > 0.
        dphi_dt: rate of change of the mean porosity d⟨Φ⟩/dt [1/s].
        eta: viscosity [Pa s].

    Example:
        >>> pressure_profile(0.0, 0.01, 1e-12, -1.0, 1e-3) == 1e-3 / 2e-12 * 1e-4
        True
    """
    zeta = _positive("zeta", zeta, "m")
    z = _check("z", z, low=-zeta, high=zeta, low_open=False, high_open=False, unit="m")
    k0 = _positive("k0", k0, "m^2")
    dphi_dt = _check("dphi_dt", dphi_dt, unit="1/s")
    eta = _positive("eta", eta, "Pa s")
    return -(eta / (2.0 * k0)) * dphi_dt * (zeta * zeta - z * z)


# ---------------------------------------------------------------- liquefaction potentials


def lp_drained(
    eta: float, v_sh: float, zeta: float, k0: float, sigma_n: float, lam: float = DEFAULT_LAMBDA
) -> float:
    """Drained liquefaction potential LP_d = λ η V_sh ζ/(2 k0 σ_n), Eq. 40.

    Example:
        >>> f"{lp_drained(1e-3, 0.76, 0.035, 1.97225e-10, 24e6):.2g}"
        '2.8e-05'
    """
    sigma_n = _positive("sigma_n", sigma_n, "Pa")
    lam = _positive("lam", lam)
    return lam * drained_pressure(eta, v_sh, zeta, k0) / sigma_n


def lp_mixed(
    eta: float,
    phi: float,
    v_sh: float,
    d: float,
    beta: float,
    k0: float,
    sigma_n: float,
    lam: float = DEFAULT_LAMBDA,
) -> float:
    """Mixed-mode liquefaction potential LP_m = λ√(ηΦV_sh d/(πβk0σ_n²)), Eq. 43.

    Example:
        >>> f"{lp_mixed(1e-3, 0.2, 7.6, 1e-3, 4.5e-10, 1.97225e-14, 24e6):.2g}"
        '0.097'
    """
    sigma_n = _positive("sigma_n", sigma_n, "Pa")
    lam = _positive("lam", lam)
    return lam * mixed_pressure(eta, phi, v_sh, d, beta, k0) / sigma_n


def lp_undrained(delta_phi: float, beta: float, phi: float, sigma_n: float) -> float:
    """Undrained liquefaction potential LP_u = −ΔΦ/(βΦ(1−Φ)σ_n), Eq. 41 (no λ).

    Example:
        >>> f"{lp_undrained(-6.075e-4, 4.5e-10, 0.1, 15e6):.3f}"
        '1.000'
    """
    sigma_n = _positive("sigma_n", sigma_n, "Pa")
    return undrained_pressure_change(delta_phi, beta, phi) / sigma_n


def critical_v_sh_drained(
    k0: float, sigma_n: float, eta: float, zeta: float, lam: float = DEFAULT_LAMBDA
) -> float:
    """V_sh [m/s] at which LP_d = 1: V_c = 2 k0 σ_n / (λ η ζ) (Eq. 40 inverted).

    Example (section 6.3: 10 m deep soil, k = 1e-10 m², σ' ≈ 0.15 MPa):
        >>> f"{critical_v_sh_drained(1e-10, 0.15e6, 1e-3, 10.0):.2f}"
        '0.30'
    """
    k0 = _check("k0", k0, low=0.0, low_open=False, unit="m^2")
    sigma_n = _positive("sigma_n", sigma_n, "Pa")
    eta = _positive("eta", eta, "Pa s")
    zeta = _positive("zeta", zeta, "m")
    lam = _positive("lam", lam)
    return 2.0 * k0 * sigma_n / (lam * eta * zeta)


def critical_v_sh_mixed(
    k0: float,
    sigma_n: float,
    eta: float,
    phi: float,
    d: float,
    beta: float,
    lam: float = DEFAULT_LAMBDA,
) -> float:
    """V_sh [m/s] at which LP_m = 1: V_c = π β k0 σ_n² / (λ² η Φ d) (Eq. 43 inverted).

    Example:
        >>> v = critical_v_sh_mixed(1.97225e-14, 24e6, 1e-3, 0.2, 1e-3, 4.5e-10)
        >>> f"{lp_mixed(1e-3, 0.2, v, 1e-3, 4.5e-10, 1.97225e-14, 24e6):.6f}"
        '1.000000'
    """
    k0 = _check("k0", k0, low=0.0, low_open=False, unit="m^2")
    sigma_n = _positive("sigma_n", sigma_n, "Pa")
    eta = _positive("eta", eta, "Pa s")
    phi = _porosity("phi", phi)
    d = _positive("d", d, "m")
    beta = _positive("beta", beta, "1/Pa")
    lam = _positive("lam", lam)
    return math.pi * beta * k0 * sigma_n**2 / (lam**2 * eta * phi * d)


def critical_delta_porosity(beta: float, phi: float, sigma_n: float) -> float:
    """ΔΦ at which LP_u = 1: ΔΦ_c = −β Φ (1−Φ) σ_n (Eq. 41 inverted).

    Example (section 6.3: gouge at 1 km, Φ = 0.1, σ_n = 15 MPa):
        >>> f"{critical_delta_porosity(4.5e-10, 0.1, 15e6):.1e}"
        '-6.1e-04'
    """
    beta = _positive("beta", beta, "1/Pa")
    phi = _porosity("phi", phi)
    sigma_n = _positive("sigma_n", sigma_n, "Pa")
    return -beta * phi * (1.0 - phi) * sigma_n
