"""Unit tests of poregrain.analysis.dimensionless (Goren et al. 2011, sections 4, 6.3)."""

from __future__ import annotations

import doctest
import math

import pytest

from poregrain.analysis import assessment, liquefaction_potential, regime
from poregrain.analysis import dimensionless as dl
from poregrain.analysis.dimensionless import (
    assess,
    carman_kozeny,
    classify_regime,
    critical_delta_porosity,
    critical_v_sh_drained,
    critical_v_sh_mixed,
    deborah,
    drained_pressure,
    internal_diffusivity,
    length_scale,
    lp_drained,
    lp_mixed,
    lp_undrained,
    mixed_pressure,
    permeability_scale,
    pressure_profile,
    undrained_pressure_change,
)

BETA, ETA, PHI = 4.5e-10, 1e-3, 0.2
K_D9 = 4.2875 * 4.6e-15  # Eq. 24 at Phi = 0.2


def test_doctests() -> None:
    results = [doctest.testmod(m) for m in (dl, regime, liquefaction_potential, assessment)]
    assert sum(r.attempted for r in results) > 10 and not any(r.failed for r in results)


def test_carman_kozeny_factor_at_table_porosity() -> None:
    assert carman_kozeny(0.2, 1.0) == pytest.approx(4.2875, rel=1e-14)
    assert carman_kozeny(0.2, 4.6e-11) == pytest.approx(1.97225e-10, rel=1e-12)
    assert carman_kozeny(0.0 + 1e-12, 1.0) == pytest.approx(1.0, rel=1e-9)


def test_internal_diffusivity() -> None:
    assert internal_diffusivity(1.97225e-9, BETA, ETA, PHI) == pytest.approx(21913.9, rel=1e-5)


def test_permeability_scale_limits_and_harmonic_mean() -> None:
    k_i, zeta = 1e-12, 0.035
    assert permeability_scale(zeta, k_i) == k_i
    assert permeability_scale(zeta, k_i, k_b=math.inf) == k_i
    assert permeability_scale(zeta, k_i, k_b=0.0) == 0.0
    # Eq. 27 and its Eq. 28 limits: k_b >> k_i -> k_i ; k_b << k_i -> zeta k_b / delta
    assert permeability_scale(zeta, k_i, k_b=1e-3, delta=1e-3) == pytest.approx(k_i, rel=1e-6)
    assert permeability_scale(zeta, k_i, k_b=1e-20, delta=1e-3) == pytest.approx(
        zeta * 1e-20 / 1e-3, rel=1e-6
    )
    mid = permeability_scale(zeta, k_i, k_b=1e-14, delta=1e-3)
    assert mid == pytest.approx(zeta * k_i * 1e-14 / (1e-3 * k_i + zeta * 1e-14))
    with pytest.raises(ValueError, match="delta"):
        permeability_scale(zeta, k_i, k_b=1e-14)


def test_length_scale() -> None:
    assert length_scale(0.035, 0.21914, 0.76) == 0.035
    assert length_scale(0.035, 0.21914, 7.6) == pytest.approx(0.21914 / 7.6)


def test_deborah_branches() -> None:
    # l = zeta
    assert deborah(0.035, 0.76, K_D9) == pytest.approx(0.035 * 0.76 * BETA * ETA * PHI / K_D9)
    # l = D_i/u0 with k0 = k_i gives exactly 1 (section 4.2)
    assert deborah(0.035, 7.6, K_D9) == 1.0
    # undrained
    assert deborah(0.035, 0.76, 0.0, k_i=1.97e-9) == math.inf
    with pytest.raises(ValueError, match="k_i"):
        deborah(0.035, 0.76, 0.0)
    # drained, small system: De < 1 always (section 4.1)
    for v in (1e-3, 0.1, 1.0, 7.0):
        assert deborah(0.035, v, K_D9) <= 1.0


def test_classify_regime_thresholds() -> None:
    assert classify_regime(0.0) == "drained"
    assert classify_regime(0.121) == "drained"
    assert classify_regime(0.3) == "drained"
    assert classify_regime(0.32) == "mixed"
    assert classify_regime(1.0) == "mixed"
    assert classify_regime(3.1) == "mixed"
    assert classify_regime(3.2) == "undrained"
    assert classify_regime(math.inf) == "undrained"
    assert classify_regime(0.5, drained_max=0.6, undrained_min=2.0) == "drained"
    with pytest.raises(ValueError):
        classify_regime(-1.0)


def test_pressure_estimates() -> None:
    # Eq. 42 for D10 -> 233 MPa (section 6.3)
    assert mixed_pressure(ETA, PHI, 7.6, 1e-3, BETA, K_D9) / 1e6 == pytest.approx(233, abs=0.5)
    # Eq. 38 is Eq. 36 at z = 0 with dPhi/dt = -V_sh/zeta
    zeta, v = 0.035, 0.76
    assert drained_pressure(ETA, v, zeta, K_D9) == pytest.approx(
        pressure_profile(0.0, zeta, K_D9, -v / zeta, ETA)
    )
    assert drained_pressure(ETA, v, zeta, 0.0) == math.inf
    # U14: dPhi = -2e-4 at Phi = 0.2385 -> P ~ sigma_n = 2.4 MPa (Eq. 34)
    assert undrained_pressure_change(-2e-4, BETA, 0.2385) == pytest.approx(2.4e6, rel=0.03)
    assert undrained_pressure_change(2e-4, BETA, 0.2385) < 0  # dilation depressurizes


def test_pressure_profile_shape() -> None:
    zeta, k0, rate = 0.02, 1e-13, -0.5
    assert pressure_profile(zeta, zeta, k0, rate, ETA) == 0.0
    assert pressure_profile(-zeta, zeta, k0, rate, ETA) == 0.0
    assert pressure_profile(0.01, zeta, k0, rate, ETA) == pytest.approx(
        0.75 * pressure_profile(0.0, zeta, k0, rate, ETA)
    )
    assert pressure_profile(0.0, zeta, k0, -rate, ETA) < 0  # dilation -> suction
    with pytest.raises(ValueError, match="z"):
        pressure_profile(0.03, zeta, k0, rate, ETA)


def test_liquefaction_potentials_and_criticals() -> None:
    # Field example, section 6.3: 10 m soil, k = 1e-10, sigma' = 0.15 MPa -> V_sh > 0.3 m/s
    v_c = critical_v_sh_drained(1e-10, 0.15e6, ETA, 10.0)
    assert v_c == pytest.approx(0.3)
    assert lp_drained(ETA, v_c, 10.0, 1e-10, 0.15e6) == pytest.approx(1.0)
    # Gouge at 1 km: Phi = 0.1, sigma_n = 15 MPa -> dPhi = -6e-4
    dphi = critical_delta_porosity(BETA, 0.1, 15e6)
    assert dphi == pytest.approx(-6e-4, rel=0.02)
    assert lp_undrained(dphi, BETA, 0.1, 15e6) == pytest.approx(1.0)
    # D10: LP_m ~ 0.1 (Eq. 43); critical V for LP_m = 1
    assert lp_mixed(ETA, PHI, 7.6, 1e-3, BETA, K_D9, 24e6) == pytest.approx(0.0973, abs=5e-4)
    v_m = critical_v_sh_mixed(K_D9, 24e6, ETA, PHI, 1e-3, BETA)
    assert lp_mixed(ETA, PHI, v_m, 1e-3, BETA, K_D9, 24e6) == pytest.approx(1.0)
    # lambda scales linearly
    assert lp_drained(ETA, 1.0, 1.0, 1e-12, 1e6, lam=1.0) == pytest.approx(
        100 * lp_drained(ETA, 1.0, 1.0, 1e-12, 1e6)
    )


def test_assess_drained_d11() -> None:
    a = assess(2.4e6, 0.035, 0.76, K_D9)
    assert a.regime == "drained" and a.behaviour == "viscous"
    assert a.length_branch == "zeta" and a.length == 0.035
    assert a.deborah == pytest.approx(0.12138, rel=1e-4)
    assert a.lp_formula == "Eq. 40" and a.liquefaction_potential == pytest.approx(2.8098, rel=1e-4)
    assert a.pressure_estimate == pytest.approx(a.p_drained)
    assert a.liquefaction_potential * a.critical_v_sh == pytest.approx(0.76)
    d = a.to_dict()
    for key in ("k0", "De", "regime", "LP", "pressure_estimate", "critical_v_sh"):
        assert key in d


def test_assess_mixed_d10_uses_k_internal_when_diffusion_limited() -> None:
    a = assess(24e6, 0.035, 7.6, K_D9)
    assert a.regime == "mixed" and a.deborah == 1.0 and a.length_branch == "diffusion"
    assert a.pressure_estimate / 1e6 == pytest.approx(233, abs=0.5)
    # partially drained boundaries do not matter when l = D_i/u0 (section 4.2: k0 = k_i)
    b = assess(24e6, 0.035, 7.6, k_internal=K_D9, k_boundary=1e-18, delta=1e-3)
    assert b.k0 == K_D9 and b.deborah == 1.0


def test_assess_undrained() -> None:
    a = assess(2.4e6, 0.035, 0.76, 0.0, k_internal=1.97e-9)
    assert a.regime == "undrained" and a.deborah == math.inf
    assert a.liquefaction_potential is None and a.pressure_estimate is None
    assert a.critical_v_sh is None
    assert a.critical_delta_porosity == pytest.approx(-BETA * PHI * (1 - PHI) * 2.4e6)
    b = assess(2.4e6, 0.035, 0.76, k_internal=1.97e-9, k_boundary=0.0, delta_porosity=-2e-4)
    assert b.k0 == 0.0 and b.lp_formula == "Eq. 41"
    assert b.liquefaction_potential == pytest.approx(2e-4 / (BETA * PHI * (1 - PHI) * 2.4e6))
    assert b.pressure_estimate == pytest.approx(b.dp_undrained)


def test_assess_partial_drainage_eq27() -> None:
    k_i, k_b, delta, zeta = 1e-12, 1e-17, 1e-3, 0.035
    a = assess(2.4e6, zeta, 0.76, k_internal=k_i, k_boundary=k_b, delta=delta)
    assert a.k0 == pytest.approx(permeability_scale(zeta, k_i, k_b, delta))
    assert a.k0_source.startswith("Eq. 27")
    assert a.deborah == pytest.approx(zeta * 0.76 * BETA * ETA * PHI / a.k0)
    assert a.regime == "undrained"  # De ~ 6.8 for this tight boundary


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(sigma_n=-1.0), "sigma_n"),
        (dict(sigma_n=math.nan), "sigma_n"),
        (dict(zeta=0.0), "zeta"),
        (dict(v_sh=0.0), "v_sh"),
        (dict(k0=-1e-12), "k0"),
        (dict(porosity=1.0), "porosity"),
        (dict(porosity=0.0), "porosity"),
        (dict(beta=0.0), "beta"),
        (dict(viscosity=-1.0), "viscosity"),
        (dict(diameter=0.0), "diameter"),
        (dict(lam=0.0), "lam"),
        (dict(delta_porosity=-0.5), "delta_porosity"),
        (dict(k0=None), "k0"),
        (dict(k0=0.0), "k_internal"),
        (dict(k0=None, k_internal=1e-12, k_boundary=1e-14), "delta"),
        (dict(k0=None, k_internal=1e-12, k_boundary=-1.0, delta=1e-3), "k_boundary"),
        (dict(k_boundary=1e-14, delta=1e-3), "not both"),
        (dict(sigma_n="abc"), "sigma_n"),
    ],
)
def test_assess_validation(kwargs: dict, match: str) -> None:
    base = dict(sigma_n=2.4e6, zeta=0.035, v_sh=0.76, k0=1e-14)
    base.update(kwargs)
    with pytest.raises(ValueError, match=match):
        assess(**base)


def test_error_message_names_value_and_range() -> None:
    with pytest.raises(ValueError) as info:
        assess(sigma_n=-5.0, zeta=0.035, v_sh=0.76, k0=1e-14)
    msg = str(info.value)
    assert "sigma_n" in msg and "-5.0" in msg and "(0, inf)" in msg
