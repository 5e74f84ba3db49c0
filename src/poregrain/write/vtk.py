"""Export a run's snapshots to VTK files for ParaView (via meshio).

Per snapshot ``k`` (six digits, the HDF5 snapshot index) it writes

* ``grains_k.vtu``: one vertex cell per grain at (x, y, 0) [m]; point data ``radius``
  [m], ``velocity`` (3 components, [m/s]), ``omega`` [rad/s], ``contact_stress`` [Pa],
  ``group`` (0 free, 1 bottom wall, 2 top wall). In ParaView draw them with the *Point
  Gaussian* representation, scale array ``radius`` (or a *Glyph* filter, sphere, scale
  by ``radius``, factor 2);
* ``contacts_k.vtu``: one line cell per contact between the two grain centres, cell data
  ``normal_force``, ``tangential_force`` [N] and ``contact`` (index into the snapshot's
  contact list). A contact across the periodic x boundary is drawn as two lines, each
  from a grain to the periodic image of the other (image points are appended after the
  N grain centres), so no line spans the box;
* ``fluid_k.vtu`` (with fluid): the fluid grid nodes (x_i, y_j, 0), point index
  ``j * nx + i``, joined by quad cells; point data ``pressure`` [Pa], ``porosity`` [-];

and one ``grains.pvd``, ``contacts.pvd``, ``fluid.pvd`` collection each, listing the
files with their simulated times [s]: open the ``.pvd`` in ParaView to get a time series.

Example:
    >>> from poregrain.write.vtk import export_vtk  # doctest: +SKIP
    >>> export_vtk("runs/demo")                     # doctest: +SKIP
    [PosixPath('runs/demo/vtk/grains_000000.vtu'), ...]
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

import numpy as np

from poregrain.write.readers import find_output, read_snapshot, snapshot_indices

__all__ = ["contact_segments", "export_vtk", "write_pvd"]


def _points3(xy: np.ndarray) -> np.ndarray:
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    return np.column_stack([xy, np.zeros(len(xy))])


def contact_segments(
    position: np.ndarray, pairs: np.ndarray, box_length: float | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Line segments between contacting grain centres, periodic images handled.

    A pair whose x separation exceeds ``box_length / 2`` touches across the periodic
    boundary; it yields two segments, from each grain to the image of the other shifted
    by ±L_x, so that (clipped to the box) both halves are drawn and none spans the box.

    Args:
        position: grain centres (N, 2) [m].
        pairs: contacts (M, 2) grain indices.
        box_length: periodic length L_x [m]; ``None`` for no periodicity.

    Returns:
        ``(start, end, contact)``: segment end points (K, 2) [m] and, for each segment,
        the index of its contact in ``pairs`` (K,).
    """
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    position = np.asarray(position, dtype=float)
    a, b = position[pairs[:, 0]], position[pairs[:, 1]]
    contact = np.arange(len(pairs))
    if not box_length:
        return a, b, contact
    dx = b[:, 0] - a[:, 0]
    shift = -np.round(dx / box_length) * box_length  # image of b nearest to a
    wrapped = shift != 0
    b_image = b.copy()
    b_image[:, 0] += shift
    a_image = a[wrapped].copy()
    a_image[:, 0] -= shift[wrapped]
    start = np.vstack([a, b[wrapped]])
    end = np.vstack([b_image, a_image])
    return start, end, np.concatenate([contact, contact[wrapped]])


def write_pvd(path: str | os.PathLike, entries: list[tuple[float, str]]) -> Path:
    """Write a ParaView collection file.

    Args:
        path: the ``.pvd`` file.
        entries: ``(time [s], file name relative to the .pvd)`` pairs.

    Returns:
        The written path.
    """
    path = Path(path)
    lines = [
        '<?xml version="1.0"?>',
        '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
        "  <Collection>",
    ]
    for time, name in entries:
        lines.append(
            f'    <DataSet timestep="{time:.17g}" group="" part="0" file={quoteattr(name)}/>'
        )
    lines += ["  </Collection>", "</VTKFile>", ""]
    path.write_text("\n".join(lines))
    return path


def _grains_mesh(snapshot: dict[str, Any]) -> Any:
    import meshio

    position = snapshot["position"]
    n = len(position)
    point_data: dict[str, np.ndarray] = {}
    for name in ("radius", "omega", "contact_stress"):
        if name in snapshot:
            point_data[name] = np.asarray(snapshot[name], dtype=float)
    if "velocity" in snapshot:
        point_data["velocity"] = _points3(snapshot["velocity"])
    if "group" in snapshot:
        point_data["group"] = np.asarray(snapshot["group"], dtype=np.int32)
    cells = [("vertex", np.arange(n, dtype=np.int64).reshape(-1, 1))]
    return meshio.Mesh(_points3(position), cells, point_data=point_data)


def _contacts_mesh(snapshot: dict[str, Any]) -> Any:
    import meshio

    position = np.asarray(snapshot["position"], dtype=float)
    pairs = np.asarray(snapshot.get("contact_pairs", np.zeros((0, 2))), dtype=np.int64)
    pairs = pairs.reshape(-1, 2)
    start, end, contact = contact_segments(position, pairs, snapshot.get("box_length"))
    n, m = len(position), len(pairs)
    wrapped = contact[m:]  # contacts across the periodic boundary
    k = len(wrapped)
    # points: grain centres, then images of b (for a -> b'), then images of a (b -> a')
    points = np.vstack([position, end[:m][wrapped], end[m:]])
    lines = pairs.copy()
    lines[wrapped, 1] = n + np.arange(k)
    second = np.column_stack([pairs[wrapped, 1], n + k + np.arange(k)])
    lines = np.vstack([lines, second])
    cell_data = {}
    for name, key in (
        ("normal_force", "contact_normal_force"),
        ("tangential_force", "contact_tangential_force"),
    ):
        if key in snapshot:
            cell_data[name] = [np.asarray(snapshot[key], dtype=float)[contact]]
    cell_data["contact"] = [contact.astype(np.int64)]
    return meshio.Mesh(_points3(points), [("line", lines)], cell_data=cell_data)


def _fluid_mesh(snapshot: dict[str, Any]) -> Any:
    import meshio

    gx = np.asarray(snapshot["grid_x"], dtype=float)
    gy = np.asarray(snapshot["grid_y"], dtype=float)
    nx, ny = len(gx), len(gy)
    xx, yy = np.meshgrid(gx, gy)  # (ny, nx): point j * nx + i
    points = np.column_stack([xx.ravel(), yy.ravel(), np.zeros(nx * ny)])
    idx = np.arange(nx * ny).reshape(ny, nx)
    quads = np.column_stack(
        [
            idx[:-1, :-1].ravel(),
            idx[:-1, 1:].ravel(),
            idx[1:, 1:].ravel(),
            idx[1:, :-1].ravel(),
        ]
    )
    point_data = {}
    if "pressure" in snapshot:
        point_data["pressure"] = np.asarray(snapshot["pressure"], dtype=float).ravel()
    if "porosity_field" in snapshot:
        point_data["porosity"] = np.asarray(snapshot["porosity_field"], dtype=float).ravel()
    return meshio.Mesh(points, [("quad", quads)], point_data=point_data)


def export_vtk(
    directory: str | os.PathLike,
    out_dir: str | os.PathLike | None = None,
    binary: bool = True,
) -> list[Path]:
    """Write VTK files of every snapshot of a run, and ``.pvd`` time collections.

    Args:
        directory: run folder holding ``output.h5`` (or the file itself).
        out_dir: where to write; default ``<run folder>/vtk``.
        binary: binary (compressed) or ASCII ``.vtu`` [default binary].

    Returns:
        Every written path: the ``.vtu`` files in snapshot order, then the ``.pvd`` files.
    """
    h5 = find_output(directory)
    out = Path(out_dir) if out_dir is not None else h5.parent / "vtk"
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    collections: dict[str, list[tuple[float, str]]] = {"grains": [], "contacts": [], "fluid": []}
    for index in snapshot_indices(h5):
        snapshot = read_snapshot(h5, index)
        meshes = {"grains": _grains_mesh(snapshot), "contacts": _contacts_mesh(snapshot)}
        if "grid_x" in snapshot and "grid_y" in snapshot:
            meshes["fluid"] = _fluid_mesh(snapshot)
        for kind, mesh in meshes.items():
            path = out / f"{kind}_{index:06d}.vtu"
            mesh.write(path, file_format="vtu", binary=binary)
            written.append(path)
            collections[kind].append((float(snapshot["time"]), path.name))
    for kind, entries in collections.items():
        if entries:
            written.append(write_pvd(out / f"{kind}.pvd", entries))
    return written
