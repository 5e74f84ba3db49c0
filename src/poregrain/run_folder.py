"""The run folder: its safety checks, the configuration fingerprint, resuming, recording.

Run folder layout: ``config.toml`` (resolved configuration), ``output.h5`` (time series and
snapshots, see docs/output.md), ``checkpoints/``, ``summary.json``, ``figures/``.

* :func:`prepare_run_folder` refuses a non-empty ``--out`` unless ``overwrite`` (which
  clears it first) or ``resume``; ``--out`` naming a file is refused.
* Every checkpoint carries a *fingerprint* of the resolved configuration
  (:func:`config_fingerprint`: SHA-256 over every key except :data:`RESUMABLE_KEYS`, which
  may change between the legs of a run); a resume whose configuration differs from the
  checkpoint's (or from the folder's ``config.toml``) in any other key is refused with a
  message naming the keys. A checkpoint written before the boundary conditions became
  sub-tables (flat ``fluid.bottom = "drained"`` keys) is compared key by key after
  translating its keys (:func:`upgrade_flat`).
* A run holds its folder for as long as it runs (:func:`hold_run_folder`): an exclusive
  ``fcntl.flock`` on ``run.lock`` (:data:`LOCK_FILE`), taken before anything is written,
  the file naming the holder's host, PID and start time. A second run, ``--overwrite`` or
  ``--resume`` of a held folder is refused with :class:`~poregrain.errors.RunFolderBusyError`
  naming the holder. The kernel releases the lock when its process ends, however it ends
  (``kill -9``, a reboot), so a lock file that still names a holder but can be locked is
  stale: it is taken over, and that is said in one line. The lock file is removed when the
  run ends.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import shutil
import socket
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

from .config import Config
from .config.legacy import OLD_KINDS, OLD_SUFFIXES, SIDES
from .config.schema import defaults, kind_keys
from .errors import ConfigError, RunFolderBusyError, StorageError

RUN_FILES = ("config.toml", "output.h5", "summary.json")

#: The lock file a run holds in its folder (:func:`hold_run_folder`).
LOCK_FILE = "run.lock"

#: Configuration keys left out of the fingerprint: they may change between the legs of one
#: run (``--resume DIR --set run.duration=...`` extends a run; a requeued job may get
#: another wall-time limit) without changing the physics or the schedule of the output.
RESUMABLE_KEYS: tuple[str, ...] = (
    "run.duration",
    "run.wall_time_limit",
    "run.checkpoint_interval",
    "run.progress",
    "run.steady_from",
    "layer.packing_cache",
)


def _flatten(config: Any) -> dict[str, Any]:
    """``{"section.key": value}``, sub-tables as ``"section.table.key"``."""
    data = config.to_dict() if hasattr(config, "to_dict") else config

    def walk(prefix: str, table: dict) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key, value in table.items():
            if isinstance(value, dict):
                out.update(walk(f"{prefix}{key}.", value))
            else:
                out[f"{prefix}{key}"] = value
        return out

    return {
        k: v for s, t in data.items() if isinstance(t, dict) for k, v in walk(f"{s}.", t).items()
    }


def upgrade_flat(flat: dict[str, Any]) -> dict[str, Any]:
    """A flat configuration of the old form with its boundary keys in the new form:
    ``fluid.bottom = "partial"``, ``fluid.bottom_permeability`` … →
    ``fluid.bottom.kind = "partially_drained"``, ``fluid.bottom.permeability`` …"""
    out = dict(flat)
    for side in SIDES:
        old = out.pop(f"fluid.{side}", None)
        values = {w: out.pop(f"fluid.{side}_{w}", None) for w in OLD_SUFFIXES}
        if not isinstance(old, str):
            if old is not None:
                out[f"fluid.{side}"] = old
            continue
        kind = OLD_KINDS.get(old, old)
        out[f"fluid.{side}.kind"] = kind
        for key in kind_keys(kind)[1:] if kind in OLD_KINDS.values() else ():
            if values.get(key) is not None:
                out[f"fluid.{side}.{key}"] = values[key]
    return out


def fingerprinted(config: Any) -> dict[str, Any]:
    """The ``section.key → value`` items of ``config`` that its fingerprint covers."""
    return {k: v for k, v in sorted(_flatten(config).items()) if k not in RESUMABLE_KEYS}


def config_fingerprint(config: Any) -> str:
    """SHA-256 (hex) of the resolved configuration without :data:`RESUMABLE_KEYS`.

    Args:
        config: a :class:`poregrain.config.Config` or its ``to_dict()``.

    Example:
        >>> from poregrain.config import load_config
        >>> a = load_config(preset="demo")
        >>> config_fingerprint(a) == config_fingerprint(
        ...     load_config(preset="demo", overrides=["run.duration=1.0"]))
        True
        >>> config_fingerprint(a) == config_fingerprint(
        ...     load_config(preset="demo", overrides=["walls.normal_stress=1e6"]))
        False
    """
    text = json.dumps(fingerprinted(config), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def fingerprint_differences(stored: Any, requested: Any) -> list[str]:
    """``"key: stored X, requested Y"`` for each fingerprinted key that differs.

    Args:
        stored, requested: configurations, their ``to_dict()``, or already flat
            ``{"section.key": value}`` mappings (as kept in a checkpoint). A key that
            ``stored`` lacks (a checkpoint written before the key existed) compares as
            the key's schema default.
    """

    def flat(config: Any) -> dict[str, Any]:
        if isinstance(config, dict) and all("." in k for k in config):
            return {k: v for k, v in upgrade_flat(config).items() if k not in RESUMABLE_KEYS}
        return fingerprinted(config)

    a, b = flat(stored), flat(requested)
    # A key the stored configuration lacks was added to the schema after it was written;
    # new keys default to the behaviour that came before them, so it reads as its default.
    default = _flatten(defaults())
    a.update({k: default[k] for k in set(b) - set(a) if k in default})
    return [
        f"{key}: stored {a.get(key)!r}, requested {b.get(key)!r}"
        for key in sorted(set(a) | set(b))
        if a.get(key) != b.get(key)
    ]


def refuse_differences(diff: list[str], what: str, out: Path) -> None:
    if diff:
        shown = "; ".join(diff[:4]) + (f"; and {len(diff) - 4} more" if len(diff) > 4 else "")
        raise ConfigError(
            f"cannot resume {out}: the configuration differs from {what} in "
            f"{len(diff)} key{'s' if len(diff) > 1 else ''} ({shown}); only "
            f"{', '.join(RESUMABLE_KEYS)} may change on resume",
            "resume",
            str(out),
        )


def prepare_run_folder(
    out: str | os.PathLike,
    resume: bool = False,
    overwrite: bool = False,
    keep: Iterable[str] = (),
    clear: bool = True,
) -> Path:
    """Check (and with ``overwrite`` clear) the run folder ``out`` before a run.

    A fresh run needs a missing or empty folder; ``overwrite`` clears a folder that holds a
    poregrain run (any of ``config.toml``, ``output.h5``, ``summary.json``,
    ``checkpoints/``) and refuses to clear anything else; ``resume`` needs the folder's
    ``config.toml``. The lock file (:data:`LOCK_FILE`) and the names in ``keep`` (the
    campaign's ``run.log`` and ``campaign_legs.json``) neither count as content nor are
    cleared. Clearing a folder another run holds is the caller's mistake: take the lock
    first (:func:`hold_run_folder`; :func:`poregrain.runner.run_case` does).
    ``clear=False`` makes every check and clears nothing (the check before the lock).

    Returns:
        ``Path(out)``.

    Raises:
        ConfigError: ``out`` is a file, or is not empty (without ``overwrite``/``resume``),
            or holds no run to resume or to overwrite.
    """
    path = Path(out)
    if resume and overwrite:
        raise ConfigError("--resume and --overwrite exclude each other", "overwrite", True)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"--out {path} is a file, not a folder", "out", str(path))
    if resume:
        if not (path / "config.toml").is_file():
            raise ConfigError(
                f"cannot resume {path}: it holds no config.toml (not a run folder)",
                "resume",
                str(path),
            )
        return path
    if not path.is_dir():
        return path
    kept = {LOCK_FILE, *keep}
    entries = sorted(p.name for p in path.iterdir() if p.name not in kept)
    if not entries:
        return path
    shown = ", ".join(entries[:4]) + (", ..." if len(entries) > 4 else "")
    if not overwrite:
        raise ConfigError(
            f"run folder {path} is not empty ({shown}); use --overwrite to replace it, "
            f"--resume {path} to continue it, or another --out",
            "out",
            str(path),
        )
    if not any((path / name).exists() for name in (*RUN_FILES, "checkpoints")):
        raise ConfigError(
            f"not clearing {path}: it holds files ({shown}) but no poregrain run "
            "(config.toml, output.h5, summary.json or checkpoints/); choose another --out",
            "out",
            str(path),
        )
    if not clear:
        return path
    for entry in path.iterdir():
        if entry.name in kept:
            continue
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry)
        else:
            entry.unlink()
    return path


#: how long a run refused by a held lock waits for the holder's record to appear [s]
HOLDER_GRACE_S = 2.0


def _read_holder(fd: int) -> dict[str, Any]:
    """What a lock file says of its holder (empty if nothing, or not readable)."""
    try:
        text = os.pread(fd, 4096, 0).decode("utf-8", errors="replace").strip()
        holder = json.loads(text) if text else {}
    except (OSError, ValueError):
        return {}
    return holder if isinstance(holder, dict) else {}


def describe_holder(holder: dict[str, Any]) -> str:
    """``PID <pid> on <host> (started <UTC ISO time>)`` from a lock file's record."""
    if not holder:
        return "another process (its lock file names no holder)"
    return (
        f"PID {holder.get('pid', '?')} on {holder.get('host', '?')} "
        f"(started {holder.get('started', '?')})"
    )


class RunFolderLock:
    """The hold of this process on a run folder (:func:`acquire_run_folder`).

    Attributes:
        folder: the run folder.
        path: its lock file.
        holder: the record written into the lock file (``host``, ``pid``, ``started``).
        took_over: the record of a stale holder this lock replaced, else None.
    """

    def __init__(
        self, folder: Path, fd: int, holder: dict[str, Any], took_over: dict | None
    ) -> None:
        self.folder = folder
        self.path = folder / LOCK_FILE
        self.holder = holder
        self.took_over = took_over
        self.thread = threading.get_ident()
        self._fd: int | None = fd

    @property
    def held(self) -> bool:
        return self._fd is not None

    def release(self) -> None:
        """Remove the lock file and release the lock (idempotent). The file is removed while
        the lock is still held, so that a process waiting on the old file finds it gone
        (:func:`acquire_run_folder` checks) instead of sharing the folder."""
        fd, self._fd = self._fd, None
        if fd is None:
            return
        try:
            with contextlib.suppress(OSError):
                if _same_file(fd, self.path):
                    self.path.unlink()
        finally:
            os.close(fd)

    def __repr__(self) -> str:
        state = "held" if self.held else "released"
        return f"RunFolderLock({str(self.folder)!r}, {state})"


def _same_file(fd: int, path: Path) -> bool:
    try:
        a, b = os.fstat(fd), os.stat(path)
    except OSError:
        return False
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


def _reason(err: OSError) -> str:
    return err.strerror or str(err)


def acquire_run_folder(
    out: str | os.PathLike, say: Callable[[str], None] | None = None
) -> RunFolderLock:
    """Create the run folder ``out`` if needed and take its lock, or refuse.

    The lock is an exclusive, non-blocking ``fcntl.flock`` on ``out/run.lock``, which then
    holds ``{"host", "pid", "started"}`` (JSON; ``started`` in UTC). The kernel releases a
    flock when its process ends, however it ends; a lock file that names a holder but can be
    locked is therefore stale (``kill -9``, a reboot): it is taken over, and ``say`` is told
    so in one line.

    Returns:
        The :class:`RunFolderLock`; :meth:`RunFolderLock.release` ends the hold.

    Raises:
        RunFolderBusyError: another process holds the folder (the message names it).
        StorageError: the folder or its lock file cannot be created or written (a read-only
            folder, a full disk, a file system without locks).
    """
    say = say or (lambda text: None)
    folder = Path(out)
    lock_path = folder / LOCK_FILE
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise ConfigError(
            f"--out {folder} is not a folder (it, or a folder above it, is a file)",
            "out",
            str(folder),
        ) from None
    except OSError as err:
        raise StorageError(
            f"cannot create the run folder {folder}: {_reason(err)}", folder
        ) from err
    for _ in range(20):  # another run removed the file between our open and our lock: again
        try:
            fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as err:
            raise StorageError(
                f"cannot create the lock file {lock_path}: {_reason(err)}", lock_path
            ) from err
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _read_holder(fd)
            # the holder writes its record just after it locks (and truncates first): a
            # moment's wait names it rather than "no holder"
            grace = time.monotonic() + HOLDER_GRACE_S
            while not holder and time.monotonic() < grace:
                time.sleep(0.02)
                holder = _read_holder(fd)
            os.close(fd)
            raise RunFolderBusyError(
                f"run folder {folder} is in use by {describe_holder(holder)}: one run writes "
                "a folder at a time; wait for that run to end or stop it, or choose another "
                "--out",
                str(folder),
                holder,
            ) from None
        except OSError as err:
            os.close(fd)
            raise StorageError(
                f"cannot lock {lock_path}: {_reason(err)} (the file system must support flock)",
                lock_path,
            ) from err
        if _same_file(fd, lock_path):
            break
        os.close(fd)
    else:  # pragma: no cover - a lock file replaced twenty times in a row
        raise StorageError(f"cannot lock {lock_path}: the file keeps being replaced", lock_path)
    previous = _read_holder(fd)
    holder = {
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, (json.dumps(holder) + "\n").encode(), 0)
        os.fsync(fd)
    except OSError as err:
        os.close(fd)
        raise StorageError(f"cannot write the lock file {lock_path}: {_reason(err)}") from err
    if previous:
        say(f"{folder}: taking over the lock of {describe_holder(previous)}: its process is gone")
    return RunFolderLock(folder, fd, holder, previous or None)


_HELD: dict[str, RunFolderLock] = {}


@contextlib.contextmanager
def hold_run_folder(
    out: str | os.PathLike, say: Callable[[str], None] | None = None
) -> Iterator[RunFolderLock]:
    """Hold the run folder ``out`` for the ``with`` block (:func:`acquire_run_folder`).

    Re-entrant within one thread: a block inside another one on the same folder (the
    campaign's worker holds the folder around :func:`poregrain.runner.run_case`) uses the
    lock already held.

    Example:
        >>> import tempfile
        >>> folder = tempfile.mkdtemp()
        >>> with hold_run_folder(folder) as lock:
        ...     (lock.path.name, lock.holder["pid"] == os.getpid())
        ('run.lock', True)
        >>> lock.held, lock.path.exists()
        (False, False)
    """
    key = os.path.realpath(out)
    held = _HELD.get(key)
    if held is not None and held.held and held.thread == threading.get_ident():
        yield held
        return
    lock = acquire_run_folder(out, say)
    _HELD[key] = lock
    try:
        yield lock
    finally:
        if _HELD.get(key) is lock:
            del _HELD[key]
        lock.release()


#: the stop reasons of a run that ended as configured: at ``run.duration``, or by one of its
#: configured stop criteria (``loading.stop_velocity``'s runaway); a resume, a sweep or a
#: campaign leaves such a run as it is
ENDED = frozenset({"stop_time", "criterion"})


def finished_summary(out: Path, config: Config) -> dict | None:
    """The summary of a run in ``out`` that ended as configured (:data:`ENDED`: it reached
    ``config``'s duration, or a stop criterion ended it), else None."""
    from .schedules import time_reached

    try:
        summary = json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(summary, dict) or summary.get("stop_reason") not in ENDED:
        return None
    if summary["stop_reason"] == "criterion":
        return summary
    reached = summary.get("simulated_time")
    if not isinstance(reached, int | float):
        return None
    return summary if time_reached(float(reached), float(config["run"]["duration"])) else None


def resume_point(
    out: Path, config: Config, say: Callable[[str], None]
) -> tuple[bool | Path, dict[str, Any]]:
    """The checkpoint file to resume from (False: none) and its metadata, after checking
    its configuration fingerprint against ``config``."""
    from .write.checkpoint import list_checkpoints, load_latest

    directory = out / "checkpoints"
    if not list_checkpoints(directory):
        say(f"no checkpoint in {directory}: starting the run from the beginning")
        return False, {}
    loaded = load_latest(directory)
    meta = loaded.payload.get("metadata")
    meta = dict(meta) if isinstance(meta, dict) else {}
    meta["operations"] = [op.get("type") for op in loaded.payload["operations"]]
    if "config_fingerprint" not in meta:
        say(
            f"warning: {loaded.path.name} carries no configuration fingerprint (written by an "
            "older poregrain): its configuration cannot be checked"
        )
        return loaded.path, meta
    if meta["config_fingerprint"] != config_fingerprint(config):
        stored = dict(meta.get("config") or {})
        diff = fingerprint_differences(stored, config)
        # an older checkpoint (old-form keys, or keys added since) may match key by key
        if diff or not stored:
            refuse_differences(
                diff or ["(fingerprint differs; keys unknown)"],
                f"checkpoint {loaded.path.name}",
                out,
            )
    return loaded.path, meta


def record_provenance(h5: Path, provenance: dict[str, Any], say: Callable[[str], None]) -> None:
    """Store ``provenance`` as root attributes of ``h5`` (``provenance``: JSON text, and
    ``numba_threads``, ``git_describe`` when known)."""
    if not h5.exists():
        return
    try:
        from .write.hdf5 import _h5py

        with _h5py().File(h5, "a") as f:
            f.attrs["provenance"] = json.dumps(provenance, sort_keys=True, default=str)
            if provenance.get("numba_threads") is not None:
                f.attrs["numba_threads"] = int(provenance["numba_threads"])
            if provenance.get("git_describe"):
                f.attrs["git_describe"] = str(provenance["git_describe"])
    except Exception as err:  # never lose a run over its provenance
        say(f"warning: could not record provenance in {h5}: {err}")
