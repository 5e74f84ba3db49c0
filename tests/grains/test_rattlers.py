"""The loose preparation: rattler removal by contact count (U14; docs/physics.md)."""

from __future__ import annotations

import numpy as np
import pytest

from poregrain.grains.hertz_mindlin import HertzMindlin
from poregrain.grains.packing import layer_porosity
from poregrain.grains.preparation import prepare_layer, remove_rattlers
from poregrain.model import Model
from poregrain.walls import ShearWalls


@pytest.fixture(scope="module")
def dense(tmp_path_factory):
    cache = tmp_path_factory.mktemp("packs")
    return prepare_layer(12, 12, normal_stress=2.4e6, seed=3, cache=cache)


def _contacts(state, box):
    pairs, fn, _ = Model(
        state, box, HertzMindlin(), ShearWalls(shear_velocity=0.0)
    ).contact_forces()
    return np.bincount(pairs[fn > 0].ravel(), minlength=state.n)


@pytest.mark.parametrize("minimum", [1, 2, 3])
def test_every_kept_free_grain_has_the_required_contacts(dense, minimum) -> None:
    state, box, _ = dense
    loose = remove_rattlers(state, box, HertzMindlin(), minimum)
    count = _contacts(loose, box)
    assert (count[: loose.n_free] >= minimum).all()
    assert loose.n_bottom == state.n_bottom and loose.n_top == state.n_top  # walls untouched


def test_counts_nest_and_the_literal_rule_removes_only_grains_without_contacts(dense) -> None:
    state, box, _ = dense
    kept = [remove_rattlers(state, box, HertzMindlin(), m).n_free for m in (1, 2, 3)]
    assert kept[0] >= kept[1] >= kept[2]
    count = _contacts(state, box)
    assert kept[0] == int((count[: state.n_free] > 0).sum())
    assert kept[2] < state.n_free  # a compacted layer always has some 3-rattlers


def test_loose_preparation_reports_its_rule_and_porosity(tmp_path) -> None:
    state, box, report = prepare_layer(
        12, 12, normal_stress=2.4e6, seed=3, cache=tmp_path, preparation="loose"
    )
    assert report["rattler_contacts"] == 3
    assert report["removed_rattlers"] == 144 - state.n_free > 0
    assert report["porosity"] == pytest.approx(layer_porosity(state, box))
    assert report["porosity"] > report["dense_porosity"]
