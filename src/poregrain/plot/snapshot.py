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
from typing import Any

import numpy as np

from poregrain.plot._common import (
    FORCE_COLOUR,
    WALL_COLOUR,
    new_figure,
    save,
    stress_colormap,
)

__all__ = [
    "draw_grains",
    "draw_pressure",
    "draw_snapshot",
    "figure_size",
    "periodic_grid",
    "plot_pressure",
    "plot_snapshot",
]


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


def root_figure(ax: Any) -> Any:
    """The top-level ``Figure`` an Axes belongs to (also inside a subfigure)."""
    try:
        return ax.get_figure(root=True)
    except TypeError:  # matplotlib < 3.10
        fig = ax.figure
        return getattr(fig, "figure", fig) or fig


def _scale_of(length_unit: str) -> float:
    return {"m": 1.0, "mm": 1e3, "um": 1e6}[length_unit]


def _extent(snapshot: dict[str, Any], scale: float) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) of the drawing [length unit]: the periodic strip [0, L_x] (or the
    grains' span) by the grains' span in y."""
    position = np.asarray(snapshot["position"], dtype=float) * scale
    radius = np.asarray(snapshot["radius"], dtype=float) * scale
    lx = snapshot.get("box_length")
    y0 = float(np.min(position[:, 1] - radius))
    y1 = float(np.max(position[:, 1] + radius))
    if lx:
        return 0.0, float(lx) * scale, y0, y1
    x0 = float(np.min(position[:, 0] - radius))
    return x0, float(np.max(position[:, 0] + radius)), y0, y1


def periodic_grid(
    grid_x: np.ndarray, values: np.ndarray, box_length: float | None
) -> tuple[np.ndarray, np.ndarray]:
    """Node x [m] and values (ny, nx) with the periodic columns wrapped around: the last
    column copied to ``x_{nx-1} - L_x`` in front and the first to ``x_0 + L_x`` behind,
    so a cell-centred (``shading="nearest"``) map covers the whole strip [0, L_x].

    Args:
        grid_x: node x positions (nx,) [m].
        values: field on the nodes (ny, nx).
        box_length: periodic length L_x [m]; ``None`` or 0: returned unchanged.

    Returns:
        ``(x (nx + 2,), values (ny, nx + 2))``.
    """
    grid_x = np.asarray(grid_x, dtype=float)
    values = np.asarray(values)
    if not box_length or grid_x.size == 0:
        return grid_x, values
    x = np.concatenate([[grid_x[-1] - box_length], grid_x, [grid_x[0] + box_length]])
    return x, np.concatenate([values[:, -1:], values, values[:, :1]], axis=1)


def draw_grains(
    ax: Any,
    snapshot: dict[str, Any],
    force_width: float = 2.5,
    show_forces: bool = True,
    length_unit: str = "mm",
    colorbar: bool = True,
) -> Any:
    """Draw the grains (coloured by relative contact stress) and force chains into ``ax``.

    Args:
        ax: a matplotlib Axes.
        snapshot: as returned by :func:`poregrain.write.hdf5.read_snapshot`.
        force_width: line width [pt] of the largest normal force in the frame.
        show_forces: draw the force-chain lines.
        length_unit: unit of the axes, ``"mm"`` [default], ``"m"`` or ``"um"``.
        colorbar: add the relative contact-stress colour bar beside ``ax``.

    Returns:
        ``ax``.
    """
    from matplotlib.cm import ScalarMappable
    from matplotlib.collections import EllipseCollection, LineCollection
    from matplotlib.colors import Normalize, to_rgba

    from poregrain.write.vtk import contact_segments

    scale = _scale_of(length_unit)
    position = np.asarray(snapshot["position"], dtype=float) * scale
    radius = np.asarray(snapshot["radius"], dtype=float) * scale
    n = len(radius)
    group = np.asarray(snapshot.get("group", np.zeros(n)), dtype=int)
    stress = np.asarray(snapshot.get("contact_stress", np.zeros(n)), dtype=float)
    lx = snapshot.get("box_length")
    lx = float(lx) * scale if lx else None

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

    x0, x1, y0, y1 = _extent(snapshot, scale)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_ylabel(f"y [{length_unit}]")
    if colorbar:
        scalar = ScalarMappable(norm=norm, cmap=cmap)
        bar = ax.figure.colorbar(scalar, ax=ax, fraction=0.03, pad=0.01)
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
    ax.tick_params(labelsize=7)
    return ax


def draw_pressure(
    ax: Any,
    snapshot: dict[str, Any],
    pressure_limit: float | None = None,
    length_unit: str = "mm",
    colorbar: bool = True,
) -> Any:
    """Draw the excess pore-pressure map [MPa] of a snapshot into ``ax``, over the whole
    periodic strip [0, L_x] (the periodic column is wrapped, see :func:`periodic_grid`).

    Args:
        ax: a matplotlib Axes.
        snapshot: with ``pressure`` (ny, nx) [Pa], ``grid_x``, ``grid_y`` [m].
        pressure_limit: colour limit [Pa] (symmetric, ±); default the frame's max |P|.
        length_unit: unit of the axes, ``"mm"`` [default], ``"m"`` or ``"um"``.
        colorbar: add the colour bar beside ``ax``.

    Returns:
        The ``QuadMesh`` of the map.
    """
    from matplotlib.colors import TwoSlopeNorm

    scale = _scale_of(length_unit)
    pressure = np.asarray(snapshot["pressure"], dtype=float)
    limit = pressure_limit or float(np.nanmax(np.abs(pressure))) or 1.0
    pnorm = TwoSlopeNorm(vcenter=0.0, vmin=-limit / 1e6, vmax=limit / 1e6)
    x, values = periodic_grid(snapshot["grid_x"], pressure, snapshot.get("box_length"))
    mesh = ax.pcolormesh(
        x * scale,
        np.asarray(snapshot["grid_y"], dtype=float) * scale,
        values / 1e6,
        shading="nearest",
        cmap="RdBu_r",
        norm=pnorm,
        rasterized=True,
    )
    for key in ("y_bottom", "y_top"):
        if key in snapshot:
            ax.axhline(float(snapshot[key]) * scale, color="0.2", lw=0.6)
    if "position" in snapshot and "radius" in snapshot:
        x0, x1, y0, y1 = _extent(snapshot, scale)
    else:
        gy = np.asarray(snapshot["grid_y"], dtype=float) * scale
        x0, x1 = 0.0, float(snapshot.get("box_length") or x[-1]) * scale
        y0, y1 = float(gy.min()), float(gy.max())
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_ylabel(f"y [{length_unit}]")
    ax.tick_params(labelsize=7)
    if colorbar:
        pbar = ax.figure.colorbar(mesh, ax=ax, fraction=0.03, pad=0.01)
        pbar.set_label("P [MPa]", fontsize=8)
        pbar.ax.tick_params(labelsize=7)
    return mesh


def draw_snapshot(
    fig: Any,
    snapshot: dict[str, Any],
    force_width: float = 2.5,
    show_forces: bool = True,
    pressure_limit: float | None = None,
    length_unit: str = "mm",
    axes: Any = None,
) -> list[Any]:
    """Draw a snapshot into an empty figure; returns the axes (grains, [pressure]).

    Args:
        fig: an empty matplotlib figure (or subfigure).
        snapshot: as returned by :func:`poregrain.write.hdf5.read_snapshot`.
        force_width: line width [pt] of the largest normal force in the frame.
        show_forces: draw the force-chain lines.
        pressure_limit: colour limit of the pressure map [Pa] (symmetric, ±); default the
            frame's max |P|.
        length_unit: unit of the axes, ``"mm"`` [default] or ``"m"``.
        axes: existing axes to draw into instead of new ones in ``fig``: one Axes (the
            grains only) or a pair (grains, pressure map).
    """
    has_fluid = "pressure" in snapshot and "grid_x" in snapshot and "grid_y" in snapshot
    if axes is not None:
        axes = list(axes) if isinstance(axes, (list, tuple, np.ndarray)) else [axes]
    elif has_fluid:
        axes = list(fig.subplots(2, 1, sharex=True))
    else:
        axes = [fig.add_subplot(1, 1, 1)]
    draw_grains(axes[0], snapshot, force_width, show_forces, length_unit)
    if has_fluid and len(axes) > 1:
        draw_pressure(axes[1], snapshot, pressure_limit, length_unit)
    axes[-1].set_xlabel(f"x [{length_unit}]")
    return axes


def plot_snapshot(
    directory: str | os.PathLike,
    index: int = -1,
    out: str | os.PathLike | None = None,
    width: float = 10.0,
    dpi: float = 150,
    ax: Any = None,
) -> Any:
    """Figure of one snapshot of a run: grains and force chains, and the pressure map.

    Args:
        directory: run folder holding ``output.h5`` (or the file itself).
        index: snapshot index, negative from the end [default -1, the last].
        out: image path to save the figure to (format from the suffix); default not
            saved (``fig.savefig(path)`` later, or :func:`poregrain.plot.plot_run`).
        width: figure width [inches]; the height follows the layer's aspect ratio.
        dpi: resolution [dots per inch] of the saved image.
        ax: draw into existing axes: one Axes (grains only) or a pair (grains,
            pressure map); default a new figure with both.

    Returns:
        The matplotlib ``Figure``.
    """
    from poregrain.write.readers import read_snapshot

    snapshot = read_snapshot(directory, index)
    if ax is None:
        fig = new_figure(*figure_size(snapshot, width))
        draw_snapshot(fig, snapshot)
    else:
        first = ax[0] if isinstance(ax, (list, tuple, np.ndarray)) else ax
        fig = root_figure(first)
        draw_snapshot(first.figure, snapshot, axes=ax)
    if out is not None:
        save(fig, out, dpi=dpi)
    return fig


def plot_pressure(
    directory: str | os.PathLike,
    index: int = -1,
    out: str | os.PathLike | None = None,
    ax: Any = None,
    pressure_limit: float | None = None,
    dpi: float = 150,
) -> Any:
    """Figure of one snapshot's excess pore-pressure map [MPa] over the periodic strip.

    Args:
        directory: run folder holding ``output.h5`` (or the file itself).
        index: snapshot index, negative from the end [default -1, the last].
        out: image path to save the figure to; default not saved.
        ax: an Axes to draw into; default a new figure.
        pressure_limit: colour limit [Pa] (symmetric, ±); default the frame's max |P|.
        dpi: resolution [dots per inch] of the saved image.

    Returns:
        The matplotlib ``Figure``.

    Raises:
        ValueError: if the run has no fluid.
    """
    from poregrain.write.readers import read_snapshot

    snapshot = read_snapshot(directory, index)
    if "pressure" not in snapshot or "grid_x" not in snapshot:
        raise ValueError(f"{directory}: the snapshot holds no pressure field")
    if ax is None:
        width, height = figure_size(snapshot, 10.0)
        fig = new_figure(width, height / 2 + 0.3)
        ax = fig.add_subplot(1, 1, 1)
    draw_pressure(ax, snapshot, pressure_limit)
    ax.set_xlabel("x [mm]")
    fig = root_figure(ax)
    if out is not None:
        save(fig, out, dpi=dpi)
    return fig
