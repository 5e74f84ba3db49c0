"""Arrays that enter the dynamics are computed with the C library, not NumPy's SIMD ufuncs,
so that a seed prepares the same layer on every CPU (:mod:`poregrain.libm`)."""

from __future__ import annotations

import math

import numpy as np

from poregrain.grains.packing import loose_packing
from poregrain.libm import power
from poregrain.state import GrainState


def test_power_is_the_c_library_pow_element_by_element():
    x = np.random.default_rng(0).uniform(1e-4, 1e-2, size=(50, 3))
    for exponent in (3, 1.5, 2.0 / 3.0, -1.0 / 6.0):
        got = power(x, exponent)
        assert got.shape == x.shape and got.dtype == np.float64
        want = np.array([[math.pow(v, exponent) for v in row] for row in x])
        assert np.array_equal(got, want), exponent


def test_grain_masses_are_the_c_library_ones():
    # on an AVX-512 CPU NumPy's r**3 differs from pow(r, 3) in ~5 % of the radii, which
    # moved the prepared layer of a seed by micrometres; on any CPU the masses must be these
    rng = np.random.default_rng(1)
    n = 4000
    radius = rng.uniform(4e-4, 6e-4, n)
    state = GrainState(rng.random((n, 2)), np.zeros((n, 2)), np.zeros(n), radius, n, 0, 0)
    volume = np.array([4.0 / 3.0 * math.pi * math.pow(r, 3) for r in radius])
    assert np.array_equal(state.volume, volume)
    assert np.array_equal(state.mass, state.density * volume)


def test_the_layer_thickness_is_the_c_library_one():
    state, box = loose_packing(24, 36, 1e-3, seed=4, density=2650.0)
    r = state.radius[: state.n_free]
    cubes = np.array([math.pow(v, 3) for v in r.tolist()])
    assert box.thickness == float((4.0 / 3.0 * cubes).sum() / (r**2).sum())
