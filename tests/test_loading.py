"""Loading protocols of the top wall (poregrain.walls.loading): each kind against what it
imposes, checked on a small dry layer."""

from __future__ import annotations

import numpy as np
import pytest

import poregrain as pg
from poregrain.errors import ConfigError
from poregrain.grains import parameters as gp
from poregrain.state import W_DRIVE, W_LOAD_POINT, W_TIME, W_TRAVEL, W_V_X
from poregrain.walls.loading import Loading


@pytest.fixture(scope="module")
def layer():
    return pg.prepare_layer(12, 12, walls=pg.ShearWalls(2.4e6), seed=3)


def _model(layer, loading, fluid=None):
    state, box, _ = layer
    return pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76),
                    fluid=fluid, loading=loading)  # fmt: skip


def test_velocity_steps_move_the_wall_at_each_segment_velocity(layer):
    m = _model(layer, None)
    dt = m.stable_dt()
    segs = ((300 * dt, 0.2), (300 * dt, 1.5), (300 * dt, 0.0))
    m = _model(layer, Loading("velocity_steps", segments=segs))
    for _, v in segs:
        x0 = float(m.wall[W_TRAVEL])
        m.advance(300, dt)
        assert m.wall[W_V_X] == v
        assert float(m.wall[W_TRAVEL]) - x0 == pytest.approx(v * 300 * dt, rel=1e-12, abs=1e-18)
    m.advance(50, dt)  # after the last segment its velocity goes on
    assert m.wall[W_V_X] == 0.0


def test_spring_force_is_stiffness_times_load_point_minus_wall(layer):
    K, v_lp = 5e9, 0.5  # Pa/m, m/s
    m = _model(layer, Loading("spring_slider", stiffness=K, load_velocity=v_lp))
    dt = m.stable_dt()
    assert m.rp[gp.R_LOAD_A] == K * m.box.area
    m.advance(400, dt)
    for _ in range(5):
        expected = m.rp[gp.R_LOAD_A] * (m.wall[W_LOAD_POINT] - m.wall[W_TRAVEL])
        m.advance(1, dt)
        assert m.wall[W_DRIVE] == expected
    assert m.wall[W_LOAD_POINT] == pytest.approx(v_lp * 405 * dt, rel=1e-12)
    d = m.diagnostics()
    assert d["drive_stress"] == pytest.approx(m.wall[W_DRIVE] / m.box.area)


@pytest.mark.parametrize("ratio, runaway", [(0.05, False), (1.5, True)])
def test_stress_control_stops_below_the_strength_and_accelerates_above(layer, ratio, runaway):
    """Dry layer, friction 0.5 (steady μ_a ≈ 0.3): τ = 0.05 σ_n creeps to a halt, τ = 1.5 σ_n
    runs away (the wall's x velocity grows without bound)."""
    m = _model(layer, Loading("stress", stress=ratio * 2.4e6))
    dt = m.stable_dt()
    speeds = []
    for _ in range(6):
        m.advance(500, dt)
        speeds.append(float(m.wall[W_V_X]))
    if runaway:
        assert all(b > a > 0 for a, b in zip(speeds, speeds[1:], strict=False))
        assert speeds[-1] > 1.0
    else:
        assert abs(speeds[-1]) < 0.01 and float(m.wall[W_TRAVEL]) < 1e-4


def test_cyclic_displacement_returns_to_zero_after_whole_cycles(layer):
    m = _model(layer, None)
    dt = m.stable_dt()
    per = 400  # steps per cycle
    amp = 2e-5
    m = _model(layer, Loading("cyclic", amplitude=amp, frequency=1.0 / (per * dt)))
    m.advance(per // 2, dt)
    assert float(m.wall[W_TRAVEL]) == pytest.approx(2 * amp, rel=1e-9)  # half a cycle
    m.advance(per // 2 + 2 * per, dt)
    assert abs(float(m.wall[W_TRAVEL])) < 1e-9 * amp


def test_cyclic_normal_stress_oscillates(layer):
    m = _model(layer, Loading("cyclic", amplitude=1e-5, frequency=1e3, normal_amplitude=1e6))
    dt = m.stable_dt()
    n = int(round(0.25e-3 / dt))  # a quarter period
    m.advance(n, dt)
    t = float(m.wall[W_TIME])
    assert t == pytest.approx(n * dt, rel=1e-12)
    assert m.diagnostics()["normal_load"] == pytest.approx(2.4e6 + 1e6 * np.sin(2e3 * np.pi * t))


LOADINGS = {
    "velocity_steps": Loading("velocity_steps", segments=((2e-5, 0.3), (1e-3, 1.0))),
    "spring_slider": Loading("spring_slider", stiffness=5e9, load_velocity=0.5),
    "stress": Loading("stress", stress=0.4 * 2.4e6, stress_rate=1e9),
    "cyclic": Loading("cyclic", amplitude=2e-5, frequency=2e3, normal_amplitude=2e5),
}


@pytest.mark.parametrize("kind", list(LOADINGS))
def test_restart_is_bit_identical_mid_protocol(layer, kind):
    """Checkpointed mid-segment, mid-slip, mid-ramp and mid-cycle, with the pore fluid."""
    fluid = pg.PoreFluid(permeability_prefactor=4.6e-13, top=pg.Undrained())
    m = _model(layer, LOADINGS[kind], fluid)
    dt = m.stable_dt()
    m.advance(333, dt)
    saved = m.get_state()
    m.advance(400, dt)
    a = m.get_state()
    r = _model(layer, LOADINGS[kind], fluid)
    r.set_state(saved)
    r.advance(400, dt)
    b = r.get_state()
    for key in ("position", "velocity", "wall", "fluid_pressure"):
        assert np.array_equal(a[key], b[key]), key


@pytest.mark.parametrize(
    "kw, key",
    [
        (dict(kind="spring_slider", stiffness=-1.0), "stiffness"),
        (dict(kind="cyclic", amplitude=1e-5, frequency=0.0), "frequency"),
        (dict(kind="velocity_steps", segments=()), "segments"),
        (dict(kind="velocity_steps", segments=((0.0, 1.0),)), "segments"),
        (dict(kind="shaking"), "kind"),
    ],
)
def test_bad_loading_is_refused_naming_the_key(kw, key):
    with pytest.raises(ConfigError, match=f"loading.{key}"):
        Loading(**kw)


def test_stress_above_what_a_layer_carries_is_refused(layer):
    with pytest.raises(ConfigError, match="loading.stress"):
        _model(layer, Loading("stress", stress=5 * 2.4e6))


@pytest.mark.threads
@pytest.mark.parametrize("kind", ["spring_slider", "cyclic"])
def test_every_driver_runs_the_loading(layer, kind):
    """The loading law sits in the walls' update every driver calls: the dry team
    reproduces the two-region driver bit for bit, and both follow the serial one."""
    import numba

    from threads import advance_with_threads

    if numba.get_num_threads() < 2:
        pytest.skip("the team driver needs 2 threads")
    state, box, _ = layer
    runs = {}
    for name, parallel, team in (("serial", False, False), ("regions", True, False),
                                 ("team", True, True)):  # fmt: skip
        m = pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76),
                     parallel=parallel, loading=LOADINGS[kind])  # fmt: skip
        m.use_team = team
        advance_with_threads(m, 1500)
        runs[name] = m
    assert np.array_equal(runs["team"].state.position, runs["regions"].state.position)
    assert np.array_equal(runs["team"].wall, runs["regions"].wall)
    assert np.abs(runs["team"].wall[W_TRAVEL] - runs["serial"].wall[W_TRAVEL]) < 1e-12


def test_a_runaway_ends_the_run_by_its_criterion(tmp_path):
    """Stress control above the dry layer's strength with loading.stop_velocity: the run
    stops with stop_reason "criterion" and says why, its output intact."""
    from poregrain.cli import main

    out = tmp_path / "runaway"
    rc = main(["run", "--preset", "stress-ramp", "--set", "fluid.enabled=false", "--set",
               "layer.rows=8", "--set", "loading.stress=3e6", "--set", "loading.stress_rate=0",
               "--set", "loading.stop_velocity=1.0", "--out", str(out), "--no-progress",
               "--no-figures"])  # fmt: skip
    assert rc == 0
    import json

    summary = json.loads((out / "summary.json").read_text())
    assert summary["stop_reason"] == "criterion" and "runaway" in summary["stop_detail"]
    assert summary["simulated_time"] < summary["duration"]
    ts = pg.write.hdf5.read_timeseries(out)
    assert ts["top_velocity"][-1] > 1.0
    # the run ended as configured: a sweep or a campaign skips it, a resume leaves it alone
    from poregrain.config import load_config
    from poregrain.ensemble.plan import SKIP, plan_run

    assert plan_run(out, load_config(out / "config.toml")) == SKIP
    before = (out / "summary.json").read_text()
    assert main(["run", "--resume", str(out), "--no-progress", "--no-figures"]) == 0
    assert (out / "summary.json").read_text() == before
