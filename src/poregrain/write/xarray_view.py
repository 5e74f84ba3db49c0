"""Labelled views of a run's output as :class:`xarray.Dataset` objects.

``open_run`` gives the time series on a ``time`` coordinate [s]; ``open_fields`` gives the
snapshots: fluid fields on ``(time, y, x)`` and grain arrays on ``(time, grain)``. Every
variable carries ``units`` and ``long_name`` attrs, and the dataset attrs carry the run's
metadata (version, seed, dt [s], the resolved configuration as JSON).

Example:
    >>> from poregrain.write.xarray_view import open_run  # doctest: +SKIP
    >>> run = open_run("runs/demo")                        # doctest: +SKIP
    >>> run.friction.sel(time=slice(0.25, None)).mean()    # doctest: +SKIP
"""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np

from poregrain.write.hdf5 import (
    LONG_NAMES,
    UNITS,
    _h5py,
    find_output,
    open_for_reading,
    read_metadata,
    read_timeseries,
)

__all__ = ["open_fields", "open_run"]

_GRAIN_FIELDS = ("radius", "omega", "group", "contact_stress")
_VECTOR_FIELDS = ("position", "velocity")
_CONTACT_FIELDS = ("contact_normal_force", "contact_tangential_force")
_GRID_FIELDS = ("pressure", "porosity_field")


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


def open_run(directory: str | os.PathLike) -> Any:
    """The run's time series as an :class:`xarray.Dataset` on a ``time`` coordinate.

    Args:
        directory: run folder holding ``output.h5`` (or the file itself).

    Returns:
        Dataset with coordinate ``time`` [s], variable ``iteration`` and one variable per
        stored diagnostic (``friction``, ``porosity``, ``pressure_mean`` [Pa], ...), each
        with ``units``/``long_name`` attrs. Array outputs get extra dims ``<name>_dim_k``.
    """
    import xarray as xr

    arrays, stored = read_timeseries(directory, with_attrs=True)
    time = arrays.pop("time", np.zeros(0))
    data_vars = {}
    for name, values in arrays.items():
        dims = ("time", *(f"{name}_dim_{k}" for k in range(values.ndim - 1)))
        data_vars[name] = xr.Variable(dims, values, attrs=_attrs(name, stored.get(name)))
    coords = {"time": xr.Variable("time", time, attrs=_attrs("time", stored.get("time")))}
    return xr.Dataset(data_vars, coords=coords, attrs=_dataset_attrs(directory))


def _pad(arrays: list[np.ndarray], fill: Any) -> np.ndarray:
    """Stack arrays of different lengths along a new first axis, padding with ``fill``."""
    n = max((a.shape[0] for a in arrays), default=0)
    first = arrays[0]
    out = np.full((len(arrays), n, *first.shape[1:]), fill, dtype=np.result_type(first, fill))
    for k, a in enumerate(arrays):
        out[k, : a.shape[0]] = a
    return out


def open_fields(directory: str | os.PathLike) -> Any:
    """The run's snapshots as an :class:`xarray.Dataset`.

    Args:
        directory: run folder holding ``output.h5`` (or the file itself).

    Returns:
        Dataset on dims ``time`` (snapshot times [s]), and where present:

        * ``pressure`` [Pa], ``porosity_field`` [-] on ``(time, y, x)``, with coordinate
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
    with open_for_reading(find_output(directory)) as f:
        snaps = f.get("snapshots")
        names = sorted(snaps) if snaps is not None else []
        groups = [snaps[n] for n in names]
        times = np.array([g.attrs["time"] for g in groups], dtype=float)
        data_vars: dict[str, Any] = {
            "iteration": ("time", np.array([g.attrs["iteration"] for g in groups], np.int64)),
            "snapshot": ("time", np.array([int(n) for n in names], np.int64)),
        }
        for key in ("y_bottom", "y_top"):
            if groups and all(key in g.attrs for g in groups):
                values = np.array([g.attrs[key] for g in groups], float)
                data_vars[key] = xr.Variable("time", values, attrs=_attrs(key))
        coords: dict[str, Any] = {"time": xr.Variable("time", times, attrs=_attrs("time"))}

        def stored(name: str) -> list[np.ndarray] | None:
            if not groups or not all(name in g for g in groups):
                return None
            return [g[name][()] for g in groups]

        def field_attrs(name: str) -> dict[str, str]:
            return _attrs(name, {k: v for k, v in groups[0][name].attrs.items()})

        grid_x, grid_y = stored("grid_x"), stored("grid_y")
        for name in _GRID_FIELDS:
            values = stored(name)
            if values is None:
                continue
            data_vars[name] = xr.Variable(("time", "y", "x"), np.stack(values), field_attrs(name))
        if grid_x is not None and any(n in data_vars for n in _GRID_FIELDS):
            coords["x"] = xr.Variable("x", grid_x[0], _attrs("grid_x"))
            coords["y"] = xr.Variable("y", grid_y[0], _attrs("grid_y"))
            stacked_y = np.stack(grid_y)
            if not np.all(stacked_y == stacked_y[0]):
                coords["grid_y"] = xr.Variable(("time", "y"), stacked_y, _attrs("grid_y"))

        for name in _GRAIN_FIELDS:
            values = stored(name)
            if values is not None:
                fill = -1 if np.issubdtype(values[0].dtype, np.integer) else np.nan
                data_vars[name] = xr.Variable(
                    ("time", "grain"), _pad(values, fill), field_attrs(name)
                )
        for name in _VECTOR_FIELDS:
            values = stored(name)
            if values is not None:
                padded = _pad(values, np.nan)
                for k, axis in enumerate("xy"):
                    attrs = field_attrs(name)
                    attrs["long_name"] += f", {axis} component"
                    data_vars[f"{name}_{axis}"] = xr.Variable(
                        ("time", "grain"), padded[..., k], attrs
                    )
        pairs = stored("contact_pairs")
        if pairs is not None:
            data_vars["contact_pairs"] = xr.Variable(
                ("time", "contact", "end"), _pad(pairs, -1), field_attrs("contact_pairs")
            )
        for name in _CONTACT_FIELDS:
            values = stored(name)
            if values is not None:
                data_vars[name] = xr.Variable(
                    ("time", "contact"), _pad(values, np.nan), field_attrs(name)
                )
    return xr.Dataset(data_vars, coords=coords, attrs=_dataset_attrs(directory))
