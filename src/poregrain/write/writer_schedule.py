"""``WriterSchedule``: the schedule of a writer with time-series rows and snapshots.

Example:
    >>> from poregrain.schedules import IterationInterval
    >>> from poregrain.clock import Clock
    >>> schedule = WriterSchedule(IterationInterval(2), IterationInterval(3))
    >>> clock = Clock(); clock.iteration = 3
    >>> schedule(clock), schedule.fired_timeseries, schedule.fired_snapshots
    (True, False, True)
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from poregrain.schedules import Schedule

__all__ = ["WriterSchedule"]


class WriterSchedule(Schedule):
    """Schedule of an :class:`HDF5Writer`: fires when the time-series or the snapshot
    schedule fires, and remembers which of them did.

    Each sub-schedule is asked exactly once per call, so stateful schedules (a
    ``TimeInterval`` remembering its last actuation) behave as if used alone.

    Args:
        timeseries: schedule of the time-series rows.
        snapshots: schedule of the snapshots, or ``None`` for none.
    """

    def __init__(self, timeseries: Any, snapshots: Any | None = None) -> None:
        self.timeseries = timeseries
        self.snapshots = snapshots
        self.fired_iteration: int | None = None
        self.fired_timeseries = False
        self.fired_snapshots = False

    def __call__(self, clock: Any) -> bool:
        self.fired_timeseries = bool(self.timeseries(clock))
        self.fired_snapshots = bool(self.snapshots(clock)) if self.snapshots is not None else False
        self.fired_iteration = int(clock.iteration)
        return self.fired_timeseries or self.fired_snapshots

    def _parts(self) -> list[Any]:
        return [s for s in (self.timeseries, self.snapshots) if s is not None]

    def steps_until(self, clock: Any, dt: float) -> int | None:
        """Steps of ``dt`` until either sub-schedule fires, or ``None`` if unpredictable."""
        steps = [s.steps_until(clock, dt) for s in self._parts()]
        steps = [n for n in steps if n is not None]
        return min(steps) if steps else None

    def next_time(self) -> float | None:
        """Earliest ``next_time()`` of the sub-schedules that have one [s], else ``None``."""
        times = [s.next_time() for s in self._parts() if hasattr(s, "next_time")]
        times = [t for t in times if t is not None]
        return min(times) if times else None

    def __repr__(self) -> str:
        return f"WriterSchedule({self.timeseries!r}, snapshots={self.snapshots!r})"

    def get_state(self) -> dict:
        """State of both sub-schedules (for checkpoints)."""
        return {
            name: s.get_state()
            for name, s in (("timeseries", self.timeseries), ("snapshots", self.snapshots))
            if s is not None and hasattr(s, "get_state")
        }

    def set_state(self, state: Mapping) -> None:
        """Restore what :meth:`get_state` returned."""
        for name, value in state.items():
            sub = getattr(self, name)
            if sub is not None and hasattr(sub, "set_state"):
                sub.set_state(value)
