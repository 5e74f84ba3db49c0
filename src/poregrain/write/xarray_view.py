"""Labelled views of a run's output as :class:`xarray.Dataset` objects.

``open_run`` gives the time series, lazily (dask arrays of :data:`ROWS_PER_CHUNK` rows), on a
``time`` coordinate that is a duration since the run's start (``timedelta64[ns]``, encoded
as CF ``units = "seconds"``, so xarray writes and reads it back as a duration), with the
exact simulated time in seconds beside it (``time_seconds``); ``open_fields`` gives the
snapshots, lazily (dask arrays, one chunk per snapshot): fluid fields on ``(time, y, x)``
and grain arrays on ``(time, grain)``, ``time`` in seconds [s]. Every variable carries
``units`` and ``long_name`` attrs, and the dataset attrs carry the run's metadata (version,
seed, dt [s], the resolved configuration as JSON).

``output.h5`` is itself a netCDF-4/CF file: without poregrain,
``xarray.open_dataset("runs/demo/output.h5", chunks={})`` opens the time series and the fluid
fields (dims ``time``, ``snapshot_time``, ``y``, ``x``), and
``xarray.open_dataset(path, group="snapshots/000003")`` one snapshot's grains and contacts.

Example:
    >>> from poregrain.write.xarray_view import open_run  # doctest: +SKIP
    >>> run = open_run("runs/demo")                        # doctest: +SKIP
    >>> run.friction.sel(time=slice("250ms", None)).mean()  # doctest: +SKIP
"""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np

from poregrain.write.output_layout import (
    GRID_FIELDS,
    LONG_NAMES,
    SNAPSHOT_DIM,
    UNITS,
    _first_dim,
    _h5py,
    _plain_attrs,
)
from poregrain.write.readers import find_output, open_for_reading, read_metadata
from poregrain.write.upgrade import is_format_1, series_group

__all__ = ["ROWS_PER_CHUNK", "open_fields", "open_run"]

#: Rows of the time series per dask chunk of :func:`open_run` (a scalar column: 512 KiB).
ROWS_PER_CHUNK = 65536

_GRAIN_FIELDS = ("radius", "omega", "group", "contact_stress")
_VECTOR_FIELDS = ("position", "velocity")
_CONTACT_FIELDS = ("contact_normal_force", "contact_tangential_force")


def _attrs(name: str, stored: dict[str, Any] | None = None) -> dict[str, str]:
    stored = stored or {}
    return {
        "units": str(stored.get("units", UNITS.get(name, ""))),
        "long_name": str(stored.get("long_name", LONG_NAMES.get(name, name))),
    }


def _dataset_attrs(path: str | os.PathLike) -> dict[str, Any]:
    meta = read_metadata(path)
    attrs: dict[str, Any] = {"source": str(find_output(path))}
    for key in ("poregrain_version", "format", "created", "box_length"):
        if meta.get(key) is not None:
            attrs[key] = meta[key]
    if meta.get("seed") is not None:
        attrs["seed"] = int(meta["seed"])
    if meta.get("dt") is not None:
        attrs["dt"] = float(meta["dt"])
    attrs["config"] = json.dumps(meta.get("config", {}), sort_keys=True)
    return attrs


class _Column:
    """One time-series variable as an array that dask reads in slices; each read opens and
    closes the file, so a lazy dataset holds no file handle."""

    def __init__(self, path: str, name: str, shape: tuple[int, ...], dtype: Any) -> None:
        self.path, self.name = path, name
        self.shape, self.dtype, self.ndim = shape, np.dtype(dtype), len(shape)

    def __getitem__(self, key: Any) -> np.ndarray:
        with open_for_reading(self.path) as f:
            return np.asarray(f[self.name][key], dtype=self.dtype)


def _duration(seconds: np.ndarray) -> np.ndarray:
    """Seconds [float] as ``timedelta64[ns]`` (rounded to the nanosecond)."""
    return np.round(np.asarray(seconds, dtype=float) * 1e9).astype("timedelta64[ns]")


def open_run(directory: str | os.PathLike) -> Any:
    """The run's time series as a lazy :class:`xarray.Dataset` on a ``time`` coordinate.

    Only the times and the variables' shapes are read here; every variable is a dask array
    of :data:`ROWS_PER_CHUNK` rows, read (opening and closing the file) when computed, so a
    long run does not have to fit in memory and a running simulation's file can be opened.

    Args:
        directory: run folder holding ``output.h5`` (or the file itself).

    Returns:
        Dataset on the dimension ``time``: the coordinate ``time`` is the simulated time as a
        duration since the run's start (``timedelta64[ns]``; ``encoding["units"] =
        "seconds"``, so ``to_netcdf`` stores CF seconds that xarray decodes as a duration
        again; select with ``sel(time=slice("250ms", None))``), the coordinate
        ``time_seconds`` the same times in seconds [s], exactly as stored; variable
        ``iteration`` and one variable per stored diagnostic (``friction``, ``porosity``,
        ``pressure_mean`` [Pa], ...), each with ``units``/``long_name`` attrs. Array
        outputs get extra dims ``<name>_dim_k``.
    """
    import dask.array as da
    import xarray as xr

    _h5py()
    path = find_output(directory)
    data_vars: dict[str, Any] = {}
    with open_for_reading(path) as f:
        group, names = series_group(f)
        seconds = np.asarray(group["time"][()], dtype=float) if "time" in names else np.zeros(0)
        time_attrs = _attrs("time", _plain_attrs(group["time"]) if "time" in names else None)
        rows = len(seconds)
        order = [n for n in ("iteration",) if n in names]
        order += [n for n in names if n not in order and n != "time"]
        for name in order:
            stored = group[name]
            shape = (rows, *stored.shape[1:])
            where = stored.name  # the path in the file (format 1: /timeseries/<name>)
            column = _Column(str(path), where, shape, stored.dtype)
            chunks = (max(1, min(rows, ROWS_PER_CHUNK)), *stored.shape[1:])
            array = da.from_array(column, chunks=chunks, name=False, asarray=False, lock=False)
            dims = ("time", *(f"{name}_dim_{k}" for k in range(stored.ndim - 1)))
            data_vars[name] = xr.Variable(dims, array, attrs=_attrs(name, _plain_attrs(stored)))
    time = xr.Variable(
        "time", _duration(seconds), attrs={"long_name": "simulated time since the run's start"}
    )
    time.encoding = {"units": "seconds", "dtype": "float64"}
    coords = {
        "time": time,
        "time_seconds": xr.Variable("time", seconds, attrs=time_attrs),
    }
    return xr.Dataset(data_vars, coords=coords, attrs=_dataset_attrs(directory))


def _load(
    path: str,
    snapshot: str,
    name: str,
    row: int | None,
    shape: tuple[int, ...],
    fill: Any,
    dtype: Any,
) -> np.ndarray:
    """Read one snapshot's field (group ``/snapshots/<snapshot>`` or, with ``row``, row
    ``row`` of the root variable), padded with ``fill`` to ``shape``; the file is opened
    and closed for each call, so a lazy dataset holds no file handle."""
    with open_for_reading(path) as f:
        data = f[name][row] if row is not None else f["snapshots"][snapshot][name][()]
    if data.shape == shape:
        return data.astype(dtype, copy=False)
    out = np.full(shape, fill, dtype=dtype)
    out[tuple(slice(0, n) for n in data.shape)] = data
    return out


def _lazy(
    path: str,
    names: list[str],
    field: str,
    shapes: list[tuple[int, ...]],
    dtype: Any,
    rows: list[int | None],
) -> Any:
    """A dask array (snapshot, *max shape) of one field, one chunk per snapshot; shorter
    arrays are padded with NaN (floats) or -1 (integers)."""
    import dask
    import dask.array as da

    shape = tuple(int(n) for n in np.max(np.array(shapes, dtype=np.int64), axis=0))
    fill = -1 if np.issubdtype(dtype, np.integer) else np.nan
    dtype = np.dtype(dtype)
    load = dask.delayed(_load, pure=True)
    parts = [
        da.from_delayed(load(path, n, field, r, shape, fill, dtype), shape, dtype=dtype)
        for n, r in zip(names, rows)
    ]
    return da.stack(parts)


def open_fields(directory: str | os.PathLike) -> Any:
    """The run's snapshots as a lazy (dask-backed) :class:`xarray.Dataset`.

    Nothing but the snapshot times, wall lines and grid coordinates is read here; every
    field is a dask array with one chunk per snapshot, read when computed (``.values``,
    ``.compute()``, ``.load()``, plotting).

    Args:
        directory: run folder holding ``output.h5`` (or the file itself).

    Returns:
        Dataset on dims ``time`` (snapshot times [s]), and where present:

        * ``pressure`` [Pa], ``porosity_field`` [1] on ``(time, y, x)``, with coordinate
            ``x`` [m] and ``y`` [m] (the first snapshot's grid); if the grid's y moves with
            the walls, the exact node heights are in the coordinate ``grid_y (time, y)``;
        * grain arrays ``radius`` [m], ``omega`` [rad/s], ``group``, ``contact_stress``
            [Pa], ``position_x``, ``position_y`` [m], ``velocity_x``, ``velocity_y`` [m/s]
            on ``(time, grain)`` (padded with NaN/-1 if the grain count changes);
        * contacts ``contact_pairs (time, contact, end)`` (-1 padded),
            ``contact_normal_force``, ``contact_tangential_force`` [N] on ``(time, contact)``
            (NaN padded, as the number of contacts changes between snapshots);
        * ``iteration``, ``y_bottom``, ``y_top`` [m] on ``time``.

        Empty (no variables) if the run stored no snapshots.
    """
    import xarray as xr

    _h5py()
    path = find_output(directory)
    data_vars: dict[str, Any] = {}
    with open_for_reading(path) as f:
        snaps = f.get("snapshots")
        names = sorted(snaps) if snaps is not None else []
        groups = [snaps[n] for n in names]
        times = np.array([g.attrs["time"] for g in groups], dtype=float)
        data_vars["iteration"] = (
            "time",
            np.array([g.attrs["iteration"] for g in groups], np.int64),
        )
        data_vars["snapshot"] = ("time", np.array([int(n) for n in names], np.int64))
        for key in ("y_bottom", "y_top"):
            if groups and all(key in g.attrs for g in groups):
                values = np.array([g.attrs[key] for g in groups], float)
                data_vars[key] = xr.Variable("time", values, attrs=_attrs(key))
        coords: dict[str, Any] = {"time": xr.Variable("time", times, attrs=_attrs("time"))}
        at_root = (
            bool(groups)
            and not is_format_1(f)
            and SNAPSHOT_DIM in f
            and len(f[SNAPSHOT_DIM]) >= len(groups)
        )

        def root_var(name: str) -> bool:
            return at_root and name in f and _first_dim(f[name]) == SNAPSHOT_DIM

        def lazy(name: str) -> tuple[Any, dict[str, str]] | None:
            """(dask array, attrs) of a field stored for every snapshot, else None."""
            if not groups:
                return None
            if root_var(name):
                ds = f[name]
                shapes = [ds.shape[1:]] * len(groups)
                rows: list[int | None] = list(range(len(groups)))
            elif all(name in g for g in groups):
                ds = groups[0][name]
                shapes = [g[name].shape for g in groups]
                rows = [None] * len(groups)
            else:
                return None
            attrs = _attrs(name, _plain_attrs(ds))
            return _lazy(str(path), names, name, shapes, ds.dtype, rows), attrs

        def small(name: str) -> list[np.ndarray] | None:  # grid coordinates, read now
            if root_var(name):
                return list(f[name][: len(groups)])
            if name == "grid_x" and root_var("grid_y") and "x" in f:
                return [f["x"][()]] * len(groups)
            if not groups or not all(name in g for g in groups):
                return None
            return [g[name][()] for g in groups]

        for name in GRID_FIELDS:
            found = lazy(name)
            if found is not None:
                data_vars[name] = xr.Variable(("time", "y", "x"), found[0], found[1])
        grid_x, grid_y = small("grid_x"), small("grid_y")
        if grid_x is not None and grid_y is not None and any(n in data_vars for n in GRID_FIELDS):
            coords["x"] = xr.Variable("x", grid_x[0], _attrs("grid_x"))
            coords["y"] = xr.Variable("y", grid_y[0], _attrs("grid_y"))
            stacked_y = np.stack(grid_y)
            if not np.all(stacked_y == stacked_y[0]):
                coords["grid_y"] = xr.Variable(("time", "y"), stacked_y, _attrs("grid_y"))

        for name in _GRAIN_FIELDS:
            found = lazy(name)
            if found is not None:
                data_vars[name] = xr.Variable(("time", "grain"), *found)
        for name in _VECTOR_FIELDS:
            found = lazy(name)
            if found is not None:
                for k, axis in enumerate("xy"):
                    attrs = dict(found[1])
                    attrs["long_name"] += f", {axis} component"
                    data_vars[f"{name}_{axis}"] = xr.Variable(
                        ("time", "grain"), found[0][..., k], attrs
                    )
        found = lazy("contact_pairs")
        if found is not None:
            data_vars["contact_pairs"] = xr.Variable(("time", "contact", "end"), *found)
        for name in _CONTACT_FIELDS:
            found = lazy(name)
            if found is not None:
                data_vars[name] = xr.Variable(("time", "contact"), *found)
    return xr.Dataset(data_vars, coords=coords, attrs=_dataset_attrs(directory))
