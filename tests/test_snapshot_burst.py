"""A window of dense snapshots (``run.snapshot_burst_*``): where they land, that they leave
the trajectory alone (serial and on all threads), and the guard on their number."""

from __future__ import annotations

import json

import numpy as np
import pytest

from poregrain.cli import main
from poregrain.config.loading import MAX_BURST_SNAPSHOTS, load_config
from poregrain.errors import ConfigError
from poregrain.write.readers import read_snapshot, read_timeseries, snapshot_indices

BASE = ["--preset", "D12", "--set", "layer.rows=4", "--set", "layer.columns=8"]
BASE += ["--set", "run.duration=4e-4", "--set", "run.snapshot_interval=2e-4"]
BASE += ["--no-progress", "--no-figures"]
WINDOW = ["--set", "run.snapshot_burst_start=1e-4", "--set", "run.snapshot_burst_end=1.5e-4"]
WINDOW += ["--set", "run.snapshot_burst_interval=2.5e-5"]


def _run(out, *extra: str) -> None:
    assert main(["run", *BASE, *extra, "--out", str(out)]) == 0


def _times(out) -> list[float]:
    return [float(read_snapshot(out, i)["time"]) for i in snapshot_indices(out)]


@pytest.mark.parametrize("parallel", ["false", pytest.param("true", marks=pytest.mark.threads)])
def test_a_window_adds_snapshots_and_leaves_the_trajectory_alone(
    tmp_path, monkeypatch, parallel
) -> None:
    monkeypatch.setenv("POREGRAIN_CACHE", str(tmp_path / "cache"))
    plain, dense = tmp_path / "plain", tmp_path / "dense"
    threads = ["--set", f"run.parallel={parallel}"]
    _run(plain, *threads)
    _run(dense, *threads, *WINDOW)
    dt = json.loads((plain / "summary.json").read_text())["time_step"]["dt"]
    expected = [0.0, 1e-4, 1.25e-4, 1.5e-4, 2e-4, 4e-4]
    # a snapshot is taken on the first step that reaches its time: within one step after it
    plain_times = np.array(_times(plain))
    assert np.all((plain_times >= [0.0, 2e-4, 4e-4]) & (plain_times < np.add([0, 2e-4, 4e-4], dt)))
    got = np.array(_times(dense))
    assert got.size == len(expected), got
    assert np.all((got >= expected) & (got < np.add(expected, dt))), got
    a, b = read_timeseries(plain), read_timeseries(dense)
    assert set(a) == set(b)
    for key in a:  # bit for bit: the snapshots are output, not a change of the steps
        assert np.array_equal(np.asarray(a[key]), np.asarray(b[key]), equal_nan=True), key
    last_a, last_b = read_snapshot(plain, -1), read_snapshot(dense, -1)
    for key in ("position", "velocity", "pressure"):
        assert np.array_equal(last_a[key], last_b[key]), key


def test_a_window_with_too_many_snapshots_is_refused() -> None:
    over = ["run.snapshot_burst_start=0.1", "run.snapshot_burst_end=0.2"]
    interval = 0.1 / (MAX_BURST_SNAPSHOTS * 2)
    with pytest.raises(ConfigError, match="holds 20000 snapshots") as err:
        load_config(preset="D12", overrides=[*over, f"run.snapshot_burst_interval={interval}"])
    assert err.value.key == "run.snapshot_burst_interval"
    ok = load_config(preset="D12", overrides=[*over, "run.snapshot_burst_interval=1e-4"])
    assert ok["run"]["snapshot_burst_end"] == 0.2
    empty = load_config(preset="D12", overrides=["run.snapshot_burst_interval=1e-12"])
    assert empty["run"]["snapshot_burst_end"] == 0.0  # no window: the interval is not checked
