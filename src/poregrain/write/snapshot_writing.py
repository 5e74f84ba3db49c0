"""The snapshot part of :class:`poregrain.write.hdf5.HDF5Writer`: the root variables on
``snapshot_time`` (grid fields, wall lines) and one ``/snapshots/<k:06d>`` group per snapshot
(grain and contact arrays with their netCDF dimensions). The layout is in
``poregrain.write.hdf5``'s module text and docs/output.md."""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np

from poregrain.write.output_layout import (
    _CONTACT_NAMES,
    _GRAIN_NAMES,
    _SNAPSHOT_ATTRS,
    GRID_FIELDS,
    SNAPSHOT_DIM,
    _attach,
    _scale,
)

__all__ = ["SnapshotWriting"]


class SnapshotWriting:
    """Mixin of `HDF5Writer`: writes one snapshot into the open file ``self._file``
    (uses the writer's ``compression``, ``_snapshot_vars``, ``_n_snapshots``,
    ``_check_file``, ``_var_attrs`` and ``_set_attrs``)."""

    _file: Any
    compression: Any
    _snapshot_vars: dict[str, Any]
    _n_snapshots: int
    _last_snapshot_iteration: int

    def _snapshot_variable(
        self, name: str, dims: list[Any], dtype: Any, chunks: tuple[int, ...], **attrs: Any
    ) -> Any:
        """A root variable on (snapshot_time, *dims) [created if new, NaN/-1 filled]."""
        if name in self._snapshot_vars:
            return self._snapshot_vars[name]
        f = self._file
        shape = tuple(len(d) for d in dims)
        kwargs = {}
        if self.compression and int(np.prod(shape, dtype=np.int64)) >= 1024:
            kwargs = {"compression": self.compression}
            if self.compression == "gzip":
                kwargs["compression_opts"] = 1
        floating = np.issubdtype(dtype, np.floating)
        ds = f.create_dataset(
            name,
            shape=(self._n_snapshots, *shape),
            maxshape=(None, *shape),
            dtype=dtype,
            chunks=chunks,
            fillvalue=np.nan if floating else -1,
            **kwargs,
        )
        _attach(ds, [f[SNAPSHOT_DIM], *dims])
        self._set_attrs(ds, name, **attrs)
        self._snapshot_vars[name] = ds
        return ds

    def _write_snapshot(self, time: float, iteration: int, snapshot: Mapping[str, Any]) -> None:
        self._check_file()
        f = self._file
        row = self._n_snapshots
        if SNAPSHOT_DIM not in f:
            _scale(
                f,
                SNAPSHOT_DIM,
                unlimited=True,
                attrs=self._var_attrs(SNAPSHOT_DIM, axis="T"),
            )
            self._snapshot_vars[SNAPSHOT_DIM] = f[SNAPSHOT_DIM]
        rows: dict[str, Any] = {SNAPSHOT_DIM: float(time)}
        self._snapshot_variable("snapshot_iteration", [], np.int64, (1024,))
        rows["snapshot_iteration"] = int(iteration)
        for key in ("y_bottom", "y_top"):
            if key in snapshot:
                self._snapshot_variable(key, [], np.float64, (1024,))
                rows[key] = float(snapshot[key])
        if all(k in snapshot for k in ("grid_x", "grid_y")) and any(
            k in snapshot for k in GRID_FIELDS
        ):
            gx = np.asarray(snapshot["grid_x"], dtype=float)
            gy = np.asarray(snapshot["grid_y"], dtype=float)
            x = _scale(f, "x", gx, attrs=self._var_attrs("x", axis="X"))
            y = _scale(f, "y", gy, attrs=self._var_attrs("y", axis="Y"))
            if len(x) == len(gx) and len(y) == len(gy):
                chunk = (1, len(gy))
                self._snapshot_variable("grid_y", [y], np.float64, chunk)
                rows["grid_y"] = gy
                for name in GRID_FIELDS:
                    if name in snapshot:
                        value = np.asarray(snapshot[name])
                        dtype = np.result_type(value, np.float64)
                        self._snapshot_variable(
                            name, [y, x], dtype, (1, len(gy), len(gx)), coordinates="grid_y"
                        )
                        rows[name] = value
        for name, ds in self._snapshot_vars.items():
            ds.resize(row + 1, axis=0)
            if name in rows:
                ds[row] = rows[name]

        group = f["snapshots"].create_group(f"{row:06d}")
        group.attrs["time"] = float(time)
        group.attrs["iteration"] = int(iteration)
        n_grains = len(np.asarray(snapshot["position"])) if "position" in snapshot else None
        for name, value in snapshot.items():
            if name in _SNAPSHOT_ATTRS:
                if name != "time":
                    group.attrs[name] = float(value)
                continue
            if name in rows or name == "grid_x":
                continue
            array = np.asarray(value)
            if array.dtype == object or array.dtype.kind in "OVU":
                warnings.warn(f"HDF5Writer: snapshot field {name!r} skipped", stacklevel=3)
                continue
            kwargs = {}
            if self.compression and array.size >= 1024:
                kwargs = {"compression": self.compression}
                if self.compression == "gzip":
                    kwargs["compression_opts"] = 1
            if array.ndim and array.shape[0] == 0:
                kwargs["maxshape"] = (None, *array.shape[1:])
                kwargs["chunks"] = (256, *array.shape[1:]) if array.ndim > 1 else (1024,)
            ds = group.create_dataset(name, data=array, **kwargs)
            _attach(ds, self._group_dims(group, name, array.shape, n_grains))
            self._set_attrs(ds, name)
            if name == "group":
                ds.attrs["flag_values"] = np.array([0, 1, 2], dtype=array.dtype)
                ds.attrs["flag_meanings"] = "free bottom_wall top_wall"
        if "box_length" in group.attrs and "box_length" not in f.attrs:
            f.attrs["box_length"] = group.attrs["box_length"]
        self._n_snapshots += 1
        self._last_snapshot_iteration = int(iteration)

    @staticmethod
    def _group_dims(
        group: Any, name: str, shape: tuple[int, ...], n_grains: int | None
    ) -> list[Any]:
        """netCDF dimensions of a snapshot-group array: ``grain``, ``contact``, ``xy``,
        ``end``, or ``<name>_dim_<k>``."""
        dims = []
        for axis, size in enumerate(shape):
            dim = f"{name}_dim_{axis}"
            if axis == 0 and name in _CONTACT_NAMES:
                dim = "contact"
            elif axis == 0 and (name in _GRAIN_NAMES or size == n_grains):
                dim = "grain"
            elif axis == 1 and size == 2 and name == "contact_pairs":
                dim = "end"
            elif axis == 1 and size == 2 and name in ("position", "velocity"):
                dim = "xy"
            if dim in group and len(group[dim]) != size:
                dim = f"{name}_dim_{axis}"
            dims.append(_scale(group, dim, size=size))
        return dims
