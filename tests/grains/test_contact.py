"""The contact law against theory: Hertz force–overlap (Eq. 5), contact duration, restitution
for both damping readings, and Coulomb stick/slip (Eqs. 6–7)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import free_grains
from poregrain.grains.hertz_mindlin import HertzMindlin

R1, R2 = 0.5e-3, 0.45e-3


def collide(contact: HertzMindlin, v0: float, dt_fraction: float = 0.005):
    """Head-on collision of two grains approaching at relative speed v0 [m/s].

    Returns (overlaps, normal forces, contact duration [s], restitution, model)."""
    gap = 1e-7
    pos = [[0.3, 0.5], [0.3 + R1 + R2 + gap, 0.5]]
    model = free_grains(pos, [[0.5 * v0, 0.0], [-0.5 * v0, 0.0]], [R1, R2], contact=contact)
    m1, m2 = model.state.mass[:2]
    mu = m1 * m2 / (m1 + m2)
    r_ij = 2 * R1 * R2 / (R1 + R2)  # the paper's harmonic mean
    k_h = contact.normal_prefactor * math.sqrt(r_ij)
    xi_max = (5 * mu * v0**2 / (4 * k_h)) ** 0.4
    t_theory = 2.9432 * xi_max / v0
    dt = dt_fraction * t_theory
    model.advance(int(gap / v0 / dt) - 1, dt)
    overlaps, forces = [], []
    steps_in_contact = 0
    started = False
    for _ in range(int(4 * t_theory / dt)):
        model.advance(1, dt)
        pairs, fn, _ = model.contact_forces()
        d = model.state.position[1, 0] - model.state.position[0, 0]
        xi = R1 + R2 - d
        if xi > 0:
            started = True
            steps_in_contact += 1
            overlaps.append(xi)
            forces.append(fn[0] if len(fn) else 0.0)
        elif started:
            break
    v = model.state.velocity
    restitution = (v[1, 0] - v[0, 0]) / v0
    return np.array(overlaps), np.array(forces), steps_in_contact * dt, restitution, t_theory


def test_hertz_force_overlap_law_and_contact_duration():
    contact = HertzMindlin(damping=0.0)
    xi, fn, duration, e, t_theory = collide(contact, v0=1.0)
    r_ij = 2 * R1 * R2 / (R1 + R2)
    expected = contact.normal_prefactor * np.sqrt(r_ij) * xi**1.5
    # the undamped law F = √2 E/(3(1−ν²)) √(R_ij) ξ^{3/2} (Eq. 5, √2·E reading)
    assert np.max(np.abs(fn - expected) / expected.max()) < 1e-9
    assert abs(duration - t_theory) / t_theory < 0.02
    assert abs(e - 1.0) < 0.01  # elastic without damping


@pytest.mark.parametrize("mode", ["natural", "literal"])
def test_restitution_for_both_damping_readings(mode, capsys):
    contact = HertzMindlin(damping=0.8, damping_mode=mode)
    e1 = collide(contact, v0=0.5)[3]
    e2 = collide(contact, v0=2.0)[3]
    with capsys.disabled():
        print(
            f"\n  restitution, damping_mode={mode!r}, gamma=0.8: e(0.5 m/s)={e1:.4f} "
            f"e(2 m/s)={e2:.4f}"
        )
    if mode == "natural":
        # γ√(k̃_n m_ij) ξ̇ with k̃_n ∝ ξ^½: a velocity-independent restitution below one
        assert 0.05 < e1 < 0.95
        assert abs(e1 - e2) < 0.01
    else:
        # γ m_ij ξ̇ with γ = 0.8 s⁻¹ at contact frequencies ~1e6 s⁻¹: essentially elastic
        assert e1 > 0.999 and e2 > 0.999


R_ON_WALL = 0.5e-3  # radius of the grain resting on a wall grain [m]


def _grain_on_wall_grain(contact, big: float, fn: float, length: float, y_top: float):
    """A grain of radius `R_ON_WALL` resting on one huge wall grain of radius ``big`` [m] at
    the middle of a box ``length`` [m] long, pressed on it by gravity with ``fn`` [N], at its
    Hertz overlap."""
    r = R_ON_WALL
    mass = 2640 * 4 / 3 * math.pi * r**3
    xi0 = (fn / (contact.normal_prefactor * math.sqrt(2 * r * big / (r + big)))) ** (2 / 3)
    x = 0.5 * length
    pos = [[x, big + r - xi0], [x, 0.0]]
    return free_grains(pos, np.zeros((2, 2)), [r, big], length=length, n_bottom=1,
                       contact=contact, gravity=(0.0, -fn / mass), y_top=y_top)  # fmt: skip


def _grain_on_flat(push_ratio: float):
    """A grain on a (nearly flat) huge wall grain, loaded by gravity, pushed sideways."""
    contact = HertzMindlin(friction=0.5)
    fn = 0.5  # N
    model = _grain_on_wall_grain(contact, 0.05, fn, length=1.0, y_top=0.2)
    model.state.inv_inertia[0] = 0.0  # no rolling: a pure sliding test
    dt = model.stable_dt(stress=1e6) * 0.5
    model.advance(20000, dt)  # settle
    model.ext[0, 0] = push_ratio * contact.friction * fn
    x0 = model.state.position[0, 0]
    model.advance(500, dt)
    # the tangential spring is undamped (Eq. 6 has no tangential damping): average the
    # contact force over many of its oscillations
    fns, fts = [], []
    for _ in range(200):
        model.advance(10, dt)
        _, fnormal, ft = model.contact_forces()
        fns.append(fnormal[0])
        fts.append(ft[0])
    dx = model.state.position[0, 0] - x0
    return dx, model.state.velocity[0, 0], float(np.mean(fns)), float(np.mean(fts))


def test_sticks_below_coulomb_limit():
    dx, vx, fn, ft = _grain_on_flat(0.9)
    # bounded elastic deflection only (the undamped tangential spring oscillates)
    assert abs(dx) < 1e-6
    assert abs(abs(ft) - 0.9 * 0.5 * fn) / (0.5 * fn) < 0.01


def test_slides_at_coulomb_limit():
    dx, vx, fn, ft = _grain_on_flat(1.1)
    assert dx > 1e-6 and vx > 0
    assert abs(abs(ft) - 0.5 * fn) / (0.5 * fn) < 1e-6


@pytest.mark.parametrize("nu", [0.0, 0.25, 0.4])
def test_eq7_stiffness_ratio_both_readings(nu) -> None:
    from poregrain.grains.hertz_mindlin import HertzMindlin

    paper = HertzMindlin(poisson_ratio=nu)
    mindlin = HertzMindlin(poisson_ratio=nu, tangential_stiffness="mindlin")
    # printed Eq. 7 over Eq. 5 (secant k_n = F_n/ξ): 6(1−ν)/(2−ν)
    assert paper.tangential_prefactor / paper.normal_prefactor == pytest.approx(
        6 * (1 - nu) / (2 - nu), rel=1e-12
    )
    # Mindlin: k_t = 8 G* a, G* = E/(4(1+ν)(2−ν)), a = √(R ξ)/√2 (R the harmonic mean,
    # twice the reduced radius), against the same secant k_n = (4/3) E/(2(1−ν²)) √(R ξ/2)·√2
    e = mindlin.young_modulus
    g_star = e / (4 * (1 + nu) * (2 - nu))
    e_star = e / (2 * (1 - nu**2))
    assert mindlin.tangential_prefactor / mindlin.normal_prefactor == pytest.approx(
        8 * g_star / (4.0 / 3.0 * e_star), rel=1e-12
    )
    with pytest.raises(Exception, match="tangential_stiffness"):
        HertzMindlin(tangential_stiffness="hooke")


def _rolling_disc(mu_r: float, v0: float, duration: float):
    """A disc rolling without slip on a nearly flat huge wall grain (radius 10 m: its
    curvature tilts gravity by < 1e-5 rad over the run), loaded by gravity, started at
    speed ``v0`` with the spin of pure rolling; returns (distance [m], final speed [m/s],
    the expected deceleration [m/s²])."""
    contact = HertzMindlin(friction=0.5, rolling_friction=mu_r)
    big = 10.0
    r = R_ON_WALL
    mass = 2640 * 4 / 3 * math.pi * r**3
    fn = 0.05  # N
    model = _grain_on_wall_grain(contact, big, fn, length=100.0, y_top=big + 0.1)
    dt = model.stable_dt(stress=1e6) * 0.5
    model.advance(20000, dt)  # settle on the wall grain
    model.state.velocity[0] = (v0, 0.0)
    model.state.omega[0] = -v0 / r  # rolling to +x: the contact point at rest
    x0 = model.state.position[0, 0]
    model.advance(int(round(duration / dt)), dt)
    # ½ m v² + ½ I ω² with v = −ω r and I = 0.4 m r² (solid sphere), decelerated by the
    # torque μ_r R* F_n: a = μ_r R* F_n r / (I + m r²)
    r_star = r * big / (r + big)
    decel = mu_r * r_star * fn * r / (1.4 * mass * r**2)
    return model.state.position[0, 0] - x0, float(model.state.velocity[0, 0]), decel


def test_rolling_resistance_stops_a_disc_in_the_predicted_distance():
    """With rolling friction μ_r a disc rolling on a plane decelerates uniformly at
    a = μ_r R* F_n r/(I + m r²) (the torque μ_r R* F_n against the spin, the plane's
    friction keeping the rolling): it stops after v0²/(2a). Within 3 %, and it stays
    stopped (the speed left is below 1 % of v0)."""
    v0 = 0.1
    mu_r = 0.02
    _, _, decel = _rolling_disc(mu_r, v0, 0.0)
    t_stop = v0 / decel
    distance, v_end, _ = _rolling_disc(mu_r, v0, 2.0 * t_stop)
    expected = v0**2 / (2 * decel)
    assert abs(distance / expected - 1.0) < 0.03
    assert abs(v_end) < 0.01 * v0


def test_without_rolling_friction_the_disc_keeps_rolling():
    """μ_r = 0 (the default): the same disc rolls on at v0 (no slip, no loss: within 1 %
    over the time the rolling resistance would stop it in)."""
    v0 = 0.1
    _, _, decel = _rolling_disc(0.02, v0, 0.0)
    t = 2.0 * v0 / decel
    distance, v_end, _ = _rolling_disc(0.0, v0, t)
    assert abs(v_end / v0 - 1.0) < 0.01
    assert abs(distance / (v0 * t) - 1.0) < 0.01
