"""``ProgressBar``: a tqdm bar of simulated time with steps/s and ETA, or status lines.

On a terminal (or with ``force=True``) the bar shows simulated time out of ``total_time``
(default the simulation's ``stop_time``), the iteration, the speed in steps per wall-clock
second, and tqdm's elapsed / remaining estimate. In a Jupyter notebook (default stream) the
bar is ``tqdm.auto``'s (a widget when ipywidgets is installed). When the stream is not a
terminal (batch jobs, SLURM logs, CI) it prints instead one status line every
``status_every`` seconds of wall time [default 60 s]::

    poregrain: t = 0.0123/0.5 s (2.5 %), it = 111800, 1.86e+04 steps/s, ETA 0:21:45,
    mu_a = 0.612, P = -1.23 kPa                                  (one line in the log)

(``mu_a`` the apparent friction τ/σ_n, ``P`` the mean excess pore pressure P̄, with a
fluid). At the end of every run it prints one summary line (also in batch jobs, so logs
say how a run ended), unless ``final_line=False``.

Example:
    >>> import io
    >>> from poregrain.write.progress import ProgressBar
    >>> bar = ProgressBar(schedule=100, file=io.StringIO())
    >>> bar.kind, bar.enabled
    ('callback', False)
"""

from __future__ import annotations

import math
import sys
from typing import TYPE_CHECKING, Any, TextIO

from poregrain.schedules import ScheduleLike, WallTimeInterval, as_schedule

if TYPE_CHECKING:
    from poregrain.simulation import Simulation

__all__ = ["ProgressBar", "format_duration"]


def _in_notebook() -> bool:
    """Whether this process is a Jupyter (IPython) kernel."""
    ipython = sys.modules.get("IPython")
    if ipython is None:
        return False
    try:
        shell = ipython.get_ipython()
    except Exception:
        return False
    return shell is not None and "IPKernelApp" in getattr(shell, "config", {})


def format_duration(seconds: float) -> str:
    """``H:MM:SS`` of a duration [s] (``?`` when unknown)."""
    if not math.isfinite(seconds) or seconds < 0:
        return "?"
    seconds = int(round(seconds))
    return f"{seconds // 3600}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"


def _pressure(value: float) -> str:
    """A pressure [Pa] with a readable prefix."""
    for scale, unit in ((1e6, "MPa"), (1e3, "kPa")):
        if abs(value) >= scale:
            return f"{value / scale:.3g} {unit}"
    return f"{value:.3g} Pa"


class ProgressBar:
    """Operation (kind ``"callback"``) that shows a run's progress.

    Args:
        schedule: When to refresh, default every second of wall time.
        total_time: Simulated time [s] at 100 %, default the simulation's ``stop_time``
            (no percentage or ETA when neither is set).
        force: Draw the bar even when ``file`` is not a TTY. Default ``False``.
        file: Stream to draw on, default ``sys.stderr``.
        final_line: Print a one-line summary at the end of each run. Default ``True``.
        status_every: Where no bar is drawn, print a status line every this many seconds
            of wall time [s] (checked when ``schedule`` fires); ``None`` for none.
            Default 60 s.
    """

    kind = "callback"

    def __init__(
        self,
        schedule: ScheduleLike | None = None,
        total_time: float | None = None,
        force: bool = False,
        file: TextIO | None = None,
        final_line: bool = True,
        status_every: float | None = 60.0,
    ) -> None:
        self.schedule = WallTimeInterval(1.0) if schedule is None else as_schedule(schedule)
        self.total_time = total_time
        self.force = force
        self.file = file
        self.final_line = final_line
        if status_every is not None and not status_every > 0:
            raise ValueError(f"status_every must be > 0 s or None, got {status_every!r}")
        self.status_every = status_every
        self._bar: Any = None
        self._last_status = 0.0  # wall time [s] of the last status line in this run
        self._start: tuple[float, float] | None = None  # (simulated, wall) time at start

    @property
    def stream(self) -> TextIO:
        """The stream the bar and summary go to."""
        return self.file if self.file is not None else sys.stderr

    @property
    def enabled(self) -> bool:
        """Whether the bar is drawn (a TTY, a Jupyter kernel's default stream, or
        ``force``); otherwise status lines are printed."""
        if self.force:
            return True
        if self.file is None and _in_notebook():
            return True
        isatty = getattr(self.stream, "isatty", None)
        try:
            return bool(isatty and isatty())
        except ValueError:  # a closed stream
            return False

    @staticmethod
    def _steps(simulation: Simulation) -> int:
        start = getattr(simulation, "run_start_iteration", 0)
        return simulation.clock.iteration - start

    def _steps_per_second(self, simulation: Simulation) -> float:
        elapsed = simulation.clock.wall_time
        return self._steps(simulation) / elapsed if elapsed > 0 else 0.0

    def _total(self, simulation: Simulation) -> float | None:
        return self.total_time if self.total_time is not None else simulation.stop_time

    def _track_start(self, simulation: Simulation) -> None:
        clock = simulation.clock
        if self._start is None or clock.wall_time < self._start[1]:  # a new run
            self._start = (float(clock.time), float(clock.wall_time))
            self._last_status = float(clock.wall_time)

    def eta(self, simulation: Simulation) -> float:
        """Estimated wall time [s] to ``total_time``, from this run's speed (NaN when
        unknown)."""
        total = self._total(simulation)
        clock = simulation.clock
        if not total or self._start is None:
            return math.nan
        t0, w0 = self._start
        done, wall = clock.time - t0, clock.wall_time - w0
        if done <= 0 or wall <= 0:
            return math.nan
        return max(total - clock.time, 0.0) * wall / done

    def status_line(self, simulation: Simulation) -> str:
        """One line of progress: t [s], %, iteration, steps/s, ETA, μ_a and P̄ [Pa]."""
        clock = simulation.clock
        total = self._total(simulation)
        text = f"poregrain: t = {clock.time:.4g}"
        if total:
            text += f"/{total:.4g} s ({100 * clock.time / total:.1f} %)"
        else:
            text += " s"
        text += f", it = {clock.iteration}, {self._steps_per_second(simulation):.3g} steps/s"
        if total:
            text += f", ETA {format_duration(self.eta(simulation))}"
        try:
            diagnostics = simulation.model.diagnostics()
        except Exception:  # a model without (working) diagnostics: no μ_a, P̄
            diagnostics = {}
        if "friction" in diagnostics:
            text += f", mu_a = {float(diagnostics['friction']):.3g}"
        if "pressure_mean" in diagnostics:
            text += f", P = {_pressure(float(diagnostics['pressure_mean']))}"
        return text

    def __call__(self, simulation: Simulation) -> None:
        """Refresh the bar, or print a status line when one is due."""
        clock = simulation.clock
        self._track_start(simulation)
        if not self.enabled:
            due = self.status_every is not None and (
                clock.wall_time - self._last_status >= self.status_every
            )
            if due:
                self._last_status = float(clock.wall_time)
                print(self.status_line(simulation), file=self.stream, flush=True)
            return
        total = self._total(simulation)
        if self._bar is None:
            from tqdm.auto import tqdm

            self._bar = tqdm(
                total=total,
                initial=clock.time,
                file=self.stream,
                unit="s",
                unit_scale=False,
                dynamic_ncols=True,
                bar_format="{l_bar}{bar}| t={n:.4g}/{total:.4g} s [{elapsed}<{remaining}{postfix}]"
                if total
                else "t={n:.4g} s [{elapsed}{postfix}]",
                disable=False,
            )
        self._bar.n = clock.time
        self._bar.set_postfix_str(
            f"it={clock.iteration}, {self._steps_per_second(simulation):.4g} steps/s",
            refresh=False,
        )
        self._bar.refresh()

    def finalize(self, simulation: Simulation) -> None:
        """Close the bar and print the summary line."""
        clock = simulation.clock
        rate = self._steps_per_second(simulation)
        steps = self._steps(simulation)
        if self._bar is not None:
            self.__call__(simulation)
            self._bar.close()
            self._bar = None
        self._start = None
        if self.final_line:
            print(
                f"poregrain: stopped ({simulation.stop_reason}) at iteration {clock.iteration}, "
                f"t = {clock.time:.6g} s; {steps} steps in {clock.wall_time:.3g} s wall "
                f"({rate:.4g} steps/s)",
                file=self.stream,
                flush=True,
            )
