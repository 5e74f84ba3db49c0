"""Old formats behind one door (:mod:`poregrain.write.upgrade`): a checkpoint written by an
older version resumes through :func:`~poregrain.write.checkpoint.read_checkpoint`, which
upgrades its model state; the model and the fluid field take today's layout only."""

from __future__ import annotations

import numpy as np
import pytest

import poregrain as pg
from poregrain.fluid import layout as K
from poregrain.state import N_WALL, W_FLUID_X_TOP, W_V_X
from poregrain.write.checkpoint import read_checkpoint, write_checkpoint
from poregrain.write.upgrade import OLD_NODE_BLOCKS, OLD_WORK_CLOCK, upgrade_model_state

SIGMA = 2.4e6
KEYS = ("position", "velocity", "omega", "ext", "wall", "fluid_pressure", "fluid_clock")


@pytest.fixture(scope="module")
def layer():
    return pg.prepare_layer(12, 12, walls=pg.ShearWalls(SIGMA), seed=3)


def _model(layer, fluid):
    state, box, _ = layer
    return pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(SIGMA, 0.76), fluid=fluid)


def _through_a_file(tmp_path, model_state: dict, name: str) -> dict:
    """``model_state`` written as a checkpoint file and read back (the one door)."""
    payload = {"format_version": 1, "model": model_state, "clock": {"iteration": 1},
               "simulation": {}, "operations": []}  # fmt: skip
    return read_checkpoint(write_checkpoint(tmp_path / name, payload))["model"]


def _continuations(layer, fluid, states, steps, dt):
    out = []
    for st in states:
        r = _model(layer, fluid)
        r.set_state(st)
        r.advance(steps, dt)
        out.append(r.get_state())
    return out


def _release_0_2_0(saved: dict, nx: int, ny: int) -> dict:
    """``saved`` (today's layout, central force, audit off) as release 0.2.0 wrote it: a
    10-slot wall, 10 iparams, no ``auto_dt``, and one fluid ``work`` array holding the
    8-slot clock, then 9 node blocks (0, 1: ∇P/(1−Φ), 8: the solid fraction) and the scratch."""
    n = nx * ny
    old = {k: v for k, v in saved.items() if k not in ("fluid_clock", "fluid_blocks")}
    old.pop("fluid_auto_dt")
    old["wall"] = saved["wall"][:10]
    old["fluid_iparams"] = saved["fluid_iparams"][: K.IP_COUPLING]
    lines = K.N_LINE_BLOCKS * max(nx, ny) + K.velocity_size(nx, ny)
    work = np.zeros(OLD_WORK_CLOCK + OLD_NODE_BLOCKS * n + lines)
    work[:OLD_WORK_CLOCK] = saved["fluid_clock"][:OLD_WORK_CLOCK]
    for row, block in enumerate((0, 1, 8)):
        work[OLD_WORK_CLOCK + block * n : OLD_WORK_CLOCK + (block + 1) * n] = saved["fluid_blocks"][
            row, :
        ]
    work[OLD_WORK_CLOCK + 2 * n : OLD_WORK_CLOCK + 8 * n] = 7.0  # scratch: never read
    old["fluid_work"] = work
    return old


def test_a_release_0_2_0_checkpoint_resumes_bit_for_bit(layer, tmp_path):
    """Sub-steps of 3 and a checkpoint between solves: the clock, the cached gradient, the
    solid fraction, the reference positions and the held forces all matter, and the old
    file's continuation is the new one's, bit for bit."""
    fluid = pg.PoreFluid(permeability_prefactor=4.6e-13, top=pg.Undrained(), substeps=3)
    m = _model(layer, fluid)
    dt = m.stable_dt()
    m.advance(301, dt)
    saved = m.get_state()
    f = m.fluid.field
    assert not saved["fluid_clock"][OLD_WORK_CLOCK:].any()  # (audit off, central force)
    assert not saved["wall"][10:].any()  # (constant V_sh: no loading state)
    old = _through_a_file(tmp_path, _release_0_2_0(saved, f.nx, f.ny), "old")
    assert "fluid_work" not in old and old["fluid_clock"].size == K.N_CLOCK
    full, resumed = _continuations(layer, fluid, (saved, old), 200, dt)
    for key in KEYS:
        assert np.array_equal(full[key], resumed[key]), key


def test_a_state_without_reference_and_held_forces_resumes(layer, tmp_path):
    """Written before the sub-steps (a solve every step, which reads neither): the state's
    own grain positions and no held forces; the continuation is the same."""
    fluid = pg.PoreFluid(permeability_prefactor=4.6e-13, top=pg.Undrained())
    m = _model(layer, fluid)
    dt = m.stable_dt()
    m.advance(100, dt)
    saved = m.get_state()
    old = {k: v for k, v in saved.items() if k not in ("fluid_reference", "fluid_held")}
    old = _through_a_file(tmp_path, old, "no_reference")
    assert np.array_equal(old["fluid_reference"], saved["position"])
    assert old["fluid_held"].shape == saved["fluid_held"].shape and not old["fluid_held"].any()
    full, resumed = _continuations(layer, fluid, (saved, old), 100, dt)
    for key in KEYS:
        assert np.array_equal(full[key], resumed[key]), key


def test_a_state_written_before_the_adjoint_force_restores_as_central(layer, tmp_path):
    """10 iparams (before ``fluid.grain_force``): the central force's continuation."""
    fluid = pg.PoreFluid(permeability_prefactor=4.6e-13)
    m = _model(layer, fluid)
    dt = m.stable_dt()
    m.advance(100, dt)
    saved = m.get_state()
    assert saved["fluid_iparams"].size == K.N_IPARAMS
    old = dict(saved, fluid_iparams=saved["fluid_iparams"][: K.IP_COUPLING])
    old = _through_a_file(tmp_path, old, "central")
    assert old["fluid_iparams"][K.IP_COUPLING] == K.COUPLING_CENTRAL
    full, resumed = _continuations(layer, fluid, (saved, old), 100, dt)
    for key in ("position", "velocity", "fluid_pressure"):
        assert np.array_equal(full[key], resumed[key]), key


def test_the_model_and_the_field_take_todays_layout_only(layer):
    """An old layout handed to ``set_state`` directly is refused, naming the door."""
    m = _model(layer, pg.PoreFluid())
    saved = m.get_state()
    with pytest.raises(ValueError, match="wall has 14 slots.*read_checkpoint"):
        m.set_state(dict(saved, wall=saved["wall"][:14]))
    with pytest.raises(ValueError, match="clock"):
        m.set_state(dict(saved, fluid_clock=saved["fluid_clock"][:17]))
    with pytest.raises(KeyError):
        m.set_state({k: v for k, v in saved.items() if k != "fluid_held"})
    upgraded = upgrade_model_state(dict(saved, wall=saved["wall"][:14]))
    assert upgraded["wall"].size == N_WALL and np.array_equal(upgraded["wall"], saved["wall"])
    m.set_state(upgraded)


def test_todays_layout_and_other_models_pass_unchanged(layer):
    saved = _model(layer, pg.PoreFluid()).get_state()
    same = upgrade_model_state(saved)
    assert same.keys() == saved.keys() and all(same[k] is saved[k] for k in saved)
    other = {"x": np.arange(3.0)}  # another model's state (Simulation takes any model)
    assert upgrade_model_state(other) is other


@pytest.mark.parametrize("grain_force", ["adjoint", "central"])
def test_checkpoint_written_before_the_wall_x_traction_resumes(tmp_path, grain_force):
    """A checkpoint file written before the walls' x-traction slots (a 14-slot wall state, a
    17-slot fluid clock) resumes. Its continuation is the one the code of that time ran:
    until the next solve the walls' x-traction is 0 (the old state has none), after it the
    traction is the same as in the continuation of the full state.

    Under constant V_sh (the loading imposes the wall's x motion, so the traction does not
    move it) both continuations are therefore bit for bit the same trajectory, and after
    the first step the traction slots agree (adjoint: nonzero, both walls undrained;
    central: 0). Under a spring-slider the adjoint force's traction moves the wall, so the
    old state's first step differs by the missing impulse, Δv_x = F_x Δt / M (to 1e-9 of
    it: the same contact and spring forces, the same arithmetic but one term); the central
    force's continuation is again bit for bit."""
    state, box, _ = pg.prepare_layer(12, 12, walls=pg.ShearWalls(2.4e6), seed=3)
    fluid = pg.PoreFluid(permeability_prefactor=4.6e-13, grain_force=grain_force,
                         bottom=pg.Undrained(), top=pg.Undrained())  # fmt: skip

    def model(loading=None):
        return pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76),
                        fluid=fluid, loading=loading)  # fmt: skip

    spring = pg.Loading("spring_slider", stiffness=1e11, load_velocity=0.76)
    for loading in (None, spring):
        m = model(loading)
        dt = m.stable_dt()
        m.advance(300, dt)
        saved = m.get_state()
        assert saved["wall"].size == N_WALL == 16 and saved["fluid_clock"].size == 21
        old = dict(saved, wall=saved["wall"][:14], fluid_clock=saved["fluid_clock"][:17])
        payload = {"format_version": 1, "model": old, "clock": {"iteration": 300},
                   "simulation": {}, "operations": {}}  # fmt: skip
        old = read_checkpoint(write_checkpoint(tmp_path / str(loading), payload))["model"]
        runs = []
        for st in (saved, old):
            r = model(loading)
            r.set_state(st)
            runs.append(r)
        full, resumed = runs
        assert resumed.wall[W_FLUID_X_TOP] == 0.0 and resumed.wall.size == 16
        traction = full.wall[W_FLUID_X_TOP]
        assert (traction != 0.0) == (grain_force == "adjoint")
        v_full, v_old = (float(r.wall[W_V_X]) for r in runs)
        for r in runs:
            r.advance(1, dt)
        if loading is None or grain_force == "central":
            assert resumed.wall[W_FLUID_X_TOP] == full.wall[W_FLUID_X_TOP]
            for r in runs:
                r.advance(99, dt)
            for key in ("position", "velocity", "fluid_pressure", "wall", "fluid_clock"):
                a, b = full.get_state()[key], resumed.get_state()[key]
                assert np.array_equal(a, b), key
        else:
            impulse = traction * dt / full.top_wall_mass
            dv = (full.wall[W_V_X] - v_full) - (resumed.wall[W_V_X] - v_old)
            assert dv == pytest.approx(impulse, rel=1e-9)
