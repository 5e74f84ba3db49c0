"""VTK export round-trips through meshio.read."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from poregrain.write.hdf5 import read_snapshot
from poregrain.write.vtk import contact_segments, export_vtk
from test_hdf5 import make_run

meshio = pytest.importorskip("meshio")


def test_export_round_trip(tmp_path):
    make_run(tmp_path, steps=100, snapshot_every=50)
    paths = export_vtk(tmp_path)
    names = sorted(p.name for p in paths)
    assert "grains_000001.vtu" in names and "fluid_000000.vtu" in names
    assert {"grains.pvd", "contacts.pvd", "fluid.pvd"} <= set(names)
    assert all(p.parent == tmp_path / "vtk" for p in paths)

    snap = read_snapshot(tmp_path, 1)
    grains = meshio.read(tmp_path / "vtk" / "grains_000001.vtu")
    np.testing.assert_allclose(grains.points[:, :2], snap["position"])
    np.testing.assert_allclose(grains.points[:, 2], 0.0)
    for name in ("radius", "omega", "contact_stress"):
        np.testing.assert_allclose(grains.point_data[name], snap[name])
    np.testing.assert_allclose(grains.point_data["velocity"][:, :2], snap["velocity"])
    np.testing.assert_array_equal(grains.point_data["group"], snap["group"])

    fluid = meshio.read(tmp_path / "vtk" / "fluid_000001.vtu")
    nx, ny = len(snap["grid_x"]), len(snap["grid_y"])
    xy = fluid.points[:, :2].reshape(ny, nx, 2)
    np.testing.assert_allclose(xy[0, :, 0], snap["grid_x"])
    np.testing.assert_allclose(xy[:, 0, 1], snap["grid_y"])
    np.testing.assert_allclose(fluid.point_data["pressure"].reshape(ny, nx), snap["pressure"])
    np.testing.assert_allclose(fluid.point_data["porosity"].reshape(ny, nx), snap["porosity_field"])
    assert fluid.cells_dict["quad"].shape == ((nx - 1) * (ny - 1), 4)


def test_contacts_never_span_the_box(tmp_path):
    make_run(tmp_path, steps=50, snapshot_every=50)
    export_vtk(tmp_path, out_dir=tmp_path / "out")
    snap = read_snapshot(tmp_path, 0)
    mesh = meshio.read(tmp_path / "out" / "contacts_000000.vtu")
    lines = mesh.cells_dict["line"]
    length = np.abs(np.diff(mesh.points[lines][:, :, 0], axis=1)).max()
    assert length < snap["box_length"] / 2
    force = mesh.cell_data_dict["normal_force"]["line"]
    contact = mesh.cell_data_dict["contact"]["line"]
    np.testing.assert_allclose(force, snap["contact_normal_force"][contact])
    assert len(lines) > len(snap["contact_pairs"])  # wrapped contacts got two lines
    assert set(contact) == set(range(len(snap["contact_pairs"])))


def test_pvd_lists_times(tmp_path):
    make_run(tmp_path, fluid=False, steps=100, snapshot_every=50)
    paths = export_vtk(tmp_path)
    assert not any(p.name.startswith("fluid") for p in paths)
    root = ET.parse(tmp_path / "vtk" / "grains.pvd").getroot()
    sets = root.findall("./Collection/DataSet")
    assert [d.get("file") for d in sets] == ["grains_000000.vtu", "grains_000001.vtu"]
    np.testing.assert_allclose([float(d.get("timestep")) for d in sets], [0.05, 0.1])


def test_contact_segments_periodic_image():
    pos = np.array([[0.1, 0.5], [9.9, 0.5], [5.0, 0.5], [5.5, 0.5]])
    start, end, contact = contact_segments(pos, np.array([[0, 1], [2, 3]]), 10.0)
    np.testing.assert_allclose(start, [[0.1, 0.5], [5.0, 0.5], [9.9, 0.5]])
    np.testing.assert_allclose(end, [[-0.1, 0.5], [5.5, 0.5], [10.1, 0.5]])
    np.testing.assert_array_equal(contact, [0, 1, 0])
