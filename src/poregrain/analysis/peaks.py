"""Pore-pressure peaks and overpressure of a run (Goren et al. 2011, sections 5.1, 6.3).

* :func:`block_means` — means of blocks of k rows, at most ``points`` of them (the blocks
  of the published Fig. 8 curves, :func:`poregrain.paper.figures.fig8_series`).
* :func:`pressure_peaks` — the P̄ peak and trough, μ_a's peak, and P̄ in each half of the
  shear, all from the block means (Fig. 8; the P̄ peaks of section 5.1).
* :func:`series_peaks` — the same from a published block-mean series
  (``series/<run>.npz``: P̄ in MPa).
* :func:`overpressure` — the largest node pressure and when, the intervals with a node
  above σ_n (length, μ_a then), and at each snapshot the share of nodes above σ_n.

All SI (Pa, s) unless a key says otherwise; plain data, JSON-ready. The claims that read
them are listed in :mod:`poregrain.paper.claims`.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from poregrain.analysis.run_parameters import shearing
from poregrain.analysis.series import runs_of

__all__ = [
    "PEAK_POINTS",
    "block_means",
    "overpressure",
    "pressure_peaks",
    "series_peaks",
]

#: blocks of a run's curves: the published series' :data:`SERIES_POINTS` (4000)
PEAK_POINTS = 4000

#: grain diameter [m] of the Table 1 runs (section 5), for the deformation time d/V_sh
DIAMETER = 1e-3


def block_means(values: np.ndarray, points: int = PEAK_POINTS) -> np.ndarray:
    """Means of consecutive blocks of k = ⌈n/points⌉ values (a trailing partial block is
    dropped), as :func:`poregrain.paper.figures.fig8_series` publishes them.

    Example:
        >>> block_means(np.arange(6.0), 3).tolist()
        [0.5, 2.5, 4.5]
    """
    values = np.asarray(values, dtype=float)
    step = max(1, math.ceil(values.size / max(1, points)))
    n = values.size // step * step
    return values[:n].reshape(-1, step).mean(axis=1)


def _peaks(
    time: np.ndarray, p: np.ndarray, mu: np.ndarray, sigma: float, block: int
) -> dict[str, Any]:
    """The peak measures of block means ``time``, ``p`` [Pa], ``mu`` (first block left out:
    it holds t0)."""
    out: dict[str, Any] = {"blocks": int(time.size), "block_rows": block}
    if time.size < 3:
        return out
    t, p, mu = time[1:], p[1:], mu[1:]
    good = np.isfinite(p)
    if good.any():
        i = int(np.nanargmax(np.where(good, p, -np.inf)))
        out.update(
            peak=float(p[i]),
            peak_time=float(t[i]),
            trough=float(np.nanmin(p)),
            peak_over_sigma_n=float(p[i]) / sigma if sigma > 0 else math.nan,
        )
    if np.isfinite(mu).any():
        out["friction_peak"] = float(np.nanmax(mu))
    middle = 0.5 * (time[0] + t[-1])
    for name, sel in (("first_half", t <= middle), ("second_half", t > middle)):
        vals = p[sel & good]
        if vals.size >= 2:
            mean, std = float(vals.mean()), float(vals.std(ddof=1))
            out[name] = {"mean": mean, "std": std, "z": mean / std if std > 0 else math.nan}
    return out


def pressure_peaks(
    ts: Mapping[str, np.ndarray], params: Mapping[str, Any], points: int = PEAK_POINTS
) -> dict[str, Any]:
    """P̄ peak, trough and halves, and μ_a's peak, from block means of the time series.

    Args:
        ts: time series (``time``, ``pressure_mean`` [Pa], ``friction``).
        params: :func:`~poregrain.analysis.run_parameters.run_parameters` (``sigma_n``).
        points: at most this many blocks (the published series' count by default).

    Returns:
        ``blocks``, ``block_rows``; ``peak`` (largest block-mean P̄ over the shear) [Pa],
        ``peak_time`` [s], ``trough`` [Pa], ``peak_over_sigma_n``, ``friction_peak``;
        ``first_half`` / ``second_half`` ``{"mean", "std", "z"}`` of the block-mean P̄
        [Pa] (z = mean/std) over t0…(t0 + t_end)/2 and the rest; ``peak_raw`` (largest
        P̄ of any row) [Pa]. Empty of the P̄ keys without a fluid.
    """
    time = np.asarray(ts["time"], dtype=float)
    if "pressure_mean" not in ts or time.size < 3:
        return {}
    p = np.asarray(ts["pressure_mean"], dtype=float)
    mu = np.asarray(ts.get("friction", np.full(time.shape, math.nan)), dtype=float)
    block = max(1, math.ceil(time.size / max(1, points)))
    out = _peaks(
        block_means(time, points),
        block_means(p, points),
        block_means(mu, points),
        float(params.get("sigma_n", math.nan)),
        block,
    )
    live = shearing(ts) & np.isfinite(p)
    out["peak_raw"] = float(p[live].max()) if live.any() else math.nan
    return out


def series_peaks(series: Mapping[str, Any], sigma_n: float) -> dict[str, Any]:
    """:func:`pressure_peaks` of a published block-mean series (``time`` [s],
    ``pressure_mean`` [MPa], ``friction``); ``source`` says so and ``peak_raw`` is absent.
    """
    time = np.asarray(series["time"], dtype=float)
    p = np.asarray(series["pressure_mean"], dtype=float) * 1e6
    mu = np.asarray(series.get("friction", np.full(time.shape, math.nan)), dtype=float)
    out = _peaks(time, p, mu, float(sigma_n), 0)
    out.pop("block_rows")
    out["source"] = "published series (block means)"
    return out


def overpressure(
    ts: Mapping[str, np.ndarray],
    params: Mapping[str, Any],
    directory: str | os.PathLike | None = None,
) -> dict[str, Any]:
    """Node pressures against σ_n: the largest, the rows above σ_n, the snapshots' share.

    Args:
        ts: time series (``time``, ``pressure_max`` [Pa], ``friction``).
        params: ``sigma_n`` [Pa], ``v_sh`` [m/s].
        directory: run folder; its snapshots give the share of nodes above σ_n.

    Returns:
        ``node_max`` [Pa] and ``node_max_time`` [s] (largest ``pressure_max`` over the
        shear); ``over_fraction`` (share of the shear rows with a node above σ_n),
        ``intervals`` (runs of such rows), ``longest`` / ``median`` (their durations, [s],
        one output interval per row), ``deformation_time`` d/V_sh [s] (Eq. 26,
        d = 1e-3 m), ``friction_over`` (mean μ_a over those rows), ``friction_run`` (over
        the shear); from the snapshots: ``snapshot_times`` [s], ``snapshot_shares`` (share
        of the grid's nodes above σ_n in each), ``snapshots_over`` (how many have one),
        ``share_over_mean`` (mean share over those). Empty without ``pressure_max``.
    """
    time = np.asarray(ts["time"], dtype=float)
    sigma = float(params.get("sigma_n", math.nan))
    if "pressure_max" not in ts or time.size < 2 or not sigma > 0:
        return {}
    pmax = np.asarray(ts["pressure_max"], dtype=float)
    mu = np.asarray(ts.get("friction", np.full(time.shape, math.nan)), dtype=float)
    live = shearing(ts) & np.isfinite(pmax)
    if not live.any():
        return {}
    i = int(np.argmax(np.where(live, pmax, -np.inf)))
    step = float(np.median(np.diff(time)))
    over = live & (pmax > sigma)
    lengths = [(j - k + 1) * step for k, j in runs_of(over)]
    v_sh = float(params.get("v_sh", math.nan))
    out: dict[str, Any] = {
        "sigma_n": sigma,
        "node_max": float(pmax[i]),
        "node_max_time": float(time[i]),
        "over_fraction": float(over.sum()) / float(live.sum()),
        "intervals": len(lengths),
        "longest": max(lengths) if lengths else 0.0,
        "median": float(np.median(lengths)) if lengths else 0.0,
        "deformation_time": DIAMETER / v_sh if v_sh > 0 else math.nan,
        "friction_over": _mean(mu[over]),
        "friction_run": _mean(mu[live]),
    }
    if directory is not None:
        out.update(_snapshot_shares(Path(directory), sigma))
    return out


def _mean(values: np.ndarray) -> float:
    values = values[np.isfinite(values)]
    return float(values.mean()) if values.size else math.nan


def _snapshot_shares(directory: Path, sigma: float) -> dict[str, Any]:
    from poregrain.write.readers import read_snapshot, snapshot_indices

    times: list[float] = []
    shares: list[float] = []
    try:
        indices = snapshot_indices(directory)
    except (OSError, FileNotFoundError):
        return {}
    for k in indices:
        snap = read_snapshot(directory, k)
        if "pressure" not in snap:
            continue
        grid = np.asarray(snap["pressure"], dtype=float)
        times.append(float(snap["time"]))
        shares.append(float((grid > sigma).mean()) if grid.size else math.nan)
    hit = [s for s in shares if s > 0]
    return {
        "snapshot_times": times,
        "snapshot_shares": shares,
        "snapshots_over": len(hit),
        "share_over_mean": float(np.mean(hit)) if hit else math.nan,
    }
