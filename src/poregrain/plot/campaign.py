"""Figures of a campaign: Fig. 18-style slope vs k0, Fig. 15d/16c-style ΔP̄ vs −ΔΦ, Fig. 8
of D3 and D9, and every run's μ_a and P̄ (written by :func:`poregrain.campaign.write_report`).

Example:
    >>> from poregrain.plot.campaign import campaign_figures  # doctest: +SKIP
    >>> campaign_figures(Path("campaign"), records, analyses)  # doctest: +SKIP
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from poregrain.analysis.claims import _f, _g
from poregrain.analysis.measures import porosity_rate
from poregrain.plot._common import new_figure, save
from poregrain.write.readers import read_timeseries

__all__ = ["campaign_figures"]


def campaign_figures(
    root: Path,
    records: Mapping[str, Mapping[str, Any]],
    analyses: Mapping[str, Mapping[str, Any] | None],
) -> list[Path]:
    """Fig. 18-style slope vs k0 and Fig. 15d/16c-style ΔP̄ vs −ΔΦ for the campaign."""
    fig_dir = root / "figures"
    paths: list[Path] = []
    drained = {
        p: a
        for p, a in analyses.items()
        if a
        and (a.get("parameters") or {}).get("drained")
        and math.isfinite(_g(a, "extremum_slope", "slope"))
    }
    if drained:
        fig = new_figure(5.5, 4.2)
        ax = fig.add_subplot(1, 1, 1)
        k0 = np.array([_g(a, "parameters", "k0") for a in drained.values()])
        slope = np.array([_g(a, "extremum_slope", "slope") for a in drained.values()])
        pred = np.array([_g(a, "extremum_slope", "predicted_eq36") for a in drained.values()])
        pred_m = np.array([_g(a, "extremum_slope", "predicted_model") for a in drained.values()])
        pos = slope > 0
        ax.loglog(k0[pos], slope[pos], "o", mfc="none", color="k", label="runs (slope > 0)")
        if (~pos).any():
            ax.loglog(k0[~pos], -slope[~pos], "x", color="tab:red", label="runs (slope < 0, |·|)")
        order = np.argsort(k0)
        ax.loglog(k0[order], pred[order], "-", color="tab:red", label=r"$\eta\zeta^2/2k_0$")
        ax.loglog(
            k0[order], pred_m[order], ":", color="tab:purple", label=r"$\eta\zeta^2/2k_0(1-\Phi)$"
        )
        for p, x, y in zip(drained, k0, np.abs(slope), strict=True):
            ax.annotate(p, (x, y), fontsize=6, xytext=(3, 3), textcoords="offset points")
        ax.set_xlabel(r"$k_0$ [m$^2$]")
        ax.set_ylabel(r"slope of $P$ vs $-d\Phi/dt$ [Pa s]")
        ax.legend(fontsize=7)
        paths.append(save(fig, fig_dir / "campaign_slope.png", dpi=110))
    undrained = {
        p: a for p, a in analyses.items() if a and (a.get("parameters") or {}).get("undrained")
    }
    if undrained:
        fig = new_figure(5.5 * len(undrained), 4.2)
        axes = fig.subplots(1, len(undrained), squeeze=False)[0]
        for ax, (p, a) in zip(axes, undrained.items(), strict=True):
            try:
                ts = read_timeseries(records[p]["directory"])
            except (OSError, KeyError):
                continue
            phi = np.asarray(ts["porosity"], dtype=float)
            pm = np.asarray(ts["pressure_mean"], dtype=float)
            x, y = -(phi - phi[0]), (pm - pm[0]) * 1e-6
            ax.plot(x, y, "o", mfc="none", ms=3, label=p)
            xs = np.array([np.nanmin(x), np.nanmax(x)])
            ax.plot(xs, _g(a, "undrained", "predicted") * xs * 1e-6, "r-", label="Eq. 34")
            ax.set_xlabel(r"$-\Delta\Phi$")
            ax.set_ylabel(r"$\Delta\bar P$ [MPa]")
            ax.set_title(
                f"{p}: slope / Eq. 34 = {_f(_g(a, 'undrained', 'ratio'), '.3f')}", fontsize=9
            )
            ax.legend(fontsize=7)
        paths.append(save(fig, fig_dir / "campaign_undrained.png", dpi=110))
    pair = [next((p for p in records if p.split("/")[0] == name), None) for name in ("D3", "D9")]
    if all(p is not None and (root / p / "output.h5").exists() for p in pair):
        paths.append(_fig8(root, pair, analyses))
    series = [p for p in records if (root / p / "output.h5").exists()]
    if series:
        fig = new_figure(7.0, 1.3 * len(series) + 0.6)
        axes = fig.subplots(len(series), 1, squeeze=False)[:, 0]
        for ax, p in zip(axes, series, strict=True):
            try:
                ts = read_timeseries(root / p)
            except OSError:
                continue
            t = np.asarray(ts["time"], dtype=float)[1:]
            ax.plot(t, np.asarray(ts["friction"], dtype=float)[1:], color="tab:blue", lw=0.7)
            ax.axhline(0.0, color="k", lw=0.5, ls="--")
            ax.set_ylabel(f"{p}\n" + r"$\mu_a$", fontsize=7, color="tab:blue")
            if "pressure_mean" in ts:
                tw = ax.twinx()
                tw.plot(
                    t,
                    np.asarray(ts["pressure_mean"], dtype=float)[1:] * 1e-6,
                    color="tab:green",
                    lw=0.7,
                )
                tw.set_ylabel(r"$\bar P$ [MPa]", fontsize=7, color="tab:green")
                tw.invert_yaxis()
                tw.tick_params(labelsize=6)
            ax.tick_params(labelsize=6)
        axes[-1].set_xlabel("t [s]")
        paths.append(save(fig, fig_dir / "campaign_timeseries.png", dpi=100))
    return paths


def _fig8(root: Path, pair: Sequence[str], analyses: Mapping[str, Any]) -> Path:
    """Fig. 8 analogue: Φ̄, dΦ̄/dt (the analysis' window), P̄ and μ_a of D3 and D9."""
    fig = new_figure(9.0, 7.0)
    axes = fig.subplots(4, 2, sharex="col", squeeze=False)
    for col, run in enumerate(pair):
        ts = read_timeseries(root / run)
        params = (analyses.get(run) or {}).get("parameters") or {}
        t = np.asarray(ts["time"], dtype=float)
        rate, used = porosity_rate(ts, "window", params=params)
        rows = (
            (np.asarray(ts["porosity"], dtype=float), r"$\bar\Phi$"),
            (rate, r"$d\bar\Phi/dt$ [1/s]"),
            (np.asarray(ts["pressure_mean"], dtype=float) * 1e-6, r"$\bar P$ [MPa]"),
            (np.asarray(ts["friction"], dtype=float), r"$\mu_a$"),
        )
        for ax, (y, label) in zip(axes[:, col], rows, strict=True):
            ax.plot(t[1:], y[1:], lw=0.6)
            ax.set_ylabel(label, fontsize=8)
            ax.tick_params(labelsize=7)
        axes[0, col].set_title(f"{run} (rate: {used})", fontsize=8)
        axes[-1, col].set_xlabel("t [s]")
    return save(fig, root / "figures" / "campaign_fig8.png", dpi=100)
