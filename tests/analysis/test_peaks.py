"""P̄ peaks, halves and node overpressure (poregrain.analysis.peaks) on synthetic series
with known answers."""

from __future__ import annotations

import doctest
import json
import math
from pathlib import Path

import numpy as np
import pytest

from poregrain.analysis import peaks

SIGMA = 24e6


def test_doctests() -> None:
    assert doctest.testmod(peaks).failed == 0


def test_block_means_drops_the_partial_block() -> None:
    assert peaks.block_means(np.arange(7.0), 3).tolist() == [1.0, 4.0]  # k = 3, 1 left
    assert peaks.block_means(np.arange(4.0), 10).tolist() == [0.0, 1.0, 2.0, 3.0]


def _series(n_blocks: int = 20, rows: int = 5) -> dict[str, np.ndarray]:
    """Rows whose block means (``rows`` each) are known: −2 MPa ± 1 in the first half, a
    4 MPa spike at block 15, 0 ± 1 otherwise in the second half."""
    n = n_blocks * rows
    time = np.arange(n) * 1e-3
    block = np.repeat(np.arange(n_blocks), rows)
    sign = np.where(block % 2 == 0, 1.0, -1.0)
    p = np.where(block < n_blocks // 2, -2e6 + 1e6 * sign, 1e6 * sign)
    p[block == 15] = 4e6
    mu = 0.3 + 0.01 * block
    return {"time": time, "pressure_mean": p, "friction": mu}


def test_pressure_peaks_known_answer() -> None:
    ts = _series()
    out = peaks.pressure_peaks(ts, {"sigma_n": SIGMA}, points=20)
    assert out["blocks"] == 20 and out["block_rows"] == 5
    assert out["peak"] == pytest.approx(4e6)
    assert out["peak_time"] == pytest.approx(np.mean(ts["time"][75:80]))
    assert out["peak_over_sigma_n"] == pytest.approx(4e6 / SIGMA)
    assert out["trough"] == pytest.approx(-3e6)
    assert out["friction_peak"] == pytest.approx(0.3 + 0.01 * 19)
    first = out["first_half"]  # blocks 1..9 (block 0 holds t0): five −3, four −1 MPa
    vals = np.array([-3e6 if b % 2 else -1e6 for b in range(1, 10)])
    assert first["mean"] == pytest.approx(vals.mean())
    assert first["std"] == pytest.approx(vals.std(ddof=1))
    assert first["z"] == pytest.approx(vals.mean() / vals.std(ddof=1))
    assert out["second_half"]["mean"] > first["mean"]
    assert out["peak_raw"] == pytest.approx(4e6)


def test_series_peaks_equal_the_analysis_on_the_same_blocks() -> None:
    ts = _series()
    mine = peaks.pressure_peaks(ts, {"sigma_n": SIGMA}, points=20)
    series = {k: peaks.block_means(v, 20) for k, v in ts.items()}
    series["pressure_mean"] = series["pressure_mean"] * 1e-6  # published in MPa
    theirs = peaks.series_peaks(series, SIGMA)
    for key in ("peak", "peak_time", "trough", "friction_peak"):
        assert theirs[key] == pytest.approx(mine[key])
    for half in ("first_half", "second_half"):
        assert theirs[half]["z"] == pytest.approx(mine[half]["z"])
    assert "published series" in theirs["source"]


def test_pressure_peaks_without_fluid_is_empty() -> None:
    assert peaks.pressure_peaks({"time": np.arange(10.0)}, {"sigma_n": SIGMA}) == {}


def _overpressure_series() -> dict[str, np.ndarray]:
    n = 101
    time = np.arange(n) * 1e-5
    pmax = np.full(n, 0.5 * SIGMA)
    pmax[10:15] = 1.5 * SIGMA
    pmax[50:60] = 1.2 * SIGMA
    pmax[80] = 3.0 * SIGMA
    pmax[0] = 10 * SIGMA  # the initial row never counts
    mu = np.full(n, 0.4)
    mu[10:15] = 0.1
    return {"time": time, "pressure_max": pmax, "friction": mu}


def test_overpressure_known_answer() -> None:
    out = peaks.overpressure(_overpressure_series(), {"sigma_n": SIGMA, "v_sh": 0.76})
    assert out["node_max"] == pytest.approx(3.0 * SIGMA)
    assert out["node_max_time"] == pytest.approx(80e-5)
    assert out["intervals"] == 3
    assert out["over_fraction"] == pytest.approx(16 / 100)
    assert out["longest"] == pytest.approx(10e-5)
    assert out["median"] == pytest.approx(5e-5)
    assert out["deformation_time"] == pytest.approx(1e-3 / 0.76)
    assert out["friction_over"] == pytest.approx((5 * 0.1 + 11 * 0.4) / 16)
    assert out["friction_run"] == pytest.approx((5 * 0.1 + 95 * 0.4) / 100)
    assert "snapshot_shares" not in out


def test_overpressure_never_above_sigma() -> None:
    ts = _overpressure_series()
    ts["pressure_max"] = np.full(ts["time"].shape, 0.1 * SIGMA)
    out = peaks.overpressure(ts, {"sigma_n": SIGMA, "v_sh": 7.6})
    assert out["intervals"] == 0 and out["over_fraction"] == 0.0 and out["longest"] == 0.0
    assert math.isnan(out["friction_over"])


def test_overpressure_snapshot_shares(tmp_path: Path) -> None:
    h5py = pytest.importorskip("h5py")
    with h5py.File(tmp_path / "output.h5", "w") as f:
        f.attrs["format"] = "poregrain-output-1"
        f.attrs["config"] = json.dumps({})
        f.attrs["units"] = "{}"
        f.create_group("timeseries")
        snaps = f.create_group("snapshots")
        for i, grid in enumerate((np.zeros((4, 5)), np.full((4, 5), 2 * SIGMA))):
            if i == 0:
                grid[0, :2] = 2 * SIGMA  # 2 of 20 nodes above σ_n
            g = snaps.create_group(f"{i:06d}")
            g.attrs["time"] = 0.1 * (i + 1)
            g["pressure"] = grid
    out = peaks.overpressure(_overpressure_series(), {"sigma_n": SIGMA, "v_sh": 0.76}, tmp_path)
    assert out["snapshot_times"] == pytest.approx([0.1, 0.2])
    assert out["snapshot_shares"] == pytest.approx([0.1, 1.0])
    assert out["snapshots_over"] == 2
    assert out["share_over_mean"] == pytest.approx(0.55)
