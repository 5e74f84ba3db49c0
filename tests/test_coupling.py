"""Two-way coupling of grains and fluid through the public API."""

from __future__ import annotations

import numpy as np
import pytest

import poregrain as pg
from poregrain import state as st
from threads import advance_with_threads, needs_threads


@pytest.fixture(scope="module")
def layer36(tmp_path_factory):
    """The 24×36 layer compacted at 2.4 MPa (cached)."""
    return pg.prepare_layer(24, 36, walls=pg.ShearWalls(2.4e6), seed=1)


@pytest.mark.parametrize("pressure", [0.5e6, 1.2e6])
def test_uniform_pressure_effective_stress_at_rest(layer36, pressure):
    """With uniform P inside and undrained (piston) walls, the contacts carry σ_n − P."""
    state, box, _ = layer36
    sigma = 2.4e6
    fluid = pg.PoreFluid(bottom=pg.Undrained(), top=pg.Undrained())
    model = pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(sigma, 0.0), fluid=fluid)
    model.fluid.set_uniform_pressure(model, pressure, hold=True)
    dt = model.stable_dt()
    model.advance(20000, dt)  # the skeleton unloads by P and settles
    top, bottom = [], []
    for _ in range(100):
        model.advance(100, dt)
        top.append(model.wall[5] / model.box.area)
        bottom.append(-model.wall[7] / model.box.area)
    expected = sigma - pressure
    assert abs(np.mean(top) / expected - 1) < 0.02
    assert abs(np.mean(bottom) / expected - 1) < 0.02
    # the fluid pushes the top wall with P·Lx·h
    assert abs(model.wall[8] / (pressure * model.box.area) - 1) < 1e-9


def test_drained_layer_at_rest_stays_at_zero_pressure(layer36):
    state, box, _ = layer36
    model = pg.Model(
        state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.0), fluid=pg.PoreFluid()
    )
    model.advance(3000, model.stable_dt())
    d = model.diagnostics()
    # the packing is at rest: |P| stays at round-off of the small residual motion
    assert abs(d["pressure_max"]) < 1e-3 * 2.4e6 and abs(d["pressure_min"]) < 1e-3 * 2.4e6


def _prescribed(layer36, grain_force: str, steps: int = 2000):
    state, box, _ = layer36
    model = pg.Model(
        state.copy(),
        box,
        pg.HertzMindlin(),
        pg.ShearWalls(2.4e6, 0.76),
        fluid=pg.PoreFluid(mode="prescribed", grain_force=grain_force),
    )
    model.advance(steps, model.stable_dt())
    return model


@pytest.mark.parametrize("grain_force", ["central", "adjoint"])
def test_prescribed_mode_gives_no_force_back(layer36, grain_force):
    """One-way coupling: no fluid force on grains nor walls (y, and the adjoint's x)."""
    model = _prescribed(layer36, grain_force)
    assert np.all(model.ext == 0.0) and model.wall[st.W_FLUID_TOP] == 0.0
    assert model.wall[st.W_FLUID_X_TOP] == 0.0 and model.wall[st.W_FLUID_X_BOTTOM] == 0.0
    d = model.diagnostics()
    assert max(abs(d["pressure_max"]), abs(d["pressure_min"])) > 0.0  # the fluid responds


def test_prescribed_mode_does_not_depend_on_the_grain_force(layer36):
    """The one-way replays (docs/physics.md) are the same for both forces: with nothing acting
    back, the grain force only changes the unused force fields, so the grains and the
    pressure field must agree bit for bit."""
    central = _prescribed(layer36, "central")
    adjoint = _prescribed(layer36, "adjoint")
    assert np.array_equal(central.state.position, adjoint.state.position)
    assert np.array_equal(central.fluid.field.pressure, adjoint.fluid.field.pressure)
    assert np.abs(central.fluid.field.pressure).max() > 0.0


@pytest.mark.parametrize("walls", ["drained", "undrained"])
def test_short_coupled_shear_runs(tmp_path, walls):
    from poregrain.config import load_config
    from poregrain.runner import run_case

    cfg = load_config(
        preset="demo",
        overrides=[
            "layer.rows=8",
            "run.duration=0.002",
            f"fluid.bottom.kind={walls}",
            f"fluid.top.kind={walls}",
            "run.progress=false",
        ],
    )
    summary = run_case(cfg, tmp_path / walls, figures=False, log=lambda s: None)
    assert summary["stop_reason"] == "stop_time"
    ts = pg.write.hdf5.read_timeseries(tmp_path / walls)
    assert np.isfinite(ts["pressure_mean"]).all() and np.isfinite(ts["friction"]).all()
    if walls == "undrained":
        # dense layer dilates under shear: undrained pressure drops (dilatancy hardening)
        assert ts["pressure_mean"][-1] < 0


def _coupled_run(layer, parallel, use_team=True, substeps=1, threads=None, steps=2500,
                 grain_force="central"):  # fmt: skip
    state, box, _ = layer
    fluid = pg.PoreFluid(
        permeability_prefactor=4.6e-13,
        bottom=pg.Drained(),
        top=pg.Undrained(),
        substeps=substeps,
        grain_force=grain_force,
    )
    model = pg.Model(
        state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76), fluid=fluid,
        parallel=parallel,
    )  # fmt: skip
    model.use_team = use_team
    advance_with_threads(model, steps, threads)
    return model


@pytest.mark.threads
@needs_threads
@pytest.mark.parametrize(
    "substeps, grain_force", [(1, "central"), (3, "central"), (1, "adjoint"), (3, "adjoint")]
)
def test_coupled_team_kernel_follows_the_serial_step(layer36, substeps, grain_force):
    """One parallel region per chunk of coupled steps (per-thread deposit copies, the grid
    solved by one thread while the others compute contacts) against the serial kernel:
    the same physics up to the order of the sums (differences at round-off, grown by the
    dynamics over 2500 steps)."""
    serial = _coupled_run(layer36, False, substeps=substeps, grain_force=grain_force)
    team = _coupled_run(layer36, True, substeps=substeps, grain_force=grain_force)
    assert team.use_team and team.pairs.builds == serial.pairs.builds > 1
    P0, P1 = serial.fluid.field.pressure, team.fluid.field.pressure
    assert np.abs(P1 - P0).max() < 1e-6 * np.abs(P0).max()
    assert np.abs(team.state.position - serial.state.position).max() < 1e-9 * 1e-3
    assert np.abs(team.ext - serial.ext).max() < 1e-6 * np.abs(serial.ext).max()
    assert abs(team.wall[8] - serial.wall[8]) < 1e-6 * abs(serial.wall[8])
    # the adjoint force's x-traction on the (undrained) top wall; none with the central force
    fx_serial, fx_team = serial.wall[st.W_FLUID_X_TOP], team.wall[st.W_FLUID_X_TOP]
    assert (fx_serial != 0.0) == (grain_force == "adjoint")
    assert abs(fx_team - fx_serial) <= 1e-6 * abs(fx_serial)
    assert team.fluid.field.clock[0] == serial.fluid.field.clock[0]  # the sub-step clock


@pytest.mark.threads
@needs_threads
def test_coupled_with_fewer_threads_than_blocks_runs_the_two_region_kernel(layer36):
    reference = _coupled_run(layer36, True, use_team=False, steps=200)
    model = _coupled_run(layer36, True, threads=1, steps=200)
    assert model.steps == 200
    assert np.array_equal(model.state.position, reference.state.position)
    assert np.array_equal(model.fluid.field.pressure, reference.fluid.field.pressure)


@pytest.mark.threads
@needs_threads
def test_parallel_coupled_restart_is_bit_identical(layer36):
    """Everything the multi-threaded coupled step carries from one call to the next is in
    `get_state` (sub-step clock, reference positions, held forces)."""
    model = _coupled_run(layer36, True, substeps=3, steps=301)
    dt = model.stable_dt()
    saved = model.get_state()
    model.advance(500, dt)
    a = model.get_state()
    model.set_state(saved)
    model.advance(500, dt)
    b = model.get_state()
    for key in a:
        if isinstance(a[key], np.ndarray):
            assert np.array_equal(a[key], b[key]), key


@pytest.mark.threads
@needs_threads
def test_switching_between_team_and_two_region_kernels_keeps_the_forces(layer36):
    """A run that goes from the one-region to the two-region kernels (threads taken away)
    continues as if it had used the two-region kernels throughout (to round-off)."""
    steps = 400
    ref = _coupled_run(layer36, True, use_team=False, steps=steps)
    mixed = _coupled_run(layer36, True, steps=steps // 2)
    advance_with_threads(mixed, steps - steps // 2, threads=1)
    assert np.abs(mixed.state.position - ref.state.position).max() < 1e-12
    assert abs(mixed.wall[5] - ref.wall[5]) < 1e-6 * abs(ref.wall[5])


def test_the_pressure_checks_name_the_cell_and_the_cause():
    """A non-finite pore pressure, or one beyond the run's physical bound, stops the run with
    an InstabilityError that names the grid cell, the step and the cause."""
    import poregrain as pg
    from poregrain.errors import InstabilityError

    state, box, _ = pg.prepare_layer(12, 12, walls=pg.ShearWalls(2.4e6), seed=3)
    model = pg.Model(state, box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76),
                     fluid=pg.PoreFluid(permeability_prefactor=4.6e-13))  # fmt: skip
    model.fluid.check(model)  # a fresh field passes
    P = model.fluid.field.pressure
    P[3, 2] = np.nan
    with pytest.raises(InstabilityError, match=r"not finite at grid cell \(row 3, column 2\)") as e:
        model.fluid.check(model)
    assert e.value.cell == (3, 2) and e.value.cause == "pressure"
    P[3, 2] = 0.0
    model.fluid.pressure_bound = 1e7
    P[1, 4] = -2e7
    with pytest.raises(InstabilityError, match=r"exceeds the physical bound") as e:
        model.fluid.check(model)
    assert e.value.cell == (1, 4)
