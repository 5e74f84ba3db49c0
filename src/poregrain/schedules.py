"""Schedules: tiny callables of the clock that say when an operation fires.

Every schedule has

* ``schedule(clock) -> bool``: does it fire at this clock? Stateful schedules
  (``TimeInterval``, ``SpecifiedTimes``, ``WallTimeInterval``) remember their last firing, so
  each is evaluated once per clock value by the simulation, in order.
* ``schedule.steps_until(clock, dt) -> int | None``: how many more steps of size ``dt`` until
  it next fires (always >= 1), or ``None`` when that cannot be known from the clock
  (wall-time schedules, exhausted ``SpecifiedTimes``). ``Simulation.run`` advances the model by
  the minimum over all schedules, so it lands exactly on every firing; a value is a lower
  bound: the schedule never fires earlier.
* ``get_state() / set_state(state)`` so a checkpoint restores them.

An ``int`` wherever a schedule is expected means ``IterationInterval(int)`` (see
:func:`as_schedule`).

Times are compared with a relative tolerance of :data:`TIME_RTOL`, so ``10 * 0.1`` reaches
``1.0`` and an output time that is a multiple of ``dt`` is hit on the step that lands on it.

Example:
    >>> from poregrain.clock import Clock
    >>> from poregrain.schedules import IterationInterval, TimeInterval, Or
    >>> every_10 = IterationInterval(10)
    >>> every_10(Clock(iteration=20)), every_10.steps_until(Clock(iteration=23), dt=1e-6)
    (True, 7)
    >>> out = TimeInterval(1e-3)
    >>> out.steps_until(Clock(iteration=0, time=0.0), dt=3e-4)  # fires at 0, then t >= 1e-3
    1
    >>> out(Clock(time=0.0)), out.steps_until(Clock(time=0.0), dt=3e-4)
    (True, 4)
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any, Protocol, runtime_checkable

from poregrain.errors import ConfigError

__all__ = [
    "TIME_RTOL",
    "Schedule",
    "ScheduleLike",
    "IterationInterval",
    "TimeInterval",
    "WallTimeInterval",
    "SpecifiedTimes",
    "And",
    "Or",
    "as_schedule",
    "time_reached",
    "steps_until_time",
]

TIME_RTOL = 1e-10
"""Relative tolerance with which a simulated time counts as having reached a target."""


def time_reached(time: float, target: float) -> bool:
    """Whether ``time`` has reached ``target`` within :data:`TIME_RTOL` (relative).

    Example:
        >>> time_reached(10 * 0.1, 1.0), time_reached(0.7 * 0.99, 0.7)
        (True, False)
    """
    return time >= target - TIME_RTOL * max(abs(target), 1e-300)


def steps_until_time(time: float, target: float, dt: float) -> int:
    """Smallest ``k >= 1`` such that ``time + k * dt`` reaches ``target`` (:func:`time_reached`).

    Args:
        time: Current simulated time [s].
        target: Time to reach [s]; when already reached the answer is 1.
        dt: Time step [s], > 0.

    Example:
        >>> steps_until_time(0.0, 1.0, 0.1), steps_until_time(0.0, 1.0, 0.3)
        (10, 4)
    """
    if time_reached(time + dt, target):
        return 1
    k = max(1, math.ceil((target - time) / dt))
    while k > 1 and time_reached(time + (k - 1) * dt, target):
        k -= 1
    while not time_reached(time + k * dt, target):
        k += 1
    return k


@runtime_checkable
class ScheduleProtocol(Protocol):
    """What the simulation needs from a schedule (duck typing is fine)."""

    def __call__(self, clock: Any) -> bool: ...

    def steps_until(self, clock: Any, dt: float) -> int | None: ...


class Schedule:
    """Base class of poregrain's schedules: stateless defaults for the state methods."""

    def __call__(self, clock: Any) -> bool:  # pragma: no cover - abstract
        raise NotImplementedError

    def steps_until(self, clock: Any, dt: float) -> int | None:  # pragma: no cover - abstract
        """Steps of ``dt`` until the next firing (>= 1), or ``None`` if not predictable."""
        raise NotImplementedError

    def get_state(self) -> dict[str, Any]:
        """The schedule's memory, for a checkpoint (empty when stateless)."""
        return {}

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore :meth:`get_state`'s output."""

    def __and__(self, other: ScheduleLike) -> And:
        return And(self, other)

    def __or__(self, other: ScheduleLike) -> Or:
        return Or(self, other)


ScheduleLike = Schedule | ScheduleProtocol | int
"""A schedule, or an ``int`` meaning ``IterationInterval(int)``."""


def as_schedule(schedule: ScheduleLike) -> Schedule | ScheduleProtocol:
    """Turn a schedule-like value into a schedule.

    An ``int`` ``n`` means ``IterationInterval(n)``; a schedule (anything with ``__call__`` and
    ``steps_until``) is returned as is.

    Raises:
        ConfigError: for anything else (including ``bool``).

    Example:
        >>> as_schedule(100)
        IterationInterval(100, offset=0)
    """
    if isinstance(schedule, bool):
        raise ConfigError(
            f"a schedule cannot be a bool ({schedule!r})",
            key="schedule",
            value=schedule,
            allowed="an int (iterations) or a schedule object",
        )
    if isinstance(schedule, int):
        return IterationInterval(schedule)
    if callable(schedule) and callable(getattr(schedule, "steps_until", None)):
        return schedule
    raise ConfigError(
        f"not a schedule: {schedule!r}",
        key="schedule",
        value=schedule,
        allowed="an int (iterations) or an object with __call__(clock) and steps_until(clock, dt)",
    )


def _positive_float(value: Any, key: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not (math.isfinite(number) and number > 0.0):
        raise ConfigError(
            f"{key} must be a positive finite number, got {value!r}",
            key=key,
            value=value,
            allowed="> 0",
        )
    return number


class IterationInterval(Schedule):
    """Fires when ``iteration ≡ offset (mod n)``: at 0, n, 2n, ... for ``offset=0``.

    Args:
        n: Interval [steps], >= 1.
        offset: Phase shift [steps], default 0.

    Example:
        >>> s = IterationInterval(5, offset=2)
        >>> from poregrain.clock import Clock
        >>> [i for i in range(13) if s(Clock(iteration=i))]
        [2, 7, 12]
    """

    def __init__(self, n: int, offset: int = 0) -> None:
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ConfigError(
                f"IterationInterval needs an integer n >= 1, got {n!r}",
                key="n",
                value=n,
                allowed=">= 1",
            )
        if isinstance(offset, bool) or not isinstance(offset, int):
            raise ConfigError(
                f"IterationInterval offset must be an int, got {offset!r}",
                key="offset",
                value=offset,
            )
        self.n = n
        self.offset = offset

    def __call__(self, clock: Any) -> bool:
        return (clock.iteration - self.offset) % self.n == 0

    def steps_until(self, clock: Any, dt: float) -> int:
        remaining = (self.offset - clock.iteration) % self.n
        return remaining if remaining > 0 else self.n

    def __repr__(self) -> str:
        return f"IterationInterval({self.n}, offset={self.offset})"


class TimeInterval(Schedule):
    """Fires at the first clock reaching each of ``start, start + T, start + 2T, ...``.

    When one step jumps over several targets it fires once and skips to the next target
    after the current time. With ``T`` a multiple of ``dt`` it fires on exactly those steps.

    Args:
        interval: ``T`` [s], > 0.
        start: Time of the first firing [s], default 0 (the initial state).

    Example:
        >>> from poregrain.clock import Clock
        >>> s = TimeInterval(1.0)
        >>> [t for t in (0.0, 0.4, 0.8, 1.2, 1.6, 2.0) if s(Clock(time=t))]
        [0.0, 1.2, 2.0]
    """

    def __init__(self, interval: float, start: float = 0.0) -> None:
        self.interval = _positive_float(interval, "interval")
        self.start = float(start)
        self._next = 0  # index m of the next target start + m * interval

    def next_time(self) -> float:
        """The next target time [s]."""
        return self.start + self._next * self.interval

    def __call__(self, clock: Any) -> bool:
        time = clock.time
        if not time_reached(time, self.next_time()):
            return False
        index = max(self._next + 1, math.floor((time - self.start) / self.interval) + 1)
        while index > self._next + 1 and not time_reached(
            time, self.start + (index - 1) * self.interval
        ):
            index -= 1
        while time_reached(time, self.start + index * self.interval):
            index += 1
        self._next = index
        return True

    def steps_until(self, clock: Any, dt: float) -> int:
        return steps_until_time(clock.time, self.next_time(), dt)

    def get_state(self) -> dict[str, Any]:
        return {"next": self._next}

    def set_state(self, state: dict[str, Any]) -> None:
        self._next = int(state["next"])

    def __repr__(self) -> str:
        return f"TimeInterval({self.interval!r}, start={self.start!r})"


class WallTimeInterval(Schedule):
    """Fires every ``seconds`` of wall-clock time (``clock.wall_time``) within a run.

    Not predictable from the clock, so ``steps_until`` is ``None`` and the simulation polls it
    (see ``Simulation(poll_interval=...)``). Wall time restarts with every ``run`` call, so the
    schedule keeps no state across a checkpoint.

    Args:
        seconds: Interval [s of wall time], > 0.

    Example:
        >>> from poregrain.clock import Clock
        >>> s = WallTimeInterval(60)
        >>> s(Clock(wall_time=30)), s(Clock(wall_time=61)), s(Clock(wall_time=90))
        (False, True, False)
    """

    def __init__(self, seconds: float) -> None:
        self.seconds = _positive_float(seconds, "seconds")
        self._last = 0.0

    def __call__(self, clock: Any) -> bool:
        wall = clock.wall_time
        if wall < self._last:  # a new run started: wall time restarted
            self._last = 0.0
        if wall - self._last >= self.seconds:
            self._last = wall
            return True
        return False

    def steps_until(self, clock: Any, dt: float) -> None:
        return None

    def __repr__(self) -> str:
        return f"WallTimeInterval({self.seconds!r})"


class SpecifiedTimes(Schedule):
    """Fires at the first clock reaching each of the given times, once each.

    Args:
        times: Times [s], in any order; duplicates are merged.

    Example:
        >>> from poregrain.clock import Clock
        >>> s = SpecifiedTimes([0.5, 0.1])
        >>> [t for t in (0.0, 0.1, 0.3, 0.6, 0.9) if s(Clock(time=t))]
        [0.1, 0.6]
    """

    def __init__(self, times: Iterable[float]) -> None:
        values = sorted({float(t) for t in times})
        if any(not math.isfinite(t) for t in values):
            raise ConfigError(
                "SpecifiedTimes needs finite times", key="times", value=values, allowed="finite"
            )
        self.times = tuple(values)
        self._next = 0

    def next_time(self) -> float | None:
        """The next time [s] it fires at, or ``None`` when all have passed."""
        return self.times[self._next] if self._next < len(self.times) else None

    def __call__(self, clock: Any) -> bool:
        fired = False
        while self._next < len(self.times) and time_reached(clock.time, self.times[self._next]):
            self._next += 1
            fired = True
        return fired

    def steps_until(self, clock: Any, dt: float) -> int | None:
        target = self.next_time()
        return None if target is None else steps_until_time(clock.time, target, dt)

    def get_state(self) -> dict[str, Any]:
        return {"next": self._next}

    def set_state(self, state: dict[str, Any]) -> None:
        self._next = int(state["next"])

    def __repr__(self) -> str:
        return f"SpecifiedTimes({list(self.times)!r})"


class _Composite(Schedule):
    def __init__(self, *schedules: ScheduleLike) -> None:
        if not schedules:
            raise ConfigError(
                f"{type(self).__name__} needs at least one schedule", key="schedules", value=()
            )
        self.schedules = tuple(as_schedule(s) for s in schedules)

    def _fire_all(self, clock: Any) -> list[bool]:
        # Evaluate every child (no short-circuit) so stateful children stay in step.
        return [bool(s(clock)) for s in self.schedules]

    def _known(self, clock: Any, dt: float) -> list[int]:
        steps = (s.steps_until(clock, dt) for s in self.schedules)
        return [s for s in steps if s is not None]

    def get_state(self) -> dict[str, Any]:
        return {"schedules": [_state_of(s) for s in self.schedules]}

    def set_state(self, state: dict[str, Any]) -> None:
        for schedule, sub in zip(self.schedules, state["schedules"], strict=True):
            if hasattr(schedule, "set_state"):
                schedule.set_state(sub)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(map(repr, self.schedules))})"


def _state_of(schedule: Any) -> dict[str, Any]:
    return schedule.get_state() if hasattr(schedule, "get_state") else {}


class And(_Composite):
    """Fires when all of its schedules fire at the same clock (all are evaluated).

    ``steps_until`` is a lower bound: the latest of the children's next firings.

    Example:
        >>> from poregrain.clock import Clock
        >>> s = And(IterationInterval(2), IterationInterval(3))
        >>> [i for i in range(13) if s(Clock(iteration=i))]
        [0, 6, 12]
    """

    def __call__(self, clock: Any) -> bool:
        return all(self._fire_all(clock))

    def steps_until(self, clock: Any, dt: float) -> int | None:
        known = self._known(clock, dt)
        return max(known) if known else None


class Or(_Composite):
    """Fires when any of its schedules fires (all are evaluated).

    ``steps_until`` is the earliest of the children's predictable next firings.

    Example:
        >>> from poregrain.clock import Clock
        >>> s = Or(IterationInterval(4), IterationInterval(6))
        >>> [i for i in range(13) if s(Clock(iteration=i))]
        [0, 4, 6, 8, 12]
    """

    def __call__(self, clock: Any) -> bool:
        return any(self._fire_all(clock))

    def steps_until(self, clock: Any, dt: float) -> int | None:
        known = self._known(clock, dt)
        return min(known) if known else None
