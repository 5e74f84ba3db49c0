"""The simulation clock: iteration count, simulated time and wall time.

Example:
    >>> from poregrain.clock import Clock
    >>> clock = Clock()
    >>> clock.iteration, clock.time
    (0, 0.0)
    >>> Clock(iteration=10, time=1e-3).get_state()
    {'iteration': 10, 'time': 0.001}
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["Clock"]


@dataclass
class Clock:
    """Where a simulation is in time.

    Args:
        iteration: Number of model steps taken since the start of the run (survives pickup).
        time: Simulated time [s] (survives pickup).
        wall_time: Wall-clock seconds since the current ``Simulation.run`` call started [s].
            Not part of a checkpoint: it restarts at 0 in every ``run`` call, which is what
            ``WallTimeInterval`` and ``wall_time_limit`` measure.
    """

    iteration: int = 0
    time: float = 0.0
    wall_time: float = 0.0

    def get_state(self) -> dict[str, Any]:
        """The part of the clock a checkpoint restores (iteration and time)."""
        return {"iteration": int(self.iteration), "time": float(self.time)}

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore iteration and time from :meth:`get_state`'s output."""
        self.iteration = int(state["iteration"])
        self.time = float(state["time"])

    def copy(self) -> Clock:
        """An independent copy."""
        return Clock(self.iteration, self.time, self.wall_time)
