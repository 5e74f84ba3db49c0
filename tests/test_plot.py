"""Figures from synthetic runs: non-empty PNGs, GIF frames, speed of a big snapshot."""

from __future__ import annotations

import time

import numpy as np
import pytest

from poregrain.plot import animate, plot_run, plot_snapshot, plot_timeseries
from poregrain.plot._common import moving_average, smoothed_derivative
from poregrain.write.hdf5 import HDF5Writer
from test_hdf5 import FakeModel, FakeSimulation, make_run

matplotlib = pytest.importorskip("matplotlib")
iio = pytest.importorskip("imageio.v3")

PNG = b"\x89PNG\r\n\x1a\n"


def _is_png(path) -> bool:
    data = path.read_bytes()
    return data.startswith(PNG) and len(data) > 5000


@pytest.mark.parametrize("fluid", [True, False])
def test_plot_timeseries(tmp_path, fluid):
    make_run(tmp_path, fluid=fluid, steps=200, snapshot_every=50)
    out = plot_timeseries(tmp_path, invert_pressure=True, extra=("wall_height",))
    assert out == tmp_path / "figures" / "timeseries.png"
    assert _is_png(out)


@pytest.mark.parametrize("fluid", [True, False])
def test_plot_snapshot(tmp_path, fluid):
    make_run(tmp_path, fluid=fluid, steps=100, snapshot_every=50)
    out = plot_snapshot(tmp_path, 0, tmp_path / "s.png")
    assert _is_png(out)
    image = iio.imread(out)
    assert image.shape[0] > 100 and image.std() > 10  # not blank


def test_plot_run_and_animation(tmp_path):
    make_run(tmp_path, steps=200, snapshot_every=50)
    paths = plot_run(tmp_path, max_snapshots=3)
    names = {p.name for p in paths}
    assert {"timeseries.png", "snapshot_000000.png", "snapshot_000003.png"} <= names
    assert "animation.gif" in names
    assert len([n for n in names if n.startswith("snapshot_")]) == 3
    frames = iio.imread(tmp_path / "figures" / "animation.gif", index=None)
    assert frames.shape[0] == 4


def test_animate_needs_snapshots(tmp_path):
    make_run(tmp_path, steps=20, snapshot_every=None)
    with pytest.raises(ValueError):
        animate(tmp_path)


def test_big_snapshot_is_fast(tmp_path):
    sim = FakeSimulation(FakeModel(nx=60, ny=28))  # 1680 free grains + 120 wall grains
    sim.add(HDF5Writer(tmp_path, schedule=1, snapshot_schedule=1))
    sim.run(1)
    start = time.perf_counter()
    out = plot_snapshot(tmp_path, -1)
    assert time.perf_counter() - start < 5.0
    assert _is_png(out)


def test_smoothing_helpers():
    t = np.linspace(0, 1, 201)
    phi = 0.2 + 0.05 * t + 1e-3 * np.sin(400 * t)
    rate = smoothed_derivative(t, phi, window=0.05)
    assert np.allclose(rate[20:-20], 0.05, atol=0.01)
    assert np.allclose(moving_average(np.ones(10), 3), 1.0)
