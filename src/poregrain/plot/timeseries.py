"""Stacked time-series panels in the style of Goren et al. (2011), Figs. 8 and 11."""

from __future__ import annotations

import os
import string
from typing import Any

import numpy as np

from poregrain.plot._common import LABELS, new_figure, save, smoothed_derivative
from poregrain.plot.snapshot import root_figure

__all__ = ["plot_timeseries"]


def _snapshot_times(directory: str | os.PathLike) -> np.ndarray:
    from poregrain.write.output_layout import _h5py
    from poregrain.write.readers import find_output, open_for_reading

    _h5py()
    with open_for_reading(find_output(directory)) as f:
        snaps = f.get("snapshots")
        if snaps is None:
            return np.zeros(0)
        return np.array([snaps[n].attrs["time"] for n in sorted(snaps)], dtype=float)


def _rate(
    directory: str | os.PathLike, ts: dict[str, Any], time: np.ndarray, smooth: float | None
) -> tuple[np.ndarray, str]:
    """dΦ̄/dt [1/s] for panel (b) and its legend label."""
    if smooth is None:
        from poregrain.analysis.measures import porosity_rate
        from poregrain.analysis.run_parameters import run_config, run_parameters
        from poregrain.write.readers import find_output

        try:
            params = run_parameters(run_config(find_output(directory).parent), ts)
        except (OSError, KeyError, ValueError, TypeError):
            params = None
        if params is not None:
            rate, source = porosity_rate(ts, "window", params=params)
            return rate, source.split(" (")[0]
    return smoothed_derivative(time, ts["porosity"], smooth), "smoothed"


def plot_timeseries(
    directory: str | os.PathLike,
    out: str | os.PathLike | None = None,
    smooth: float | None = None,
    invert_pressure: bool = False,
    mark_snapshots: bool = True,
    extra: tuple[str, ...] = (),
    fig: Any = None,
    ax: Any = None,
) -> Any:
    """Stacked panels of the system averages against time [s].

    Panels, top to bottom: mean porosity Φ̄(t); its rate dΦ̄/dt [1/s], by default the rate
    the analysis correlates with P̄ — the change of Φ̄ over the window of
    :func:`poregrain.analysis.drained.default_window` (2.78 τ1 of a drained layer; 1e-3 s
    without a drainage time), named in the legend — or, with ``smooth``, the derivative of
    Φ̄ after a centred moving average over ``smooth`` seconds (the model's one-solve
    ``porosity_rate``, when stored, is drawn faintly behind it); mean excess pore pressure
    P̄(t) [MPa], only if the run has fluid; apparent friction μ_a = τ/σ_n(t), with μ_a = 0
    dashed (below it the layer is liquefied, section 5.1); then any ``extra`` diagnostics.
    Snapshot times are marked with letters a, b, c... as the framed letters of Fig. 11.

    Args:
        directory: run folder holding ``output.h5`` (or the file itself).
        out: image path to save the figure to (format from the suffix); default not
            saved (``fig.savefig(path)`` later, or :func:`poregrain.plot.plot_run`).
        smooth: smoothing width of the derivative [s]; default the analysis's rate window
            (2 % of the run where the folder has no configuration to derive it from).
        invert_pressure: draw P̄ increasing downwards, as in the paper's Figs. 11, 13, 16.
        mark_snapshots: mark the snapshot times (up to 26 of them).
        extra: further diagnostics to add as panels, e.g. ``("wall_height",)``.
        fig: an empty figure (or subfigure) to draw the panels into; default a new one.
        ax: existing axes, one per panel (their number must match the panels drawn).

    Returns:
        The matplotlib ``Figure``.
    """
    from poregrain.write.readers import read_timeseries

    ts = read_timeseries(directory)
    time = np.asarray(ts.get("time", np.zeros(0)), dtype=float)
    panels: list[str] = ["porosity", "porosity_derivative"]
    if "pressure_mean" in ts:
        panels.append("pressure_mean")
    panels.append("friction")
    panels += [name for name in extra if name in ts]
    panels = [p for p in panels if p in ts or p == "porosity_derivative" and "porosity" in ts]

    if ax is not None:
        axes = np.atleast_1d(np.asarray(ax, dtype=object)).ravel()
        if len(axes) != len(panels):
            raise ValueError(f"{len(panels)} panels ({', '.join(panels)}), {len(axes)} axes given")
        fig = axes[0].figure
    else:
        if fig is None:
            fig = new_figure(8.0, 1.7 * len(panels) + 0.8)
        axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    for ax, name in zip(axes, panels):
        if name == "porosity_derivative":
            if "porosity_rate" in ts:
                ax.plot(time, ts["porosity_rate"], color="0.75", lw=0.6, label="model")
            rate, label = _rate(directory, ts, time, smooth)
            ax.plot(time, rate, color="C0", lw=1.2, label=label)
            ax.axhline(0.0, color="0.5", lw=0.6, ls=":")
            ax.set_ylabel(LABELS["porosity_rate"][0])
            ax.legend(loc="upper right", fontsize=7, frameon=False)
            continue
        label, scale = LABELS.get(name, (name, 1.0))
        colour = {"pressure_mean": "C2", "friction": "C0"}.get(name, "C0")
        ax.plot(time, np.asarray(ts[name], dtype=float) * scale, color=colour, lw=1.0)
        ax.set_ylabel(label)
        low, high = ax.get_ylim()
        if name in ("friction", "pressure_mean") and low <= 0.0 <= high:
            # μ_a = 0: liquefaction threshold; P̄ = 0: hydrostatic. Drawn only when in view.
            ax.axhline(0.0, color="0.4", lw=0.6, ls="--" if name == "friction" else ":")
            ax.set_ylim(low, high)
        if name == "pressure_mean" and invert_pressure:
            ax.invert_yaxis()
    for ax, letter in zip(axes, string.ascii_lowercase):
        ax.text(
            0.01,
            0.92,
            f"({letter})",
            transform=ax.transAxes,
            va="top",
            fontsize=9,
            bbox={"fc": "white", "ec": "none", "alpha": 0.7, "pad": 1.0},
        )
        ax.grid(alpha=0.25, lw=0.5)
    axes[-1].set_xlabel("time [s]")
    if time.size:
        axes[-1].set_xlim(time[0], time[-1])

    if mark_snapshots:
        times = _snapshot_times(directory)
        if 0 < times.size <= 26:
            top = axes[0]
            for t, letter in zip(times, string.ascii_lowercase):
                for ax in axes:
                    ax.axvline(t, color="0.6", lw=0.5, ls=":")
                top.annotate(
                    letter,
                    (t, 1.0),
                    xycoords=("data", "axes fraction"),
                    xytext=(0, 3),
                    textcoords="offset points",
                    ha="center",
                    va="bottom",
                    fontsize=8,
                    bbox={"boxstyle": "square,pad=0.15", "fc": "white", "ec": "0.3", "lw": 0.6},
                )
    fig.align_ylabels(list(axes))
    root = root_figure(axes[0])
    if out is not None:
        save(root, out)
    return root
