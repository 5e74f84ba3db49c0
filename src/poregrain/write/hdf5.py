"""HDF5 output: a scheduled writer of time series and snapshots, and readers.

One run writes one file (``output.h5`` by default) with this layout::

    /                         attrs: format, poregrain_version, seed, dt, config (JSON),
                                     box_length, created
    /timeseries/time          (n,) float64 [s]        resizable, one row per write
    /timeseries/iteration     (n,) int64   [-]
    /timeseries/<name>        (n,) float64 (or (n, *shape) for array outputs),
                                     attrs ``units`` and ``long_name``
    /snapshots/<index:06d>/   group, attrs time [s], iteration, box_length, y_bottom, y_top [m]
        position (N, 2) [m], radius (N,) [m], velocity (N, 2) [m/s], omega (N,) [rad/s],
        group (N,) int8, contact_stress (N,) [Pa], contact_pairs (M, 2) int64,
        contact_normal_force (M,) [N], contact_tangential_force (M,) [N],
        and with fluid pressure (ny, nx) [Pa], porosity_field (ny, nx) [-],
        grid_x (nx,) [m], grid_y (ny,) [m]; every dataset has a ``units`` attr.

The file is flushed after every write, so a run that is killed leaves a readable file
holding every row written so far. See ``docs/output.md``.

Example:
    >>> import tempfile, pathlib
    >>> class Model:
    ...     def diagnostics(self):
    ...         return {"porosity": 0.2, "friction": 0.5}
    >>> class Clock:
    ...     time, iteration = 0.0, 0
    >>> class Sim:
    ...     model, clock, dt = Model(), Clock(), 1e-6
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "output.h5"
    >>> writer = HDF5Writer(path, schedule=1)
    >>> writer(Sim()); writer.finalize(Sim())
    >>> read_timeseries(path)["friction"]
    array([0.5])
"""

from __future__ import annotations

import json
import math
import os
import time as _wall_time
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from poregrain.schedules import Schedule, as_schedule

__all__ = [
    "DEFAULT_FILENAME",
    "LONG_NAMES",
    "UNITS",
    "HDF5Writer",
    "find_output",
    "read_metadata",
    "read_snapshot",
    "read_timeseries",
    "snapshot_indices",
]

DEFAULT_FILENAME = "output.h5"
FORMAT = "poregrain-output-1"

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
    "pressure_mean": "Pa",
    "pressure_min": "Pa",
    "pressure_max": "Pa",
    "porosity_rate": "1/s",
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
    "pressure_mean": "mean excess pore pressure P̄",
    "pressure_min": "minimum excess pore pressure",
    "pressure_max": "maximum excess pore pressure",
    "porosity_rate": "rate of change of mean porosity dΦ̄/dt",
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
}

_SNAPSHOT_ATTRS = ("time", "box_length", "y_bottom", "y_top")


def _h5py():  # imported here only, so ``import poregrain`` stays light (style rule 8)
    import h5py

    return h5py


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
        raise FileNotFoundError(f"no {DEFAULT_FILENAME} in {path}")
    if not path.exists():
        raise FileNotFoundError(path)
    return path


def _as_schedule(schedule: Any) -> Any:
    """An int means ``IterationInterval(n)`` (style rule 3)."""
    return as_schedule(schedule)


class WriterSchedule(Schedule):
    """Schedule of an :class:`HDF5Writer`: fires when the time-series or the snapshot
    schedule fires, and remembers which of them did.

    Each sub-schedule is asked exactly once per call, so stateful schedules (a
    ``TimeInterval`` remembering its last actuation) behave as if used alone.

    Args:
        timeseries: schedule of the time-series rows.
        snapshots: schedule of the snapshots, or ``None`` for none.
    """

    def __init__(self, timeseries: Any, snapshots: Any | None = None) -> None:
        self.timeseries = timeseries
        self.snapshots = snapshots
        self.fired_iteration: int | None = None
        self.fired_timeseries = False
        self.fired_snapshots = False

    def __call__(self, clock: Any) -> bool:
        self.fired_timeseries = bool(self.timeseries(clock))
        self.fired_snapshots = bool(self.snapshots(clock)) if self.snapshots is not None else False
        self.fired_iteration = int(clock.iteration)
        return self.fired_timeseries or self.fired_snapshots

    def _parts(self) -> list[Any]:
        return [s for s in (self.timeseries, self.snapshots) if s is not None]

    def steps_until(self, clock: Any, dt: float) -> int | None:
        """Steps of ``dt`` until either sub-schedule fires, or ``None`` if unpredictable."""
        steps = [s.steps_until(clock, dt) for s in self._parts()]
        steps = [n for n in steps if n is not None]
        return min(steps) if steps else None

    def next_time(self) -> float | None:
        """Earliest ``next_time()`` of the sub-schedules that have one [s], else ``None``."""
        times = [s.next_time() for s in self._parts() if hasattr(s, "next_time")]
        times = [t for t in times if t is not None]
        return min(times) if times else None

    def __repr__(self) -> str:
        return f"WriterSchedule({self.timeseries!r}, snapshots={self.snapshots!r})"

    def get_state(self) -> dict:
        """State of both sub-schedules (for checkpoints)."""
        return {
            name: s.get_state()
            for name, s in (("timeseries", self.timeseries), ("snapshots", self.snapshots))
            if s is not None and hasattr(s, "get_state")
        }

    def set_state(self, state: Mapping) -> None:
        """Restore what :meth:`get_state` returned."""
        for name, value in state.items():
            sub = getattr(self, name)
            if sub is not None and hasattr(sub, "set_state"):
                sub.set_state(value)


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    if value is None or isinstance(value, (str, int, float, bool)):
        return value
    return repr(value)


def to_json(value: Any) -> str:
    """JSON text of a (nested) configuration; unknown objects become their ``repr``."""
    return json.dumps(_jsonable(value), sort_keys=True)


class HDF5Writer:
    """Scheduled writer of diagnostics time series and snapshots into one HDF5 file.

    Each time its schedule fires it appends one row to ``/timeseries`` (simulated time
    [s], iteration, and every named output), and when ``snapshot_schedule`` fires it also
    stores ``model.snapshot()`` as ``/snapshots/<index:06d>``. Called by the
    ``Simulation`` after the clock advanced; the last step is always written.

    Args:
        filename: the HDF5 file, or a run folder (then ``<folder>/output.h5``).
        outputs: ``{name: fn(model) -> float | array}``; ``None`` [default] stores every
            key of ``model.diagnostics()`` (keys that appear later are padded with NaN).
        schedule: when to write a time-series row: a schedule object
            (``callable(clock) -> bool``) or an int n meaning every n iterations
            [default 1].
        snapshot_schedule: when to store a snapshot; ``None`` [default] for never.
        units: unit strings overriding/adding to :data:`UNITS`, e.g. ``{"my_out": "Pa"}``.
        long_names: descriptions overriding/adding to :data:`LONG_NAMES`.
        config: resolved configuration (JSON-serialisable mapping) stored as root attr
            ``config``; default: ``simulation.config`` if present.
        seed: random seed stored as root attr; default ``simulation.seed`` or
            ``model.seed`` if present.
        summary: write ``summary.json`` next to the file in :meth:`finalize`
            [default True].
        compression: h5py compression for snapshot arrays [default ``"gzip"``, level 1].

    State for checkpoints: :meth:`get_state` / :meth:`set_state`. After ``set_state``
    the next write reopens the file and truncates every row and snapshot written after
    the checkpoint's iteration, so a resumed run yields the same file as an unbroken one.
    """

    kind = "writer"

    def __init__(
        self,
        filename: str | os.PathLike = DEFAULT_FILENAME,
        outputs: Mapping[str, Callable[[Any], Any]] | None = None,
        schedule: Any = 1,
        snapshot_schedule: Any | None = None,
        units: Mapping[str, str] | None = None,
        long_names: Mapping[str, str] | None = None,
        config: Mapping[str, Any] | None = None,
        seed: int | None = None,
        summary: bool = True,
        compression: str | None = "gzip",
    ) -> None:
        path = Path(filename)
        if path.suffix not in (".h5", ".hdf5"):
            path = path / DEFAULT_FILENAME
        self.filename = path
        self.outputs = dict(outputs) if outputs is not None else None
        self.schedule = WriterSchedule(
            _as_schedule(schedule),
            _as_schedule(snapshot_schedule) if snapshot_schedule is not None else None,
        )
        self.units = {**UNITS, **(units or {})}
        self.long_names = {**LONG_NAMES, **(long_names or {})}
        self.config = dict(config) if config is not None else None
        self.seed = seed
        self.summary = summary
        self.compression = compression
        self._file = None
        self._rows = 0
        self._n_snapshots = 0
        self._last_row_iteration: int | None = None
        self._last_snapshot_iteration: int | None = None
        self._forced_row = False
        self._forced_snapshot = False
        self._resume: tuple[int, int] | None = None  # (keep rows <=, keep snapshots <=)

    # ------------------------------------------------------------------ file handling
    def _open(self, simulation: Any) -> Any:
        if self._file is not None:
            return self._file
        h5py = _h5py()
        self.filename.parent.mkdir(parents=True, exist_ok=True)
        if self._resume is not None and self.filename.exists():
            self._file = h5py.File(self.filename, "a")
            now = int(simulation.clock.iteration) - 1  # rows of this step are rewritten
            self._truncate(min(self._resume[0], now), min(self._resume[1], now))
        else:
            self._file = h5py.File(self.filename, "w")
            self._write_metadata(simulation)
            self._file.create_group("timeseries")
            self._file.create_group("snapshots")
            self._rows = 0
            self._n_snapshots = 0
        self._resume = None
        return self._file

    def _write_metadata(self, simulation: Any) -> None:
        from poregrain import __version__

        attrs = self._file.attrs
        model = getattr(simulation, "model", None)
        config = self.config if self.config is not None else getattr(simulation, "config", None)
        seed = self.seed
        if seed is None:
            seed = getattr(simulation, "seed", getattr(model, "seed", None))
        dt = getattr(simulation, "dt", None)
        attrs["format"] = FORMAT
        attrs["poregrain_version"] = __version__
        attrs["config"] = to_json(config if config is not None else {})
        attrs["seed"] = -1 if seed is None else int(seed)
        attrs["dt"] = math.nan if dt is None else float(dt)
        attrs["created"] = _wall_time.strftime("%Y-%m-%dT%H:%M:%S%z")
        attrs["units"] = to_json(self.units)

    def _truncate(self, row_iteration: int, snapshot_iteration: int) -> None:
        """Drop every row after ``row_iteration`` and snapshot after ``snapshot_iteration``."""
        ts = self._file["timeseries"]
        if "iteration" in ts:
            its = ts["iteration"][()]
            keep = int(np.searchsorted(its, row_iteration, side="right"))
            for name in ts:
                ts[name].resize(keep, axis=0)
            self._rows = keep
            self._last_row_iteration = int(its[keep - 1]) if keep else None
        else:
            self._rows = 0
        snaps = self._file["snapshots"]
        names = sorted(snaps)
        kept = 0
        self._last_snapshot_iteration = None
        for name in names:
            it = int(snaps[name].attrs["iteration"])
            if it > snapshot_iteration:
                del snaps[name]
            else:
                kept += 1
                self._last_snapshot_iteration = it
        self._n_snapshots = kept
        self._file.flush()

    # ------------------------------------------------------------------ writing
    def _values(self, model: Any) -> dict[str, Any]:
        if self.outputs is None:
            return dict(model.diagnostics())
        return {name: fn(model) for name, fn in self.outputs.items()}

    def _attach_attrs(self, dataset: Any, name: str) -> None:
        dataset.attrs["units"] = self.units.get(name, "")
        dataset.attrs["long_name"] = self.long_names.get(name, name)

    def _append_row(self, time: float, iteration: int, values: Mapping[str, Any]) -> None:
        ts = self._file["timeseries"]
        row = self._rows
        columns = {"time": float(time), "iteration": int(iteration), **values}
        for name, value in columns.items():
            value = np.asarray(value)
            if name not in ts:
                dtype = np.int64 if name == "iteration" else np.result_type(value, np.float64)
                if not np.issubdtype(dtype, np.number):
                    continue
                ds = ts.create_dataset(
                    name,
                    shape=(row, *value.shape),
                    maxshape=(None, *value.shape),
                    dtype=dtype,
                    chunks=(256, *value.shape) if value.ndim else (1024,),
                    fillvalue=np.nan if np.issubdtype(dtype, np.floating) else 0,
                )
                self._attach_attrs(ds, name)
            ds = ts[name]
            ds.resize(row + 1, axis=0)
            ds[row] = value
        for name in ts:  # outputs missing this time: NaN
            if name not in columns:
                ts[name].resize(row + 1, axis=0)
        self._rows = row + 1
        self._last_row_iteration = int(iteration)

    def _write_snapshot(self, time: float, iteration: int, snapshot: Mapping[str, Any]) -> None:
        group = self._file["snapshots"].create_group(f"{self._n_snapshots:06d}")
        group.attrs["time"] = float(time)
        group.attrs["iteration"] = int(iteration)
        for name, value in snapshot.items():
            if name in _SNAPSHOT_ATTRS:
                if name != "time":
                    group.attrs[name] = float(value)
                continue
            array = np.asarray(value)
            if array.dtype == object or array.dtype.kind in "OV":
                warnings.warn(f"HDF5Writer: snapshot field {name!r} skipped", stacklevel=3)
                continue
            kwargs = {}
            if self.compression and array.size >= 1024:
                kwargs = {"compression": self.compression}
                if self.compression == "gzip":
                    kwargs["compression_opts"] = 1
            ds = group.create_dataset(name, data=array, **kwargs)
            self._attach_attrs(ds, name)
        if "box_length" in group.attrs and "box_length" not in self._file.attrs:
            self._file.attrs["box_length"] = group.attrs["box_length"]
        self._n_snapshots += 1
        self._last_snapshot_iteration = int(iteration)

    def __call__(self, simulation: Any) -> None:
        """Write what is due at the current step: a row, a snapshot, or both.

        Called when :attr:`schedule` fired; if called on a step where it did not (the
        always-written last step), both a row and a snapshot (if snapshots are
        scheduled at all) are written. A step already written is not written twice.
        """
        clock = simulation.clock
        iteration = int(clock.iteration)
        sched = self.schedule
        if sched.fired_iteration == iteration and (sched.fired_timeseries or sched.fired_snapshots):
            want_row, want_snapshot = sched.fired_timeseries, sched.fired_snapshots
            forced = False
        else:  # forced (e.g. the last step)
            want_row, want_snapshot = True, sched.snapshots is not None
            forced = True
        want_row = want_row and self._last_row_iteration != iteration
        want_snapshot = want_snapshot and self._last_snapshot_iteration != iteration
        if not (want_row or want_snapshot):
            return
        self._open(simulation)
        model = simulation.model
        if want_row:
            self._append_row(clock.time, iteration, self._values(model))
            self._forced_row = forced
        if want_snapshot:
            self._write_snapshot(clock.time, iteration, model.snapshot())
            self._forced_snapshot = forced
        self._file.flush()

    def finalize(self, simulation: Any) -> None:
        """Write the final step if not yet written, close, and write ``summary.json``.

        The last step is always written: if the run ended on a step where only the
        snapshot schedule fired, the time-series row of that step is added here (and a
        snapshot, if snapshots are scheduled, when only the row was written).
        """
        if self._file is not None:
            iteration = int(simulation.clock.iteration)
            want_row = self._last_row_iteration != iteration
            want_snapshot = (
                self.schedule.snapshots is not None and self._last_snapshot_iteration != iteration
            )
            try:
                if want_row:
                    self._append_row(
                        simulation.clock.time, iteration, self._values(simulation.model)
                    )
                    self._forced_row = True
                if want_snapshot:
                    self._write_snapshot(
                        simulation.clock.time, iteration, simulation.model.snapshot()
                    )
                    self._forced_snapshot = True
            except Exception as error:  # a broken model must not lose the file
                warnings.warn(f"HDF5Writer: final step not written: {error}", stacklevel=2)
            self._file.flush()
            self._file.close()
            self._file = None
        if self.summary and self.filename.exists():
            from poregrain.write.summary import write_summary

            meta = read_metadata(self.filename)
            write_summary(
                self.filename.parent,
                config=meta["config"],
                version=meta["poregrain_version"],
                seed=meta["seed"],
                dt=meta["dt"],
                timeseries=read_timeseries(self.filename),
                units=self.units,
            )

    def close(self) -> None:
        """Close the file without writing a summary (idempotent)."""
        if self._file is not None:
            self._file.close()
            self._file = None

    # ------------------------------------------------------------------ checkpoints
    def get_state(self) -> dict:
        """What a checkpoint needs to resume this writer: rows and snapshots written and
        the last written iterations (the ``Simulation`` saves :attr:`schedule`'s state)."""
        return {
            "rows": self._rows,
            "n_snapshots": self._n_snapshots,
            "last_row_iteration": self._last_row_iteration,
            "last_snapshot_iteration": self._last_snapshot_iteration,
            "forced_row": self._forced_row,
            "forced_snapshot": self._forced_snapshot,
        }

    def set_state(self, state: Mapping) -> None:
        """Resume from :meth:`get_state`.

        At the next write the file is reopened for appending and every row and snapshot
        written after the checkpointed state is dropped, as is a last row/snapshot that
        was only written because the run ended there (an unbroken run has no such row).
        """
        self.close()
        self._rows = int(state["rows"])
        self._n_snapshots = int(state["n_snapshots"])
        self._last_row_iteration = state["last_row_iteration"]
        self._last_snapshot_iteration = state["last_snapshot_iteration"]
        self._forced_row = self._forced_snapshot = False

        def keep_up_to(last: int | None, forced: bool) -> int:
            if last is None:
                return -1
            return int(last) - 1 if forced else int(last)

        self._resume = (
            keep_up_to(self._last_row_iteration, bool(state.get("forced_row", False))),
            keep_up_to(self._last_snapshot_iteration, bool(state.get("forced_snapshot", False))),
        )
        if state.get("forced_row"):
            self._last_row_iteration = None
        if state.get("forced_snapshot"):
            self._last_snapshot_iteration = None

    def __getstate__(self) -> dict:  # picklable: drop the open file handle
        state = self.__dict__.copy()
        state["_file"] = None
        return state

    def __repr__(self) -> str:
        n_rows, n_snaps = self._rows, self._n_snapshots
        return f"HDF5Writer({str(self.filename)!r}, rows={n_rows}, snapshots={n_snaps})"


# ---------------------------------------------------------------------- readers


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
        ts = f.get("timeseries")
        names = list(ts) if ts is not None else []
        order = [n for n in ("time", "iteration") if n in names]
        order += [n for n in names if n not in order]
        for name in order:
            arrays[name] = ts[name][()]
            attrs[name] = {k: _str(v) for k, v in ts[name].attrs.items()}
    return (arrays, attrs) if with_attrs else arrays


def _str(value: Any) -> Any:
    return value.decode() if isinstance(value, bytes) else value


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
        out: dict[str, Any] = {key: group[key][()] for key in group}
        for key, value in group.attrs.items():
            out[key] = value.item() if isinstance(value, np.generic) else value
        out["index"] = int(name)
        if "box_length" not in out and "box_length" in f.attrs:
            out["box_length"] = float(f.attrs["box_length"])
    return out
