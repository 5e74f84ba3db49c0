"""The packing cache under concurrency: two processes preparing the same layer at once
compute it once, and both get the same arrays; a damaged cache file is recomputed."""

from __future__ import annotations

import multiprocessing as mp
from pathlib import Path

import numpy as np
import pytest

from poregrain.preparation import prepare_layer
from poregrain.walls import ShearWalls

LAYER = {"columns": 4, "rows": 3, "walls": ShearWalls(normal_stress=2.4e6), "seed": 5}


def _prepare(cache: str, barrier, out: str) -> None:
    barrier.wait(timeout=120)  # both processes are imported and start together
    state, box, report = prepare_layer(**LAYER, cache=cache)
    np.savez(
        out,
        position=state.position,
        radius=state.radius,
        box=np.array([box.length, box.y_bottom, box.y_top]),
        from_cache=np.array(report["from_cache"]),
    )


def test_two_processes_prepare_one_layer_once(tmp_path):
    cache = tmp_path / "cache"
    ctx = mp.get_context("spawn")
    barrier = ctx.Barrier(2)
    outs = [str(tmp_path / f"result{i}.npz") for i in range(2)]
    procs = [ctx.Process(target=_prepare, args=(str(cache), barrier, o)) for o in outs]
    for p in procs:
        p.start()
    for p in procs:
        p.join(timeout=300)
        assert p.exitcode == 0
    a, b = (np.load(o) for o in outs)
    # exactly one computed the layer, the other waited for the lock and read it
    assert sorted([bool(a["from_cache"]), bool(b["from_cache"])]) == [False, True]
    for key in ("position", "radius", "box"):
        np.testing.assert_array_equal(a[key], b[key])
    files = sorted(p.name for p in cache.iterdir())
    assert len([f for f in files if f.endswith(".npz")]) == 1, files  # no temporary left
    assert not [f for f in files if f.endswith(".tmp")], files


def test_damaged_cache_file_is_prepared_again(tmp_path):
    state, _, report = prepare_layer(**LAYER, cache=tmp_path)
    assert not report["from_cache"]
    path = Path(report["cache"])
    path.write_bytes(path.read_bytes()[:100])  # truncated, as by a crash of an old writer
    again, _, report = prepare_layer(**LAYER, cache=tmp_path)
    assert not report["from_cache"]
    np.testing.assert_array_equal(again.position, state.position)
    _, _, report = prepare_layer(**LAYER, cache=tmp_path)
    assert report["from_cache"]


def test_a_layer_that_does_not_settle_is_refused_and_not_cached(tmp_path, monkeypatch):
    """A compaction that stops at its step limit before the layer settled (a tall layer at
    low σ_n: 24x140 at 2.4 MPa is still at porosity 0.23 after 2e6 steps) is an error, not
    a layer; here the limit is lowered to a few chunks of a small layer."""
    from poregrain import preparation
    from poregrain.errors import ConfigError

    real = preparation.compact
    monkeypatch.setattr(
        preparation, "compact", lambda *a, **k: real(*a, **{**k, "max_steps": 4000})
    )
    with pytest.raises(ConfigError, match="did not settle") as info:
        prepare_layer(**LAYER, cache=tmp_path)
    assert info.value.key == "layer.rows"
    assert not list(tmp_path.glob("*.npz"))
