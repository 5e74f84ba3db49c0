"""What an operation of a :class:`~poregrain.simulation.Simulation` is, and its firing order.

An operation is any object with

* ``schedule``: a schedule (see :mod:`poregrain.schedules`) or an ``int`` (every n steps);
* ``__call__(simulation)``: what it does when its schedule fires;
* optionally ``kind``: one of :data:`KINDS` (default ``"callback"``), which decides its place
  in the order; ops of the same kind fire in the order they were added;
* optionally ``get_state() / set_state(state)``: restored by ``run(pickup=...)``;
* optionally ``finalize(simulation)``: called once at the end of every ``run`` call, however
  it ends (close files, print a summary);
* ``write(payload)``: required for kind ``"checkpointer"`` (see
  :class:`poregrain.write.checkpoint.Checkpointer`).

This module holds the order (:data:`PHASES`), the checks :meth:`Simulation.add` makes, and
the record the simulation keeps per operation; the operations themselves live with what they
do (:class:`~poregrain.simulation.InstabilityCheck` and
:class:`~poregrain.simulation.Callback` in :mod:`poregrain.simulation`, writers and the
checkpointer in :mod:`poregrain.write`).

Example:
    >>> class Tick:
    ...     schedule = 10
    ...     def __call__(self, simulation): pass
    >>> check_operation(Tick())
    'callback'
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from poregrain.errors import ConfigError

__all__ = ["KINDS", "PHASES", "STOP_REASONS", "Entry", "check_operation", "type_name"]

PHASES = ("check", "writer", "checkpointer", "callback", "updater")
"""Operation kinds in the order they fire at each clock value (updaters then step)."""

KINDS = frozenset(PHASES)
"""Valid values of an operation's ``kind``."""

STOP_REASONS = (
    "stop_time",
    "stop_iteration",
    "wall_time_limit",
    "signal",
    "instability",
    "error",
    "criterion",
)
"""Values ``Simulation.stop_reason`` takes after ``run`` (``None`` before)."""


@dataclass
class Entry:
    """One added operation: the op, its schedule, its kind and the iteration it last fired."""

    op: Any
    schedule: Any
    kind: str
    last_fired: int | None = None


def type_name(op: Any) -> str:
    """``module.QualName`` of an operation's class (what a checkpoint records per operation)."""
    cls = type(op)
    return f"{cls.__module__}.{cls.__qualname__}"


def check_operation(op: Any) -> str:
    """Check that ``op`` is an operation (see the module docstring); return its kind.

    Raises:
        ConfigError: if ``op`` is not callable, has no ``schedule``, has an unknown ``kind``,
            or is a checkpointer without ``write``.
    """
    if not callable(op):
        raise ConfigError(f"operation {op!r} is not callable", "op", op)
    if not hasattr(op, "schedule"):
        raise ConfigError(f"operation {op!r} has no schedule", "op.schedule", None)
    kind = getattr(op, "kind", "callback")
    if kind not in KINDS:
        raise ConfigError(
            f"operation {op!r} has unknown kind {kind!r}", "op.kind", kind, sorted(KINDS)
        )
    if kind == "checkpointer" and not callable(getattr(op, "write", None)):
        raise ConfigError(f"checkpointer {op!r} has no write(payload) method", "op.write", None)
    return kind
