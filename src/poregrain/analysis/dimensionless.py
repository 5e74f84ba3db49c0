"""Dimensionless analysis of a sheared fluid-filled granular layer.

Goren, Aharonov, Sparks & Toussaint (2011), sections 4 and 6.3: the Deborah number (Eq. 32)
picks the pore-pressure regime (Fig. 20), each regime has a pressure estimate (Eqs. 34, 38,
42) and a liquefaction potential (Eqs. 40, 41, 43). All quantities are SI: Pa, m, m², m/s,
Pa·s, Pa⁻¹; porosity Φ is the 2D porosity (dimensionless).

Regime thresholds (our choice; the paper only writes De ≪ 1, De ≈ 1, De ≫ 1):

* drained / viscous-like   : De < 10^-1/2 ≈ 0.316   (:data:`DRAINED_MAX_DEBORAH`)
* mixed / viscoelastic     : 10^-1/2 ≤ De ≤ 10^1/2
* undrained / elastic-like : De > 10^1/2 ≈ 3.16    (:data:`UNDRAINED_MIN_DEBORAH`)

"≈ 1" is read as "within half a decade of 1" (log-symmetric). This keeps every run the paper
evaluates with Eq. 40 (D1–D9, D11, D12: De ≤ 0.121) drained, D10 (De = 1) mixed and the
undrained runs (De = ∞) elastic, i.e. it reproduces footnote e of Table 1.

Example:
    >>> a = assess(sigma_n=2.4e6, zeta=0.035, v_sh=0.76, k0=1.97225e-14)
    >>> a.regime, f"{a.deborah:.3g}", f"{a.liquefaction_potential:.2g}"
    ('drained', '0.121', '2.8')
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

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
    return kc * (1.0 + 2.0 * phi) ** 3 / (1.0 - phi) ** 2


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


# ---------------------------------------------------------------- the whole decision path


@dataclass(frozen=True)
class Assessment:
    """Outputs of :func:`assess` (Fig. 20's decision path). SI units throughout.

    Attributes:
        sigma_n, zeta, v_sh, porosity, beta, viscosity, diameter, lam, delta_porosity: inputs
            [Pa, m, m/s, -, Pa⁻¹, Pa s, m, -, -].
        k_internal: internal permeability k_i [m²].
        k0: permeability scale factor used in De [m²] (Eqs. 27–28; k_i when l = D_i/u0).
        k0_source: how k0 was obtained.
        diffusivity: D_i = k_i/(βηΦ) [m²/s].
        diffusion_length: D_i/u0 [m].
        length: l = min(ζ, D_i/u0) [m].
        length_branch: ``'zeta'`` or ``'diffusion'``.
        deborah: De, Eq. 32 (``inf`` when k0 = 0).
        regime: ``'drained'``, ``'mixed'`` or ``'undrained'``.
        behaviour: ``'viscous'``, ``'viscoelastic'`` or ``'elastic'``.
        p_drained: P_d, Eq. 38 [Pa]. p_mixed: P_m, Eq. 42 [Pa].
        dp_undrained: ΔP̄, Eq. 34 [Pa] (``None`` without ΔΦ).
        lp_drained, lp_mixed, lp_undrained: Eqs. 40, 43, 41 (``None`` where not computable).
        pressure_estimate, pressure_formula: the regime's pressure [Pa] and its equation.
        liquefaction_potential, lp_formula: the regime's LP and its equation.
        critical_v_sh: V_sh at which the regime's LP = 1 [m/s] (``None`` when undrained).
        critical_v_sh_deborah: De at that V_sh (to check it stays in the regime).
        critical_delta_porosity: ΔΦ at which LP_u = 1 (always reported).
    """

    sigma_n: float
    zeta: float
    v_sh: float
    porosity: float
    beta: float
    viscosity: float
    diameter: float
    lam: float
    delta_porosity: float | None
    k_internal: float
    k0: float
    k0_source: str
    diffusivity: float
    diffusion_length: float
    length: float
    length_branch: str
    deborah: float
    regime: str
    behaviour: str
    p_drained: float
    p_mixed: float
    dp_undrained: float | None
    lp_drained: float
    lp_mixed: float
    lp_undrained: float | None
    pressure_estimate: float | None
    pressure_formula: str
    liquefaction_potential: float | None
    lp_formula: str
    critical_v_sh: float | None
    critical_v_sh_deborah: float | None
    critical_delta_porosity: float

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of all fields, plus the short keys ``k0, De, regime, LP,
        pressure_estimate, critical_v_sh`` (floats may be ``inf``)."""
        out = asdict(self)
        out["De"] = self.deborah
        out["LP"] = self.liquefaction_potential
        return out


def _resolve_permeability(
    zeta: float,
    k0: float | None,
    k_internal: float | None,
    k_boundary: float | None,
    delta: float | None,
) -> tuple[float, float, str]:
    """Return (k0 from Eqs. 27–28 or as given, k_i, source description)."""
    if k0 is not None:
        if k_boundary is not None or delta is not None:
            raise ValueError("give either k0 or k_boundary/delta, not both")
        k0 = _check("k0", k0, low=0.0, low_open=False, unit="m^2")
        if k_internal is None:
            if k0 == 0.0:
                raise ValueError("k_internal (m^2) is required when k0 = 0 (undrained)")
            return k0, k0, "given (k_i = k0, drained)"
        k_i = _positive("k_internal", k_internal, "m^2")
        return k0, k_i, "given"
    if k_internal is None:
        raise ValueError("give k0, or k_internal (optionally with k_boundary and delta)")
    k_i = _positive("k_internal", k_internal, "m^2")
    if k_boundary is None:
        if delta is not None:
            raise ValueError("delta needs k_boundary")
        return k_i, k_i, "Eq. 28 (drained, k_b = inf): k0 = k_i"
    k_b = _check("k_boundary", k_boundary, low=0.0, low_open=False, allow_inf=True, unit="m^2")
    value = permeability_scale(zeta, k_i, k_b, delta)
    if k_b == 0.0:
        return value, k_i, "Eq. 28 (undrained, k_b = 0): k0 = 0"
    if math.isinf(k_b):
        return value, k_i, "Eq. 28 (drained, k_b = inf): k0 = k_i"
    return value, k_i, "Eq. 27 (harmonic mean)"


def assess(
    sigma_n: float,
    zeta: float,
    v_sh: float,
    k0: float | None = None,
    *,
    k_internal: float | None = None,
    k_boundary: float | None = None,
    delta: float | None = None,
    porosity: float = TABLE1_POROSITY,
    beta: float = WATER_COMPRESSIBILITY,
    viscosity: float = WATER_VISCOSITY,
    diameter: float = GRAIN_DIAMETER,
    delta_porosity: float | None = None,
    lam: float = DEFAULT_LAMBDA,
) -> Assessment:
    """Follow Fig. 20: De (Eq. 32) → regime → pressure estimate and liquefaction potential.

    Permeability: give ``k0`` (then k_i = k0 unless ``k_internal`` is also given, as for
    Table 1's undrained runs, k0 = 0 (k_i)), or ``k_internal`` with optional ``k_boundary``
    and ``delta`` (Eqs. 27–28). u0 = V_sh. When ζ > D_i/u0, l = D_i/u0 and, as section 4.2
    prescribes, k0 = k_i (so De = 1) whatever the boundary permeability.

    Regime → pressure / LP / critical value:
        drained: P_d (Eq. 38), LP_d (Eq. 40), V_c with LP_d = 1;
        mixed: P_m (Eq. 42), LP_m (Eq. 43), V_c with LP_m = 1;
        undrained: ΔP̄ (Eq. 34) and LP_u (Eq. 41) need ``delta_porosity``; ΔΦ_c with LP_u = 1.

    Args:
        sigma_n: normal (initial effective) stress σ_n [Pa], > 0.
        zeta: half thickness ζ [m], > 0.
        v_sh: shear velocity V_sh [m/s], > 0.
        k0: permeability scale factor [m²], ≥ 0.
        k_internal: internal permeability k_i [m²], > 0.
        k_boundary: boundary permeability k_b [m²], ≥ 0 or inf.
        delta: boundary-layer thickness δ [m], > 0.
        porosity: Φ, in (0, 1); default 0.2.
        beta: fluid compressibility [Pa⁻¹]; default 4.5e-10.
        viscosity: η [Pa s]; default 1e-3.
        diameter: grain diameter d [m]; default 1e-3.
        delta_porosity: porosity change ΔΦ for Eqs. 34/41, |ΔΦ| < 1; default None.
        lam: statistical factor λ of Eqs. 40/43, > 0; default 0.01.

    Raises:
        ValueError: naming the argument, its value and the allowed range.

    Example:
        >>> a = assess(24e6, 0.035, 7.6, 1.97225e-14)
        >>> a.regime, a.deborah, f"{a.pressure_estimate / 1e6:.0f}", a.lp_formula
        ('mixed', 1.0, '233', 'Eq. 43')
    """
    sigma_n = _positive("sigma_n", sigma_n, "Pa")
    zeta = _positive("zeta", zeta, "m")
    v_sh = _positive("v_sh", v_sh, "m/s")
    porosity = _porosity("porosity", porosity)
    beta = _positive("beta", beta, "1/Pa")
    viscosity = _positive("viscosity", viscosity, "Pa s")
    diameter = _positive("diameter", diameter, "m")
    lam = _positive("lam", lam)
    if delta_porosity is not None:
        delta_porosity = _check("delta_porosity", delta_porosity, low=-porosity, high=1 - porosity)
    k0_value, k_i, source = _resolve_permeability(zeta, k0, k_internal, k_boundary, delta)

    d_i = internal_diffusivity(k_i, beta, viscosity, porosity)
    diffusion_length = d_i / v_sh
    if diffusion_length < zeta:
        length, branch = diffusion_length, "diffusion"
        if k0_value != k_i:
            source += "; section 4.2: l = D_i/u0 so k0 = k_i"
        k0_value = k_i
    else:
        length, branch = zeta, "zeta"
    de = deborah(zeta, v_sh, k0_value, k_i, beta, viscosity, porosity)
    regime = classify_regime(de)
    behaviour, p_eq, lp_eq = REGIME_EQUATIONS[regime]

    p_d = drained_pressure(viscosity, v_sh, zeta, k0_value)
    p_m = mixed_pressure(viscosity, porosity, v_sh, diameter, beta, k0_value)
    lp_d = lp_drained(viscosity, v_sh, zeta, k0_value, sigma_n, lam)
    lp_m = lp_mixed(viscosity, porosity, v_sh, diameter, beta, k0_value, sigma_n, lam)
    if delta_porosity is None:
        dp_u = lp_u = None
    else:
        dp_u = undrained_pressure_change(delta_porosity, beta, porosity)
        lp_u = dp_u / sigma_n
    dphi_c = critical_delta_porosity(beta, porosity, sigma_n)

    crit_v: float | None
    if regime == DRAINED:
        p_est, lp = p_d, lp_d
        crit_v = critical_v_sh_drained(k0_value, sigma_n, viscosity, zeta, lam)
    elif regime == MIXED:
        p_est, lp = p_m, lp_m
        crit_v = critical_v_sh_mixed(k0_value, sigma_n, viscosity, porosity, diameter, beta, lam)
    else:
        p_est, lp, crit_v = dp_u, lp_u, None
    crit_de = None
    if crit_v is not None and crit_v > 0.0:
        crit_de = deborah(zeta, crit_v, k0_value, k_i, beta, viscosity, porosity)

    return Assessment(
        sigma_n=sigma_n,
        zeta=zeta,
        v_sh=v_sh,
        porosity=porosity,
        beta=beta,
        viscosity=viscosity,
        diameter=diameter,
        lam=lam,
        delta_porosity=delta_porosity,
        k_internal=k_i,
        k0=k0_value,
        k0_source=source,
        diffusivity=d_i,
        diffusion_length=diffusion_length,
        length=length,
        length_branch=branch,
        deborah=de,
        regime=regime,
        behaviour=behaviour,
        p_drained=p_d,
        p_mixed=p_m,
        dp_undrained=dp_u,
        lp_drained=lp_d,
        lp_mixed=lp_m,
        lp_undrained=lp_u,
        pressure_estimate=p_est,
        pressure_formula=p_eq,
        liquefaction_potential=lp,
        lp_formula=lp_eq,
        critical_v_sh=crit_v,
        critical_v_sh_deborah=crit_de,
        critical_delta_porosity=dphi_c,
    )
