"""Figures of a run's analysis: ``<run>/figures/analysis_*.png`` (Figs. 9–19 of the paper).

Drawn from an :func:`poregrain.analysis.run_analysis.analyze_run` result and the run's
time series and snapshots.

Example:
    >>> from poregrain.analysis.run_analysis import analyze_run  # doctest: +SKIP
    >>> plot_analysis("runs/D1", analyze_run("runs/D1"))  # doctest: +SKIP
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from poregrain.analysis.measures import porosity_rate
from poregrain.analysis.run_parameters import shearing
from poregrain.analysis.series import pressure_extremum
from poregrain.plot._common import new_figure, save
from poregrain.plot.drained import plot_transfer, plot_window_scan
from poregrain.plot.snapshot import draw_snapshot, figure_size
from poregrain.write.readers import read_snapshot, read_timeseries, snapshot_indices

__all__ = ["event_snapshots", "plot_analysis"]


def event_snapshots(directory: Path, liquefaction: Mapping[str, Any]) -> list[int]:
    """Snapshot indices before, during and after the first liquefaction event (Figs. 12,
    14, 17), else the first (after t0), the one with the largest |P| and the last."""
    indices = snapshot_indices(directory)
    if not indices:
        return []
    times = np.array([float(read_snapshot(directory, i)["time"]) for i in indices])
    events = liquefaction.get("events") or []
    if events:
        ev = events[0]
        picks = [
            int(np.argmin(np.abs(times - (ev["start"] - ev["duration"])))),
            int(np.argmin(np.abs(times - 0.5 * (ev["start"] + ev["end"])))),
            int(np.argmin(np.abs(times - (ev["end"] + ev["duration"])))),
        ]
    else:
        peak = []
        for i in indices:
            snap = read_snapshot(directory, i)
            p = np.asarray(snap.get("pressure", np.zeros(1)), dtype=float)
            peak.append(float(np.abs(p).max()))
        picks = [min(1, len(indices) - 1), int(np.argmax(peak)), len(indices) - 1]
    chosen: list[int] = []
    for k in picks:
        if indices[k] not in chosen:
            chosen.append(indices[k])
    return sorted(chosen)


def plot_analysis(
    directory: str | os.PathLike,
    result: Mapping[str, Any],
    ts: Mapping[str, np.ndarray] | None = None,
    dpi: float = 110,
) -> list[Path]:
    """Draw the analysis figures into ``DIR/figures/analysis_*.png``; returns the paths.

    ``analysis_correlation.png`` (P̄ with dΦ/dt and with Φ̄, P̄ axis inverted as Figs. 9,
    10, 15a–b), ``analysis_slope.png`` (P extremum vs −dΦ/dt with the fit and Eq. 36 /
    corrected lines, Fig. 18), ``analysis_undrained.png`` (ΔP̄ vs −ΔΦ with Eq. 34, Figs. 15d,
    16c; undrained runs), ``analysis_profiles.png`` (P(y) vs Eq. 36, Fig. 19; drained),
    ``analysis_friction.png`` (μ_a and P̄, events shaded, Figs. 11, 13),
    ``analysis_window_scan.png`` and ``analysis_transfer.png`` (:mod:`poregrain.plot.drained`),
    ``analysis_snapshots.png`` (Figs. 12, 14, 17).
    """
    root = Path(directory)
    fig_dir = root / "figures"
    ts = read_timeseries(root) if ts is None else ts
    params = result["parameters"]
    time = np.asarray(ts["time"], dtype=float)
    live = shearing(ts)
    paths: list[Path] = []
    has_p = "pressure_mean" in ts
    rate, used = porosity_rate(ts, "auto", params=params)
    p_mpa = np.asarray(ts.get("pressure_mean", np.zeros_like(time)), dtype=float) * 1e-6

    if has_p:
        fig = new_figure(7.0, 5.0)
        axes = fig.subplots(2, 1, sharex=True)
        corr = result["correlations"]
        for ax, y, label, r in (
            (axes[0], rate, r"$d\bar\Phi/dt$ [1/s]", corr["r_rate"]),
            (axes[1], np.asarray(ts["porosity"], dtype=float), r"$\bar\Phi$", corr["r_porosity"]),
        ):
            ax.plot(time[live], y[live], color="tab:blue", lw=0.8)
            ax.set_ylabel(label, color="tab:blue")
            twin = ax.twinx()
            twin.plot(time[live], p_mpa[live], color="tab:green", lw=0.8)
            twin.set_ylabel(r"$\bar P$ [MPa] (down)", color="tab:green")
            twin.invert_yaxis()
            ax.set_title(f"r = {r:.3f}" if math.isfinite(r) else "r undefined", fontsize=9)
        axes[-1].set_xlabel("t [s]")
        paths.append(save(fig, fig_dir / "analysis_correlation.png", dpi=dpi))

        slope = result["extremum_slope"]
        if slope.get("source") == "timeseries":
            fig = new_figure(5.5, 4.2)
            ax = fig.add_subplot(1, 1, 1)
            x = -rate[live]
            y = pressure_extremum(ts)[live] * 1e-6
            ax.plot(x, y, ".", ms=2, color="0.4", label="P extremum")
            xs = np.linspace(np.nanmin(x), np.nanmax(x), 2) if np.isfinite(x).any() else x[:0]
            if math.isfinite(slope.get("slope", math.nan)):
                ax.plot(
                    xs,
                    (slope["slope"] * xs + slope["intercept"]) * 1e-6,
                    "k-",
                    label=f"fit {slope['slope']:.3g} Pa s",
                )
            for key, style, name in (
                ("predicted_eq36", "r--", r"$\eta\zeta^2/2k_0$"),
                ("predicted_model", "m:", r"$\eta\zeta^2/2k_0(1-\Phi)$"),
            ):
                if math.isfinite(slope.get(key, math.nan)):
                    ax.plot(xs, slope[key] * xs * 1e-6, style, label=f"{name} = {slope[key]:.3g}")
            ax.set_xlabel(r"$-d\Phi/dt$ [1/s]")
            ax.set_ylabel("P extremum [MPa]")
            ax.legend(fontsize=7)
            paths.append(save(fig, fig_dir / "analysis_slope.png", dpi=dpi))

        und = result["undrained"]
        if params.get("undrained") and "slope" in und:
            phi = np.asarray(ts["porosity"], dtype=float)
            p = np.asarray(ts["pressure_mean"], dtype=float)
            x, y = -(phi - phi[0]), (p - p[0]) * 1e-6
            fig = new_figure(5.5, 4.2)
            ax = fig.add_subplot(1, 1, 1)
            ax.plot(x, y, "o", mfc="none", ms=3, color="tab:blue", label="run")
            xs = np.array([np.nanmin(x), np.nanmax(x)])
            ax.plot(xs, und["predicted"] * xs * 1e-6, "r-", label="Eq. 34")
            ax.set_xlabel(r"$-\Delta\Phi$")
            ax.set_ylabel(r"$\Delta\bar P$ [MPa]")
            ax.set_title(f"slope ratio to Eq. 34: {und['ratio']:.3f}", fontsize=9)
            ax.legend(fontsize=7)
            paths.append(save(fig, fig_dir / "analysis_undrained.png", dpi=dpi))

        profiles = result["profiles"]
        if profiles:
            fig = new_figure(7.0, 4.2)
            ax = fig.add_subplot(1, 1, 1)
            for k, prof in enumerate(profiles[-6:]):
                colour = f"C{k}"
                z_mm = np.asarray(prof["z"]) * 1e3
                ax.plot(
                    np.asarray(prof["pressure"]) * 1e-6,
                    z_mm,
                    "-",
                    color=colour,
                    label=f"t = {prof['time']:.4g} s",
                )
                if params.get("drained"):
                    ax.plot(
                        np.asarray(prof["predicted_eq36"]) * 1e-6, z_mm, "--", color=colour, lw=0.8
                    )
            ax.set_xlabel("horizontally averaged P [MPa] (dashed: Eq. 36)")
            ax.set_ylabel("z [mm]")
            ax.legend(fontsize=6)
            paths.append(save(fig, fig_dir / "analysis_profiles.png", dpi=dpi))

    if "friction" in ts:
        fig = new_figure(7.0, 3.2)
        ax = fig.add_subplot(1, 1, 1)
        mu = np.asarray(ts["friction"], dtype=float)
        ax.plot(time[live], mu[live], color="tab:blue", lw=0.8)
        ax.axhline(0.0, color="k", ls="--", lw=0.6)
        ax.set_ylabel(r"$\mu_a$", color="tab:blue")
        ax.set_xlabel("t [s]")
        for ev in result["liquefaction"]["events"]:
            ax.axvspan(ev["start"], ev["end"], color="tab:red", alpha=0.25, lw=0)
        if has_p:
            twin = ax.twinx()
            twin.plot(time[live], p_mpa[live], color="tab:green", lw=0.8)
            twin.set_ylabel(r"$\bar P$ [MPa] (down)", color="tab:green")
            twin.invert_yaxis()
        paths.append(save(fig, fig_dir / "analysis_friction.png", dpi=dpi))

    if (result.get("window_scan") or {}).get("window"):
        paths.append(save(plot_window_scan(result), fig_dir / "analysis_window_scan.png", dpi=dpi))
    if (result.get("transfer_function") or {}).get("frequency") is not None:
        paths.append(save(plot_transfer(result), fig_dir / "analysis_transfer.png", dpi=dpi))
    paths.extend(_plotevent_snapshots(root, result["liquefaction"], dpi))
    return paths


def _plotevent_snapshots(root: Path, liquefaction: Mapping[str, Any], dpi: float) -> list[Path]:
    try:
        chosen = event_snapshots(root, liquefaction)
    except (OSError, IndexError):
        return []
    if not chosen:
        return []
    snaps = [read_snapshot(root, i) for i in chosen]
    width, height = figure_size(snaps[0], 4.0)
    fig = new_figure(width * len(snaps), height + 0.3)
    subs = fig.subfigures(1, len(snaps), squeeze=False)[0]
    for letter, sub, snap in zip("abcdefgh", subs, snaps, strict=False):
        draw_snapshot(sub, snap)
        sub.suptitle(f"{letter}: t = {snap['time']:.4g} s", fontsize=8)
    return [save(fig, root / "figures" / "analysis_snapshots.png", dpi=dpi)]
