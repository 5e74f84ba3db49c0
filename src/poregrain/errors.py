"""Exceptions raised by poregrain.

Every poregrain exception derives from :class:`PoregrainError`, so ``except PoregrainError``
catches them all, and each also derives from the built-in exception a caller would expect
(``ConfigError`` is a ``ValueError``, ``InstabilityError`` a ``RuntimeError``).
All of them pickle (they cross process boundaries under dask / multiprocessing).

Example:
    >>> from poregrain.errors import InstabilityError
    >>> err = InstabilityError("grain left the box", step=12, grain=3, cause="escape")
    >>> str(err)
    'grain left the box (step=12, grain=3, cause=escape)'
    >>> isinstance(err, RuntimeError)
    True
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "PoregrainError",
    "ConfigError",
    "InstabilityError",
    "CheckpointError",
    "RunFolderBusyError",
    "StorageError",
]


class PoregrainError(Exception):
    """Base class of every exception raised by poregrain."""


class ConfigError(PoregrainError, ValueError):
    """An invalid configuration value.

    Args:
        message: What is wrong, in words a user can act on.
        key: The configuration key or keyword argument, e.g. ``"fluid.viscosity"`` or ``"dt"``.
        value: The offending value.
        allowed: What would have been accepted (a range, a set of names, a type), if known.
    """

    def __init__(
        self, message: str, key: str | None = None, value: Any = None, allowed: Any = None
    ) -> None:
        super().__init__(message)
        self.message = message
        self.key = key
        self.value = value
        self.allowed = allowed

    def __str__(self) -> str:
        text = self.message
        if self.allowed is not None and "allowed" not in text:
            text += f" (allowed: {self.allowed})"
        return text

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.message, self.key, self.value, self.allowed))


class InstabilityError(PoregrainError, RuntimeError):
    """A run went numerically unstable (NaN, an escaped grain, a deep overlap, ...).

    Args:
        message: What was detected.
        step: The model step at which it was detected, if known.
        grain: Index of the offending grain, if any.
        cell: ``(iy, ix)`` of the offending fluid cell, if any.
        cause: A short machine-readable tag, e.g. ``"nan"``, ``"escape"``, ``"overlap"``.
    """

    def __init__(
        self,
        message: str,
        step: int | None = None,
        grain: int | None = None,
        cell: Any = None,
        cause: str | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.step = step
        self.grain = grain
        self.cell = cell
        self.cause = cause

    def __str__(self) -> str:
        details = [
            f"{name}={value}"
            for name, value in (
                ("step", self.step),
                ("grain", self.grain),
                ("cell", self.cell),
                ("cause", self.cause),
            )
            if value is not None
        ]
        return f"{self.message} ({', '.join(details)})" if details else self.message

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.message, self.step, self.grain, self.cell, self.cause))


class CheckpointError(PoregrainError):
    """A checkpoint could not be written, read or validated.

    Args:
        message: What went wrong.
        path: The checkpoint file or directory concerned, if any.
    """

    def __init__(self, message: str, path: Any = None) -> None:
        super().__init__(message)
        self.message = message
        self.path = path

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.message, self.path))


class StorageError(PoregrainError, OSError):
    """A run's files could not be written: a full disk (``ENOSPC``), a read-only folder, an
    output file deleted or replaced while the run wrote it.

    The run stops; what was written before (the newest checkpoint above all) is kept, and
    ``poregrain run --resume DIR`` continues once the cause is gone (exit status 4).

    Args:
        message: What could not be written and why, in one line.
        path: The file or folder concerned, if any.
    """

    def __init__(self, message: str, path: Any = None) -> None:
        super().__init__(message)
        self.message = message
        self.path = path

    def __str__(self) -> str:
        return self.message

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.message, self.path))


class RunFolderBusyError(PoregrainError):
    """A run folder is held by another run (its lock file, ``run.lock``, is locked).

    Args:
        message: The refusal, naming the holder.
        path: The run folder.
        holder: What the lock file says of the holder: ``{"host", "pid", "started"}``
            (empty if it could not be read).
    """

    def __init__(self, message: str, path: Any = None, holder: dict | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.path = path
        self.holder = dict(holder or {})

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.message, self.path, self.holder))
