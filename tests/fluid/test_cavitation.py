"""The cavitation floor (`fluid.cavitation_pressure`): a dilating undrained layer's pore
pressure falls below the floor without it and stays on or above it with it."""

from __future__ import annotations

import numpy as np
import pytest

import poregrain as pg


@pytest.fixture(scope="module")
def layer():
    return pg.prepare_layer(12, 12, walls=pg.ShearWalls(2.4e6), seed=3)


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
    from poregrain.fluid.layout import RP_CAVITATION

    cfg = load_config(overrides=["fluid.cavitation_pressure=-1.96e6"])
    assert cfg["fluid"]["cavitation_pressure"] == -1.96e6
    _, rp = pack_parameters(pg.PoreFluid(cavitation_pressure=-1.96e6), 4, 4)
    assert rp[RP_CAVITATION] == -1.96e6
    assert np.isnan(pack_parameters(pg.PoreFluid(), 4, 4)[1][RP_CAVITATION])
    with pytest.raises(ValueError, match="fluid.cavitation_pressure"):
        pg.PoreFluid(cavitation_pressure=1e5)


def test_cavitation_conserves_the_fluid_volume():
    """The floor never creates water: a node pulled below the floor stores the missing volume
    as vapour, and compressing it back closes the vapour before the water is compressed."""
    from poregrain.fluid.pressure import cavitate

    beta, phi, floor = 4.5e-10, np.array([0.2, 0.2]), -1e6
    P = np.array([-3e6, 0.5e6])
    vapour = np.zeros(2)
    cavitate(P, phi, vapour, floor, beta)
    assert P[0] == floor and vapour[0] == pytest.approx(beta * 0.2 * 2e6)
    assert P[1] == 0.5e6 and vapour[1] == 0.0
    P[0] = floor + 1e6  # a compression worth half the vapour
    cavitate(P, phi, vapour, floor, beta)
    assert P[0] == floor and vapour[0] == pytest.approx(beta * 0.2 * 1e6)
    P[0] = floor + 3e6  # more than the vapour left: the water takes the rest
    cavitate(P, phi, vapour, floor, beta)
    assert vapour[0] == 0.0 and P[0] == pytest.approx(floor + 2e6)
