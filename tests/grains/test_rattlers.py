"""The loose preparation (U14; docs/physics.md): removal of the least-loaded grains to a
porosity (the default) and rattler removal by contact count."""

from __future__ import annotations

import numpy as np
import pytest

from poregrain.grains.hertz_mindlin import HertzMindlin
from poregrain.grains.packing import layer_porosity
from poregrain.model import Model
from poregrain.preparation import (
    grain_load,
    prepare_layer,
    remove_least_loaded,
    remove_rattlers,
)
from poregrain.walls import ShearWalls


@pytest.fixture(scope="module")
def dense(tmp_path_factory):
    cache = tmp_path_factory.mktemp("packs")
    return prepare_layer(12, 12, walls=ShearWalls(normal_stress=2.4e6), seed=3, cache=cache)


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
        12,
        12,
        walls=ShearWalls(normal_stress=2.4e6),
        seed=3,
        cache=tmp_path,
        preparation="loose",
        loose_rule="contacts",
    )
    assert report["rattler_contacts"] == 3 and report["loose_rule"] == "contacts"
    assert report["removed_rattlers"] == 144 - state.n_free > 0
    assert report["porosity"] == pytest.approx(layer_porosity(state, box))
    assert report["porosity"] > report["dense_porosity"]


def _half_grain(state, box) -> float:
    """Half the porosity step of one free grain of the largest size."""
    return 0.5 * np.pi * state.radius[: state.n_free].max() ** 2 / (box.length * box.height)


@pytest.mark.parametrize("target", [0.2, 0.2385, 0.3])
def test_least_loaded_rule_reaches_the_porosity_within_half_a_grain(dense, target) -> None:
    state, box, _ = dense
    loose, report = remove_least_loaded(state, box, HertzMindlin(), target)
    phi = layer_porosity(loose, box)
    assert report["porosity"] == pytest.approx(phi)
    assert abs(phi - target) <= _half_grain(state, box)
    assert report["removed"] == state.n_free - loose.n_free > 0
    assert loose.n_bottom == state.n_bottom and loose.n_top == state.n_top


def test_least_loaded_rule_removes_the_grains_that_carry_least(dense) -> None:
    state, box, _ = dense
    load = grain_load(state, box, HertzMindlin())[: state.n_free]
    loose, report = remove_least_loaded(state, box, HertzMindlin(), 0.25)
    kept = np.isin(state.position[: state.n_free], loose.position[: loose.n_free]).all(axis=1)
    assert (~kept).sum() == report["removed"]
    assert load[~kept].max() <= load[kept].min()
    assert (~kept)[load == 0].all()  # every grain without a contact goes first
    assert report["removed_load_share"] == pytest.approx(load[~kept].sum() / load.sum())
    assert report["removed_load_share"] < 0.05  # the stress chains stay


def test_least_loaded_rule_leaves_a_layer_already_looser_than_the_target(dense) -> None:
    state, box, _ = dense
    loose, report = remove_least_loaded(state, box, HertzMindlin(), 0.05)
    assert report["removed"] == 0 and loose.n_free == state.n_free


def test_grain_load_is_the_normal_force_sum_over_the_radius(dense) -> None:
    state, box, _ = dense
    pairs, fn, _ = Model(
        state, box, HertzMindlin(), ShearWalls(shear_velocity=0.0)
    ).contact_forces()
    i = int(pairs[0, 0])
    expected = fn[(pairs == i).any(axis=1)].sum() / state.radius[i]
    assert grain_load(state, box, HertzMindlin())[i] == pytest.approx(expected)
