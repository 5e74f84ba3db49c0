"""Figures from synthetic runs: non-empty PNGs, GIF frames, a big snapshot drawn as collections."""

from __future__ import annotations

import numpy as np
import pytest

from poregrain.plot import animate, plot_pressure, plot_run, plot_snapshot, plot_timeseries
from poregrain.plot._common import moving_average, smoothed_derivative
from poregrain.write.hdf5 import HDF5Writer
from test_hdf5 import FakeModel, FakeSimulation, make_run

matplotlib = pytest.importorskip("matplotlib")
iio = pytest.importorskip("imageio.v3")
from matplotlib.figure import Figure  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"


def _is_png(path) -> bool:
    data = path.read_bytes()
    return data.startswith(PNG) and len(data) > 5000


@pytest.mark.parametrize("fluid", [True, False])
def test_plot_timeseries(tmp_path, fluid):
    make_run(tmp_path, fluid=fluid, steps=200, snapshot_every=50)
    out = tmp_path / "figures" / "timeseries.png"
    fig = plot_timeseries(tmp_path, out, invert_pressure=True, extra=("wall_height",))
    assert isinstance(fig, Figure) and len(fig.axes) == (5 if fluid else 4)
    assert _is_png(out)


def test_rate_panel_shows_the_analysis_rate(tmp_path):
    """Panel (b) draws the windowed rate the analysis correlates with P̄, named by its
    window; ``smooth`` switches back to the smoothed derivative."""
    from poregrain.analysis.measures import porosity_rate
    from poregrain.analysis.run_parameters import run_config, run_parameters
    from poregrain.write.hdf5 import read_timeseries

    make_run(tmp_path, fluid=True, steps=200, snapshot_every=50)
    ts = read_timeseries(tmp_path)
    expected, source = porosity_rate(ts, "window", params=run_parameters(run_config(tmp_path), ts))
    ax = plot_timeseries(tmp_path).axes[1]
    line = ax.get_lines()[1]  # behind it, the model's one-solve rate
    assert line.get_label() == source.split(" (")[0] and line.get_label().startswith("window")
    np.testing.assert_allclose(line.get_ydata(), expected)
    smoothed = plot_timeseries(tmp_path, smooth=1e-6).axes[1].get_lines()[1]
    assert smoothed.get_label() == "smoothed"
    assert not np.allclose(smoothed.get_ydata(), expected)


@pytest.mark.parametrize("fluid", [True, False])
def test_plot_snapshot(tmp_path, fluid):
    make_run(tmp_path, fluid=fluid, steps=100, snapshot_every=50)
    out = tmp_path / "s.png"
    fig = plot_snapshot(tmp_path, 0, out)
    assert isinstance(fig, Figure)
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


def test_big_snapshot_draws_its_grains_as_one_collection(tmp_path):
    """A Table 1-sized snapshot (1800 grains) is drawn with one disc collection, not a patch
    per grain: what keeps its plot quick (its time is the benchmark's business, not
    asserted here)."""
    from matplotlib.collections import EllipseCollection

    sim = FakeSimulation(FakeModel(nx=60, ny=28))  # 1680 free grains + 120 wall grains
    sim.add(HDF5Writer(tmp_path, schedule=1, snapshot_schedule=1))
    sim.run(1)
    out = tmp_path / "big.png"
    fig = plot_snapshot(tmp_path, -1, out)
    assert _is_png(out)
    discs = [c for ax in fig.axes for c in ax.collections if isinstance(c, EllipseCollection)]
    assert sum(len(c.get_offsets()) for c in discs) >= 1800  # and periodic images
    assert len(discs) <= len(fig.axes)  # one per panel at most
    assert sum(len(ax.patches) for ax in fig.axes) < 10


def test_smoothing_helpers():
    t = np.linspace(0, 1, 201)
    phi = 0.2 + 0.05 * t + 1e-3 * np.sin(400 * t)
    rate = smoothed_derivative(t, phi, window=0.05)
    assert np.allclose(rate[20:-20], 0.05, atol=0.01)
    assert np.allclose(moving_average(np.ones(10), 3), 1.0)


def test_plot_functions_return_figures_and_take_ax(tmp_path):
    from poregrain.plot._common import new_figure

    make_run(tmp_path, steps=100, snapshot_every=50)
    fig = plot_timeseries(tmp_path)  # nothing saved without out=
    assert isinstance(fig, Figure) and not (tmp_path / "figures").exists()
    host = new_figure(8, 8)
    axes = host.subplots(4, 1)
    assert plot_timeseries(tmp_path, ax=axes) is host
    assert axes[-1].get_xlabel() == "time [s]" and axes[0].lines
    with pytest.raises(ValueError, match="panels"):
        plot_timeseries(tmp_path, ax=axes[:2])

    host = new_figure(10, 6)
    grains, pressure = host.subplots(2, 1)
    assert plot_snapshot(tmp_path, ax=(grains, pressure)) is host
    assert grains.collections and pressure.collections
    single = new_figure(6, 3)
    ax = single.add_subplot(1, 1, 1)
    assert plot_snapshot(tmp_path, 0, ax=ax) is single  # grains only
    assert len(ax.collections) == 2  # discs and force chains
    sub = new_figure(6, 3).subfigures(1, 2)[1]
    ax = sub.add_subplot(1, 1, 1)
    fig = plot_pressure(tmp_path, ax=ax)
    assert isinstance(fig, Figure) and fig is not sub
    assert isinstance(plot_pressure(tmp_path, out=tmp_path / "p.png"), Figure)
    assert _is_png(tmp_path / "p.png")


def test_plot_pressure_needs_fluid(tmp_path):
    make_run(tmp_path, fluid=False, steps=50, snapshot_every=25)
    with pytest.raises(ValueError, match="no pressure"):
        plot_pressure(tmp_path)


def test_pressure_map_covers_the_periodic_strip(tmp_path):
    """Nodes at x_i = i dx (as the fluid grid's): the map reaches x = L_x, and the wrapped
    column there is column 0 (periodic)."""
    from matplotlib.collections import QuadMesh

    from poregrain.write.hdf5 import read_snapshot

    class Shifted(FakeModel):  # P > 0 everywhere, so the map is nowhere white
        def snapshot(self):
            s = super().snapshot()
            s["pressure"] = s["pressure"] + 1.5e6
            return s

    model = Shifted()
    model.gx = np.arange(8) * model.lx / 8  # the real grid: nodes from 0 to (nx - 1) dx
    sim = FakeSimulation(model)
    sim.add(HDF5Writer(tmp_path, schedule=1, snapshot_schedule=1))
    sim.run(1)
    snap = read_snapshot(tmp_path)
    fig = plot_pressure(tmp_path)
    (mesh,) = [c for c in fig.axes[0].collections if isinstance(c, QuadMesh)]
    corners = mesh.get_coordinates()  # (ny + 1, columns + 1, 2) cell corners [mm]
    lx_mm = model.lx * 1e3
    assert corners[..., 0].min() <= 0.0 and corners[..., 0].max() >= lx_mm
    data = np.asarray(mesh.get_array()).reshape(corners.shape[0] - 1, corners.shape[1] - 1)
    np.testing.assert_allclose(data[:, -1], snap["pressure"][:, 0] / 1e6)  # x = L_x: column 0
    np.testing.assert_allclose(data[:, 1:-1], snap["pressure"] / 1e6)
    assert fig.axes[0].get_xlim() == pytest.approx((0.0, lx_mm))
    # rendered: the strip just left of x = L_x is coloured, not the white background
    fig.canvas.draw()
    x_px, y_px = fig.axes[0].transData.transform((0.99 * lx_mm, float(model.gy[2]) * 1e3))
    image = np.asarray(fig.canvas.buffer_rgba())
    pixel = image[image.shape[0] - int(round(y_px)), int(x_px) - 1, :3]
    assert pixel.min() < 200, pixel
