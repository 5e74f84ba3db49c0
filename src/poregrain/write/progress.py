"""``ProgressBar``: a tqdm bar of simulated time with steps/s and ETA.

The bar shows simulated time out of ``total_time`` (default the simulation's ``stop_time``),
the iteration, the speed in steps per wall-clock second, and tqdm's elapsed / remaining
estimate. It draws nothing when its stream is not a terminal (batch jobs, CI), unless
``force=True``. At the end of every run it prints one summary line (also in batch jobs, so
logs say how a run ended), unless ``final_line=False``.

Example:
    >>> import io
    >>> from poregrain.write.progress import ProgressBar
    >>> bar = ProgressBar(schedule=100, file=io.StringIO())
    >>> bar.kind, bar.enabled
    ('callback', False)
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Any, TextIO

from tqdm import tqdm

from poregrain.schedules import ScheduleLike, WallTimeInterval, as_schedule

if TYPE_CHECKING:
    from poregrain.simulation import Simulation

__all__ = ["ProgressBar"]


class ProgressBar:
    """Operation (kind ``"callback"``) that shows a run's progress.

    Args:
        schedule: When to refresh, default every second of wall time.
        total_time: Simulated time [s] at 100 %, default the simulation's ``stop_time``
            (no percentage or ETA when neither is set).
        force: Draw even when ``file`` is not a TTY. Default ``False``.
        file: Stream to draw on, default ``sys.stderr``.
        final_line: Print a one-line summary at the end of each run. Default ``True``.
    """

    kind = "callback"

    def __init__(
        self,
        schedule: ScheduleLike | None = None,
        total_time: float | None = None,
        force: bool = False,
        file: TextIO | None = None,
        final_line: bool = True,
    ) -> None:
        self.schedule = WallTimeInterval(1.0) if schedule is None else as_schedule(schedule)
        self.total_time = total_time
        self.force = force
        self.file = file
        self.final_line = final_line
        self._bar: Any = None

    @property
    def stream(self) -> TextIO:
        """The stream the bar and summary go to."""
        return self.file if self.file is not None else sys.stderr

    @property
    def enabled(self) -> bool:
        """Whether the bar is drawn (a TTY, or ``force``)."""
        if self.force:
            return True
        isatty = getattr(self.stream, "isatty", None)
        return bool(isatty and isatty())

    @staticmethod
    def _steps(simulation: Simulation) -> int:
        start = getattr(simulation, "run_start_iteration", 0)
        return simulation.clock.iteration - start

    def _steps_per_second(self, simulation: Simulation) -> float:
        elapsed = simulation.clock.wall_time
        return self._steps(simulation) / elapsed if elapsed > 0 else 0.0

    def __call__(self, simulation: Simulation) -> None:
        """Refresh the bar."""
        clock = simulation.clock
        if not self.enabled:
            return
        total = self.total_time if self.total_time is not None else simulation.stop_time
        if self._bar is None:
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
        if self.final_line:
            print(
                f"poregrain: stopped ({simulation.stop_reason}) at iteration {clock.iteration}, "
                f"t = {clock.time:.6g} s; {steps} steps in {clock.wall_time:.3g} s wall "
                f"({rate:.4g} steps/s)",
                file=self.stream,
                flush=True,
            )
