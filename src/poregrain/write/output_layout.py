"""The layout of poregrain's output file (format ``poregrain-output-2``): names and units.

The names, units and long names of every variable, the dimensions, and the netCDF-4
helpers that make and read HDF5 dimension scales; shared by the writer
(:mod:`poregrain.write.hdf5`), the readers (:mod:`poregrain.write.readers`), the xarray
view and ``summary.json``. The layout itself is described in :mod:`poregrain.write.hdf5`
and ``docs/output.md``. h5py is imported only when a helper that needs it is called.

Example:
    >>> UNITS["shear_stress"], FORMAT
    ('Pa', 'poregrain-output-2')
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = [
    "CONVENTIONS",
    "DEFAULT_FILENAME",
    "FORMAT",
    "GRID_FIELDS",
    "LONG_NAMES",
    "NETCDF_DIM_ONLY",
    "RESERVED_NAMES",
    "SNAPSHOT_DIM",
    "TIME_DIM",
    "UNITS",
]

DEFAULT_FILENAME = "output.h5"
FORMAT = "poregrain-output-2"
CONVENTIONS = "CF-1.8"
#: Name of the unlimited dimension (and coordinate) of the time series rows.
TIME_DIM = "time"
#: Name of the unlimited dimension (and coordinate) of the snapshots.
SNAPSHOT_DIM = "snapshot_time"
#: Snapshot fields stored at the root on (snapshot_time, y, x).
GRID_FIELDS = ("pressure", "porosity_field")
_GRAIN_NAMES = ("position", "radius", "velocity", "omega", "group", "contact_stress")
_CONTACT_NAMES = ("contact_pairs", "contact_normal_force", "contact_tangential_force")
#: Root names the snapshots use; a time-series output of one of these names is skipped.
RESERVED_NAMES = frozenset(
    {SNAPSHOT_DIM, "snapshot_iteration", "y_bottom", "y_top", "x", "y", "grid_y", "snapshots"}
    | set(GRID_FIELDS)
)
#: ``NAME`` attribute netCDF-4 gives a dimension that has no coordinate variable.
NETCDF_DIM_ONLY = "This is a netCDF dimension but not a netCDF variable."
_SCALE_ATTRS = frozenset(
    {"CLASS", "NAME", "REFERENCE_LIST", "DIMENSION_LIST", "_Netcdf4Dimid", "_Netcdf4Coordinates"}
)

#: SI unit of every quantity the model reports (diagnostics and snapshot fields).
UNITS: dict[str, str] = {
    "time": "s",
    "iteration": "1",
    "porosity": "1",
    "wall_height": "m",
    "shear_stress": "Pa",
    "normal_stress": "Pa",
    "friction": "1",
    "coordination": "1",
    "kinetic_energy": "J",
    "energy_elastic": "J",
    "work_contacts": "J",
    "work_fluid": "J",
    "work_gravity": "J",
    "work_drag": "J",
    "work_walls": "J",
    "dissipation_damping": "J",
    "dissipation_friction": "J",
    "work_tangential_stiffness": "J",
    "energy_closure": "J",
    "energy_residual": "J",
    "energy_fluid": "J",
    "work_fluid_forcing": "J",
    "work_fluid_storage": "J",
    "dissipation_darcy": "J",
    "work_fluid_boundary": "J",
    "work_fluid_cavitation": "J",
    "work_fluid_walls": "J",
    "energy_fluid_residual": "J",
    "energy_coupling_residual": "J",
    "top_velocity": "m/s",
    "top_travel": "m",
    "load_point": "m",
    "drive_stress": "Pa",
    "normal_load": "Pa",
    "fluid_shear_stress": "Pa",
    "pressure_mean": "Pa",
    "pressure_centre": "Pa",
    "pressure_min": "Pa",
    "pressure_max": "Pa",
    "porosity_rate": "1/s",
    "grid_porosity": "1",
    "snapshot_time": "s",
    "snapshot_iteration": "1",
    "x": "m",
    "y": "m",
    "position": "m",
    "radius": "m",
    "velocity": "m/s",
    "omega": "rad/s",
    "group": "1",
    "contact_stress": "Pa",
    "contact_pairs": "1",
    "contact_normal_force": "N",
    "contact_tangential_force": "N",
    "pressure": "Pa",
    "porosity_field": "1",
    "grid_x": "m",
    "grid_y": "m",
    "box_length": "m",
    "y_bottom": "m",
    "y_top": "m",
}

#: Human-readable names (used as ``long_name`` attrs and plot labels).
LONG_NAMES: dict[str, str] = {
    "time": "simulated time",
    "iteration": "time step number",
    "porosity": "mean porosity Φ̄",
    "wall_height": "distance between wall lines",
    "shear_stress": "shear stress on the top wall τ",
    "normal_stress": "normal stress on the top wall σ_n",
    "friction": "apparent friction μ_a = τ/σ_n",
    "coordination": "mean coordination number",
    "kinetic_energy": "kinetic energy of the free grains",
    "energy_elastic": "elastic energy in the contacts (energy audit)",
    "work_contacts": "work of the contact forces on the free grains since the start (audit)",
    "work_fluid": "work of the fluid forces on the free grains since the start (audit)",
    "work_gravity": "work of the body force on the free grains since the start (audit)",
    "work_drag": "work of the preparation drag since the start (audit)",
    "work_walls": "work the walls put into the contacts since the start (audit)",
    "dissipation_damping": "energy dissipated by contact damping since the start (audit)",
    "dissipation_friction": "energy dissipated by contact sliding since the start (audit)",
    "work_tangential_stiffness": "energy the tangential springs gained as their stiffness "
    "changed (audit)",
    "energy_closure": "kinetic energy change minus the works on the grains (audit; round-off)",
    "energy_residual": "energy created by the scheme since the start (audit; docs/physics.md)",
    "energy_fluid": "stored compression energy of the pore fluid, ½ Σ βΦP²V (audit)",
    "work_fluid_forcing": "work of the compaction forcing on the fluid since the start (audit)",
    "work_fluid_storage": "change of the fluid's stored energy by porosity and cell volume at "
    "fixed pressure (audit)",
    "dissipation_darcy": "energy dissipated by Darcy flow since the start (audit)",
    "work_fluid_boundary": "work of the fluid boundaries since the start (audit)",
    "work_fluid_cavitation": "change of the fluid's stored energy by the cavitation floor (audit)",
    "work_fluid_walls": "work of the fluid forces on the walls since the start (audit)",
    "energy_fluid_residual": "energy created by the fluid solve since the start (audit)",
    "energy_coupling_residual": "energy created by the grain-fluid coupling since the start "
    "(audit; docs/physics.md)",
    "top_velocity": "x velocity of the top wall (loading protocols)",
    "top_travel": "x travel of the top wall",
    "load_point": "x of the spring-slider's load point",
    "drive_stress": "driving shear stress of the loading (spring or imposed stress)",
    "normal_load": "imposed normal stress on the top wall",
    "fluid_shear_stress": "shear stress of the pore fluid on the top wall's grains, −F_x/(L_x h) "
    "(adjoint grain force; not in μ_a)",
    "pressure_mean": "mean excess pore pressure P̄",
    "pressure_centre": "mean excess pore pressure of the grid's centre row",
    "pressure_min": "minimum excess pore pressure",
    "pressure_max": "maximum excess pore pressure",
    "porosity_rate": "rate of change of mean porosity dΦ̄/dt",
    "grid_porosity": "mean porosity on the fluid grid",
    "snapshot_time": "simulated time of the snapshot",
    "snapshot_iteration": "time step number of the snapshot",
    "x": "x of fluid grid nodes",
    "y": "y of fluid grid node rows at the first snapshot (each snapshot's: grid_y)",
    "y_bottom": "y of the bottom wall line",
    "y_top": "y of the top wall line",
    "position": "grain centre (x, y)",
    "radius": "grain radius",
    "velocity": "grain velocity (u, v)",
    "omega": "grain angular velocity",
    "group": "grain group (0 free, 1 bottom wall, 2 top wall)",
    "contact_stress": "contact-borne mean normal stress of the grain",
    "contact_pairs": "indices of the two grains in contact",
    "contact_normal_force": "normal contact force",
    "contact_tangential_force": "tangential contact force",
    "pressure": "excess pore pressure",
    "porosity_field": "porosity on the fluid grid",
    "grid_x": "x of fluid grid nodes",
    "grid_y": "y of fluid grid nodes",
    "box_length": "periodic length of the layer L_x",
}

_SNAPSHOT_ATTRS = ("time", "box_length", "y_bottom", "y_top")


def _h5py():  # imported here only, so ``import poregrain`` stays light (style rule 8)
    import h5py

    return h5py


# ---------------------------------------------------------------------- netCDF-4 helpers
def _scale(
    group: Any,
    name: str,
    data: Any = None,
    *,
    size: int = 0,
    unlimited: bool = False,
    dtype: Any = np.float64,
    attrs: Mapping[str, Any] | None = None,
) -> Any:
    """A netCDF-4 dimension in ``group``: an HDF5 dimension scale named ``name``.

    With ``data`` (or ``dtype`` and ``unlimited``) it is a coordinate variable; with
    ``data=None`` and ``attrs=None`` it is a dimension without a variable (netCDF's
    marker ``NAME``). A zero-length dimension is made unlimited (netCDF-4 has no fixed
    dimension of length 0).
    """
    if name in group:
        return group[name]
    if data is not None:
        data = np.asarray(data)
        size, dtype = len(data), data.dtype
    unlimited = unlimited or size == 0
    kwargs: dict[str, Any] = {"maxshape": (None,)} if unlimited else {}
    if unlimited:
        kwargs["chunks"] = (1024,)
    ds = group.create_dataset(name, shape=(size,), dtype=dtype, **kwargs)
    if data is not None and size:
        ds[...] = data
    if data is None and attrs is None:
        ds.make_scale(f"{NETCDF_DIM_ONLY}{size:10d}")
    else:
        ds.make_scale(name)
    for key, value in (attrs or {}).items():
        ds.attrs[key] = value
    return ds


def _attach(dataset: Any, scales: list[Any]) -> None:
    """Attach one dimension scale per axis of ``dataset`` (netCDF's variable dims)."""
    for axis, scale in enumerate(scales):
        dataset.dims[axis].attach_scale(scale)


def _is_dimension_only(dataset: Any) -> bool:
    """Whether a dataset is a netCDF dimension without a variable (not data)."""
    name = dataset.attrs.get("NAME", b"")
    name = name.decode() if isinstance(name, bytes) else str(name)
    return name.startswith(NETCDF_DIM_ONLY)


def _first_dim(dataset: Any) -> str | None:
    """Name of the dimension scale attached to axis 0, or ``None``."""
    if dataset.ndim == 0 or "DIMENSION_LIST" not in dataset.attrs:
        return None
    scales = dataset.dims[0]
    if len(scales) == 0:
        return None
    return scales[0].name.rsplit("/", 1)[-1]


def _series_names(file: Any) -> list[str]:
    """Names of the root variables on the ``time`` dimension (``time`` first)."""
    h5py = _h5py()
    if TIME_DIM not in file:
        return []
    names = [TIME_DIM]
    for name, obj in file.items():
        if name != TIME_DIM and isinstance(obj, h5py.Dataset) and _first_dim(obj) == TIME_DIM:
            names.append(name)
    return names


def _snapshot_names(file: Any) -> list[str]:
    """Names of the root variables on the ``snapshot_time`` dimension."""
    h5py = _h5py()
    if SNAPSHOT_DIM not in file:
        return []
    names = [SNAPSHOT_DIM]
    for name, obj in file.items():
        if name != SNAPSHOT_DIM and isinstance(obj, h5py.Dataset):
            if _first_dim(obj) == SNAPSHOT_DIM:
                names.append(name)
    return names


def _plain_attrs(dataset: Any) -> dict[str, Any]:
    """A dataset's attributes without the HDF5 dimension-scale bookkeeping."""
    return {k: _str(v) for k, v in dataset.attrs.items() if k not in _SCALE_ATTRS}


def _str(value: Any) -> Any:
    return value.decode() if isinstance(value, bytes) else value
