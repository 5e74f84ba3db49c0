"""The opt-in fast compaction (``layer.compaction = "fast"``, preparation version 3): it
settles under σ_n like the standard one, is deterministic, keeps the seed's grains, lands
near the standard porosity, and is cached apart from the standard packings."""

from __future__ import annotations

import numpy as np
import pytest

from poregrain.errors import ConfigError
from poregrain.preparation import prepare_layer
from poregrain.walls import ShearWalls

SIGMA_N = 2.4e7
LAYER = {"columns": 12, "rows": 12, "walls": ShearWalls(normal_stress=SIGMA_N), "seed": 3}

#: |fast − standard| porosity allowed on the 12x12 layer, one seed. On this layer the
#: standard packings of seeds 1-5 scatter with a standard deviation of 0.007 (0.164-0.182
#: at 24 MPa) and fast − standard was within ±0.011 at 24 MPa and ±0.015 at 2.4 MPa: the
#: size of that scatter, so a test on one small layer can only hold the fast porosity to
#: it (on 24x70, three seeds, the means agree within 0.001; docs/physics.md, "Preparation").
POROSITY_TOLERANCE = 0.015


@pytest.fixture(scope="module")
def layers():
    fast = prepare_layer(**LAYER, compaction="fast", use_cache=False)
    standard = prepare_layer(**LAYER, use_cache=False)
    return fast, standard


def test_fast_compaction_settles_and_balances_sigma_n(layers):
    (state, box, report), (_, _, standard) = layers
    assert report["settled"]
    assert report["compaction"] == "fast"
    assert abs(report["contact_normal_stress"] / SIGMA_N - 1.0) < 0.01
    assert not state.velocity.any() and not state.omega.any()
    assert state.contacts is not None and state.contacts["pair_i"].size > 0
    assert report["steps"] < standard["steps"] / 2, (report["steps"], standard["steps"])


def test_fast_compaction_keeps_the_grains_and_is_near_the_standard_porosity(layers):
    (fast, box, report), (standard, std_box, std_report) = layers
    np.testing.assert_array_equal(fast.radius, standard.radius)  # same seed, same grains
    assert (fast.n_free, fast.n_bottom, fast.n_top) == (
        standard.n_free,
        standard.n_bottom,
        standard.n_top,
    )
    assert box.length == std_box.length and box.thickness == std_box.thickness
    assert abs(report["porosity"] - std_report["porosity"]) < POROSITY_TOLERANCE


def test_fast_compaction_is_deterministic(layers):
    (state, box, report), _ = layers
    again, again_box, again_report = prepare_layer(**LAYER, compaction="fast", use_cache=False)
    np.testing.assert_array_equal(again.position, state.position)
    assert again_box.y_top == box.y_top
    assert again_report["steps"] == report["steps"]


def test_fast_and_standard_packings_are_cached_apart(tmp_path):
    small = {**LAYER, "columns": 4, "rows": 3, "cache": tmp_path}
    _, _, fast = prepare_layer(**small, compaction="fast")
    _, _, standard = prepare_layer(**small)
    assert fast["cache"] != standard["cache"]
    assert len(list(tmp_path.glob("*.npz"))) == 2
    _, _, again = prepare_layer(**small, compaction="fast")
    assert again["from_cache"] and again["cache"] == fast["cache"]
    assert again["compaction"] == "fast" and "compaction" not in standard


def test_a_bad_compaction_names_the_field():
    with pytest.raises(ConfigError, match="layer.compaction") as info:
        prepare_layer(**LAYER, compaction="quick", use_cache=False)
    assert info.value.key == "layer.compaction"
    assert "standard" in str(info.value) and "fast" in str(info.value)
