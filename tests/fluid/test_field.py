"""FluidField: prescribed-motion physics (Eqs. 34, 51), force balance, modes, restart."""

import numpy as np
import pytest
from fluid_lattice import compacted, make_lattice

from poregrain.fluid import Drained, FluidField, PoreFluid, Undrained, prescribed_motion

BETA = 4.5e-10


def field_for(lat, **kw):
    return FluidField(PoreFluid(**kw), lat["Lx"], lat["y_bottom"], lat["y_top"], lat["a"])


def motion_of(lat, height_of_t, rate_of_t):
    def motion(t):
        H = height_of_t(t)
        pos, vel = compacted(lat, H, rate_of_t(t))
        return pos, vel, lat["y_bottom"] + H

    return motion


def run_motion(field, lat, motion, dt, n):
    return prescribed_motion(field, motion, lat["radius"], lat["volume"], lat["n_free"],
                             lat["n_bottom"], lat["thickness"], dt, n)  # fmt: skip


def test_grid_shape_and_geometry():
    lat = make_lattice()
    f = field_for(lat)
    assert (f.ny, f.nx) == (11, 12)
    assert f.grid_y()[0] == 0.0 and f.grid_y()[-1] == pytest.approx(lat["y_top"])
    assert f.grid_y(0.0, 0.03)[-1] == pytest.approx(0.03)
    assert f.grid_x()[1] == pytest.approx(f.dx)


@pytest.mark.parametrize("forcing", ["porosity_rate", "velocity_divergence"])
def test_drained_layer_at_rest_stays_at_zero(forcing):
    lat = make_lattice()
    f = field_for(lat, forcing=forcing)
    H0 = lat["y_top"]
    out = run_motion(f, lat, motion_of(lat, lambda t: H0, lambda t: 0.0), 1e-6, 100)
    assert np.abs(f.pressure).max() == 0.0
    assert out["pressure_max"].max() == 0.0


@pytest.mark.parametrize("forcing", ["porosity_rate", "velocity_divergence"])
def test_undrained_uniform_compaction_eq34(forcing):
    """ΔP̄ = −ΔΦ/(βΦ(1−Φ)) (Eq. 34) with Φ the initial porosity."""
    lat = make_lattice()
    f = field_for(lat, forcing=forcing, bottom=Undrained(), top=Undrained())
    H0, T, eps, n = lat["y_top"], 1e-4, 1e-3, 100
    dt = T / n
    rate = -eps * H0 / T
    run_motion(f, lat, motion_of(lat, lambda t: H0 + rate * t, lambda t: rate), dt, n)
    phi0 = lat["phi_exact"]
    phi1 = 1.0 - (1.0 - phi0) * H0 / (H0 * (1 - eps))
    expected = -(phi1 - phi0) / (BETA * phi0 * (1 - phi0))
    got = f.diagnostics()["pressure_mean"]
    print(f"Eq. 34 [{forcing}]: P = {got:.6e} Pa, expected {expected:.6e}, "
          f"rel err {got / expected - 1:.2e}")  # fmt: skip
    assert got == pytest.approx(expected, rel=1e-2)
    assert f.pressure.max() - f.pressure.min() < 1e-6 * abs(expected)  # uniform


@pytest.mark.parametrize("forcing", ["porosity_rate", "velocity_divergence"])
def test_undrained_closed_cycle_returns(forcing):
    lat = make_lattice()
    f = field_for(lat, forcing=forcing, bottom=Undrained(), top=Undrained())
    H0, T, eps, n = lat["y_top"], 1e-4, 1e-3, 200
    dt = T / n
    amp = eps * H0 / 2

    def H(t):  # compaction then dilation back: H(0) = H(T) = H0
        return H0 - amp * (1 - np.cos(2 * np.pi * t / T))

    def rate(t):
        return -amp * 2 * np.pi / T * np.sin(2 * np.pi * t / T)

    out = run_motion(f, lat, motion_of(lat, H, rate), dt, n)
    peak = np.abs(out["pressure_max"]).max()
    final = np.abs(f.pressure).max()
    print(f"cycle [{forcing}]: peak {peak:.4e} Pa, final |P| {final:.3e} Pa, "
          f"ratio {final / peak:.2e}")  # fmt: skip
    assert final < 1e-3 * peak


def test_drained_steady_compaction_eq51():
    """Steady uniform compaction, drained walls, De << 1: parabolic P(z).

    The model (Eq. 18) gives P(z) = (η/(2k)) (−(dΦ/dt)/(1−Φ)) (ζ² − z²) (Eqs. 45–46); Eq. 51
    drops the 1/(1−Φ) via ln(1−Φ) ≈ −Φ (Eq. 47), a factor (1−Φ) = 0.79 here; we compare with
    the former and check the literal Eq. 51 ratio.
    """
    lat = make_lattice()
    fluid = PoreFluid()
    f = field_for(lat)
    H0, strain_rate, dt, n = lat["y_top"], -1.0, 1e-7, 60  # H = H0 exp(ε̇ t)
    out = run_motion(
        f, lat,
        motion_of(lat, lambda t: H0 * np.exp(strain_rate * t),
                  lambda t: strain_rate * H0 * np.exp(strain_rate * t)),
        dt, n,
    )  # fmt: skip
    phi = out["porosity_mean"][-1]
    k = fluid.permeability(phi)
    H = H0 * np.exp(strain_rate * n * dt)
    zeta = H / 2
    z = f.grid_y(0.0, H) - zeta
    dphidt = (1 - phi) * strain_rate  # d/dt of 1−Φ ∝ 1/H
    model = fluid.viscosity / (2 * k) * (-dphidt / (1 - phi)) * (zeta**2 - z**2)
    eq51 = -fluid.viscosity / (2 * k) * dphidt * (zeta**2 - z**2)
    centre = f.pressure[f.ny // 2].mean()
    print(f"Eq. 51: centre P {centre:.4f} Pa, model {model[f.ny // 2]:.4f}, "
          f"literal Eq. 51 {eq51[f.ny // 2]:.4f}; rel err {centre / model[f.ny // 2] - 1:.2e}; "
          f"mean dPhi/dt {out['porosity_mean'][-1] - out['porosity_mean'][-2]:.3e}/dt")  # fmt: skip
    assert centre == pytest.approx(model[f.ny // 2], rel=2e-2)
    assert np.abs(f.pressure.mean(1) - model).max() < 2e-2 * model.max()
    assert f.diagnostics()["porosity_rate_mean"] == pytest.approx(dphidt, rel=1e-3)


def grain_forces(lat, f, force=None):
    force = np.zeros_like(lat["pos"]) if force is None else force
    force, fb, ft = f.step(lat["pos"], lat["vel"], lat["radius"], lat["volume"], lat["n_free"],
                           lat["n_bottom"], lat["y_bottom"], lat["y_top"], lat["thickness"],
                           1e-7, force)  # fmt: skip
    return force, fb, ft


def test_uniform_pressure_drained_walls_force_balance():
    lat = make_lattice()
    f = field_for(lat)
    f.initialize(lat["pos"], lat["radius"], lat["n_free"], lat["n_bottom"])
    P = 1e6
    f.set_uniform_pressure(P)
    force, fb, ft = grain_forces(lat, f)
    nf = lat["n_free"]
    low = lat["pos"][:nf, 1] < lat["y_top"] / 2
    target = P * lat["Lx"] * lat["thickness"]
    fy_low, fy_high = force[:nf][low, 1].sum(), force[:nf][~low, 1].sum()
    print(f"drained: grain force near bottom {fy_low / target:+.6f} P Lx h, "
          f"near top {fy_high / target:+.6f} P Lx h")  # fmt: skip
    assert fy_low == pytest.approx(-target, rel=1e-2)
    assert fy_high == pytest.approx(target, rel=1e-2)
    assert np.abs(force[:nf, 0]).max() < 1e-9 * target
    assert np.all(force[nf:] == 0.0)
    assert fb == 0.0 and ft == 0.0
    assert np.all(f.pressure[1:-1] == P)  # held: Eq. 15 not solved


def test_uniform_pressure_undrained_walls_push_walls_only():
    lat = make_lattice()
    f = field_for(lat, bottom=Undrained(), top=Undrained())
    f.initialize(lat["pos"], lat["radius"], lat["n_free"], lat["n_bottom"])
    P = 1e6
    f.set_uniform_pressure(P)
    force, fb, ft = grain_forces(lat, f)
    target = P * lat["Lx"] * lat["thickness"]
    assert np.abs(force).max() == 0.0
    assert fb == pytest.approx(-target, rel=1e-12) and ft == pytest.approx(target, rel=1e-12)
    # and when not held, an undrained uniform field at rest stays put
    f.release_pressure()
    force, fb, ft = grain_forces(lat, f)
    assert np.abs(f.pressure - P).max() < 1e-9 * P


def test_prescribed_mode_writes_zero_forces():
    lat = make_lattice()
    f = field_for(lat, mode="prescribed")
    f.initialize(lat["pos"], lat["radius"], lat["n_free"], lat["n_bottom"])
    f.set_uniform_pressure(1e6)
    force, fb, ft = grain_forces(lat, f, np.full_like(lat["pos"], 7.0))
    assert np.all(force == 0.0) and fb == 0.0 and ft == 0.0


def test_substeps_use_the_whole_interval():
    """Undrained compaction, porosity-rate forcing: solving every 4th step gives the same P
    as every step (the Φ difference spans the whole interval)."""
    lat = make_lattice()
    H0, rate, dt, n = lat["y_top"], -0.2, 1e-6, 100
    res = []
    for sub in (1, 4):
        f = field_for(
            lat, bottom=Undrained(), top=Undrained(), substeps=sub, forcing="porosity_rate"
        )
        run_motion(f, lat, motion_of(lat, lambda t: H0 + rate * t, lambda t: rate), dt, n)
        res.append(f.pressure.copy())
    assert np.abs(res[1] - res[0]).max() < 1e-9 * np.abs(res[0]).max()


def test_restart_is_bit_identical():
    lat = make_lattice()
    H0 = lat["y_top"]
    motion = motion_of(lat, lambda t: H0 * (1 - 0.3 * t), lambda t: -0.3 * H0)
    f = field_for(lat, substeps=3, bottom=Drained(), top=Undrained())
    pos, vel, yt = motion(0.0)
    f.initialize(pos, lat["radius"], lat["n_free"], lat["n_bottom"], 0.0, yt)
    force = np.zeros_like(pos)

    def advance(s0, s1):
        out = []
        for s in range(s0, s1):
            pos, vel, yt = motion((s + 1) * 1e-4)
            _, fb, ft = f.step(pos, vel, lat["radius"], lat["volume"], lat["n_free"],
                               lat["n_bottom"], 0.0, yt, lat["thickness"], 1e-4, force)  # fmt: skip
            out.append((fb, ft, force.copy()))
        return out

    advance(0, 10)
    state = f.get_state()
    held = force.copy()  # between solves the caller's force array holds the fluid force
    a = advance(10, 20)
    pa = f.pressure.copy()
    f.set_state(state)
    force[:] = held
    b = advance(10, 20)
    assert np.array_equal(pa, f.pressure)
    assert all(x[0] == y[0] and x[1] == y[1] and np.array_equal(x[2], y[2]) for x, y in zip(a, b))


def test_fluid_step_callable_from_compiled_loop_and_packing():
    """The grain engine calls fluid_step from its own @njit loop with FluidField.arrays()."""
    import reference_kernels as K
    from numba import njit

    from poregrain.fluid import PartiallyDrained, pack_parameters

    @njit
    def engine_loop(n, fl, pos, vel, radius, volume, n_free, n_bottom, Lx, yb, yt, dt, force):
        fb = 0.0
        for _ in range(n):
            fb, ft = K.fluid_step(fl, pos, vel, radius, volume, n_free, n_bottom, Lx, yb, yt, dt,
                                  force)  # fmt: skip
        return fb

    lat = make_lattice()
    bc = PartiallyDrained(permeability=1e-12, thickness=1e-3, pressure=2.0)
    f = field_for(lat, bottom=bc, top=Undrained())
    ip, rp = pack_parameters(f.fluid, f.nx, f.ny)
    assert ip[K.IP_BC_BOTTOM] == K.BC_PARTIAL and ip[K.IP_BC_TOP] == K.BC_UNDRAINED
    assert rp[K.RP_COND_BOTTOM] == pytest.approx(1e-12 / (1e-3 * 1e-3))
    assert rp[K.RP_PB_BOTTOM] == 2.0
    f.initialize(lat["pos"], lat["radius"], lat["n_free"], lat["n_bottom"])
    force = np.zeros_like(lat["pos"])
    fb = engine_loop(5, f.arrays(lat["thickness"]), lat["pos"], lat["vel"], lat["radius"],
                     lat["volume"], lat["n_free"], lat["n_bottom"], lat["Lx"], 0.0, lat["y_top"],
                     1e-6, force)  # fmt: skip
    # the bottom reservoir at 2 Pa leaks in through the boundary layer: P rises toward 2 Pa
    assert 0.0 < f.pressure.mean() < 2.0 and fb < 0.0
    assert f.clock[K.C_N_SOLVES] == 5


def test_every_packed_slot_is_set():
    """`pack_parameters` is the one path from `PoreFluid` to the kernels: every ``IP_*`` and
    ``RP_*`` slot is set (they start as -1 and NaN), for a fluid with every option on."""
    import reference_kernels as K

    from poregrain.fluid import PartiallyDrained, pack_parameters

    side = PartiallyDrained(permeability=1e-12, thickness=1e-3, pressure=2.0)
    fluid = PoreFluid(permeability_floor=1e-14, permeability_cap=1e-9, bottom=side, top=side,
                      cavitation_pressure=-1e6, grain_force="adjoint")  # fmt: skip
    ip, rp = pack_parameters(fluid, 5, 6)
    assert ip.shape == (K.N_IPARAMS,) and rp.shape == (K.N_RPARAMS,)
    assert (ip >= 0).all() and np.isfinite(rp).all()
    slots = sorted(v for k, v in vars(K).items() if k.startswith("RP_") and isinstance(v, int))
    assert slots == list(range(K.N_RPARAMS))  # named, distinct, and all of them packed
    assert rp[K.RP_CAVITATION] == -1e6 and rp[K.RP_K_CAP] == 1e-9
    assert np.isnan(pack_parameters(PoreFluid(), 5, 6)[1][K.RP_CAVITATION])  # None: off


def test_state_is_named_and_checkpoints_keep_state_only():
    """The fluid's state by name (FluidState: views of the same arrays the kernels use), and
    checkpoints keep state only (no solve scratch). Older layouts: tests/test_upgrade.py."""
    import reference_kernels as K

    import poregrain as pg

    state, box, _ = pg.prepare_layer(12, 12, walls=pg.ShearWalls(2.4e6), seed=3)
    fluid = pg.PoreFluid(permeability_prefactor=4.6e-13, top=pg.Undrained(), substeps=3)
    m = pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76), fluid=fluid)
    m.advance(301, m.stable_dt())
    f = m.fluid.field
    assert f.state.pressure is f.pressure and f.state.clock is f.clock
    assert np.shares_memory(f.state.gradient, f.work)
    saved = m.get_state()
    blocks = saved["fluid_blocks"]
    assert "fluid_work" not in saved and blocks.shape == (len(K.STATE_BLOCKS), f.nx * f.ny)
