"""Figures of a run (matplotlib, Agg, imported only here).

* :func:`plot_timeseries`: Φ̄(t), dΦ̄/dt, P̄(t), μ_a(t) stacked (Goren et al. 2011, Figs. 8, 11);
* :func:`plot_snapshot`: grains coloured by relative contact stress, force chains, and the
  pressure map below (Figs. 12, 14, 17);
* :func:`plot_pressure`: the pressure map alone (one Axes);
* :func:`animate`: the snapshots as a GIF (and MP4 with ffmpeg);
* :func:`plot_run`: all of them into ``<run>/figures/``.

The ``plot_*`` functions return the matplotlib ``Figure`` (shown inline in Jupyter) and save
it only when given ``out=`` (or call ``fig.savefig(path)``); they accept ``ax=`` to draw
into existing axes. :func:`plot_run` and :func:`animate` write files and return the paths.

Example:
    >>> import poregrain.plot as pgplot     # doctest: +SKIP
    >>> fig = pgplot.plot_timeseries("runs/demo")   # doctest: +SKIP
    >>> pgplot.plot_run("runs/demo")        # doctest: +SKIP
"""

from poregrain.plot.animation import animate
from poregrain.plot.run import plot_run
from poregrain.plot.snapshot import draw_snapshot, plot_pressure, plot_snapshot
from poregrain.plot.timeseries import plot_timeseries

__all__ = [
    "animate",
    "draw_snapshot",
    "plot_pressure",
    "plot_run",
    "plot_snapshot",
    "plot_timeseries",
]
