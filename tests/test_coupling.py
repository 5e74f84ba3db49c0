"""Two-way coupling of grains and fluid through the public API."""

from __future__ import annotations

import numpy as np
import pytest

import poregrain as pg


@pytest.fixture(scope="module")
def layer36(tmp_path_factory):
    """The 24×36 layer compacted at 2.4 MPa (cached)."""
    return pg.prepare_layer(24, 36, normal_stress=2.4e6, seed=1)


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


def test_prescribed_mode_gives_no_force_back(layer36):
    state, box, _ = layer36
    model = pg.Model(
        state.copy(),
        box,
        pg.HertzMindlin(),
        pg.ShearWalls(2.4e6, 0.76),
        fluid=pg.PoreFluid(mode="prescribed"),
    )
    model.advance(2000, model.stable_dt())
    assert np.all(model.ext == 0.0) and model.wall[8] == 0.0
    d = model.diagnostics()
    assert max(abs(d["pressure_max"]), abs(d["pressure_min"])) > 0.0  # the fluid responds


@pytest.mark.parametrize("walls", ["drained", "undrained"])
def test_short_coupled_shear_runs(tmp_path, walls):
    from poregrain.config import load_config
    from poregrain.runner import run_case

    cfg = load_config(
        preset="demo",
        overrides=[
            "layer.rows=8",
            "run.duration=0.002",
            f"fluid.bottom={walls}",
            f"fluid.top={walls}",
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
