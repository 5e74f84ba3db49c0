"""Shared pieces of the figures: colour maps, labels, loading, saving (Agg only).

Figures are built on :class:`matplotlib.figure.Figure` directly (no ``pyplot``), so they
never touch a GUI backend or global state and render with Agg wherever they run.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from poregrain.analysis.series import moving_average  # noqa: F401  (re-exported)

#: Relative contact-stress colours (Goren et al. 2011, Fig. 12): min light blue → max red.
STRESS_COLOURS = ("#a6d8f0", "#ffffb2", "#fd8d3c", "#d7191c")
WALL_COLOUR = "#8c8c8c"
FORCE_COLOUR = "#202020"

#: Axis labels of the time-series quantities, with the unit they are plotted in.
LABELS: dict[str, tuple[str, float]] = {
    "porosity": (r"$\bar\Phi$", 1.0),
    "porosity_rate": (r"$d\bar\Phi/dt$ [1/s]", 1.0),
    "pressure_mean": (r"$\bar P$ [MPa]", 1e-6),
    "friction": (r"$\mu_a$", 1.0),
    "shear_stress": (r"$\tau$ [MPa]", 1e-6),
    "normal_stress": (r"$\sigma_n$ [MPa]", 1e-6),
    "wall_height": ("wall height [mm]", 1e3),
    "coordination": ("coordination", 1.0),
    "kinetic_energy": ("kinetic energy [J]", 1.0),
}


def stress_colormap() -> Any:
    """Colour map of the relative contact-borne grain stress (light blue → red)."""
    from matplotlib.colors import LinearSegmentedColormap

    return LinearSegmentedColormap.from_list("poregrain_stress", STRESS_COLOURS)


def new_figure(width: float, height: float, dpi: float = 100) -> Any:
    """A pyplot-free figure [inches] with an Agg canvas and constrained layout."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=dpi, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save(fig: Any, out: str | os.PathLike, dpi: float = 150) -> Path:
    """Save a figure (format from the suffix), creating the folder; returns the path."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    return out


def rgb_array(fig: Any) -> np.ndarray:
    """Render a figure to an (H, W, 3) uint8 array."""
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def smoothed_derivative(time: np.ndarray, values: np.ndarray, window: float | None = None):
    """d(values)/dt after a centred moving average over ``window`` [s].

    Args:
        time: sample times (n,) [s], increasing.
        values: samples (n,).
        window: smoothing width [s]; default 2 % of the time span (at least 3 samples).

    Returns:
        (n,) derivative [values / s].
    """
    time = np.asarray(time, dtype=float)
    values = np.asarray(values, dtype=float)
    if time.size < 2:
        return np.zeros_like(values)
    span = time[-1] - time[0]
    dt = span / max(time.size - 1, 1)
    if window is None:
        window = 0.02 * span
    samples = max(3, int(round(window / dt))) if dt > 0 else 1
    smooth = moving_average(values, samples)
    derivative = np.gradient(smooth, time)
    return moving_average(derivative, samples)
