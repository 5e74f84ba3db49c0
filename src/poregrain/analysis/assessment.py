"""The whole decision path of Fig. 20 for one layer: :func:`assess` and its :class:`Assessment`.

From the layer's stress, height, velocity and fluid to De, the regime, the pressure estimate
and the liquefaction potential (Goren et al. 2011, sections 4, 6.3). SI units throughout.

Example:
    >>> a = assess(sigma_n=2.4e6, zeta=0.035, v_sh=0.76, k0=1.97225e-14)
    >>> a.regime, f"{a.deborah:.3g}", f"{a.liquefaction_potential:.2g}"
    ('drained', '0.121', '2.8')
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from poregrain.analysis.liquefaction_potential import (
    critical_delta_porosity,
    critical_v_sh_drained,
    critical_v_sh_mixed,
    drained_pressure,
    lp_drained,
    lp_mixed,
    mixed_pressure,
    undrained_pressure_change,
)
from poregrain.analysis.regime import (
    DEFAULT_LAMBDA,
    DRAINED,
    GRAIN_DIAMETER,
    MIXED,
    REGIME_EQUATIONS,
    TABLE1_POROSITY,
    WATER_COMPRESSIBILITY,
    WATER_VISCOSITY,
    _check,
    _porosity,
    _positive,
    classify_regime,
    deborah,
    internal_diffusivity,
    permeability_scale,
)

__all__ = [
    "Assessment",
    "assess",
]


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
