"""xarray views of a run folder written by HDF5Writer from the synthetic model."""

from __future__ import annotations

import json

import numpy as np
import pytest

from poregrain.write.hdf5 import read_snapshot, read_timeseries
from poregrain.write.xarray_view import open_fields, open_run
from test_hdf5 import FakeModel, make_run

xr = pytest.importorskip("xarray")


def test_open_run_time_series(tmp_path):
    make_run(tmp_path, steps=100)
    ds = open_run(tmp_path)
    ts = read_timeseries(tmp_path)
    assert ds.sizes["time"] == len(ts["time"])
    np.testing.assert_array_equal(ds.time_seconds.values, ts["time"])  # exactly as stored
    np.testing.assert_array_equal(ds.friction.values, ts["friction"])
    np.testing.assert_array_equal(ds.iteration.values, ts["iteration"])
    assert ds.time_seconds.attrs["units"] == "s"
    assert ds.pressure_mean.attrs["units"] == "Pa"
    assert ds.attrs["seed"] == 7
    assert json.loads(ds.attrs["config"])["grains"]["n"] == 96
    late = ds.friction.sel(time=slice("50ms", None))
    assert late.sizes["time"] == np.count_nonzero(ts["time"] >= 0.05 - 1e-12)


def test_open_run_time_is_a_duration_in_cf_seconds(tmp_path):
    make_run(tmp_path, steps=100)
    ds = open_run(tmp_path)
    assert ds.time.dtype == np.dtype("timedelta64[ns]")
    assert ds.time.encoding["units"] == "seconds"
    seconds = ds.time.values / np.timedelta64(1, "s")
    np.testing.assert_allclose(seconds, read_timeseries(tmp_path)["time"], rtol=0, atol=5e-10)
    ds.to_netcdf(tmp_path / "copy.nc", engine="h5netcdf")
    with xr.open_dataset(tmp_path / "copy.nc", engine="h5netcdf") as back:
        assert back.time.dtype == np.dtype("timedelta64[ns]")  # decoded as a duration again
        assert back.time.encoding["units"] == "seconds"
        np.testing.assert_array_equal(back.time.values, ds.time.values)


def test_open_run_is_lazy(tmp_path):
    dask = pytest.importorskip("dask.array")
    make_run(tmp_path, steps=100)
    ds = open_run(tmp_path)
    assert all(isinstance(v.data, dask.Array) for v in ds.data_vars.values())
    (tmp_path / "output.h5").rename(tmp_path / "moved.h5")  # nothing read yet, nothing held
    with pytest.raises(OSError):
        ds.friction.compute()
    (tmp_path / "moved.h5").rename(tmp_path / "output.h5")
    np.testing.assert_array_equal(ds.friction.values, read_timeseries(tmp_path)["friction"])


def test_open_fields_grids_and_grains(tmp_path):
    make_run(tmp_path, steps=100, snapshot_every=50)
    ds = open_fields(tmp_path)
    model = FakeModel()
    assert ds.pressure.dims == ("time", "y", "x")
    assert ds.pressure.shape == (2, len(model.gy), len(model.gx))
    np.testing.assert_allclose(ds.x.values, model.gx)
    np.testing.assert_allclose(ds.time.values, [0.05, 0.1])
    last = read_snapshot(tmp_path)
    np.testing.assert_array_equal(ds.pressure.isel(time=-1).values, last["pressure"])
    np.testing.assert_array_equal(ds.position_x.isel(time=-1).values, last["position"][:, 0])
    assert ds.radius.dims == ("time", "grain")
    assert ds.group.dtype == np.int8
    assert ds.contact_normal_force.dims == ("time", "contact")
    assert ds.contact_pairs.shape[-1] == 2
    assert ds.pressure.attrs["units"] == "Pa" and ds.velocity_y.attrs["units"] == "m/s"
    assert "grid_y" not in ds.coords  # fixed grid


def test_open_fields_dry_run_has_no_fluid(tmp_path):
    make_run(tmp_path, fluid=False, steps=50, snapshot_every=25)
    ds = open_fields(tmp_path)
    assert "pressure" not in ds and "x" not in ds.coords
    assert ds.sizes["time"] == 2 and "contact_stress" in ds
    assert "pressure_mean" not in open_run(tmp_path)


def test_open_fields_without_snapshots(tmp_path):
    make_run(tmp_path, steps=20, snapshot_every=None)
    ds = open_fields(tmp_path)
    assert ds.sizes.get("time", 0) == 0
