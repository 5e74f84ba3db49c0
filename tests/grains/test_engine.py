"""Engine invariants: momentum conservation, load transmission, determinism, diagnoses."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import free_grains
from poregrain.errors import InstabilityError
from poregrain.grains.hertz_mindlin import HertzMindlin
from poregrain.grains.packing import grain_diameters
from poregrain.model import Model
from poregrain.preparation import prepare_layer
from poregrain.walls import ShearWalls
from threads import advance_with_threads, needs_threads


def gas(n=200, seed=3, speed=1.0):
    """Grains on a lattice with random velocities in a box with no walls."""
    rng = np.random.default_rng(seed)
    side = int(np.ceil(np.sqrt(n)))
    d = 1e-3
    k = np.arange(n)
    pos = np.stack([(k % side + 0.5) * 1.3 * d, 0.3 + (k // side + 0.5) * 1.3 * d], axis=1)
    vel = rng.normal(0.0, speed, (n, 2))
    radius = 0.5 * grain_diameters(n, d, rng)
    return free_grains(pos, vel, radius, length=side * 1.3 * d, contact=HertzMindlin(friction=0.5))


@pytest.mark.parametrize("parallel", [False, pytest.param(True, marks=pytest.mark.threads)])
def test_momentum_conserved_in_periodic_box(parallel):
    model = gas()
    model.parallel = parallel
    s = model.state
    p0 = (s.mass[:, None] * s.velocity).sum(axis=0)
    dt = model.stable_dt(stress=1e6)
    model.advance(3000, dt)
    p1 = (s.mass[:, None] * s.velocity).sum(axis=0)
    scale = (s.mass[:, None] * np.abs(s.velocity)).sum()
    assert model.pairs.builds > 1  # contacts formed and lists were rebuilt
    assert np.all(np.abs(p1 - p0) < 1e-12 * scale)


@pytest.fixture(scope="module")
def packed(tmp_path_factory):
    cache = tmp_path_factory.mktemp("cache")
    return prepare_layer(12, 12, walls=ShearWalls(normal_stress=2.4e6), seed=2, cache=cache)


def test_compacted_packing_carries_load_to_both_walls(packed):
    state, box, report = packed
    assert report["settled"]
    model = Model(state.copy(), box, HertzMindlin(), ShearWalls(2.4e6, 0.0))
    model.advance(200, model.stable_dt())
    top = model.wall[5] / box.area
    bottom = -model.wall[7] / box.area
    assert abs(top / 2.4e6 - 1) < 0.01
    assert abs(bottom / 2.4e6 - 1) < 0.01


def test_same_seed_same_trajectory(packed):
    state, box, _ = packed
    runs = []
    for _ in range(2):
        model = Model(state.copy(), box, HertzMindlin(), ShearWalls(2.4e6, 0.76))
        model.advance(1500, model.stable_dt())
        runs.append(model.get_state())
    for key in ("position", "velocity", "omega", "wall", "pair_spring"):
        assert np.array_equal(runs[0][key], runs[1][key]), key


@pytest.mark.threads
@pytest.mark.parametrize("rolling", [0.0, 0.1])
def test_parallel_matches_serial_closely(packed, rolling):
    """The threaded force kernels against the serial ones, with and without the rolling
    resistance's torque (a contact term that only the spins see)."""
    state, box, _ = packed
    out = []
    for parallel in (False, True):
        contact = HertzMindlin(rolling_friction=rolling)
        model = Model(state.copy(), box, contact, ShearWalls(2.4e6, 0.76), parallel=parallel)
        model.advance(500, model.stable_dt())
        out.append((model.state.position.copy(), model.state.omega.copy()))
    assert np.allclose(out[0][0], out[1][0], rtol=0, atol=1e-12)
    scale = np.abs(out[0][1]).max()
    assert np.allclose(out[0][1], out[1][1], rtol=0, atol=1e-9 * scale)


def test_too_large_time_step_is_diagnosed(packed):
    state, box, _ = packed
    model = Model(state.copy(), box, HertzMindlin(), ShearWalls(2.4e6, 0.76))
    with pytest.raises(InstabilityError) as info:
        model.advance(2000, 20 * model.stable_dt())
    text = str(info.value)
    assert "time step" in text and "dt" in text
    assert info.value.step is not None


def test_runaway_top_wall_is_diagnosed_before_the_pair_rebuild(packed):
    """A top wall far too light for dt flies off; the next neighbour rebuild would size its
    cell grid by the layer's height (found by the CLI fuzz test as a MemoryError)."""
    state, box, _ = packed
    model = Model(state.copy(), box, HertzMindlin(), ShearWalls(2.4e6, 0.76, wall_mass=1e-29))
    with pytest.raises(InstabilityError) as info:
        model.advance(2000, model.stable_dt())
    assert info.value.cause == "wall" and "wall mass" in str(info.value)
    assert model.wall[1] - model.wall[0] > model.max_height


def test_bad_parameters_name_the_field():
    with pytest.raises(ValueError, match="grains.young_modulus"):
        HertzMindlin(young_modulus=-8e10)
    with pytest.raises(ValueError, match="walls.normal_stress"):
        ShearWalls(normal_stress=-1.0)
    with pytest.raises(ValueError, match="layer.rows"):
        prepare_layer(24, 0, use_cache=False)
    with pytest.raises(ValueError, match="walls = 2400000.0 is not a ShearWalls"):
        prepare_layer(24, 3, 1e-3, 2.4e6, use_cache=False)  # sigma_n is the walls' own


def _sheared(packed, use_team, steps=3000, threads=None, rolling=0.0):
    state, box, _ = packed
    contact = HertzMindlin(rolling_friction=rolling)
    model = Model(state.copy(), box, contact, ShearWalls(2.4e6, 0.76), parallel=True)
    model.use_team = use_team
    advance_with_threads(model, steps, threads)
    return model


@pytest.mark.threads
@needs_threads
@pytest.mark.parametrize("rolling", [0.0, 0.1])
def test_one_region_team_kernel_reproduces_two_region_kernel(packed, rolling):
    """Same blocks, same summation order: the spin-barrier kernel must give the same bits,
    across neighbour-list rebuilds, with and without the rolling resistance."""
    team, blocks = _sheared(packed, True, rolling=rolling), _sheared(packed, False, rolling=rolling)
    assert team.use_team and team.pairs.builds > 2
    assert team.pairs.builds == blocks.pairs.builds
    a, b = team.get_state(), blocks.get_state()
    for key in ("position", "velocity", "omega", "wall", "pair_spring"):
        assert np.array_equal(a[key], b[key]), key


@pytest.mark.threads
@needs_threads
def test_with_fewer_threads_than_blocks_the_two_region_kernel_runs(packed):
    """A model made with 2 blocks, run with 1 thread: the team kernel is not tried (it would
    wait for a block that never comes) and the result is the same bits."""
    reference = _sheared(packed, False, steps=300)
    model = _sheared(packed, True, steps=300, threads=1)
    assert model.use_team  # still enabled for when the threads are back
    assert model.steps == 300
    assert np.array_equal(model.state.position, reference.state.position)


@pytest.mark.threads
@needs_threads
def test_team_handshake_never_lets_a_lone_block_go_on():
    """The handshake of stepping/barrier.py: with the blocks run concurrently every block goes
    on; run one after another (one thread) every block gives up, after a bounded wait, and
    the abort flag is raised so no later barrier can wait forever."""
    import numba
    from numba import njit, prange

    from poregrain.stepping import barrier as team

    @njit(parallel=True)
    def join(sync, out):
        nb = out.shape[0]
        for b in prange(nb):
            ok = team.team_join(sync, b, nb)
            out[b] = 1 if ok else 0
            if ok:  # and a barrier after it passes
                out[b] += 2 if team.barrier(sync, b, nb, 1) else 0

    nb = 2
    sync, out = np.zeros(8 * (nb + 1), dtype=np.int64), np.zeros(nb, dtype=np.int64)
    join(sync, out)
    assert list(out) == [3, 3] and sync[8 * nb] == 0
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        sync[:] = 0
        join(sync, out)
    finally:
        numba.set_num_threads(before)
    assert list(out) == [0, 0] and sync[8 * nb] == 1
