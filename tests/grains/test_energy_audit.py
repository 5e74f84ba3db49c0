"""The energy audit (Model(energy_audit=True)) against exact bookkeeping and convergence.

The closure ΔK − (works on the grains) is an identity of the symplectic Euler kick, so it
must vanish to round-off; the residual ΔK + ΔU + dissipation − works is the time stepping's
own energy error, which must vanish as Δt → 0: to first order with damping, friction or a
sticking tangential spring (the damping force and the slip use the velocities before the
kick), faster for a purely elastic collision.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import poregrain as pg
from conftest import free_grains
from poregrain.grains import parameters as gp
from poregrain.grains.hertz_mindlin import HertzMindlin
from poregrain.state import W_DRIVE, W_FLUID_TOP, W_FLUID_X_TOP, W_FX_TOP, W_V_TOP, W_V_X

R1, R2 = 0.5e-3, 0.45e-3
ROUND_OFF = 1e-12  # of the initial kinetic energy


def collide(contact: HertzMindlin, angle: float = 0.0, spin: float = 0.0, per_contact=100):
    """Two grains approaching at 1 m/s, their line of centres at ``angle`` [rad] to the
    velocity, grain 0 spinning at ``spin`` [rad/s]; run until well after they separate.
    Returns (audit terms over K0, K_end/K0)."""
    v0, gap = 1.0, 1e-7
    off = (R1 + R2) * math.sin(angle)
    along = math.sqrt((R1 + R2 + gap) ** 2 - off**2)
    model = free_grains(
        [[0.3, 0.5], [0.3 + along, 0.5 + off]],
        [[0.5 * v0, 0.0], [-0.5 * v0, 0.0]],
        [R1, R2],
        contact=contact,
        energy_audit=True,
    )
    model.state.omega[0] = spin
    model.energy[gp.E_K0] = k0 = model.kinetic_energy()
    mu = 1.0 / (1.0 / model.state.mass[0] + 1.0 / model.state.mass[1])
    k_h = contact.normal_prefactor * math.sqrt(2 * R1 * R2 / (R1 + R2))
    t_contact = 2.9432 * (5 * mu * v0**2 / (4 * k_h)) ** 0.4 / v0  # Hertz contact time
    dt = t_contact / per_contact
    model.advance(int((gap / v0 + 3 * t_contact) / dt), dt)
    assert len(model.contact_forces()[1]) == 0  # apart again
    terms = {k: v / k0 for k, v in model.energy_terms().items()}
    return terms, model.kinetic_energy() / k0


def test_elastic_collision_closes_to_round_off():
    terms, k_end = collide(HertzMindlin(damping=0.0))
    assert abs(terms["energy_closure"]) < ROUND_OFF
    for key in ("dissipation_damping", "dissipation_friction", "work_walls", "energy_elastic"):
        assert terms[key] == 0.0
    # the residual is exactly the integrator's change of kinetic energy, and small
    assert abs(terms["energy_residual"] - (k_end - 1.0)) < ROUND_OFF
    assert abs(terms["energy_residual"]) < 1e-4  # measured 9.5e-6 at 100 steps per contact


@pytest.mark.parametrize(
    "contact, angle, spin",
    [
        (HertzMindlin(damping=0.8), 0.0, 0.0),  # damped, head-on
        (HertzMindlin(damping=0.8, friction=0.5), 0.5, 300.0),  # damped, sliding, spinning
        (HertzMindlin(damping=0.0, friction=100.0), 0.5, 300.0),  # sticking spring
    ],
    ids=["damped", "sliding", "sticking"],
)
def test_residual_converges_to_first_order_and_closure_stays_round_off(contact, angle, spin):
    coarse, _ = collide(contact, angle, spin, per_contact=50)
    fine, k_end = collide(contact, angle, spin, per_contact=100)
    finer, _ = collide(contact, angle, spin, per_contact=200)
    for t in (coarse, fine, finer):
        assert abs(t["energy_closure"]) < ROUND_OFF
    # first order: halving Δt halves the residual (measured ratios 0.49–0.51)
    for a, b in ((coarse, fine), (fine, finer)):
        assert 0.4 < b["energy_residual"] / a["energy_residual"] < 0.6
    lost = fine["dissipation_damping"] + fine["dissipation_friction"]
    lost -= fine["work_tangential_stiffness"]
    assert lost == pytest.approx(1.0 - k_end, abs=abs(fine["energy_residual"]) + ROUND_OFF)
    assert fine["dissipation_damping"] >= 0.0 and fine["dissipation_friction"] >= 0.0


@pytest.fixture(scope="module")
def layer():
    return pg.prepare_layer(12, 12, walls=pg.ShearWalls(2.4e6), seed=3)


@pytest.mark.parametrize("fluid", [False, True], ids=["dry", "coupled"])
def test_sheared_layer_audit_closes_and_converges(layer, fluid):
    """12×12 layer sheared at 0.76 m/s under 2.4 MPa: the walls' work goes into friction,
    damping and elastic energy; the residual is ≤ 1e-3 of it and falls with Δt."""
    residual = []
    for safety in (0.1, 0.05):
        state, box, _ = layer
        pf = pg.PoreFluid(permeability_prefactor=4.6e-13) if fluid else None
        model = pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76),
                         fluid=pf, energy_audit=True)  # fmt: skip
        dt = model.stable_dt(safety)
        model.advance(int(400 / safety), dt)
        t = model.energy_terms()
        w = t["work_walls"]
        assert w > 0.0
        assert abs(t["energy_closure"]) < 1e-12 * w
        assert (t["work_fluid"] < 0.0) == fluid  # the fluid resists the shear's compaction
        residual.append(t["energy_residual"] / w)
    assert abs(residual[0]) < 1e-3  # measured 4.2e-4 (dry and coupled)
    assert abs(residual[1]) < abs(residual[0])


@pytest.mark.parametrize("grain_force", ["central", "adjoint"])
@pytest.mark.parametrize("drained", [True, False], ids=["drained", "undrained"])
def test_coupled_audit_fluid_books_and_restart(layer, drained, grain_force):
    """The fluid side on the sheared 12×12 layer: the compaction's p dV work goes into
    Darcy dissipation and stored energy (and the walls, undrained); the fluid solve's own
    residual is small; the coupling residual (the grid's ∇·u_s against the gathered
    −V∇P/(1−Φ)) is stated — the adjoint force closes it —, and the books restart bit for
    bit."""
    state, box, _ = layer
    walls = {} if drained else {"bottom": pg.Undrained(), "top": pg.Undrained()}
    pf = pg.PoreFluid(permeability_prefactor=4.6e-13, grain_force=grain_force, **walls)
    model = pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76),
                     fluid=pf, energy_audit=True)  # fmt: skip
    dt = model.stable_dt()
    model.advance(3000, dt)
    saved = model.get_state()
    model.advance(1000, dt)
    t = model.energy_terms()
    forcing = t["work_fluid_forcing"]
    assert forcing > 0.0 and t["dissipation_darcy"] > 0.0
    # measured: fluid residual −4.9 % (drained), −1.5 % (undrained) of the forcing
    assert abs(t["energy_fluid_residual"]) < 0.1 * forcing
    # measured: coupling residual +19 % (drained), +3 % (undrained) of the forcing; with
    # the adjoint force −0.01 % and −0.07 % (criterion fixed before: ≤ 5 %; the undrained
    # −0.07 % is the audit's O(Δt) conventions, see the spring-slider test below)
    if grain_force == "adjoint":
        assert abs(t["energy_coupling_residual"]) < 0.01 * forcing
    else:
        assert abs(t["energy_coupling_residual"]) < 0.25 * forcing
    if not drained:
        assert t["energy_fluid"] > 0.5 * forcing and t["work_fluid_walls"] < 0.0
    again = pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76),
                     fluid=pf, energy_audit=True)  # fmt: skip
    again.set_state(saved)
    again.advance(1000, dt)
    assert again.energy_terms() == t


def test_audit_leaves_the_trajectory_alone_and_restarts(layer):
    state, box, _ = layer
    audited = pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76),
                       energy_audit=True, parallel=True)  # fmt: skip
    plain = pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76))
    assert type(audited.execution).__name__ == "Serial"  # the audit runs serial
    dt = plain.stable_dt()
    audited.advance(300, dt)
    plain.advance(300, dt)
    assert np.array_equal(audited.state.position, plain.state.position)
    saved = audited.get_state()
    audited.advance(200, dt)
    again = pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76),
                     energy_audit=True)  # fmt: skip
    again.set_state(saved)
    again.advance(200, dt)
    assert np.array_equal(again.energy, audited.energy)
    late = pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76),
                    energy_audit=True)  # fmt: skip
    late.set_state(plain.get_state())  # a state without an audit: it starts there
    assert late.energy[gp.E_K0] == late.kinetic_energy()
    late.advance(100, dt)
    assert abs(late.energy_terms()["energy_closure"]) < 1e-12 * late.energy_terms()["work_walls"]
    with pytest.raises(ValueError, match="energy audit is off"):
        plain.energy_terms()
    assert "energy_residual" in audited.diagnostics()
    assert "energy_residual" not in plain.diagnostics()


def test_adjoint_coupling_books_close_with_the_walls_x_traction_under_a_spring_slider(layer):
    """The adjoint force on the sheared 12×12 layer (k_c = 4.6e-13 m², both walls undrained:
    the pressure varies along the wall rows), the top wall driven along x by a spring-slider
    (K = 1e11 Pa/m, load point at 0.76 m/s), so the fluid's x-traction on the wall grains
    acts in the wall's x dynamics: M Δv_x/Δt = F_contacts + F_drive + F_fluid,x (checked on
    the last step to 1e-10 of the contact force; the traction is ~1e-5 of it).

    The coupling residual: per solve the adjoint force's power on grains and walls is
    exactly minus the p dV power (tests/fluid/test_adjoint_force.py), but the audit pairs
    them with two O(Δt) conventions: the grains' fluid work at the mean of the velocities
    before and after the kick (−½ Σ F·(v_{n+1} − v_n) Δt against the p dV work at v_{n+1})
    and the walls' fluid forces after the solve ((F_{n+1} − F_n)·v_wall Δt, along y and
    along x). Summed step by step and taken out, the rest — the coupling's own residual — is
    bounded by 1e-5 of the p dV work (4000 steps; measured −9.4e-7, the faces' weights
    moving between solves). Without the x-traction's power in the walls' fluid work that
    residual would be larger by the traction's power (measured 3.4e-4 of the p dV work),
    which the test requires to be above 1e-4: the bound would fail."""
    state, box, _ = layer
    fluid = pg.PoreFluid(permeability_prefactor=4.6e-13, grain_force="adjoint",
                         bottom=pg.Undrained(), top=pg.Undrained())  # fmt: skip
    loading = pg.Loading("spring_slider", stiffness=1e11, load_velocity=0.76)
    model = pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76),
                     fluid=fluid, loading=loading, energy_audit=True)  # fmt: skip
    dt = model.stable_dt()
    s, w, nf = model.state, model.wall, model.state.n_free
    conventions = 0.0
    x_power = 0.0
    for _ in range(4000):
        force = model.ext[:nf].copy()
        v0 = s.velocity[:nf].copy()
        fy, fx, vx0 = w[W_FLUID_TOP], w[W_FLUID_X_TOP], w[W_V_X]
        model.advance(1, dt)
        vx = w[W_V_X]
        conventions -= 0.5 * float((force * (s.velocity[:nf] - v0)).sum()) * dt
        conventions += (w[W_FLUID_TOP] - fy) * w[W_V_TOP] * dt
        conventions += (w[W_FLUID_X_TOP] - fx) * vx * dt
        x_power += w[W_FLUID_X_TOP] * vx * dt
    t = model.energy_terms()
    forcing = t["work_fluid_forcing"]
    assert forcing > 0.0
    own = t["energy_coupling_residual"] - conventions
    assert abs(own) < 1e-5 * forcing
    assert abs(x_power) > 1e-4 * forcing
    # the wall's x dynamics on the last step: contacts, spring and the fluid's traction
    mass = model.top_wall_mass
    balance = mass * (vx - vx0) / dt - (w[W_FX_TOP] + w[W_DRIVE] + fx)
    assert fx != 0.0 and abs(balance) < 1e-10 * abs(w[W_FX_TOP])
    d = model.diagnostics()
    assert d["fluid_shear_stress"] == -w[W_FLUID_X_TOP] / model.box.area
