"""HDF5 output: a scheduled writer of time series and snapshots, and readers.

One run writes one file (``output.h5`` by default), a netCDF-4 file (HDF5 with dimension
scales, CF-1.8 attributes) that ``xarray.open_dataset(path, chunks={})`` and other netCDF
tools open without poregrain::

    /                         attrs: Conventions = "CF-1.8", title, source, format,
                                     poregrain_version, seed, dt [s], config (JSON),
                                     units (JSON), box_length [m], created
    time          (time)      float64 [s]    unlimited dimension, one row per write
    iteration     (time)      int64
    <name>        (time)      float64 (or (time, <name>_dim_0, ...) for array outputs),
                                     attrs ``units`` and ``long_name``
    snapshot_time (snapshot_time) float64 [s]  unlimited dimension, one row per snapshot
    snapshot_iteration, y_bottom [m], y_top [m]   (snapshot_time)
    x (x) [m], y (y) [m]      fluid grid nodes (y: node rows at the first snapshot)
    grid_y        (snapshot_time, y) [m]          node rows of each snapshot (walls move)
    pressure, porosity_field  (snapshot_time, y, x) [Pa], [1]   with fluid
    /snapshots/<index:06d>/   group per snapshot (varying numbers of grains and contacts),
        attrs time [s], iteration, box_length, y_bottom, y_top [m];
        dims grain, contact, xy, end; position (grain, xy) [m], radius (grain) [m],
        velocity (grain, xy) [m/s], omega (grain) [rad/s], group (grain) int8,
        contact_stress (grain) [Pa], contact_pairs (contact, end) int64,
        contact_normal_force (contact) [N], contact_tangential_force (contact) [N].

Row ``k`` of the ``snapshot_time`` variables belongs to group ``/snapshots/<k:06d>``.
Files of the earlier layout (``format = "poregrain-output-1"``: groups ``/timeseries`` and
``/snapshots`` holding every field) are read too, through :mod:`poregrain.write.upgrade`.

Time-series rows are written in blocks of ``buffer_rows`` (and before every snapshot,
checkpoint state, finalize and close), and the file is flushed after each block and
snapshot, so a run that is killed leaves a readable file holding every row up to the last
block or snapshot. See ``docs/output.md``.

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

import contextlib
import json
import math
import os
import time as _wall_time
import warnings
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from poregrain.errors import StorageError
from poregrain.json_data import plain
from poregrain.schedules import as_schedule
from poregrain.version import __version__
from poregrain.write.output_layout import (
    CONVENTIONS,
    DEFAULT_FILENAME,
    FORMAT,
    LONG_NAMES,
    RESERVED_NAMES,
    TIME_DIM,
    UNITS,
    _attach,
    _h5py,
    _scale,
    _series_names,
    _snapshot_names,
)
from poregrain.write.readers import (  # re-exported: the readers' old import path
    find_output,
    open_for_reading,
    read_metadata,
    read_snapshot,
    read_timeseries,
    snapshot_indices,
)
from poregrain.write.snapshot_writing import SnapshotWriting
from poregrain.write.summary import write_summary
from poregrain.write.writer_schedule import WriterSchedule

__all__ = [
    "DEFAULT_FILENAME",
    "LONG_NAMES",
    "UNITS",
    "HDF5Writer",
    "WriterSchedule",
    "find_output",
    "read_metadata",
    "read_snapshot",
    "read_timeseries",
    "open_for_reading",
    "snapshot_indices",
    "to_json",
]


def _as_schedule(schedule: Any) -> Any:
    """An int means ``IterationInterval(n)`` (style rule 3)."""
    return as_schedule(schedule)


def to_json(value: Any) -> str:
    """JSON text of a (nested) configuration; unknown objects become their ``repr``."""
    return json.dumps(plain(value, nonfinite="keep"), sort_keys=True)


class HDF5Writer(SnapshotWriting):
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
        buffer_rows: time-series rows kept in memory before they are written as one block
            [default 256]; every snapshot, checkpoint, finalize and close writes them first.

    A write that fails (``OSError``: a full disk, a read-only folder) raises
    :class:`~poregrain.errors.StorageError` naming the file and the cause in one line, and so
    does finding the file deleted or replaced under the writer (checked before each block of
    rows and each snapshot); the writer then writes nothing more and only closes the file.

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
        buffer_rows: int = 256,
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
        self._series: dict[str, Any] = {}  # open datasets on the time dimension
        self._snapshot_vars: dict[str, Any] = {}  # open datasets on snapshot_time
        self._skipped: set[str] = set()  # outputs whose names the snapshots use
        self.buffer_rows = max(1, int(buffer_rows))
        self._pending: list[tuple[float, int, dict[str, Any]]] = []  # rows not yet written
        self._identity: tuple[int, int] | None = None  # (device, inode) of the open file
        self._failed = False  # a write failed: write nothing more

    # ------------------------------------------------------------------ storage
    @contextlib.contextmanager
    def _storage(self) -> Iterator[None]:
        """An ``OSError`` inside becomes a one-line :class:`StorageError`; either stops the
        writer (it only closes the file from then on)."""
        try:
            yield
        except StorageError:
            self._failed = True
            raise
        except OSError as err:
            self._failed = True
            reason = os.strerror(err.errno) if err.errno else str(err).splitlines()[0]
            raise StorageError(f"cannot write {self.filename}: {reason}", self.filename) from err

    def _check_file(self) -> None:
        """Refuse to go on writing into a file that is no longer ``filename`` (deleted or
        replaced under the run: its rows would be lost with the last handle)."""
        if self._file is None or self._identity is None:
            return
        try:
            st = os.stat(self.filename)
            same = (st.st_dev, st.st_ino) == self._identity
        except FileNotFoundError:
            same = False
        if not same:
            raise StorageError(
                f"{self.filename} was deleted or replaced while the run wrote it",
                self.filename,
            )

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
            time = _scale(
                self._file, TIME_DIM, unlimited=True, attrs=self._var_attrs(TIME_DIM, axis="T")
            )
            iteration = self._file.create_dataset(
                "iteration", shape=(0,), maxshape=(None,), dtype=np.int64, chunks=(1024,)
            )
            _attach(iteration, [time])
            self._set_attrs(iteration, "iteration")
            self._file.create_group("snapshots")
            self._rows = 0
            self._n_snapshots = 0
        st = os.stat(self.filename)
        self._identity = (st.st_dev, st.st_ino)
        self._series = {name: self._file[name] for name in _series_names(self._file)}
        self._snapshot_vars = {name: self._file[name] for name in _snapshot_names(self._file)}
        self._resume = None
        return self._file

    def _write_metadata(self, simulation: Any) -> None:
        attrs = self._file.attrs
        model = getattr(simulation, "model", None)
        config = self.config if self.config is not None else getattr(simulation, "config", None)
        seed = self.seed
        if seed is None:
            seed = getattr(simulation, "seed", getattr(model, "seed", None))
        dt = getattr(simulation, "dt", None)
        attrs["Conventions"] = CONVENTIONS
        attrs["title"] = "poregrain run: grains and pore fluid in a sheared layer"
        attrs["source"] = f"poregrain {__version__}"
        attrs["format"] = FORMAT
        attrs["poregrain_version"] = __version__
        attrs["config"] = to_json(config if config is not None else {})
        attrs["seed"] = -1 if seed is None else int(seed)
        attrs["dt"] = math.nan if dt is None else float(dt)
        attrs["created"] = _wall_time.strftime("%Y-%m-%dT%H:%M:%S%z")
        attrs["units"] = to_json(self.units)

    def _truncate(self, row_iteration: int, snapshot_iteration: int) -> None:
        """Drop every row after ``row_iteration`` and snapshot after ``snapshot_iteration``."""
        f = self._file
        if "iteration" in f and TIME_DIM in f:
            its = f["iteration"][()]
            keep = int(np.searchsorted(its, row_iteration, side="right"))
            for name in _series_names(f):
                f[name].resize(keep, axis=0)
            self._rows = keep
            self._last_row_iteration = int(its[keep - 1]) if keep else None
        else:
            self._rows = 0
        snaps = f["snapshots"]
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
        for name in _snapshot_names(f):
            f[name].resize(kept, axis=0)
        self._n_snapshots = kept
        f.flush()

    # ------------------------------------------------------------------ writing
    def _values(self, model: Any) -> dict[str, Any]:
        if self.outputs is None:
            return dict(model.diagnostics())
        return {name: fn(model) for name, fn in self.outputs.items()}

    def _var_attrs(self, name: str, **extra: Any) -> dict[str, Any]:
        return {
            "units": self.units.get(name, ""),
            "long_name": self.long_names.get(name, name),
            **extra,
        }

    def _set_attrs(self, dataset: Any, name: str, **extra: Any) -> None:
        for key, value in self._var_attrs(name, **extra).items():
            dataset.attrs[key] = value

    def _append_row(self, time: float, iteration: int, values: Mapping[str, Any]) -> None:
        """Queue a time-series row; rows reach the file in blocks of :attr:`buffer_rows`
        (and before every snapshot, checkpoint state, finalize and close): one resize and
        write per variable and block instead of per row (≈ 4.6 ms a row before)."""
        self._pending.append((float(time), int(iteration), dict(values)))
        self._last_row_iteration = int(iteration)
        if len(self._pending) >= self.buffer_rows:
            self._flush_rows()
            if self._file is not None:
                self._file.flush()  # a killed run keeps every block written

    def _flush_rows(self) -> None:
        """Write the queued rows (no-op without any or without an open file)."""
        if not self._pending or self._file is None:
            return
        self._check_file()
        rows, self._pending = self._pending, []
        f = self._file
        series = self._series
        row0 = self._rows
        n = len(rows)
        columns: dict[str, list[Any]] = {}
        for k, (time, iteration, values) in enumerate(rows):
            for name, value in ((TIME_DIM, time), ("iteration", iteration), *values.items()):
                columns.setdefault(name, [None] * n)[k] = value
        for name, column in columns.items():
            first = np.asarray(next(v for v in column if v is not None))
            if name not in series:
                dtype = np.int64 if name == "iteration" else np.result_type(first, np.float64)
                if not np.issubdtype(dtype, np.number):
                    continue
                if name in RESERVED_NAMES or name in f:
                    if name not in self._skipped:
                        warnings.warn(
                            f"HDF5Writer: time-series output {name!r} skipped (the name is "
                            "taken by the snapshot variables)",
                            stacklevel=3,
                        )
                        self._skipped.add(name)
                    continue
                ds = f.create_dataset(
                    name,
                    shape=(row0, *first.shape),
                    maxshape=(None, *first.shape),
                    dtype=dtype,
                    chunks=(256, *first.shape) if first.ndim else (1024,),
                    fillvalue=np.nan if np.issubdtype(dtype, np.floating) else 0,
                )
                extra = [
                    _scale(f, f"{name}_dim_{k}", size=size) for k, size in enumerate(first.shape)
                ]
                _attach(ds, [f[TIME_DIM], *extra])
                self._set_attrs(ds, name)
                series[name] = ds
            ds = series[name]
            fill = np.nan if np.issubdtype(ds.dtype, np.floating) else 0
            block = np.full((n, *ds.shape[1:]), fill, dtype=ds.dtype)
            for k, value in enumerate(column):
                if value is not None:
                    block[k] = value
            ds.resize(row0 + n, axis=0)
            ds[row0 : row0 + n] = block
        for name, ds in series.items():  # outputs missing from these rows: NaN
            if name not in columns:
                ds.resize(row0 + n, axis=0)
        self._rows = row0 + n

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
        if not (want_row or want_snapshot) or self._failed:
            return
        with self._storage():
            self._open(simulation)
            model = simulation.model
            if want_row:
                self._append_row(clock.time, iteration, self._values(model))
                self._forced_row = forced
            if want_snapshot:
                self._flush_rows()
                self._write_snapshot(clock.time, iteration, model.snapshot())
                self._forced_snapshot = forced
                self._file.flush()

    def finalize(self, simulation: Any) -> None:
        """Write the final step if not yet written, close, and write ``summary.json``.

        The last step is always written: if the run ended on a step where only the
        snapshot schedule fired, the time-series row of that step is added here (and a
        snapshot, if snapshots are scheduled, when only the row was written).
        """
        if self._failed:
            self._close_quietly()
            return
        try:
            with self._storage():
                self._finalize(simulation)
        except StorageError:
            self._close_quietly()
            raise

    def _close_quietly(self) -> None:
        """Close the file after a failed write, raising nothing (the failure was raised)."""
        file, self._file = self._file, None
        self._pending = []
        if file is not None:
            with contextlib.suppress(Exception):
                file.close()

    def _finalize(self, simulation: Any) -> None:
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
                    self._flush_rows()
                    self._write_snapshot(
                        simulation.clock.time, iteration, simulation.model.snapshot()
                    )
                    self._forced_snapshot = True
            except OSError:
                raise
            except Exception as error:  # a broken model must not lose the file
                warnings.warn(f"HDF5Writer: final step not written: {error}", stacklevel=3)
            try:
                self._flush_rows()
                self._file.flush()
            finally:
                self._file.close()
                self._file = None
        if self.summary and self.filename.exists():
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
        """Write the queued rows and close the file without a summary (idempotent)."""
        if self._failed:
            self._close_quietly()
            return
        if self._file is not None:
            try:
                with self._storage():
                    self._flush_rows()
            finally:
                self._file.close()
            self._file = None

    # ------------------------------------------------------------------ checkpoints
    def get_state(self) -> dict:
        """What a checkpoint needs to resume this writer: rows and snapshots written and
        the last written iterations (the ``Simulation`` saves :attr:`schedule`'s state).
        Queued rows are written first, so the file holds everything the state counts."""
        if self._pending and self._file is not None:
            with self._storage():
                self._flush_rows()
                self._file.flush()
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
        self._pending = []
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
        state["_series"] = {}
        state["_snapshot_vars"] = {}
        return state

    def __repr__(self) -> str:
        n_rows, n_snaps = self._rows, self._n_snapshots
        return f"HDF5Writer({str(self.filename)!r}, rows={n_rows}, snapshots={n_snaps})"
