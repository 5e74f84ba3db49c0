"""``Simulation``: runs a ``Model``, owns the clock, stop criteria and scheduled operations.

The model knows the physics; the simulation knows time. Everything that happens during a
run (writers, checkpoints, progress, the instability check, load ramps) is an *operation*
added with :meth:`Simulation.add` and fired by its schedule, in the order documented in
:meth:`Simulation.run`.

What an operation is (its ``schedule``, ``kind``, optional ``get_state``/``set_state`` and
``finalize``) and the order of kinds: :mod:`poregrain.operations`.

Example:
    >>> import numpy as np
    >>> class Drift:  # a stand-in for poregrain.Model
    ...     def __init__(self): self.x = 0.0
    ...     def advance(self, n_steps, dt): self.x += n_steps * dt; return n_steps
    ...     def diagnostics(self): return {"x": self.x}
    ...     def get_state(self): return {"x": self.x}
    ...     def set_state(self, state): self.x = state["x"]
    ...     def check(self): pass
    >>> seen = []
    >>> sim = Simulation(Drift(), dt=0.3, stop_time=1.0)
    >>> _ = sim.add(Callback(lambda s: seen.append(s.clock.iteration), schedule=2))
    >>> sim.run()
    >>> sim.stop_reason, sim.clock.iteration, sim.clock.time, seen
    ('stop_time', 4, 1.0, [0, 2, 4])
"""

from __future__ import annotations

import copy
import math
import operator
import signal
import threading
import warnings
from collections.abc import Callable
from pathlib import Path
from time import perf_counter
from typing import Any, Protocol

from poregrain.clock import Clock
from poregrain.errors import CheckpointError, ConfigError, InstabilityError
from poregrain.operations import KINDS, PHASES, STOP_REASONS, Entry, check_operation, type_name
from poregrain.schedules import ScheduleLike, as_schedule, steps_until_time, time_reached
from poregrain.write.checkpoint import (
    FORMAT_VERSION,
    CheckpointFile,
    list_checkpoints,
    load_latest,
    read_checkpoint,
)

__all__ = [
    "KINDS",
    "Simulation",
    "Callback",
    "InstabilityCheck",
    "ModelProtocol",
    "STOP_REASONS",
]

_CHECK, _WRITER, _CHECKPOINTER, _CALLBACK, _UPDATER = range(len(PHASES))
_MAX_CHUNK = 1 << 30


class ModelProtocol(Protocol):
    """What the simulation needs from a model (see ``poregrain.model.Model``)."""

    def advance(self, n_steps: int, dt: float) -> int: ...

    def diagnostics(self) -> dict[str, float]: ...

    def get_state(self) -> dict[str, Any]: ...

    def set_state(self, state: dict[str, Any]) -> None: ...

    def check(self) -> None: ...


class InstabilityCheck:
    """Operation that calls ``model.check()`` (NaN, escaped grains, deep overlaps).

    Kind ``"check"``: it fires first at each clock value, before any writer or checkpoint sees
    the state. Every state that passes is remembered (in memory) as the *last good state*,
    which is what gets checkpointed if the run later goes unstable. ``Simulation`` adds one by
    default (``instability_check=1000``).

    Args:
        schedule: When to check, default every 1000 steps.
    """

    kind = "check"

    def __init__(self, schedule: ScheduleLike = 1000) -> None:
        self.schedule = as_schedule(schedule)

    def __call__(self, simulation: Simulation) -> None:
        simulation.model.check()

    def __repr__(self) -> str:
        return f"InstabilityCheck(schedule={self.schedule!r})"


class Callback:
    """Wrap a function ``func(simulation)`` as an operation.

    Args:
        func: Called with the simulation when the schedule fires.
        schedule: When (an ``int`` means every n steps).
        kind: Where it fires in the order, one of :data:`KINDS`; default ``"callback"``
            (after writers and checkpoints); ``"updater"`` runs it before the model step.

    Example:
        >>> op = Callback(print, schedule=100, kind="updater")
        >>> op.kind, op.schedule
        ('updater', IterationInterval(100, offset=0))
    """

    def __init__(
        self, func: Callable[[Simulation], Any], schedule: ScheduleLike, kind: str = "callback"
    ) -> None:
        self.func = func
        self.schedule = as_schedule(schedule)
        self.kind = kind

    def __call__(self, simulation: Simulation) -> None:
        self.func(simulation)

    def __repr__(self) -> str:
        name = getattr(self.func, "__name__", repr(self.func))
        return f"Callback({name}, schedule={self.schedule!r}, kind={self.kind!r})"


def _optional_positive(value: Any, key: str, integer: bool = False) -> Any:
    if value is None:
        return None
    if integer:
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ConfigError(f"{key} must be an int >= 0, got {value!r}", key, value, ">= 0")
        return value
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not (math.isfinite(number) and number >= 0.0):
        raise ConfigError(f"{key} must be a finite number >= 0, got {value!r}", key, value, ">= 0")
    return number


class Simulation:
    """Run a model with a clock, stop criteria and scheduled operations.

    Args:
        model: The physics (``advance``, ``diagnostics``, ``get_state``, ``set_state``,
            ``check``; see :class:`ModelProtocol`).
        dt: Time step [s], > 0.
        stop_time: Stop when the simulated time reaches this [s]; the last step is cut short
            to land on it exactly when it is not a multiple of ``dt``. Default ``None``.
        stop_iteration: Stop at this iteration [steps]. Default ``None``.
        wall_time_limit: Stop after this many seconds of wall time in one ``run`` call [s].
            Default ``None``.
        checkpoint_at_end: Write a checkpoint whenever ``run`` stops normally (needs a
            :class:`~poregrain.write.checkpoint.Checkpointer`), e.g. to continue after a
            wall-time limit. Default ``False``. (On a signal one is always written.)
        instability_check: Schedule of the default :class:`InstabilityCheck`, default every
            1000 steps; ``None`` for none (not recommended).
        poll_interval: Longest wall time [s] spent inside the model between returns to
            Python (to poll signals, wall-time schedules and ``wall_time_limit``), default 1.

    Attributes:
        clock: The :class:`~poregrain.clock.Clock` (iteration, time [s], wall time [s]).
        stop_reason: Why the last ``run`` stopped (one of :data:`STOP_REASONS`) or ``None``.
        picked_up_from: Path of the checkpoint the last ``run(pickup=...)`` restored, or None.
        run_start_iteration: ``clock.iteration`` when the current / last ``run`` call began
            (after any pickup).
    """

    def __init__(
        self,
        model: ModelProtocol,
        dt: float,
        stop_time: float | None = None,
        stop_iteration: int | None = None,
        wall_time_limit: float | None = None,
        checkpoint_at_end: bool = False,
        *,
        instability_check: ScheduleLike | None = 1000,
        poll_interval: float = 1.0,
    ) -> None:
        self.model = model
        self.dt = dt
        self.stop_time = stop_time
        self.stop_iteration = stop_iteration
        self.wall_time_limit = wall_time_limit
        self.checkpoint_at_end = bool(checkpoint_at_end)
        self.poll_interval = poll_interval
        self._validate()
        self.clock = Clock()
        self.stop_reason: str | None = None
        #: what a stop criterion said when ``stop_reason == "criterion"``
        self.stop_detail: str | None = None
        self._criteria: list[tuple[Callable[[Simulation], bool], str]] = []
        self.picked_up_from: Path | None = None
        self.run_start_iteration = 0
        self._entries: list[Entry] = []
        self._next_phase = _CHECK
        self._anchor = (0, 0.0, float(self.dt))  # time = anchor_time + (i - anchor_i) * dt
        self._last_good: dict[str, Any] | None = None
        self._signal: int | None = None
        self._max_chunk = 16
        self._run_start = perf_counter()
        if instability_check is not None:
            self.add(InstabilityCheck(instability_check))

    # ------------------------------------------------------------------ configuration
    def _validate(self) -> None:
        try:
            dt = float(self.dt)
        except (TypeError, ValueError):
            dt = math.nan
        if not (math.isfinite(dt) and dt > 0.0):
            raise ConfigError(
                f"dt must be a positive finite time step, got {self.dt!r}", "dt", self.dt, "> 0 [s]"
            )
        self.dt = dt
        self.stop_time = _optional_positive(self.stop_time, "stop_time")
        self.stop_iteration = _optional_positive(self.stop_iteration, "stop_iteration", True)
        self.wall_time_limit = _optional_positive(self.wall_time_limit, "wall_time_limit")
        poll = _optional_positive(self.poll_interval, "poll_interval")
        if not poll:
            raise ConfigError("poll_interval must be > 0", "poll_interval", poll, "> 0 [s]")
        self.poll_interval = poll

    def add(self, op: Any) -> Any:
        """Add an operation; returns it. See the module docstring for what an op is.

        Raises:
            ConfigError: if ``op`` has no valid ``schedule``, an unknown ``kind``, is a
                checkpointer without ``write``, or was already added.
        """
        kind = check_operation(op)
        if any(entry.op is op for entry in self._entries):
            raise ConfigError(f"operation {op!r} was already added", "op", op)
        self._entries.append(Entry(op, as_schedule(op.schedule), kind))
        return op

    @property
    def operations(self) -> tuple[Any, ...]:
        """All operations, in the order they were added."""
        return tuple(entry.op for entry in self._entries)

    @property
    def checkpointers(self) -> list[Any]:
        """Operations of kind ``"checkpointer"``."""
        return [entry.op for entry in self._entries if entry.kind == "checkpointer"]

    # ------------------------------------------------------------------ running
    def run(self, pickup: bool | str | Path = False) -> None:
        """Run until a stop criterion is met.

        At each clock value the operations fire in this order; each is called when its
        schedule fires (``op.schedule(clock)`` is evaluated exactly once per clock value):

        1. ``"check"`` ops (the default :class:`InstabilityCheck`, every 1000 steps),
        2. ``"writer"`` ops,
        3. ``"checkpointer"`` ops,
        4. ``"callback"`` ops (progress bars, user callbacks; the default kind),
        5. stop criteria (signal, ``stop_iteration``, ``stop_time``, ``wall_time_limit``),
        6. ``"updater"`` ops (load ramps, parameter changes for the coming step),
        7. the model advances to the next clock value at which any schedule fires or the run
           stops (``model.advance`` is called as often as needed: it may do fewer steps),
        8. the clock moves on: ``iteration += n``, ``time = t0 + (iteration - i0) * dt``.

        That is: updaters → model step → clock → check → writers → checkpointer → callbacks.
        A fresh simulation starts at step 1 with the initial state (iteration 0), so writers
        whose schedule fires at 0 record it. When the run stops, every writer that has not
        written the final clock value writes it (the last step is always written), then a
        checkpoint is written if ``checkpoint_at_end`` (or on a signal), then every op's
        ``finalize(simulation)`` is called.

        Stop criteria and the instability check are on by default; a ``RuntimeWarning`` is
        issued when nothing would stop the run. If ``stop_time`` is not a multiple of ``dt``
        the last step is cut short so that ``clock.time == stop_time`` exactly (continuing
        from there follows a different time grid than a run that never stopped there; restart
        after ``stop_iteration``, ``wall_time_limit``, a signal or a crash is bit-identical).

        **Instability.** On :class:`~poregrain.errors.InstabilityError` (from ``advance`` or
        ``check``) each checkpointer writes the last state that passed ``model.check()``,
        every op is finalized and the error is re-raised, with a note saying where.

        **Signals.** SIGINT and SIGTERM (main thread only) set a flag; the current
        ``model.advance`` call finishes, the ops of that clock value run, writers write, a
        checkpoint is written (if a checkpointer is attached), ops are finalized, the
        previous handlers are restored, ``stop_reason`` is ``"signal"``, and then
        ``KeyboardInterrupt`` (SIGINT) or ``SystemExit(128 + SIGTERM)`` is raised. A second
        SIGINT raises ``KeyboardInterrupt`` at once.

        Args:
            pickup: ``False`` (default): continue from the current state. ``True``: restore
                the newest valid checkpoint of the attached checkpointer (warns and starts
                from the current state if its directory holds none). A directory or a file
                path: restore the newest valid checkpoint there / that file. The same
                operations must have been added, in the same order, as in the run that wrote
                it; the continued run is then bit-identical to an uninterrupted one.

        Raises:
            InstabilityError: the run went unstable.
            CheckpointError: ``pickup`` found no valid checkpoint, or it does not match.
            ConfigError: invalid settings (e.g. ``checkpoint_at_end`` without a checkpointer).
        """
        self._validate()
        if self.checkpoint_at_end and not self.checkpointers:
            raise ConfigError(
                "checkpoint_at_end=True needs a Checkpointer: sim.add(Checkpointer(...))",
                "checkpoint_at_end",
                True,
            )
        if pickup is not False and pickup is not None:
            self._pickup(pickup)
        if self.stop_time is None and self.stop_iteration is None and self.wall_time_limit is None:
            warnings.warn(
                "Simulation.run has no stop criterion (stop_time, stop_iteration, "
                "wall_time_limit): it runs until interrupted or unstable",
                RuntimeWarning,
                stacklevel=2,
            )
        self.stop_reason = None
        self.run_start_iteration = self.clock.iteration
        self._signal = None
        self._run_start = perf_counter()
        self.clock.wall_time = 0.0
        previous = self._install_signal_handlers()
        try:
            try:
                self._loop()
                self._end_of_run()
            except InstabilityError as err:
                self.stop_reason = "instability"
                self._on_instability(err)
                self._finalize(suppress=True)
                raise
            except BaseException:
                self.stop_reason = "signal" if self._signal is not None else "error"
                self._finalize(suppress=True)
                raise
            self._finalize(suppress=False)
        finally:
            self._restore_signal_handlers(previous)
        if self._signal == signal.SIGINT:
            raise KeyboardInterrupt("poregrain: run stopped by SIGINT; checkpoint written")
        if self._signal is not None:
            raise SystemExit(128 + int(self._signal))

    def _loop(self) -> None:
        self.model.check()
        self._last_good = self._capture()
        while True:
            for phase in range(self._next_phase, _UPDATER):
                self._next_phase = phase + 1  # a checkpoint taken now resumes after this phase
                fired = self._run_phase(phase)
                if phase == _CHECK and fired:
                    self._last_good = self._capture()
            reason = self._stop_now()
            if reason is not None:
                self.stop_reason = reason
                return
            self._run_phase(_UPDATER)
            steps, dt_cut = self._plan()
            self._advance(steps, dt_cut)
            self._next_phase = _CHECK

    def _wall(self) -> float:
        self.clock.wall_time = perf_counter() - self._run_start
        return self.clock.wall_time

    def _run_phase(self, phase: int) -> bool:
        kind = PHASES[phase]
        fired = False
        for entry in self._entries:
            if entry.kind != kind:
                continue
            self._wall()
            if entry.schedule(self.clock):
                entry.op(self)
                entry.last_fired = self.clock.iteration
                fired = True
        return fired

    def add_stop_criterion(self, test: Callable[[Simulation], bool], detail: str) -> None:
        """Stop the run (``stop_reason = "criterion"``, ``stop_detail = detail``) as soon as
        ``test(simulation)`` is true; tested with the other stop criteria, between chunks of
        steps (not an operation: not part of a checkpoint; the caller adds it again on
        resume)."""
        self._criteria.append((test, str(detail)))

    def _stop_now(self) -> str | None:
        clock = self.clock
        if self._signal is not None:
            return "signal"
        for test, detail in self._criteria:
            if test(self):
                self.stop_detail = detail
                return "criterion"
        if self.stop_iteration is not None and clock.iteration >= self.stop_iteration:
            return "stop_iteration"
        if self.stop_time is not None and time_reached(clock.time, self.stop_time):
            return "stop_time"
        if self.wall_time_limit is not None and self._wall() >= self.wall_time_limit:
            return "wall_time_limit"
        return None

    def _plan(self) -> tuple[int, float | None]:
        """Steps to the next event, and the shortened dt of a final cut step (or None)."""
        clock, dt = self.clock, self.dt
        steps = self._max_chunk
        for entry in self._entries:
            until = entry.schedule.steps_until(clock, dt)
            if until is not None:
                steps = min(steps, max(1, int(until)))
        if self.stop_iteration is not None:
            steps = min(steps, self.stop_iteration - clock.iteration)
        if self.stop_time is not None:
            to_stop = steps_until_time(clock.time, self.stop_time, dt)
            lands = time_reached(self.stop_time, clock.time + to_stop * dt)
            if lands:
                steps = min(steps, to_stop)
            elif to_stop > 1:
                steps = min(steps, to_stop - 1)
            else:
                return 1, self.stop_time - clock.time
        return max(1, steps), None

    def _call_advance(self, n_steps: int, dt: float) -> int:
        done = self.model.advance(n_steps, dt)
        try:
            done = operator.index(done)
        except TypeError:
            done = -1
        if not 1 <= done <= n_steps:
            raise RuntimeError(
                f"Model.advance({n_steps}, dt) returned {done!r}; the protocol requires an int "
                f"in 1..{n_steps}"
            )
        return done

    def _advance(self, steps: int, dt_cut: float | None) -> None:
        clock = self.clock
        if dt_cut is not None:
            clock.iteration += self._call_advance(1, dt_cut)
            clock.time = float(self.stop_time)
            self._anchor = (clock.iteration, clock.time, self.dt)
            return
        if self._anchor[2] != self.dt:
            self._anchor = (clock.iteration, clock.time, self.dt)
        anchor_iteration, anchor_time, dt = self._anchor
        done = 0
        while done < steps:
            start = perf_counter()
            n = self._call_advance(steps - done, dt)
            elapsed = perf_counter() - start
            done += n
            clock.iteration += n
            clock.time = anchor_time + (clock.iteration - anchor_iteration) * dt
            if elapsed > 0.0:
                target = int(n / elapsed * self.poll_interval)
                self._max_chunk = max(1, min(target, 4 * max(self._max_chunk, n), _MAX_CHUNK))
            if self._signal is not None:
                break
            if self.wall_time_limit is not None and self._wall() >= self.wall_time_limit:
                break

    def _end_of_run(self) -> None:
        iteration = self.clock.iteration
        for entry in self._entries:
            if entry.kind == "writer" and entry.last_fired != iteration:
                entry.op(self)
                entry.last_fired = iteration
        if self.checkpointers and (self.checkpoint_at_end or self.stop_reason == "signal"):
            payload = self.checkpoint_state()
            for checkpointer in self.checkpointers:
                checkpointer.write(payload)

    def _on_instability(self, err: InstabilityError) -> None:
        note = (
            f"poregrain: unstable at or before iteration {self.clock.iteration} "
            f"(t = {self.clock.time!r} s)"
        )
        good = self._last_good
        if good is not None:
            good_iteration = good["clock"]["iteration"]
            note += f"; last state that passed model.check(): iteration {good_iteration}"
            for checkpointer in self.checkpointers:
                try:
                    path = checkpointer.write(good)
                except Exception as exc:  # keep the instability as the error raised
                    warnings.warn(
                        f"could not write the last good checkpoint: {exc}",
                        RuntimeWarning,
                        stacklevel=3,
                    )
                else:
                    note += f", checkpointed to {path}"
        err.add_note(note)

    def _finalize(self, suppress: bool) -> None:
        for entry in self._entries:
            finalize = getattr(entry.op, "finalize", None)
            if finalize is None:
                continue
            if not suppress:
                finalize(self)
                continue
            try:
                finalize(self)
            except Exception as exc:
                warnings.warn(f"{entry.op!r}.finalize failed: {exc}", RuntimeWarning, stacklevel=3)

    # ------------------------------------------------------------------ signals
    def _on_signal(self, signum: int, frame: Any) -> None:
        if self._signal is not None and signum == signal.SIGINT:
            raise KeyboardInterrupt("second SIGINT: stopping now")
        self._signal = signum

    def _install_signal_handlers(self) -> dict[int, Any] | None:
        if threading.current_thread() is not threading.main_thread():
            return None
        previous = {}
        for signum in (signal.SIGINT, signal.SIGTERM):
            previous[signum] = signal.getsignal(signum)
            signal.signal(signum, self._on_signal)
        return previous

    @staticmethod
    def _restore_signal_handlers(previous: dict[int, Any] | None) -> None:
        for signum, handler in (previous or {}).items():
            signal.signal(signum, signal.SIG_DFL if handler is None else handler)

    # ------------------------------------------------------------------ checkpoints
    def _capture(self) -> dict[str, Any]:
        anchor_iteration, anchor_time, anchor_dt = self._anchor
        operations = []
        for entry in self._entries:
            schedule_state = (
                entry.schedule.get_state() if hasattr(entry.schedule, "get_state") else {}
            )
            op_state = entry.op.get_state() if hasattr(entry.op, "get_state") else None
            operations.append(
                {
                    "type": type_name(entry.op),
                    "kind": entry.kind,
                    "last_fired": entry.last_fired,
                    "schedule": schedule_state,
                    "state": op_state,
                }
            )
        return copy.deepcopy(
            {
                "format_version": FORMAT_VERSION,
                "model": self.model.get_state(),
                "clock": self.clock.get_state(),
                "simulation": {
                    "dt": float(self.dt),
                    "anchor": {
                        "iteration": int(anchor_iteration),
                        "time": float(anchor_time),
                        "dt": float(anchor_dt),
                    },
                    "next_phase": PHASES[min(self._next_phase, _UPDATER)],
                },
                "operations": operations,
            }
        )

    def checkpoint_state(self) -> dict[str, Any]:
        """Check the model and return everything a checkpoint holds (independent copies).

        Calls ``model.check()`` first, so no checkpoint holds a state known to be bad; the
        result also becomes the *last good state*. Used by checkpointers.

        Raises:
            InstabilityError: from ``model.check()``.
        """
        self.model.check()
        payload = self._capture()
        self._last_good = payload
        return payload

    def _pickup(self, source: bool | str | Path) -> None:
        if source is True:
            checkpointers = self.checkpointers
            if not checkpointers:
                raise ConfigError(
                    "run(pickup=True) needs a Checkpointer to know where to look; add one or "
                    "pass a directory or file: run(pickup='path/to/checkpoints')",
                    "pickup",
                    True,
                )
            directory = Path(checkpointers[0].directory)
            if not list_checkpoints(directory):
                warnings.warn(
                    f"run(pickup=True): no checkpoint in {directory}; starting from the current "
                    "state",
                    RuntimeWarning,
                    stacklevel=3,
                )
                return
            loaded = load_latest(directory)
        else:
            path = Path(source)
            if path.is_dir():
                loaded = load_latest(path)
            elif path.is_file():
                payload = read_checkpoint(path)
                loaded = CheckpointFile(path, int(payload["clock"]["iteration"]), payload)
            else:
                raise CheckpointError(f"pickup path {path} does not exist", path)
        self._restore(loaded.payload, loaded.path)
        self.picked_up_from = loaded.path

    def _restore(self, payload: dict[str, Any], path: Path) -> None:
        saved = payload["operations"]
        saved_types = [op["type"] for op in saved]
        current_types = [type_name(entry.op) for entry in self._entries]
        if saved_types != current_types:
            raise CheckpointError(
                f"checkpoint {path} was written by a simulation with operations {saved_types}, "
                f"but this one has {current_types}; add the same operations in the same order "
                "before run(pickup=...)",
                path,
            )
        state = payload["simulation"]
        if float(state["dt"]) != self.dt:
            warnings.warn(
                f"pickup: dt = {self.dt!r} differs from the checkpoint's {state['dt']!r}; the "
                "continued run will not match an uninterrupted one",
                RuntimeWarning,
                stacklevel=4,
            )
        self.model.set_state(payload["model"])
        self.clock.set_state(payload["clock"])
        anchor = state["anchor"]
        self._anchor = (int(anchor["iteration"]), float(anchor["time"]), float(anchor["dt"]))
        self._next_phase = PHASES.index(state["next_phase"])
        for entry, op_saved in zip(self._entries, saved, strict=True):
            entry.last_fired = op_saved["last_fired"]
            if hasattr(entry.schedule, "set_state"):
                entry.schedule.set_state(op_saved["schedule"])
            if op_saved["state"] is not None and hasattr(entry.op, "set_state"):
                entry.op.set_state(op_saved["state"])
        self._last_good = None
