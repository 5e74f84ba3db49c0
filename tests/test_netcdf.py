"""output.h5 as a netCDF-4/CF file other tools read, the lazy ``open_fields``, and the
LAMMPS dump export for OVITO."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from poregrain.write.hdf5 import read_snapshot, read_timeseries, snapshot_indices
from poregrain.write.lammps import COLUMNS, export_lammps
from poregrain.write.xarray_view import open_fields, open_run
from test_hdf5 import make_run

pytest.importorskip("h5netcdf")


@pytest.fixture(scope="module")
def tiny_real_run(tmp_path_factory) -> Path:
    """2 ms of the demo preset on a 6-row layer: 101 rows, 5 snapshots."""
    from poregrain.config import load_config
    from poregrain.runner import run_case

    out = tmp_path_factory.mktemp("netcdf") / "run"
    config = load_config(
        preset="demo",
        overrides=[
            "layer.rows=6",
            "run.duration=0.002",
            "run.output_interval=2e-5",
            "run.snapshot_interval=5e-4",
        ],
    )
    run_case(config, out, progress=False, figures=False, log=lambda text: None)
    return out


# A script for a fresh interpreter: only xarray (and its h5netcdf/netCDF4 backend).
OPEN_WITHOUT_POREGRAIN = textwrap.dedent(
    """
    import json, sys
    import xarray as xr
    path, engine = sys.argv[1], sys.argv[2]
    ds = xr.open_dataset(path, engine=engine, chunks={})
    snap = xr.open_dataset(path, engine=engine, group="snapshots/000001")
    lazy = {name: ds[name].chunks is not None for name in ("friction", "pressure")}
    out = {
        "imported_poregrain": any(m.split(".")[0] == "poregrain" for m in sys.modules),
        "dims": dict(ds.sizes),
        "conventions": ds.attrs.get("Conventions"),
        "units": {name: ds[name].attrs.get("units") for name in ds.variables},
        "long_name_friction": ds["friction"].attrs.get("long_name"),
        "pressure_dims": list(ds["pressure"].dims),
        "pressure_coords": sorted(ds["pressure"].coords),
        "lazy": lazy,
        "time": ds["time"].values.tolist(),
        "friction": ds["friction"].values.tolist(),
        "pressure_last": ds["pressure"].isel(snapshot_time=-1).values.tolist(),
        "grain_dims": dict(snap.sizes),
        "radius": snap["radius"].values.tolist(),
    }
    print(json.dumps(out))
    """
)


def _open_elsewhere(path: Path, engine: str) -> dict:
    result = subprocess.run(
        [sys.executable, "-c", OPEN_WITHOUT_POREGRAIN, str(path), engine],
        capture_output=True,
        text=True,
        check=False,
        cwd=path.parent,
    )
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("engine", ["h5netcdf", "netcdf4"])
def test_xarray_opens_a_real_run_without_poregrain(tiny_real_run, engine):
    if engine == "netcdf4":
        pytest.importorskip("netCDF4")  # the netCDF-C library, as ncview and others use
    h5 = tiny_real_run / "output.h5"
    got = _open_elsewhere(h5, engine)
    assert not got["imported_poregrain"]
    ts = read_timeseries(tiny_real_run)
    snap = read_snapshot(tiny_real_run, 1)
    n_snaps = len(snapshot_indices(tiny_real_run))
    ny, nx = snap["pressure"].shape
    assert got["dims"] == {"time": len(ts["time"]), "snapshot_time": n_snaps, "y": ny, "x": nx}
    assert got["conventions"] == "CF-1.8"
    units = got["units"]
    assert units["time"] == "s" and units["snapshot_time"] == "s"
    assert units["x"] == "m" and units["y"] == "m" and units["grid_y"] == "m"
    assert units["pressure"] == "Pa" and units["porosity_field"] == "1"
    assert units["shear_stress"] == "Pa" and units["friction"] == "1"
    assert units["grid_porosity"] == "1"
    assert all(u is not None for u in units.values()), units
    assert "friction" in got["long_name_friction"]
    assert got["pressure_dims"] == ["snapshot_time", "y", "x"]
    assert {"grid_y", "x", "y", "snapshot_time"} <= set(got["pressure_coords"])
    assert got["lazy"] == {"friction": True, "pressure": True}
    np.testing.assert_array_equal(got["time"], ts["time"])
    np.testing.assert_array_equal(got["friction"], ts["friction"])
    np.testing.assert_array_equal(got["pressure_last"], read_snapshot(tiny_real_run)["pressure"])
    assert got["grain_dims"]["grain"] == len(snap["radius"])
    assert got["grain_dims"]["contact"] == len(snap["contact_pairs"])
    np.testing.assert_array_equal(got["radius"], snap["radius"])


def test_open_fields_is_lazy(tiny_real_run):
    dask_array = pytest.importorskip("dask.array")
    ds = open_fields(tiny_real_run)
    for name in ("pressure", "porosity_field", "radius", "position_x", "contact_normal_force"):
        assert isinstance(ds[name].data, dask_array.Array), name
    assert ds.pressure.chunks[0] == (1,) * ds.sizes["time"]  # one chunk per snapshot
    last = read_snapshot(tiny_real_run)
    np.testing.assert_array_equal(ds.pressure.isel(time=-1).values, last["pressure"])
    n = len(last["contact_pairs"])
    np.testing.assert_array_equal(ds.contact_pairs.isel(time=-1).values[:n], last["contact_pairs"])
    np.testing.assert_array_equal(ds.position_y.isel(time=-1).values, last["position"][:, 1])


def test_open_fields_reads_the_old_layout(tmp_path):
    """A file of format 1 (every field inside /snapshots/<k>) still opens."""
    import h5py

    with h5py.File(tmp_path / "output.h5", "w") as f:
        f.attrs["format"] = "poregrain-output-1"
        f.attrs["config"] = "{}"
        ts = f.create_group("timeseries")
        ts["time"] = np.array([0.0, 1.0])
        ts["friction"] = np.array([0.5, 0.6])
        for k, n in enumerate((3, 4)):
            g = f.create_group(f"snapshots/{k:06d}")
            g.attrs["time"], g.attrs["iteration"] = float(k), k
            g["radius"] = np.full(n, 1e-3)
            g["pressure"] = np.full((2, 3), float(k))
            g["grid_x"], g["grid_y"] = np.arange(3.0), np.arange(2.0)
    ds = open_fields(tmp_path)
    assert ds.pressure.shape == (2, 2, 3) and ds.radius.shape == (2, 4)
    assert np.isnan(ds.radius.values[0, 3])
    assert read_timeseries(tmp_path)["friction"].tolist() == [0.5, 0.6]
    assert read_snapshot(tmp_path, 1)["pressure"][0, 0] == 1.0
    assert open_run(tmp_path).friction.values.tolist() == [0.5, 0.6]  # lazy, from /timeseries


# ------------------------------------------------------------------ LAMMPS dump (OVITO)
def parse_dump(path: Path) -> list[dict]:
    """A minimal reader of LAMMPS text dumps: the frames with their header and table."""
    lines = path.read_text().splitlines()
    frames, k = [], 0
    while k < len(lines):
        frame: dict = {}
        while not lines[k].startswith("ITEM: ATOMS"):
            item = lines[k]
            assert item.startswith("ITEM: "), item
            if item == "ITEM: TIME":
                frame["time"] = float(lines[k + 1])
                k += 2
            elif item == "ITEM: TIMESTEP":
                frame["timestep"] = int(lines[k + 1])
                k += 2
            elif item == "ITEM: NUMBER OF ATOMS":
                frame["n"] = int(lines[k + 1])
                k += 2
            elif item.startswith("ITEM: BOX BOUNDS"):
                frame["boundary"] = item.split()[3:]
                frame["box"] = [[float(v) for v in lines[k + j].split()] for j in (1, 2, 3)]
                k += 4
            else:
                raise AssertionError(f"unknown item {item!r}")
        frame["columns"] = lines[k].split()[2:]
        rows = lines[k + 1 : k + 1 + frame["n"]]
        frame["table"] = np.array([[float(v) for v in row.split()] for row in rows])
        frames.append(frame)
        k += 1 + frame["n"]
    return frames


def test_lammps_dump_parses(tmp_path):
    make_run(tmp_path, steps=100, snapshot_every=50)
    (path,) = export_lammps(tmp_path)
    assert path == tmp_path / "lammps" / "grains.dump"
    frames = parse_dump(path)
    assert len(frames) == len(snapshot_indices(tmp_path)) == 2
    for index, frame in zip(snapshot_indices(tmp_path), frames):
        snap = read_snapshot(tmp_path, index)
        n = len(snap["radius"])
        assert frame["n"] == n and frame["table"].shape == (n, len(COLUMNS))
        assert frame["columns"] == list(COLUMNS)
        assert frame["boundary"] == ["pp", "ff", "pp"]
        assert frame["timestep"] == snap["iteration"]
        assert frame["time"] == pytest.approx(snap["time"])
        (xlo, xhi), (ylo, yhi), (zlo, zhi) = frame["box"]
        assert (xlo, xhi) == (0.0, pytest.approx(snap["box_length"]))
        table = {c: frame["table"][:, j] for j, c in enumerate(frame["columns"])}
        np.testing.assert_array_equal(table["id"], np.arange(1, n + 1))
        np.testing.assert_array_equal(table["type"], snap["group"] + 1)
        np.testing.assert_allclose(table["x"], snap["position"][:, 0], rtol=1e-8)
        np.testing.assert_allclose(table["y"], snap["position"][:, 1], rtol=1e-8)
        np.testing.assert_allclose(table["vy"], snap["velocity"][:, 1], rtol=1e-8)
        np.testing.assert_allclose(table["radius"], snap["radius"], rtol=1e-8)
        np.testing.assert_allclose(table["contact_stress"], snap["contact_stress"], rtol=1e-8)
        assert np.all(table["z"] == 0) and zlo < 0 < zhi
        assert ylo <= (table["y"] - table["radius"]).min()
        assert (table["y"] + table["radius"]).max() <= yhi
        assert np.all((table["x"] >= xlo) & (table["x"] < xhi))


def test_lammps_per_snapshot_and_cli(tmp_path):
    from poregrain.cli import main

    make_run(tmp_path, steps=100, snapshot_every=50)
    paths = export_lammps(tmp_path, out_dir=tmp_path / "d", per_snapshot=True)
    assert [p.name for p in paths] == ["grains_000000.dump", "grains_000001.dump"]
    assert all(len(parse_dump(p)) == 1 for p in paths)
    assert main(["export", str(tmp_path), "--lammps"]) == 0
    assert len(parse_dump(tmp_path / "lammps" / "grains.dump")) == 2
    assert main(["export", str(tmp_path), "--vtk", "--lammps", "--out", str(tmp_path / "o")]) == 0
    assert (tmp_path / "o" / "lammps" / "grains.dump").exists()
    assert (tmp_path / "o" / "vtk" / "grains.pvd").exists()


def test_lammps_without_snapshots(tmp_path):
    make_run(tmp_path, steps=20, snapshot_every=None)
    with pytest.raises(ValueError, match="no snapshots"):
        export_lammps(tmp_path)


def test_resume_truncates_the_snapshot_rows(tmp_path):
    """A resumed run drops the root rows of the snapshots after the checkpoint, as it
    drops their groups: the netCDF variables match an unbroken run's."""
    import h5py

    from test_hdf5 import _real_run

    _real_run(tmp_path / "a", 200, tmp_path / "ca")
    _real_run(tmp_path / "b", 120, tmp_path / "cb", checkpoint_at_end=True)
    _real_run(tmp_path / "b", 200, tmp_path / "cb", pickup=True)
    with (
        h5py.File(tmp_path / "a" / "output.h5") as fa,
        h5py.File(tmp_path / "b" / "output.h5") as fb,
    ):
        assert len(fb["snapshot_time"]) == len(fb["snapshots"]) == len(fa["snapshots"])
        for name in ("snapshot_time", "snapshot_iteration", "pressure", "grid_y", "time"):
            np.testing.assert_array_equal(fb[name][()], fa[name][()])


def test_output_named_like_a_snapshot_variable_is_skipped(tmp_path):
    from poregrain.write.hdf5 import HDF5Writer
    from test_hdf5 import FakeModel, FakeSimulation

    sim = FakeSimulation(FakeModel())
    outputs = {"pressure": lambda m: 1.0, "mu": lambda m: 0.5}
    sim.add(HDF5Writer(tmp_path, outputs=outputs, schedule=10, snapshot_schedule=10))
    with pytest.warns(UserWarning, match="'pressure' skipped"):
        sim.run(30)
    ts = read_timeseries(tmp_path)
    assert set(ts) == {"time", "iteration", "mu"}
    assert read_snapshot(tmp_path)["pressure"].ndim == 2
