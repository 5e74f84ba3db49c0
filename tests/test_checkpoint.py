"""Checkpoints: format round trip, atomic writes, validation with fallback, bit-identical pickup."""

from __future__ import annotations

import os
import zipfile

import numpy as np
import pytest

from poregrain.errors import CheckpointError, ConfigError, InstabilityError
from poregrain.schedules import IterationInterval, Or, SpecifiedTimes, TimeInterval
from poregrain.simulation import Callback, Simulation
from poregrain.write import checkpoint as checkpoint_module
from poregrain.write.checkpoint import (
    Checkpointer,
    list_checkpoints,
    load_latest,
    read_checkpoint,
    write_checkpoint,
)


def payload(iteration: int = 3, **model) -> dict:
    return {
        "format_version": 1,
        "model": model or {"x": np.arange(4.0) * iteration},
        "clock": {"iteration": iteration, "time": iteration * 0.1},
        "simulation": {},
        "operations": [],
    }


def test_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(5)
    data = payload(
        7,
        position=rng.random((5, 2)),
        group=np.array([0, 1, 2], dtype=np.int8),
        empty=np.zeros((0, 2)),
        scalar=np.float32(1.5),
        count=np.int64(2**40),
        rng=rng.bit_generator.state,  # arbitrarily large Python ints
        nested={"tuple": (1, 2.5, "a"), "list": [None, True, float("nan")], "third": 1 / 3},
    )
    loaded = read_checkpoint(write_checkpoint(tmp_path, data))["model"]
    np.testing.assert_array_equal(loaded["position"], data["model"]["position"])
    assert loaded["group"].dtype == np.int8
    assert loaded["empty"].shape == (0, 2)
    assert type(loaded["scalar"]) is np.float32 and loaded["scalar"] == 1.5
    assert type(loaded["count"]) is np.int64
    assert loaded["rng"] == data["model"]["rng"]
    assert loaded["nested"]["tuple"] == (1, 2.5, "a")
    assert loaded["nested"]["third"] == 1 / 3
    assert np.isnan(loaded["nested"]["list"][2])
    assert loaded["position"].flags.writeable


def test_unencodable_payload_is_refused(tmp_path):
    with pytest.raises(CheckpointError, match="cannot checkpoint a object"):
        write_checkpoint(tmp_path, payload(1, thing=object()))
    with pytest.raises(CheckpointError, match="keys must be str"):
        write_checkpoint(tmp_path, payload(1, d={1: 2}))
    assert list(tmp_path.iterdir()) == []


def test_keep_newest(tmp_path):
    for iteration in (10, 20, 30, 40):
        write_checkpoint(tmp_path, payload(iteration), keep=2)
    assert [p.name for p in list_checkpoints(tmp_path)] == [
        "checkpoint_000000000030.npz",
        "checkpoint_000000000040.npz",
    ]


def test_write_is_atomic_when_interrupted(tmp_path, monkeypatch):
    write_checkpoint(tmp_path, payload(10))

    def crash(*args, **kwargs):
        raise KeyboardInterrupt  # e.g. Ctrl-C while the archive is being written

    monkeypatch.setattr(checkpoint_module.np, "savez", crash)
    with pytest.raises(KeyboardInterrupt):
        write_checkpoint(tmp_path, payload(20))
    # no half-written checkpoint, no temporary left behind, the old one intact
    assert [p.name for p in tmp_path.iterdir()] == ["checkpoint_000000000010.npz"]
    assert load_latest(tmp_path).iteration == 10


def test_write_goes_through_temp_file_and_replace(tmp_path, monkeypatch):
    seen = []
    real_replace = os.replace

    def spy(src, dst):
        seen.append((os.path.basename(src), os.path.basename(dst), os.path.dirname(src)))
        real_replace(src, dst)

    monkeypatch.setattr(checkpoint_module.os, "replace", spy)
    write_checkpoint(tmp_path, payload(5))
    ((src, dst, folder),) = seen
    assert src.startswith(".checkpoint_") and src.endswith(".tmp")
    assert dst == "checkpoint_000000000005.npz"
    assert folder == str(tmp_path)  # same directory: rename is atomic


def _truncate(path):
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _flip_array_byte(path):
    # rewrite a valid archive with one array changed but the stored checksum kept
    with np.load(path) as archive:
        members = {name: archive[name] for name in archive.files}
    name = next(n for n in members if n.startswith("array_"))
    members[name] = members[name].copy()
    members[name].flat[0] += 1.0
    np.savez(path, **members)


def _flip_raw_byte(path):
    data = bytearray(path.read_bytes())
    data[len(data) // 3] ^= 0xFF
    path.write_bytes(bytes(data))


@pytest.mark.parametrize(
    "damage, reason",
    [
        (_truncate, "unreadable"),
        (_flip_array_byte, "SHA-256"),
        (_flip_raw_byte, "(unreadable|SHA-256)"),
        (lambda p: p.write_bytes(b""), "unreadable"),
    ],
)
def test_damaged_newest_falls_back_to_previous(tmp_path, damage, reason):
    write_checkpoint(tmp_path, payload(10))
    newest = write_checkpoint(tmp_path, payload(20))
    damage(newest)
    with pytest.raises(CheckpointError, match=reason):
        read_checkpoint(newest)
    with pytest.warns(RuntimeWarning, match=f"skipping invalid checkpoint.*{newest.name}"):
        loaded = load_latest(tmp_path)
    assert loaded.iteration == 10
    np.testing.assert_array_equal(loaded.payload["model"]["x"], np.arange(4.0) * 10)


def test_no_valid_checkpoint_is_a_clear_error(tmp_path):
    with pytest.raises(CheckpointError, match="no checkpoint files"):
        load_latest(tmp_path)
    for iteration in (1, 2):
        _truncate(write_checkpoint(tmp_path, payload(iteration)))
    with pytest.warns(RuntimeWarning), pytest.raises(CheckpointError) as info:
        load_latest(tmp_path)
    message = str(info.value)
    assert "no valid checkpoint" in message
    assert "checkpoint_000000000001.npz" in message and "checkpoint_000000000002.npz" in message


def test_missing_keys_and_newer_version_refused(tmp_path):
    path = write_checkpoint(tmp_path, payload(1))
    with zipfile.ZipFile(path, "a"):
        pass
    bad = payload(2)
    bad["format_version"] = 99
    with pytest.raises(CheckpointError, match="format version 99"):
        read_checkpoint(write_checkpoint(tmp_path, bad))
    # an archive without the poregrain members
    np.savez(tmp_path / "checkpoint_000000000003.npz", x=np.zeros(2))
    with pytest.raises(CheckpointError, match="lacks its __tree__"):
        read_checkpoint(tmp_path / "checkpoint_000000000003.npz")
    with pytest.raises(CheckpointError, match="lacks"):
        write_checkpoint(tmp_path, {"model": {}})


# ----------------------------------------------------------------------------- pickup
class Counter:
    """A writer with state: how many records it has written."""

    kind = "writer"

    def __init__(self, schedule):
        self.schedule = schedule
        self.records: list[tuple[int, float]] = []

    def __call__(self, simulation):
        self.records.append((simulation.clock.iteration, simulation.clock.time))

    def get_state(self):
        return {"n": len(self.records)}

    def set_state(self, state):
        self.records = self.records[: state["n"]]


def build(model, directory, stop_time, checkpoint_schedule):
    sim = Simulation(model, dt=3e-3, stop_time=stop_time, instability_check=7)
    writer = sim.add(Counter(Or(TimeInterval(0.01), SpecifiedTimes([0.0444]))))
    sim.add(Callback(lambda s: None, schedule=TimeInterval(0.05), kind="updater"))
    sim.add(Checkpointer(directory, schedule=checkpoint_schedule, keep=3))
    return sim, writer


def assert_same(a: Simulation, b: Simulation) -> None:
    assert a.clock.iteration == b.clock.iteration
    assert a.clock.time == b.clock.time
    np.testing.assert_array_equal(a.model.x, b.model.x)
    assert a.model.rng.bit_generator.state == b.model.rng.bit_generator.state
    assert a.model.steps == b.model.steps and a.model.time == b.model.time


@pytest.mark.parametrize("checkpoint_every", [13, 25, 1])
def test_pickup_is_bit_identical(random_walk_model, tmp_path, checkpoint_every):
    stop_time = 0.2005  # not a multiple of dt: the last step is cut
    reference, ref_writer = build(
        random_walk_model(rebuild_every=11), tmp_path / "ref", stop_time, checkpoint_every
    )
    reference.run()
    assert reference.clock.time == stop_time

    first, _ = build(
        random_walk_model(rebuild_every=11), tmp_path / "cp", stop_time, checkpoint_every
    )
    first.stop_iteration = 34  # "killed" at iteration 34: resume from the newest checkpoint
    first.run()
    newest = list_checkpoints(tmp_path / "cp")[-1]
    restart_iteration = read_checkpoint(newest)["clock"]["iteration"]
    # a fresh process: new objects, a different initial model state
    second, writer = build(
        random_walk_model(seed=7, rebuild_every=11), tmp_path / "cp", stop_time, checkpoint_every
    )
    second.run(pickup=True)
    assert second.picked_up_from == newest
    assert_same(second, reference)
    # the writer's schedule continued exactly: same records after the checkpoint
    expected = [r for r in ref_writer.records if r[0] > restart_iteration]
    assert [r for r in writer.records if r[0] > restart_iteration] == expected


def test_pickup_from_explicit_file_and_directory(random_walk_model, tmp_path):
    reference, _ = build(random_walk_model(), tmp_path / "ref", 0.09, 10)
    reference.run()
    first, _ = build(random_walk_model(), tmp_path / "cp", 0.09, 10)
    first.stop_iteration = 25
    first.run()
    files = list_checkpoints(tmp_path / "cp")
    assert files[-1].name == "checkpoint_000000000020.npz"
    by_file, _ = build(random_walk_model(seed=3), tmp_path / "other", 0.09, 10)
    by_file.run(pickup=files[-1])
    assert_same(by_file, reference)
    by_dir, _ = build(random_walk_model(seed=3), tmp_path / "other2", 0.09, 10)
    by_dir.run(pickup=str(tmp_path / "cp"))
    assert_same(by_dir, reference)


def test_pickup_skips_damaged_newest(random_walk_model, tmp_path):
    reference, _ = build(random_walk_model(), tmp_path / "ref", 0.12, 10)
    reference.run()
    first, _ = build(random_walk_model(), tmp_path / "cp", 0.12, 10)
    first.stop_iteration = 30
    first.run()
    _truncate(list_checkpoints(tmp_path / "cp")[-1])  # as if killed while copying it
    second, _ = build(random_walk_model(seed=3), tmp_path / "cp", 0.12, 10)
    with pytest.warns(RuntimeWarning, match="checkpoint_000000000030.npz"):
        second.run(pickup=True)
    assert second.picked_up_from.name == "checkpoint_000000000020.npz"
    assert_same(second, reference)


def test_resume_after_instability(random_walk_model, tmp_path):
    reference, _ = build(random_walk_model(), tmp_path / "ref", 0.15, 1000)
    reference.run()
    broken, _ = build(random_walk_model(fail_at_step=30), tmp_path / "cp", 0.15, 1000)
    with pytest.raises(InstabilityError):
        broken.run()
    names = [p.name for p in list_checkpoints(tmp_path / "cp")]
    # iteration 0 (scheduled) and 28, the last state that passed a check before step 30
    assert names == ["checkpoint_000000000000.npz", "checkpoint_000000000028.npz"]
    fixed, _ = build(random_walk_model(), tmp_path / "cp", 0.15, 1000)
    fixed.run(pickup=True)
    assert_same(fixed, reference)


def test_pickup_errors(random_walk_model, tmp_path):
    sim = Simulation(random_walk_model(), dt=0.1, stop_iteration=3)
    with pytest.raises(ConfigError, match="needs a Checkpointer"):
        sim.run(pickup=True)
    with pytest.raises(CheckpointError, match="does not exist"):
        sim.run(pickup=tmp_path / "nowhere")
    with pytest.raises(CheckpointError, match="no checkpoint files"):
        sim.run(pickup=tmp_path)

    sim.add(Checkpointer(tmp_path / "cp"))
    with pytest.warns(RuntimeWarning, match="no checkpoint in"):
        sim.run(pickup=True)
    assert sim.clock.iteration == 3

    other = Simulation(random_walk_model(), dt=0.1, stop_iteration=6)
    other.add(Callback(print, schedule=100))
    other.add(Checkpointer(tmp_path / "cp"))
    sim.checkpoint_at_end = True
    sim.run()
    with pytest.raises(CheckpointError, match="same operations in the same order"):
        other.run(pickup=True)


def test_checkpointer_checks_the_model_first(random_walk_model, tmp_path):
    model = random_walk_model()
    sim = Simulation(model, dt=0.1, stop_iteration=50, instability_check=None)
    sim.add(Checkpointer(tmp_path, schedule=IterationInterval(10)))

    def poison(simulation):
        if simulation.clock.iteration == 15:
            model.x[:] = np.nan

    sim.add(Callback(poison, schedule=1, kind="updater"))
    with pytest.raises(InstabilityError):
        sim.run()
    names = [p.name for p in list_checkpoints(tmp_path)]
    assert names == ["checkpoint_000000000000.npz", "checkpoint_000000000010.npz"]


def test_checkpointer_validation():
    with pytest.raises(ConfigError):
        Checkpointer("x", keep=0)
    assert "keep=2" in repr(Checkpointer("x", schedule=5))


@pytest.mark.slow
def test_many_restarts_bit_identical(random_walk_model, tmp_path):
    reference, _ = build(random_walk_model(n=64, rebuild_every=17), tmp_path / "ref", 3.0, 97)
    reference.run()
    model = random_walk_model(n=64, rebuild_every=17)
    for segment, stop in enumerate(range(50, 1001, 73)):
        sim, _ = build(model, tmp_path / "cp", 3.0, 97)
        sim.stop_iteration = stop  # each segment "killed" at a different iteration
        sim.checkpoint_at_end = True
        if segment == 0:
            sim.run()
        else:
            sim.run(pickup=True)
        model = random_walk_model(n=64, seed=segment, rebuild_every=17)
    sim, _ = build(model, tmp_path / "cp", 3.0, 97)
    sim.run(pickup=True)
    assert_same(sim, reference)
