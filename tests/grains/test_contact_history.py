"""A packing prepared with friction starts at rest only with its contact springs: the
packing cache keeps them and `Model(contact_history=True)` starts from them."""

from __future__ import annotations

import numpy as np
import pytest

import poregrain as pg


@pytest.mark.slow  # prepares a 24x36 frictional layer (about 40 s)
def test_frictional_packing_starts_at_rest_with_its_springs():
    # the cyclic-soil preset's layer (24x36, 0.15 MPa, compacted with friction 0.5)
    state, box, _ = pg.prepare_layer(24, 36, walls=pg.ShearWalls(0.15e6), seed=1, friction=0.5)
    assert state.contacts is not None and state.contacts["pair_spring"].size > 0
    again, _, report = pg.prepare_layer(24, 36, walls=pg.ShearWalls(0.15e6), seed=1, friction=0.5)
    assert report["from_cache"]  # the cache holds the springs
    assert np.array_equal(again.contacts["pair_spring"], state.contacts["pair_spring"])
    settle = {}
    for history in (False, True):
        m = pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(0.15e6, 0.0),
                     contact_history=history)  # fmt: skip
        dt = m.stable_dt()
        h0 = m.diagnostics()["wall_height"]
        m.advance(6000, dt)
        settle[history] = h0 - m.diagnostics()["wall_height"]
    # without the springs the frictional packing compacts (measured 98 µm in 6000 steps);
    # with them it stays (measured 0.09 µm)
    assert settle[False] > 1e-5
    assert abs(settle[True]) < 0.01 * settle[False]
