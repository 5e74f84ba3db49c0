"""Animations of a run's snapshots (GIF with imageio; MP4 too when ffmpeg is usable)."""

from __future__ import annotations

import os
import shutil
import warnings
from pathlib import Path

import numpy as np

from poregrain.plot._common import new_figure, rgb_array
from poregrain.plot.snapshot import draw_snapshot, figure_size

__all__ = ["animate"]


def _frame_indices(indices: list[int], max_frames: int | None) -> list[int]:
    if max_frames is None or len(indices) <= max_frames:
        return indices
    pick = np.unique(np.linspace(0, len(indices) - 1, max_frames).round().astype(int))
    return [indices[k] for k in pick]


def animate(
    directory: str | os.PathLike,
    out: str | os.PathLike | None = None,
    fps: float = 10,
    max_frames: int | None = 300,
    width: float = 8.0,
    dpi: float = 80,
    mp4: bool = True,
) -> list[Path]:
    """Animate the snapshots of a run: one frame per snapshot, drawn as
    :func:`poregrain.plot.plot_snapshot` draws it (grain stress colours relative to each
    frame, pressure map on a colour scale fixed over the whole animation).

    Args:
        directory: run folder holding ``output.h5`` (or the file itself).
        out: GIF path; default ``<run folder>/figures/animation.gif``.
        fps: frames per second [1/s].
        max_frames: use at most this many snapshots, evenly spaced (``None``: all).
        width: frame width [inches]; all frames share the first snapshot's size.
        dpi: frame resolution [dots per inch].
        mp4: also write ``<out>.mp4`` when an ffmpeg binary is on ``PATH`` and imageio can
            drive it (imageio-ffmpeg or PyAV installed); skipped with a warning otherwise.

    Returns:
        The written paths (the GIF, then the MP4 if written).

    Raises:
        ValueError: if the run has no snapshots.
    """
    import imageio.v3 as iio

    from poregrain.write.readers import find_output, read_snapshot, snapshot_indices

    h5 = find_output(directory)
    indices = _frame_indices(snapshot_indices(h5), max_frames)
    if not indices:
        raise ValueError(f"{h5} holds no snapshots to animate")
    snapshots = [read_snapshot(h5, i) for i in indices]
    limits = [np.nanmax(np.abs(s["pressure"])) for s in snapshots if "pressure" in s]
    pressure_limit = float(max(limits)) if limits else None
    size = figure_size(snapshots[0], width)
    frames = []
    for snapshot in snapshots:
        fig = new_figure(*size, dpi=dpi)
        draw_snapshot(fig, snapshot, pressure_limit=pressure_limit or None)
        frames.append(rgb_array(fig))
    shape = frames[0].shape
    frames = [f if f.shape == shape else _fit(f, shape) for f in frames]

    out = Path(out) if out is not None else h5.parent / "figures" / "animation.gif"
    out.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(out, np.stack(frames), duration=1000.0 / fps, loop=0)
    written = [out]
    if mp4 and shutil.which("ffmpeg"):
        mp4_path = out.with_suffix(".mp4")
        try:
            even = [f[: f.shape[0] // 2 * 2, : f.shape[1] // 2 * 2] for f in frames]
            iio.imwrite(mp4_path, np.stack(even), fps=fps)
            written.append(mp4_path)
        except Exception as error:  # no imageio plugin can write MP4 here
            warnings.warn(f"MP4 not written ({error}); the GIF is at {out}", stacklevel=2)
    return written


def _fit(frame: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """Crop/pad a frame to ``shape`` with white (frames normally all match)."""
    out = np.full(shape, 255, dtype=np.uint8)
    h, w = min(shape[0], frame.shape[0]), min(shape[1], frame.shape[1])
    out[:h, :w] = frame[:h, :w]
    return out
