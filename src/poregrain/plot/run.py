"""All the figures of a run in one call."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from poregrain.plot.animation import animate
from poregrain.plot.snapshot import plot_snapshot
from poregrain.plot.timeseries import plot_timeseries

__all__ = ["plot_run"]


def plot_run(
    directory: str | os.PathLike,
    max_snapshots: int | None = 12,
    animation: bool = True,
) -> list[Path]:
    """Write every figure of a run into ``<directory>/figures/``.

    * ``timeseries.png``: :func:`plot_timeseries` (Φ̄, dΦ̄/dt, P̄, μ_a);
    * ``snapshot_<index:06d>.png``: :func:`plot_snapshot` for up to ``max_snapshots``
      snapshots, evenly spaced and always including the first and the last;
    * ``animation.gif`` (and ``.mp4`` if ffmpeg is usable): :func:`animate`, if there are
      at least two snapshots.

    Args:
        directory: run folder holding ``output.h5``.
        max_snapshots: most snapshot images to draw (``None``: all).
        animation: also write the animation.

    Returns:
        The written image paths.
    """
    from poregrain.write.readers import find_output, snapshot_indices

    h5 = find_output(directory)
    figures = h5.parent / "figures"
    written = [figures / "timeseries.png"]
    plot_timeseries(h5, out=written[0])
    indices = snapshot_indices(h5)
    chosen = indices
    if max_snapshots is not None and len(indices) > max_snapshots:
        pick = np.linspace(0, len(indices) - 1, max(max_snapshots, 1)).round().astype(int)
        chosen = [indices[k] for k in np.unique(pick)]
    for index in chosen:
        path = figures / f"snapshot_{index:06d}.png"
        plot_snapshot(h5, index, out=path)
        written.append(path)
    if animation and len(indices) >= 2:
        try:
            written += animate(h5, figures / "animation.gif")
        except Exception as error:  # figures above are still useful
            warnings.warn(f"animation not written: {error}", stacklevel=2)
    return written
