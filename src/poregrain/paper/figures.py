"""Figures of a campaign: Fig. 18-style slope vs k0, Fig. 15d/16c-style ΔP̄ vs −ΔΦ, Fig. 8
of D3 and D9, and every run's μ_a and P̄ (written by :func:`poregrain.paper.report.write_report`).

Example:
    >>> from poregrain.paper.figures import campaign_figures  # doctest: +SKIP
    >>> campaign_figures(Path("campaign"), records, analyses)  # doctest: +SKIP
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from poregrain.analysis.measures import porosity_rate
from poregrain.paper.claims import _f, _g
from poregrain.plot._common import new_figure, save
from poregrain.write.readers import read_timeseries

__all__ = ["campaign_figures", "draw_fig8", "fig8_series"]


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


#: the curves of a Fig. 8 panel: (key of `fig8_series`, axis label)
FIG8_ROWS = (
    ("porosity", r"$\bar\Phi$"),
    ("porosity_rate", r"$d\bar\Phi/dt$ [1/s]"),
    ("pressure_mean", r"$\bar P$ [MPa]"),
    ("friction", r"$\mu_a$"),
)


def fig8_series(
    ts: Mapping[str, Any], params: Mapping[str, Any], points: int | None = None
) -> dict[str, Any]:
    """The curves of one Fig. 8 column from a run's time series: time [s], Φ̄, dΦ̄/dt over
    the analysis' window [1/s] (computed at full resolution), P̄ [MPa], μ_a and
    ``rate_source`` (the window). With ``points``, the means of blocks of k rows so that at
    most ``points`` remain (float32; the rate is taken at full resolution first): small
    enough to publish."""
    t = np.asarray(ts["time"], dtype=float)
    rate, used = porosity_rate(ts, "window", params=params)
    out: dict[str, Any] = {
        "time": t,
        "porosity": np.asarray(ts["porosity"], dtype=float),
        "porosity_rate": np.asarray(rate, dtype=float),
        "pressure_mean": np.asarray(ts["pressure_mean"], dtype=float) * 1e-6,
        "friction": np.asarray(ts["friction"], dtype=float),
    }
    if points:  # block means of k rows (no aliasing of the fast P̄ and μ_a)
        step = max(1, math.ceil(t.size / points))
        n = t.size // step * step
        out = {k: v[:n].reshape(-1, step).mean(axis=1).astype(np.float32) for k, v in out.items()}
    out["rate_source"] = used
    return out


def draw_fig8(path: Path, columns: Sequence[tuple[str, Mapping[str, Any]]]) -> Path:
    """Fig. 8 analogue: Φ̄, dΦ̄/dt, P̄ and μ_a against time, one column per (run name,
    `fig8_series`) — D3 and D9 in the paper."""
    fig = new_figure(4.5 * len(columns), 7.0)
    axes = fig.subplots(4, len(columns), sharex="col", squeeze=False)
    for col, (run, series) in enumerate(columns):
        t = np.asarray(series["time"], dtype=float)
        for ax, (key, label) in zip(axes[:, col], FIG8_ROWS, strict=True):
            ax.plot(t[1:], np.asarray(series[key], dtype=float)[1:], lw=0.6)
            ax.set_ylabel(label, fontsize=8)
            ax.tick_params(labelsize=7)
        source = str(series["rate_source"]).split(" (")[0]  # the window, without its reason
        axes[0, col].set_title(f"{run}\nrate: {source}", fontsize=8)
        axes[-1, col].set_xlabel("t [s]")
    return save(fig, path, dpi=100)


def _fig8(root: Path, pair: Sequence[str], analyses: Mapping[str, Any]) -> Path:
    """Fig. 8 of the campaign's own D3 and D9 runs (from their ``output.h5``)."""
    columns = []
    for run in pair:
        params = (analyses.get(run) or {}).get("parameters") or {}
        columns.append((run, fig8_series(read_timeseries(root / run), params)))
    return draw_fig8(root / "figures" / "campaign_fig8.png", columns)
