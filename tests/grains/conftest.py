"""Shared fixtures for the grain-engine tests: tiny hand-made systems."""

from __future__ import annotations

import numpy as np
import pytest

from poregrain.grains.hertz_mindlin import HertzMindlin
from poregrain.model import Model
from poregrain.state import Box, GrainState
from poregrain.walls import ShearWalls


def free_grains(
    position,
    velocity,
    radius,
    length=1.0,
    y_top=1.0,
    n_bottom=0,
    contact=None,
    gravity=(0.0, 0.0),
    **model_options,
):
    """A model of the given grains (the last ``n_bottom`` form a fixed bottom 'wall')."""
    position = np.asarray(position, dtype=float)
    n = position.shape[0]
    state = GrainState(
        position,
        np.asarray(velocity, dtype=float),
        np.zeros(n),
        np.asarray(radius, dtype=float),
        n - n_bottom,
        n_bottom,
        0,
    )
    box = Box(length, 0.0, y_top, thickness=float(4.0 / 3.0 * np.asarray(radius)[0]))
    walls = ShearWalls(normal_stress=0.0, shear_velocity=0.0, top="fixed")
    return Model(state, box, contact or HertzMindlin(), walls, gravity=gravity, **model_options)


@pytest.fixture
def two_grain_model():
    return free_grains
