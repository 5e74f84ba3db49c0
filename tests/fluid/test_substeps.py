"""Sub-stepped fluid solves: the automatic choice of k and the force extrapolation between
solves (docs/physics.md, "Sub-stepping the fluid")."""

from __future__ import annotations

import numpy as np
import pytest
import reference_kernels as K

import poregrain as pg
from poregrain.fluid.pore_fluid import (
    AUTO_SUBSTEPS_MAX,
    AUTO_SUBSTEPS_PHASE,
    auto_substeps,
    fluid_frequency,
)


@pytest.fixture(scope="module")
def layer36():
    return pg.prepare_layer(24, 36, walls=pg.ShearWalls(2.4e6), seed=1)


def test_auto_substeps_is_the_largest_k_within_the_phase_bound():
    beta, rho, phi, h = 4.5e-10, 2640.0, 0.17, 2e-3
    w = fluid_frequency(beta, rho, phi, h)
    assert w == pytest.approx(1.0 / (h * np.sqrt(rho * beta * phi * (1 - phi))), rel=1e-12)
    for dt in (2e-8, 5e-8, 1e-7, 1.3e-7, 2e-7, 1e-6):
        k = auto_substeps(beta, rho, phi, h, dt)
        assert 1 <= k <= AUTO_SUBSTEPS_MAX
        if 1 < k:
            assert k * w * dt <= AUTO_SUBSTEPS_PHASE
        if k < AUTO_SUBSTEPS_MAX:
            assert (k + 1) * w * dt > AUTO_SUBSTEPS_PHASE
    # a stiffer fluid (smaller β) or a finer grid allows fewer steps per solve
    assert auto_substeps(4.5e-12, rho, phi, h, 1e-7) < auto_substeps(beta, rho, phi, h, 1e-7)
    assert auto_substeps(beta, rho, phi, h / 4, 1e-7) < auto_substeps(beta, rho, phi, h, 1e-7)
    # a dilute layer is judged at the dense porosity cap (it may compact later)
    assert fluid_frequency(beta, rho, 0.6, h) == fluid_frequency(beta, rho, 0.2, h)


def test_model_resolves_automatic_substeps_and_reports_them(layer36):
    state, box, _ = layer36
    walls = pg.ShearWalls(2.4e6, 0.0)
    auto = pg.Model(state.copy(), box, pg.HertzMindlin(), walls, fluid=pg.PoreFluid(substeps=0))
    dt = auto.stable_dt()
    with pytest.warns(RuntimeWarning, match="lowered from 4 to 3"):  # the node-phase check
        auto.advance(1, dt)
    f = auto.fluid
    nf = auto.state.n_free
    rho = float(np.mean(1.0 / (auto.state.inv_mass[:nf] * auto.state.volume[:nf])))
    assert rho == pytest.approx(2640.0, rel=1e-3)
    assert f.substeps == int(f.field.iparams[K.IP_SUBSTEPS]) == f.describe()["substeps_used"]
    # the rule on the mean porosity: 24x36 at 2.4 MPa, k ω_f Δt = 0.598 (k = 5: 0.75) ...
    assert f.resolve_substeps(auto, dt) == 4
    # ... but its stiffest interior node (Φ ≈ 0.11) is at 0.73 with k = 4: k = 3 in use
    assert f.substeps == 3 and f.node_phase(auto, dt) <= AUTO_SUBSTEPS_PHASE
    fixed = pg.Model(state.copy(), box, pg.HertzMindlin(), walls, fluid=pg.PoreFluid(substeps=1))
    fixed.advance(1, dt)
    assert fixed.fluid.substeps == 1
    presc = pg.Model(
        state.copy(), box, pg.HertzMindlin(), walls, fluid=pg.PoreFluid(mode="prescribed")
    )
    presc.advance(1, dt)
    assert presc.fluid.substeps == 1  # no force back: the paper's per-step solve


def test_forces_are_extrapolated_on_the_line_through_the_last_two_solves(layer36):
    """Between solves every grain's fluid force moves by (F_n − F_{n−1})/k per step, and at
    the next solve it is the gathered force again."""
    state, box, _ = layer36
    fluid = pg.PoreFluid(permeability_prefactor=4.6e-13, bottom=pg.Undrained(), substeps=4)
    model = pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76), fluid=fluid)
    dt = model.stable_dt()
    model.advance(400, dt)  # 100 solves: the pressure field is alive
    assert model.fluid.field.clock[K.C_COUNTER] == 0.0
    held = model.fluid.field.held
    f_solve = model.ext.copy()
    assert np.array_equal(held[0], f_solve)
    rate = held[1].copy()
    assert np.abs(rate).max() > 1e-9 * np.abs(f_solve).max()  # the forces do change
    f_wall = model.wall[8]
    r_wall = model.fluid.field.clock[K.C_RATE_TOP]
    for j in (1, 2, 3):
        model.advance(1, dt)
        expected = f_solve + sum(rate for _ in range(j))  # the kernel adds the rate each step
        np.testing.assert_allclose(model.ext, expected, rtol=0, atol=1e-12 * np.abs(f_solve).max())
        assert model.wall[8] == pytest.approx(f_wall + j * r_wall, rel=1e-12)
    model.advance(1, dt)  # a solve: the gathered force, and a new rate from the old line
    assert model.fluid.field.clock[K.C_COUNTER] == 0.0
    np.testing.assert_allclose(held[1], (model.ext - f_solve) / 4, rtol=1e-12, atol=1e-30)


def _kick_response(layer, substeps):
    """P̄(t) after a 0.05 m/s compaction kick of the top wall, locally undrained layer."""
    state, box, _ = layer
    fluid = pg.PoreFluid(
        permeability_prefactor=4.6e-14, bottom=pg.Undrained(), top=pg.Undrained(),
        substeps=substeps,
    )  # fmt: skip
    model = pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.0), fluid=fluid)
    dt = model.stable_dt()
    model.advance(4000, dt)
    model.wall[2] = -0.05
    out = []
    for _ in range(100):
        model.advance(40, dt)
        out.append(model.diagnostics()["pressure_mean"])
    return np.array(out)


def test_sub_stepped_kick_response_follows_the_every_step_solve(layer36):
    """The stiffest case of the automatic rule (k ω_f Δt = 0.6 at k = 4 here): the P̄ response
    stays within 3 % of the k = 1 response (measured 1.7 % over 8000 steps; holding the
    forces constant instead, 19 %, with 7.7× the kinetic energy left)."""
    p1 = _kick_response(layer36, 1)
    p4 = _kick_response(layer36, 4)
    amplitude = np.abs(p1 - p1[0]).max()
    assert amplitude > 1e3  # [Pa]: a real response
    assert np.abs(p4 - p1).max() < 0.03 * amplitude


def test_node_phase_check_lowers_automatic_substeps(layer36):
    import reference_kernels as fk

    from poregrain.fluid.pore_fluid import AUTO_SUBSTEPS_PHASE, fluid_frequency

    state, box, _ = layer36
    walls = pg.ShearWalls(2.4e6, 0.0)
    model = pg.Model(state.copy(), box, pg.HertzMindlin(), walls, fluid=pg.PoreFluid(substeps=0))
    dt = model.stable_dt()
    with pytest.warns(RuntimeWarning, match="sub-steps lowered"):  # warned once, at step 0
        model.advance(1, dt)
    f = model.fluid
    k = f.substeps
    assert k >= 2 and f.fallbacks == 1
    model.advance(k - 1 - (model.steps - 1) % k, dt)  # to the next solve boundary
    assert f.field.clock[fk.C_COUNTER] == 0.0
    # the phase the check computes: k ω_f(Φ_min) Δt over the interior nodes
    density, spacing = f._stiffness_inputs(model)
    phi_min = float(f.field.porosity[1:-1].min())
    expected = k * fluid_frequency(4.5e-10, density, phi_min, spacing) * dt
    assert f.node_phase(model, dt) == pytest.approx(expected, rel=1e-12)
    # a dense node (Φ = 0.05) is much stiffer: the check lowers k until the phase is within
    f.field.porosity[3, 3] = 0.05
    new = f.check_phase(model, dt)
    assert 1 <= new < k and f.substeps == new
    assert f.node_phase(model, dt) <= AUTO_SUBSTEPS_PHASE or new == 1
    assert f.describe()["substeps_fallbacks"] == 2
    model.advance(2 * new, dt)  # the run goes on with the new k
    assert np.isfinite(model.fluid.field.pressure).all()
    # the default (every step) and fixed k are never changed
    fixed = pg.Model(state.copy(), box, pg.HertzMindlin(), walls, fluid=pg.PoreFluid(substeps=4))
    fixed.advance(4, dt)
    fixed.fluid.field.porosity[3, 3] = 0.05
    assert fixed.fluid.check_phase(fixed, dt) == 4
