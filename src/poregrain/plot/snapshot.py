"""Snapshot figure in the style of Goren et al. (2011), Figs. 12, 14 and 17.

Top panel: grains as discs coloured by their contact-borne stress on a colour scale
relative to the frame (the most loaded grain red, the least light blue; wall grains grey),
with force-chain lines between the centres of contacting grains whose width is
proportional to the normal contact force. Bottom panel (with fluid): the excess pore
pressure map [MPa]. Drawn with matplotlib collections (one ``EllipseCollection`` for all
discs, one ``LineCollection`` for all contacts), so ~2000 grains draw in well under a
second.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from poregrain.plot._common import (
    FORCE_COLOUR,
    WALL_COLOUR,
    new_figure,
    save,
    stress_colormap,
)

__all__ = ["draw_snapshot", "figure_size", "plot_snapshot"]


def _periodic_images(
    position: np.ndarray, radius: np.ndarray, box_length: float | None
) -> np.ndarray:
    """Indices and x shifts of the discs to draw: every grain, plus an image shifted by
    ∓L_x of each grain that pokes out of [0, L_x). Returns (K, 2) of (index, shift)."""
    index = np.arange(len(position))
    out = [np.column_stack([index, np.zeros(len(index))])]
    if box_length:
        x = position[:, 0]
        left = x - radius < 0.0
        right = x + radius > box_length
        out.append(np.column_stack([index[left], np.full(left.sum(), box_length)]))
        out.append(np.column_stack([index[right], np.full(right.sum(), -box_length)]))
    return np.vstack(out)


def figure_size(snapshot: dict[str, Any], width: float = 10.0) -> tuple[float, float]:
    """Figure size [inches] with panels at the layer's aspect ratio (height/L_x)."""
    position = np.asarray(snapshot["position"])
    radius = np.asarray(snapshot["radius"])
    lx = float(snapshot.get("box_length") or np.ptp(position[:, 0]) + 2 * radius.max())
    y0 = float(np.min(position[:, 1] - radius))
    y1 = float(np.max(position[:, 1] + radius))
    n_panels = 2 if "pressure" in snapshot and "grid_x" in snapshot else 1
    aspect = (y1 - y0) / lx
    max_panel = 9.0 / n_panels
    if (width - 1.6) * aspect > max_panel:  # tall layer: narrower figure, not empty margins
        width = max(3.0, max_panel / aspect + 1.6)
    panel = float(np.clip((width - 1.6) * aspect, 1.2, max_panel))
    return width, n_panels * panel + 0.5 * n_panels + 0.4


def draw_snapshot(
    fig: Any,
    snapshot: dict[str, Any],
    force_width: float = 2.5,
    show_forces: bool = True,
    pressure_limit: float | None = None,
    length_unit: str = "mm",
) -> list[Any]:
    """Draw a snapshot into an empty figure; returns the axes (grains, [pressure]).

    Args:
        fig: an empty matplotlib figure.
        snapshot: as returned by :func:`poregrain.write.hdf5.read_snapshot`.
        force_width: line width [pt] of the largest normal force in the frame.
        show_forces: draw the force-chain lines.
        pressure_limit: colour limit of the pressure map [Pa] (symmetric, ±); default the
            frame's max |P|.
        length_unit: unit of the axes, ``"mm"`` [default] or ``"m"``.
    """
    from matplotlib.cm import ScalarMappable
    from matplotlib.collections import EllipseCollection, LineCollection
    from matplotlib.colors import Normalize, TwoSlopeNorm, to_rgba

    from poregrain.write.vtk import contact_segments

    scale = {"m": 1.0, "mm": 1e3, "um": 1e6}[length_unit]
    position = np.asarray(snapshot["position"], dtype=float) * scale
    radius = np.asarray(snapshot["radius"], dtype=float) * scale
    n = len(radius)
    group = np.asarray(snapshot.get("group", np.zeros(n)), dtype=int)
    stress = np.asarray(snapshot.get("contact_stress", np.zeros(n)), dtype=float)
    lx = snapshot.get("box_length")
    lx = float(lx) * scale if lx else None
    has_fluid = "pressure" in snapshot and "grid_x" in snapshot and "grid_y" in snapshot

    if has_fluid:
        axes = fig.subplots(2, 1, sharex=True)
    else:
        axes = [fig.add_subplot(1, 1, 1)]
    ax = axes[0]

    free = group == 0
    ref = stress[free] if free.any() else stress
    vmin, vmax = (float(ref.min()), float(ref.max())) if ref.size else (0.0, 1.0)
    if vmax <= vmin:
        vmax = vmin + 1.0
    cmap = stress_colormap()
    norm = Normalize(vmin, vmax)
    colours = cmap(norm(stress))
    colours[~free] = to_rgba(WALL_COLOUR)

    draw = _periodic_images(position, radius, lx)
    idx = draw[:, 0].astype(int)
    offsets = position[idx].copy()
    offsets[:, 0] += draw[:, 1]
    discs = EllipseCollection(
        2 * radius[idx],
        2 * radius[idx],
        np.zeros(len(idx)),
        units="xy",
        offsets=offsets,
        offset_transform=ax.transData,
        facecolors=colours[idx],
        edgecolors="0.35",
        linewidths=0.2,
    )
    ax.add_collection(discs)

    if show_forces and "contact_pairs" in snapshot and len(snapshot["contact_pairs"]):
        pairs = np.asarray(snapshot["contact_pairs"], dtype=int).reshape(-1, 2)
        force = np.abs(np.asarray(snapshot.get("contact_normal_force", np.ones(len(pairs)))))
        start, end, contact = contact_segments(position, pairs, lx)
        fmax = float(force.max()) if force.size else 0.0
        if fmax > 0:
            width = force_width * force[contact] / fmax
            keep = width > 0.03
            segments = np.stack([start[keep], end[keep]], axis=1)
            ax.add_collection(
                LineCollection(
                    segments,
                    linewidths=width[keep],
                    colors=FORCE_COLOUR,
                    capstyle="round",
                    alpha=0.9,
                )
            )

    y0 = float(np.min(position[:, 1] - radius))
    y1 = float(np.max(position[:, 1] + radius))
    x0, x1 = (
        (0.0, lx)
        if lx
        else (float(np.min(position[:, 0] - radius)), float(np.max(position[:, 0] + radius)))
    )
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_ylabel(f"y [{length_unit}]")
    scalar = ScalarMappable(norm=norm, cmap=cmap)
    bar = fig.colorbar(scalar, ax=ax, fraction=0.03, pad=0.01)
    bar.set_ticks([vmin, vmax])
    bar.set_ticklabels([f"min\n{vmin / 1e6:.3g} MPa", f"max\n{vmax / 1e6:.3g} MPa"])
    bar.ax.tick_params(labelsize=7)
    bar.set_label("contact stress (relative)", fontsize=8)
    title = f"t = {float(snapshot.get('time', 0.0)):.4g} s"
    if "index" in snapshot:
        title += f"   snapshot {int(snapshot['index'])}"
    if "iteration" in snapshot:
        title += f"   step {int(snapshot['iteration'])}"
    ax.set_title(title, fontsize=9)

    if has_fluid:
        pax = axes[1]
        pressure = np.asarray(snapshot["pressure"], dtype=float)
        limit = pressure_limit or float(np.nanmax(np.abs(pressure))) or 1.0
        pnorm = TwoSlopeNorm(vcenter=0.0, vmin=-limit / 1e6, vmax=limit / 1e6)
        mesh = pax.pcolormesh(
            np.asarray(snapshot["grid_x"]) * scale,
            np.asarray(snapshot["grid_y"]) * scale,
            pressure / 1e6,
            shading="nearest",
            cmap="RdBu_r",
            norm=pnorm,
            rasterized=True,
        )
        for key in ("y_bottom", "y_top"):
            if key in snapshot:
                pax.axhline(float(snapshot[key]) * scale, color="0.2", lw=0.6)
        pax.set_xlim(x0, x1)
        pax.set_ylim(y0, y1)
        pax.set_aspect("equal")
        pax.set_ylabel(f"y [{length_unit}]")
        pbar = fig.colorbar(mesh, ax=pax, fraction=0.03, pad=0.01)
        pbar.set_label("P [MPa]", fontsize=8)
        pbar.ax.tick_params(labelsize=7)
    axes[-1].set_xlabel(f"x [{length_unit}]")
    for a in axes:
        a.tick_params(labelsize=7)
    return list(axes)


def plot_snapshot(
    directory: str | os.PathLike,
    index: int = -1,
    out: str | os.PathLike | None = None,
    width: float = 10.0,
    dpi: float = 150,
) -> Path:
    """Draw one snapshot of a run to an image file.

    Args:
        directory: run folder holding ``output.h5`` (or the file itself).
        index: snapshot index, negative from the end [default -1, the last].
        out: image path; default ``<run folder>/figures/snapshot_<index:06d>.png``.
        width: figure width [inches]; the height follows the layer's aspect ratio.
        dpi: resolution [dots per inch].

    Returns:
        The written image path.
    """
    from poregrain.write.hdf5 import find_output, read_snapshot

    snapshot = read_snapshot(directory, index)
    fig = new_figure(*figure_size(snapshot, width))
    draw_snapshot(fig, snapshot)
    if out is None:
        out = find_output(directory).parent / "figures" / f"snapshot_{snapshot['index']:06d}.png"
    return save(fig, out, dpi=dpi)
