"""Figures of the drained measurements (:mod:`poregrain.analysis.drained`).

* :func:`plot_window_scan` — r(P̄, dΦ̄/dt) and the Fig. 18 slope ratios against the window
  over which dΦ̄/dt is taken, with τ1 and the default window marked;
* :func:`plot_transfer` — |P̄/F| and its phase against frequency (Welch estimate, F =
  −dΦ̄/dt) beside the exact drained-layer response, and the coherence.

Both take an :func:`poregrain.analysis.run_analysis.analyze_run` result and return the
matplotlib Figure (pyplot-free, Agg); ``ax=`` draws the scan into given axes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from poregrain.plot._common import new_figure


def _floats(data: Mapping[str, Any], key: str) -> np.ndarray:
    """``data[key]`` as a float array, JSON nulls (NaN written by the analysis) as NaN."""
    return np.asarray([math.nan if v is None else v for v in data.get(key, [])], dtype=float)


def plot_window_scan(result: Mapping[str, Any], ax: Any | None = None) -> Any:
    """r and slope ratios against the rate window [s] (log axis). Returns the Figure."""
    from poregrain.analysis.drained import WINDOW_FACTOR

    scan = result.get("window_scan") or {}
    if ax is None:
        fig = new_figure(6.0, 3.6)
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    w = np.asarray(scan.get("window", []), dtype=float)

    def as_float(key: str) -> np.ndarray:
        return _floats(scan, key)

    curves = (  # (values, style, colour, marker size, line width, label)
        (-as_float("r_rate"), "o-", "tab:blue", 3, None, r"$-r(\bar P, d\Phi/dt)$"),
        (as_float("extremum_ratio"), "s-", "tab:red", 3, None,
         r"extremum slope / $\eta\zeta^2/2k_0$"),
        (as_float("extremum_ratio_upper"), "s:", "tab:red", 2, 0.8, "… / r² (upper bracket)"),
        (as_float("mean_ratio"), "^-", "tab:green", 3, None,
         r"$\bar P$ slope / $\eta\zeta^2/3k_0$"),
    )  # fmt: skip
    for values, style, colour, size, width, label in curves:
        ax.semilogx(w, values, style, color=colour, ms=size, lw=width, label=label)
    ax.axhline(1.0, color="k", lw=0.6, ls="--")
    tau1 = scan.get("tau1")
    if tau1 is not None and math.isfinite(tau1):
        ax.axvline(tau1, color="0.5", lw=0.8, ls=":")
        ax.axvline(WINDOW_FACTOR * tau1, color="k", lw=0.8)
        ax.set_title(
            rf"$\tau_1$ = {tau1:.3g} s (dotted); default window {WINDOW_FACTOR:.2f} $\tau_1$"
            " (solid)",
            fontsize=8,
        )
    ax.set_xlabel("window of dΦ̄/dt [s]")
    ax.set_ylim(0.0, max(2.0, float(np.nanmax(np.r_[as_float("extremum_ratio"), 1.0])) * 1.05))
    ax.legend(fontsize=7)
    return fig


def plot_transfer(result: Mapping[str, Any]) -> Any:
    """Gain, phase and coherence of P̄ ← −dΦ̄/dt vs the drained-layer theory. Returns the
    Figure."""
    tf = result.get("transfer_function") or {}
    fig = new_figure(6.0, 6.0)
    axes = fig.subplots(3, 1, sharex=True)
    f = np.asarray(tf.get("frequency", []), dtype=float)

    def get(key: str) -> np.ndarray:
        return _floats(tf, key)

    axes[0].loglog(f, get("gain"), "o", ms=3, color="tab:blue", label="run (Welch)")
    axes[0].loglog(f, get("theory_gain"), "-", color="k", label="drained layer, exact")
    low = tf.get("low_frequency_gain")
    if low is not None and math.isfinite(low):
        axes[0].axhline(low, color="k", ls=":", lw=0.7, label=r"$\eta\zeta^2/3k_0(1-\Phi)$")
    axes[0].set_ylabel(r"$|\bar P / (-d\Phi/dt)|$ [Pa s]")
    axes[0].legend(fontsize=7)
    axes[1].semilogx(f, np.degrees(get("phase")), "o", ms=3, color="tab:blue")
    axes[1].semilogx(f, np.degrees(get("theory_phase")), "-", color="k")
    axes[1].set_ylabel("phase [deg]")
    axes[2].semilogx(f, get("coherence"), "o-", ms=3, color="tab:purple")
    axes[2].set_ylabel("coherence")
    axes[2].set_ylim(0, 1.05)
    axes[2].set_xlabel("frequency [Hz]")
    corner = tf.get("corner_frequency")
    if corner is not None and math.isfinite(corner):
        for ax in axes:
            ax.axvline(corner, color="0.5", lw=0.8, ls=":")
        band = tf.get("low_band") or {}
        ratio = band.get("gain_ratio_median")
        text = f"corner 1/(2π τ1) = {corner:.3g} Hz (dotted)"
        if ratio is not None and math.isfinite(ratio):
            text += f"; gain below corner/3: {ratio:.2f}× theory"
        axes[0].set_title(text, fontsize=8)
    return fig
