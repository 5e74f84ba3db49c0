"""Checkpoints: everything needed to continue a run bit for bit, written atomically.

A checkpoint file ``checkpoint_<iteration:012d>.npz`` holds

* ``model``: ``model.get_state()`` (arrays, floats, ints, nested dicts),
* ``clock``: iteration and time,
* ``simulation``: time-step anchor and the phase of the iteration to resume at,
* ``operations``: every operation's type name, schedule state and ``get_state()``,
* ``format_version`` and a SHA-256 of the whole payload,
* optionally ``metadata``: what the writer of the run adds (``Checkpointer(metadata=...)``;
  :func:`poregrain.runner.run_case` stores the configuration fingerprint there).

Arrays are stored as ``.npy`` members of the archive (``allow_pickle=False``: nothing
executable is ever loaded); everything else goes into one JSON member, which keeps Python
floats and arbitrarily large ints (RNG states) exact. Numpy scalars and tuples round-trip
with their type.

Files are written to a temporary file in the same directory, flushed, ``fsync``'d and
``os.replace``'d into place, so a reader never sees a half-written checkpoint, even after a
``kill -9`` or power loss mid-write. :func:`load_latest` validates the newest file (readable,
required keys, checksum) and falls back to the previous one with a warning if it is damaged.

Example:
    >>> import tempfile, numpy as np
    >>> from poregrain.write.checkpoint import write_checkpoint, load_latest
    >>> directory = tempfile.mkdtemp()
    >>> payload = {"format_version": 1, "model": {"x": np.arange(3.0)},
    ...            "clock": {"iteration": 7, "time": 0.7}, "simulation": {}, "operations": []}
    >>> path = write_checkpoint(directory, payload)
    >>> path.name
    'checkpoint_000000000007.npz'
    >>> load_latest(directory).payload["model"]["x"]
    array([0., 1., 2.])
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from poregrain.errors import CheckpointError, ConfigError, StorageError
from poregrain.schedules import ScheduleLike, SpecifiedTimes, as_schedule
from poregrain.write.upgrade import upgrade_model_state

__all__ = [
    "FORMAT_VERSION",
    "REQUIRED_KEYS",
    "Checkpointer",
    "CheckpointFile",
    "write_checkpoint",
    "read_checkpoint",
    "load_latest",
    "list_checkpoints",
    "checkpoint_path",
]

FORMAT_VERSION = 1
"""Version of the checkpoint layout; files with a newer version are refused."""

REQUIRED_KEYS = ("format_version", "model", "clock", "simulation", "operations")
"""Top-level keys every checkpoint payload has."""

_NAME = re.compile(r"^checkpoint_(\d+)\.npz$")
_TMP_PREFIX = ".checkpoint_"
_TMP_SUFFIX = ".npz.tmp"
_TREE = "__tree__"
_SHA = "__sha256__"
_MARKERS = ("__ndarray__", "__npscalar__", "__tuple__")


# --------------------------------------------------------------------------- encoding
def _encode(obj: Any, arrays: dict[str, np.ndarray], where: str) -> Any:
    """Turn ``obj`` into JSON-able data, moving arrays into ``arrays``."""
    if isinstance(obj, np.ndarray):
        if obj.dtype.hasobject:
            raise CheckpointError(f"cannot checkpoint object array at {where}")
        key = f"a{len(arrays)}"
        arrays[key] = obj
        return {"__ndarray__": key}
    if isinstance(obj, np.generic):
        key = f"a{len(arrays)}"
        arrays[key] = np.asarray(obj)
        return {"__npscalar__": key}
    if obj is None or isinstance(obj, bool | int | float | str):
        return obj
    if isinstance(obj, tuple):
        return {"__tuple__": [_encode(v, arrays, f"{where}[{i}]") for i, v in enumerate(obj)]}
    if isinstance(obj, list):
        return [_encode(v, arrays, f"{where}[{i}]") for i, v in enumerate(obj)]
    if isinstance(obj, dict):
        out = {}
        for key, value in obj.items():
            if not isinstance(key, str):
                raise CheckpointError(f"checkpoint dict keys must be str, got {key!r} at {where}")
            if key in _MARKERS:
                raise CheckpointError(f"reserved key {key!r} at {where}")
            out[key] = _encode(value, arrays, f"{where}.{key}")
        return out
    raise CheckpointError(f"cannot checkpoint a {type(obj).__name__} at {where}")


def _decode(obj: Any, arrays: dict[str, np.ndarray]) -> Any:
    if isinstance(obj, list):
        return [_decode(v, arrays) for v in obj]
    if isinstance(obj, dict):
        if len(obj) == 1:
            ((key, value),) = obj.items()
            if key == "__ndarray__":
                return arrays[value]
            if key == "__npscalar__":
                return arrays[value][()]
            if key == "__tuple__":
                return tuple(_decode(v, arrays) for v in value)
        return {k: _decode(v, arrays) for k, v in obj.items()}
    return obj


def _digest(tree: bytes, arrays: dict[str, np.ndarray]) -> str:
    sha = hashlib.sha256()
    sha.update(tree)
    for key in sorted(arrays):
        array = np.asarray(arrays[key], order="C")
        sha.update(key.encode())
        sha.update(array.dtype.str.encode())
        sha.update(repr(array.shape).encode())
        sha.update(memoryview(array).cast("B") if array.size else b"")
    return sha.hexdigest()


# --------------------------------------------------------------------------- files
def checkpoint_path(directory: str | os.PathLike[str], iteration: int) -> Path:
    """``directory / checkpoint_<iteration:012d>.npz``."""
    return Path(directory) / f"checkpoint_{int(iteration):012d}.npz"


def list_checkpoints(directory: str | os.PathLike[str]) -> list[Path]:
    """Checkpoint files in ``directory``, oldest (lowest iteration) first."""
    root = Path(directory)
    if not root.is_dir():
        return []
    found = [(int(m.group(1)), p) for p in root.iterdir() if (m := _NAME.match(p.name))]
    return [p for _, p in sorted(found)]


def _fsync_directory(directory: Path) -> None:
    with contextlib.suppress(OSError, AttributeError):
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def write_checkpoint(
    directory: str | os.PathLike[str], payload: dict[str, Any], keep: int | None = None
) -> Path:
    """Write ``payload`` atomically as ``checkpoint_<iteration>.npz`` in ``directory``.

    The iteration is ``payload["clock"]["iteration"]``. The file appears complete or not at
    all: it is written to a temporary file in the same directory, fsync'd, then renamed over
    the target with ``os.replace``.

    Args:
        directory: Where to write; created if missing.
        payload: A dict with :data:`REQUIRED_KEYS`.
        keep: If given, delete all but the newest ``keep`` checkpoints afterwards (the file
            just written is always kept).

    Returns:
        The path written.

    Raises:
        CheckpointError: if the payload cannot be encoded.
        StorageError: if the file cannot be written (a full disk, a read-only folder); the
            temporary file is removed and the checkpoints already there are untouched.
    """
    missing = [key for key in REQUIRED_KEYS if key not in payload]
    if missing:
        raise CheckpointError(f"checkpoint payload lacks {missing}")
    root = Path(directory)
    target = checkpoint_path(root, payload["clock"]["iteration"])
    arrays: dict[str, np.ndarray] = {}
    tree = json.dumps(_encode(payload, arrays, "payload"), separators=(",", ":")).encode()
    members = {f"array_{k}": np.asarray(v, order="C") for k, v in arrays.items()}
    members[_TREE] = np.frombuffer(tree, dtype=np.uint8)
    members[_SHA] = np.frombuffer(_digest(tree, arrays).encode(), dtype=np.uint8)
    tmp: Path | None = None
    try:
        root.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=_TMP_PREFIX, suffix=_TMP_SUFFIX, dir=root)
        tmp = Path(tmp_name)
        with os.fdopen(fd, "wb") as handle:
            _save(handle, members)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException as exc:
        if tmp is not None:
            with contextlib.suppress(OSError):
                tmp.unlink()
        if isinstance(exc, OSError) and not isinstance(exc, StorageError):
            reason = os.strerror(exc.errno) if exc.errno else str(exc).splitlines()[0]
            raise StorageError(
                f"cannot write checkpoint {target}: {reason} (the older checkpoints are kept)",
                target,
            ) from exc
        raise
    _fsync_directory(root)
    if keep is not None:
        _prune(root, keep, target)
    return target


def _save(handle: Any, members: dict[str, np.ndarray]) -> None:
    """The archive's members into the open temporary file."""
    np.savez(handle, **members)


def _prune(root: Path, keep: int, written: Path) -> None:
    files = list_checkpoints(root)
    stale = [p for p in files[: max(0, len(files) - keep)] if p != written]
    for path in stale:
        with contextlib.suppress(OSError):
            path.unlink()


def read_checkpoint(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read and validate one checkpoint file.

    Returns:
        The payload dict (arrays as numpy arrays); a model state written by an older
        version in today's layout (:func:`poregrain.write.upgrade.upgrade_model_state`).

    Raises:
        CheckpointError: if the file is missing, truncated or unreadable, fails its SHA-256
            checksum, lacks a required key, or has a newer format version.
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as archive:
            names = set(archive.files)
            for member in (_TREE, _SHA):
                if member not in names:
                    raise CheckpointError(f"checkpoint {path} lacks its {member} member", path)
            tree = archive[_TREE].tobytes()
            expected = archive[_SHA].tobytes().decode("ascii")
            arrays = {
                name.removeprefix("array_"): archive[name]
                for name in names
                if name.startswith("array_")
            }
    except CheckpointError:
        raise
    except Exception as exc:  # zipfile.BadZipFile, OSError, ValueError, EOFError, ...
        raise CheckpointError(
            f"checkpoint {path} is unreadable (truncated or corrupted?): "
            f"{type(exc).__name__}: {exc}",
            path,
        ) from exc
    actual = _digest(tree, arrays)
    if actual != expected:
        raise CheckpointError(
            f"checkpoint {path} fails its SHA-256 checksum (stored {expected[:12]}..., "
            f"computed {actual[:12]}...): the file is corrupted",
            path,
        )
    try:
        payload = _decode(json.loads(tree), arrays)
    except (ValueError, KeyError) as exc:
        raise CheckpointError(f"checkpoint {path} has an undecodable payload: {exc}", path) from exc
    if not isinstance(payload, dict):
        raise CheckpointError(f"checkpoint {path} payload is not a dict", path)
    missing = [key for key in REQUIRED_KEYS if key not in payload]
    if missing:
        raise CheckpointError(f"checkpoint {path} lacks required keys {missing}", path)
    version = payload["format_version"]
    if not isinstance(version, int) or version > FORMAT_VERSION:
        raise CheckpointError(
            f"checkpoint {path} has format version {version!r}; this poregrain reads "
            f"versions <= {FORMAT_VERSION}",
            path,
        )
    payload["model"] = upgrade_model_state(payload["model"])  # older layouts: today's
    return payload


@dataclass(frozen=True)
class CheckpointFile:
    """A validated checkpoint: where it came from and what it holds."""

    path: Path
    iteration: int
    payload: dict[str, Any]


def load_latest(directory: str | os.PathLike[str]) -> CheckpointFile:
    """Load the newest valid checkpoint in ``directory``.

    A newest file that is truncated, corrupted or otherwise invalid is skipped with a
    ``RuntimeWarning`` naming it and the reason, and the previous one is tried.

    Raises:
        CheckpointError: if the directory holds no checkpoint files, or none is valid.
    """
    root = Path(directory)
    files = list_checkpoints(root)
    if not files:
        raise CheckpointError(
            f"no checkpoint files (checkpoint_<iteration>.npz) in {root.resolve()}", root
        )
    problems = []
    for path in reversed(files):
        try:
            payload = read_checkpoint(path)
        except CheckpointError as exc:
            problems.append(f"{path.name}: {exc.message}")
            warnings.warn(
                f"skipping invalid checkpoint: {exc.message}; falling back to the previous one",
                RuntimeWarning,
                stacklevel=2,
            )
            continue
        return CheckpointFile(path, int(payload["clock"]["iteration"]), payload)
    raise CheckpointError(
        f"no valid checkpoint in {root.resolve()}; every file was refused:\n  "
        + "\n  ".join(problems),
        root,
    )


# --------------------------------------------------------------------------- operation
class Checkpointable(Protocol):
    """What a checkpointer needs of the simulation it runs in (see ``Simulation``)."""

    def checkpoint_state(self) -> dict[str, Any]: ...


class Checkpointer:
    """Operation that writes checkpoints; restart with ``Simulation.run(pickup=True)``.

    It runs in the ``"checkpointer"`` phase (after writers, before callbacks). Besides its own
    schedule, the simulation uses it to write a final checkpoint when a run stops on a signal,
    when it goes unstable (the last state that passed ``model.check()``), and at the end when
    ``Simulation(checkpoint_at_end=True)``. Every checkpoint is preceded by ``model.check()``,
    so a checkpoint never holds a state known to be bad.

    Args:
        directory: Folder for ``checkpoint_<iteration:012d>.npz`` files, default
            ``"checkpoints"``; created on first write.
        schedule: When to write; ``None`` (default) means only on the events above.
        keep: How many of the newest checkpoints to keep (>= 1), default 2 so a damaged
            newest file still leaves one to fall back on.
        metadata: A JSON-able mapping stored as ``payload["metadata"]`` in every checkpoint
            (e.g. a fingerprint of the configuration); not restored by a pickup.

    Example:
        >>> from poregrain.schedules import WallTimeInterval
        >>> Checkpointer("run/checkpoints", schedule=WallTimeInterval(3600)).kind
        'checkpointer'
    """

    kind = "checkpointer"

    def __init__(
        self,
        directory: str | os.PathLike[str] = "checkpoints",
        schedule: ScheduleLike | None = None,
        keep: int = 2,
        metadata: dict[str, Any] | None = None,
    ) -> None:
        if isinstance(keep, bool) or not isinstance(keep, int) or keep < 1:
            raise ConfigError(f"keep must be an int >= 1, got {keep!r}", "keep", keep, ">= 1")
        self.directory = Path(directory)
        self.schedule = SpecifiedTimes(()) if schedule is None else as_schedule(schedule)
        self.keep = keep
        self.metadata = dict(metadata) if metadata else None
        self.last_path: Path | None = None

    def __call__(self, simulation: Checkpointable) -> None:
        """Write a checkpoint of ``simulation`` now."""
        self.write(simulation.checkpoint_state())

    def write(self, payload: dict[str, Any]) -> Path:
        """Write an already captured payload (see ``Simulation.checkpoint_state``)."""
        if self.metadata:
            payload = {**payload, "metadata": self.metadata}
        self.last_path = write_checkpoint(self.directory, payload, keep=self.keep)
        return self.last_path

    def load_latest(self) -> CheckpointFile:
        """The newest valid checkpoint in :attr:`directory` (see :func:`load_latest`)."""
        return load_latest(self.directory)

    def __repr__(self) -> str:
        directory = str(self.directory)
        return f"Checkpointer({directory!r}, schedule={self.schedule!r}, keep={self.keep})"
