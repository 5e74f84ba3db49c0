"""The Deborah number and the pore-pressure regime, Goren et al. (2011), section 4.

Material and geometric scales (Carman–Kozeny Eq. 24, the internal diffusivity, the
permeability scale k0 of Eqs. 27–28, the length scale), the Deborah number (Eq. 32) and the
regime it picks (Fig. 20), with the thresholds described in
:mod:`poregrain.analysis.dimensionless`. SI units throughout.

Example:
    >>> f"{deborah(0.035, 0.76, 1.97225e-14):.3g}", classify_regime(0.121)
    ('0.121', 'drained')
"""

from __future__ import annotations

import math

from poregrain.fluid.laws import carman_kozeny as law

__all__ = [
    "DEFAULT_LAMBDA",
    "DRAINED",
    "DRAINED_MAX_DEBORAH",
    "GRAIN_DIAMETER",
    "MIXED",
    "REGIME_EQUATIONS",
    "TABLE1_POROSITY",
    "UNDRAINED",
    "UNDRAINED_MIN_DEBORAH",
    "WATER_COMPRESSIBILITY",
    "WATER_VISCOSITY",
    "carman_kozeny",
    "classify_regime",
    "deborah",
    "internal_diffusivity",
    "length_scale",
    "permeability_scale",
]

#: Fluid compressibility of water [Pa⁻¹] (section 5).
WATER_COMPRESSIBILITY = 4.5e-10
#: Viscosity of water [Pa s] (section 5).
WATER_VISCOSITY = 1e-3
#: Mean grain diameter [m] (section 5).
GRAIN_DIAMETER = 1e-3
#: Porosity used for Table 1's De and k0 (footnotes c, d).
TABLE1_POROSITY = 0.2
#: Statistical factor λ of Eqs. 40 and 43 (section 6.3).
DEFAULT_LAMBDA = 0.01
#: Largest De classified drained (viscous-like): half a decade below 1.
DRAINED_MAX_DEBORAH = 10.0**-0.5
#: Smallest De classified undrained (elastic-like): half a decade above 1.
UNDRAINED_MIN_DEBORAH = 10.0**0.5

DRAINED = "drained"
MIXED = "mixed"
UNDRAINED = "undrained"

#: Regime name → (pore-pressure behaviour, pressure equation, LP equation).
REGIME_EQUATIONS: dict[str, tuple[str, str, str]] = {
    DRAINED: ("viscous", "Eq. 38", "Eq. 40"),
    MIXED: ("viscoelastic", "Eq. 42", "Eq. 43"),
    UNDRAINED: ("elastic", "Eq. 34", "Eq. 41"),
}


# ---------------------------------------------------------------- validation helpers


def _check(
    name: str,
    value: float,
    *,
    low: float = -math.inf,
    high: float = math.inf,
    low_open: bool = True,
    high_open: bool = True,
    allow_inf: bool = False,
    unit: str = "",
) -> float:
    """Return ``float(value)`` or raise ValueError naming the argument, value and range."""
    lo_b = "(" if low_open else "["
    hi_b = ")" if high_open else "]"
    unit_s = f" {unit}" if unit else ""
    allowed = f"{lo_b}{low:g}, {high:g}{hi_b}{unit_s}"
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number in {allowed}; got {value!r}") from None
    if math.isnan(x) or (math.isinf(x) and not allow_inf):
        raise ValueError(f"{name} must be a finite number in {allowed}; got {value!r}")
    too_low = x <= low if low_open else x < low
    too_high = x >= high if high_open else x > high
    if math.isinf(x) and allow_inf and x == high:
        too_high = False
    if too_low or too_high:
        raise ValueError(f"{name} must be in {allowed}; got {value!r}")
    return x


def _positive(name: str, value: float, unit: str = "") -> float:
    return _check(name, value, low=0.0, unit=unit)


def _porosity(name: str, value: float) -> float:
    return _check(name, value, low=0.0, high=1.0)


# ---------------------------------------------------------------- material scales


def carman_kozeny(phi: float, kc: float) -> float:
    """2D Carman–Kozeny permeability [m²], Goren et al. (2011), Eq. 24.

    .. math:: k = k_c (1 + 2Φ)^3 / (1 - Φ)^2

    Args:
        phi: 2D porosity Φ, in (0, 1).
        kc: permeability prefactor k_c [m²], > 0.

    Example:
        >>> f"{carman_kozeny(0.2, 4.6e-11):.5e}"
        '1.97225e-10'
    """
    phi = _porosity("phi", phi)
    kc = _positive("kc", kc, "m^2")
    return law.py_func(phi, kc)  # the one definition, poregrain.fluid.laws


def internal_diffusivity(k_i: float, beta: float, eta: float, phi: float) -> float:
    """Internal pore-pressure diffusivity D_i = k_i/(βηΦ) [m²/s] (section 4).

    Args:
        k_i: internal permeability [m²], > 0.
        beta: fluid compressibility β [Pa⁻¹], > 0.
        eta: fluid viscosity η [Pa s], > 0.
        phi: porosity Φ, in (0, 1).

    Example:
        >>> f"{internal_diffusivity(1.97225e-14, 4.5e-10, 1e-3, 0.2):.4f}"
        '0.2191'
    """
    k_i = _positive("k_i", k_i, "m^2")
    beta = _positive("beta", beta, "1/Pa")
    eta = _positive("eta", eta, "Pa s")
    phi = _porosity("phi", phi)
    return k_i / (beta * eta * phi)


def permeability_scale(
    zeta: float, k_i: float, k_b: float | None = None, delta: float | None = None
) -> float:
    """Permeability scale factor k0 [m²], Goren et al. (2011), Eqs. 27–28.

    .. math:: k_0 = ζ k_i k_b / (δ k_i + ζ k_b)

    Limits (Eq. 28): drained boundaries (``k_b=None`` or ``math.inf``) give k0 = k_i;
    undrained (``k_b=0``) give k0 = 0; otherwise the harmonic mean needs δ > 0.

    Args:
        zeta: half thickness ζ [m], > 0.
        k_i: internal permeability [m²], > 0.
        k_b: boundary-layer permeability [m²], ≥ 0 or ``inf``; ``None`` = drained (k_b = ∞).
        delta: boundary-layer thickness δ [m], > 0 (only needed for 0 < k_b < ∞).

    Example:
        >>> permeability_scale(0.035, 1e-12), permeability_scale(0.035, 1e-12, k_b=0.0)
        (1e-12, 0.0)
        >>> f"{permeability_scale(0.035, 1e-12, k_b=1e-15, delta=1e-3):.4e}"
        '3.3816e-14'
    """
    zeta = _positive("zeta", zeta, "m")
    k_i = _positive("k_i", k_i, "m^2")
    if k_b is None:
        return k_i
    k_b = _check("k_b", k_b, low=0.0, low_open=False, allow_inf=True, unit="m^2")
    if math.isinf(k_b):
        return k_i
    if k_b == 0.0:
        return 0.0
    if delta is None:
        raise ValueError("delta (boundary-layer thickness, m) is required when 0 < k_b < inf")
    delta = _positive("delta", delta, "m")
    return zeta * k_i * k_b / (delta * k_i + zeta * k_b)


def length_scale(zeta: float, diffusivity: float, u0: float) -> float:
    """Pressure length scale l = min(ζ, D_i/u0) [m] (section 4).

    Args:
        zeta: half thickness ζ [m], > 0.
        diffusivity: internal diffusivity D_i [m²/s], > 0.
        u0: velocity scale u0 = V_sh [m/s], > 0.

    Example:
        >>> length_scale(0.035, 0.21914, 7.6) < 0.035
        True
    """
    zeta = _positive("zeta", zeta, "m")
    diffusivity = _positive("diffusivity", diffusivity, "m^2/s")
    u0 = _positive("u0", u0, "m/s")
    return min(zeta, diffusivity / u0)


def deborah(
    zeta: float,
    v_sh: float,
    k0: float,
    k_i: float | None = None,
    beta: float = WATER_COMPRESSIBILITY,
    eta: float = WATER_VISCOSITY,
    phi: float = TABLE1_POROSITY,
) -> float:
    """Deborah number De = l u0 βηΦ / k0, Goren et al. (2011), Eq. 32.

    l = min(ζ, D_i/u0) with D_i = k_i/(βηΦ) and u0 = V_sh (Table 1, footnote d). When
    l = D_i/u0, Eq. 32 reduces algebraically to De = k_i/k0, which is evaluated as such so
    that k0 = k_i gives exactly 1 (section 4.2). k0 = 0 (undrained) gives De = ∞.

    Args:
        zeta: half thickness ζ [m], > 0.
        v_sh: shear velocity V_sh [m/s], > 0.
        k0: permeability scale factor [m²], ≥ 0.
        k_i: internal permeability [m²], > 0; default k0 (drained boundaries).
        beta: fluid compressibility [Pa⁻¹]; default 4.5e-10.
        eta: viscosity [Pa s]; default 1e-3.
        phi: porosity; default 0.2.

    Example:
        >>> f"{deborah(0.035, 0.76, 1.97225e-10):.3g}", deborah(0.035, 7.6, 1.97225e-14)
        ('1.21e-05', 1.0)
    """
    zeta = _positive("zeta", zeta, "m")
    v_sh = _positive("v_sh", v_sh, "m/s")
    k0 = _check("k0", k0, low=0.0, low_open=False, unit="m^2")
    if k_i is None:
        if k0 == 0.0:
            raise ValueError("k_i (internal permeability, m^2) is required when k0 = 0")
        k_i = k0
    d_i = internal_diffusivity(k_i, beta, eta, phi)
    if k0 == 0.0:
        return math.inf
    if d_i / v_sh < zeta:
        return k_i / k0
    return zeta * v_sh * beta * eta * phi / k0


def classify_regime(
    de: float,
    drained_max: float = DRAINED_MAX_DEBORAH,
    undrained_min: float = UNDRAINED_MIN_DEBORAH,
) -> str:
    """Pore-pressure regime from De (Fig. 20): ``'drained'``, ``'mixed'`` or ``'undrained'``.

    ``'drained'`` (viscous-like, De ≪ 1) for De < ``drained_max``; ``'undrained'``
    (elastic-like, De ≫ 1) for De > ``undrained_min``; ``'mixed'`` (De ≈ 1) between.
    Defaults: 10^-1/2 and 10^1/2 (see the module docstring for why).

    Example:
        >>> classify_regime(0.121), classify_regime(1.0), classify_regime(math.inf)
        ('drained', 'mixed', 'undrained')
    """
    de = _check("De", de, low=0.0, low_open=False, allow_inf=True)
    if not 0.0 < drained_max <= undrained_min:
        raise ValueError(
            f"thresholds must satisfy 0 < drained_max <= undrained_min; "
            f"got {drained_max!r}, {undrained_min!r}"
        )
    if de < drained_max:
        return DRAINED
    if de > undrained_min:
        return UNDRAINED
    return MIXED
