"""Bit-identical stepping: every physics mode × execution mode against the golden results
saved before the stepping refactor (``tests/golden.py``)."""

from __future__ import annotations

import numpy as np
import pytest

from golden import EXECUTION, GOLDEN, PHYSICS, layer, run_case
from threads import needs_threads


@pytest.fixture(scope="module")
def golden():
    with np.load(GOLDEN) as data:
        return dict(data)


@pytest.fixture(scope="module")
def start():
    return layer()


def test_the_prepared_layer_is_the_golden_one(golden, start):
    assert np.array_equal(start[0].position, golden["start/position"])
    assert np.array_equal(start[0].radius, golden["start/radius"])


@needs_threads
@pytest.mark.parametrize(
    "execution",
    [e if e == "serial" else pytest.param(e, marks=pytest.mark.threads) for e in EXECUTION],
)
@pytest.mark.parametrize("physics", list(PHYSICS))
def test_steps_are_bit_identical_to_the_golden_results(golden, start, physics, execution):
    got = run_case(start, physics, execution)
    for key, value in got.items():
        ref = golden[f"{physics}/{execution}/{key}"]
        assert np.array_equal(value, ref), (
            f"{physics}/{execution}/{key}: max |diff| {np.abs(value - ref).max():.3e}"
        )
