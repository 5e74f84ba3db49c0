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
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .config import Config
from .config.legacy import OLD_KINDS, OLD_SUFFIXES, SIDES
from .config.schema import defaults, kind_keys
from .errors import ConfigError

RUN_FILES = ("config.toml", "output.h5", "summary.json")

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
    out: str | os.PathLike, resume: bool = False, overwrite: bool = False
) -> Path:
    """Check (and with ``overwrite`` clear) the run folder ``out`` before a run.

    A fresh run needs a missing or empty folder; ``overwrite`` clears a folder that holds a
    poregrain run (any of ``config.toml``, ``output.h5``, ``summary.json``,
    ``checkpoints/``) and refuses to clear anything else; ``resume`` needs the folder's
    ``config.toml``.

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
    entries = sorted(p.name for p in path.iterdir())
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
    for entry in path.iterdir():
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry)
        else:
            entry.unlink()
    return path


def finished_summary(out: Path, config: Config) -> dict | None:
    """The summary of a run in ``out`` that reached ``config``'s duration, else None."""
    from .schedules import time_reached

    try:
        summary = json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(summary, dict) or summary.get("stop_reason") != "stop_time":
        return None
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
