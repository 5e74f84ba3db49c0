"""The cavitation floor (`fluid.cavitation_pressure`): a dilating undrained layer's pore
pressure falls below the floor without it and stays on or above it with it."""

from __future__ import annotations

import numpy as np
import pytest

import poregrain as pg


@pytest.fixture(scope="module")
def layer():
    return pg.prepare_layer(12, 12, normal_stress=2.4e6, seed=3)


def _undrained(layer, floor):
    state, box, _ = layer
    fluid = pg.PoreFluid(bottom=pg.Undrained(), top=pg.Undrained(), cavitation_pressure=floor)
    m = pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76), fluid=fluid)
    dt = m.stable_dt()
    lowest = np.inf
    for _ in range(12):
        m.advance(250, dt)
        lowest = min(lowest, float(m.fluid.field.pressure.min()))
    return lowest


def test_cavitation_floor_holds_the_pressure_at_or_above_it(layer):
    floor = -2e5  # Pa
    free = _undrained(layer, None)
    assert free < floor  # without a floor the dilating layer goes below it
    held = _undrained(layer, floor)
    assert held >= floor
    assert held == pytest.approx(floor)  # and it binds


def test_cavitation_pressure_reaches_the_kernels_and_the_configuration():
    from poregrain.config import load_config
    from poregrain.fluid.field import pack_parameters
    from poregrain.fluid.pressure import RP_CAVITATION

    cfg = load_config(overrides=["fluid.cavitation_pressure=-1.96e6"])
    assert cfg["fluid"]["cavitation_pressure"] == -1.96e6
    _, rp = pack_parameters(pg.PoreFluid(cavitation_pressure=-1.96e6), 4, 4)
    assert rp[RP_CAVITATION] == -1.96e6
    assert np.isnan(pack_parameters(pg.PoreFluid(), 4, 4)[1][RP_CAVITATION])
    with pytest.raises(ValueError, match="fluid.cavitation_pressure"):
        pg.PoreFluid(cavitation_pressure=1e5)
