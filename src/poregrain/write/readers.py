"""Readers of poregrain's output file: metadata, time series and snapshots.

They read both layouts: format ``poregrain-output-2`` (netCDF-4 at the root, see
:mod:`poregrain.write.hdf5`) and the earlier ``poregrain-output-1`` (groups
``/timeseries`` and ``/snapshots``). Files are opened without HDF5 file locking, so a
running simulation's output can be read.

Example:
    >>> read_timeseries("runs/demo")["friction"]  # doctest: +SKIP
    array([...])
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from poregrain.write.output_layout import (
    DEFAULT_FILENAME,
    GRID_FIELDS,
    SNAPSHOT_DIM,
    _first_dim,
    _h5py,
    _is_dimension_only,
    _plain_attrs,
)
from poregrain.write.upgrade import series_group

__all__ = [
    "find_output",
    "open_for_reading",
    "read_metadata",
    "read_snapshot",
    "read_timeseries",
    "snapshot_indices",
]


def find_output(path: str | os.PathLike) -> Path:
    """Resolve a run folder or a file path to the HDF5 output file.

    Args:
        path: a run folder holding ``output.h5``, or the ``.h5`` file itself.

    Returns:
        The path of the HDF5 file.

    Raises:
        FileNotFoundError: if no output file is found.
    """
    path = Path(path)
    if path.is_dir():
        candidate = path / DEFAULT_FILENAME
        if candidate.exists():
            return candidate
        found = sorted(path.glob("*.h5"))
        if len(found) == 1:
            return found[0]
        raise FileNotFoundError(
            f"no {DEFAULT_FILENAME} in {path} (not a run folder, or its run has not written "
            "any output yet)"
        )
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist (expected a run folder or an .h5 file)")
    return path


def open_for_reading(path):
    """Open ``output.h5`` read-only without HDF5 file locking, so a file a running
    simulation is writing can be inspected; falls back to the default locking when this
    process already has the file open (HDF5 refuses mixed locking flags in one process)."""
    import h5py

    try:
        return h5py.File(path, "r", locking=False)
    except (OSError, TypeError):
        return h5py.File(path, "r")


def read_metadata(path: str | os.PathLike) -> dict[str, Any]:
    """Root attributes of an output file: ``config`` (dict), ``poregrain_version``,
    ``seed`` (int or None), ``dt`` [s] (or None), ``units`` (dict), ``box_length`` [m]."""
    _h5py()
    with open_for_reading(find_output(path)) as f:
        attrs = dict(f.attrs)
    meta: dict[str, Any] = {}
    for key, value in attrs.items():
        if isinstance(value, bytes):
            value = value.decode()
        if isinstance(value, np.generic):
            value = value.item()
        meta[key] = value
    meta["config"] = json.loads(meta.get("config", "{}"))
    meta["units"] = json.loads(meta.get("units", "{}"))
    if meta.get("seed", -1) == -1:
        meta["seed"] = None
    if isinstance(meta.get("dt"), float) and math.isnan(meta["dt"]):
        meta["dt"] = None
    meta.setdefault("poregrain_version", None)
    return meta


def read_timeseries(path: str | os.PathLike, with_attrs: bool = False) -> dict[str, Any]:
    """Read ``/timeseries`` into memory.

    Args:
        path: run folder or HDF5 file.
        with_attrs: also return ``{name: {"units": ..., "long_name": ...}}``.

    Returns:
        ``{name: np.ndarray}`` with ``time`` [s] and ``iteration`` first; with
        ``with_attrs`` a tuple ``(arrays, attrs)``.
    """
    _h5py()
    arrays: dict[str, np.ndarray] = {}
    attrs: dict[str, dict[str, str]] = {}
    with open_for_reading(find_output(path)) as f:
        ts, names = series_group(f)
        order = [n for n in ("time", "iteration") if n in names]
        order += [n for n in names if n not in order]
        for name in order:
            arrays[name] = ts[name][()]
            attrs[name] = _plain_attrs(ts[name])
    return (arrays, attrs) if with_attrs else arrays


def snapshot_indices(path: str | os.PathLike) -> list[int]:
    """Indices of the stored snapshots, in order."""
    _h5py()
    with open_for_reading(find_output(path)) as f:
        return sorted(int(name) for name in f.get("snapshots", {}))


def read_snapshot(path: str | os.PathLike, index: int = -1) -> dict[str, Any]:
    """Read one snapshot.

    Args:
        path: run folder or HDF5 file.
        index: snapshot index; negative counts from the last [default -1, the last].

    Returns:
        ``{field: np.ndarray}`` plus scalars ``time`` [s], ``iteration``, ``index`` and,
        when stored, ``box_length``, ``y_bottom``, ``y_top`` [m].

    Raises:
        IndexError: if there is no such snapshot.
    """
    _h5py()
    with open_for_reading(find_output(path)) as f:
        snaps = f.get("snapshots")
        names = sorted(snaps) if snaps is not None else []
        if not names:
            raise IndexError("the file holds no snapshots")
        name = names[index] if index < 0 else f"{index:06d}"
        if name not in snaps:
            raise IndexError(f"no snapshot {index}")
        group = snaps[name]
        out: dict[str, Any] = {
            key: group[key][()] for key in group if not _is_dimension_only(group[key])
        }
        for key, value in group.attrs.items():
            out[key] = value.item() if isinstance(value, np.generic) else value
        out["index"] = int(name)
        row = names.index(name)
        if SNAPSHOT_DIM in f and len(f[SNAPSHOT_DIM]) > row:  # grid fields at the root
            for key in ("grid_y", *GRID_FIELDS):
                if key in f and _first_dim(f[key]) == SNAPSHOT_DIM:
                    out[key] = f[key][row]
            if "grid_y" in out and "x" in f:
                out["grid_x"] = f["x"][()]
        if "box_length" not in out and "box_length" in f.attrs:
            out["box_length"] = float(f.attrs["box_length"])
    return out
