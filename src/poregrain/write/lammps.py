"""Export a run's grain snapshots as a LAMMPS text dump, which OVITO reads as particles.

Each snapshot becomes one frame::

    ITEM: TIME
    <simulated time [s]>
    ITEM: TIMESTEP
    <iteration>
    ITEM: NUMBER OF ATOMS
    <N>
    ITEM: BOX BOUNDS pp ff pp
    0 <L_x>                       x: periodic [m]
    <y_lo> <y_hi>                 y: fixed, the wall lines ± the largest radius [m]
    <-r_max> <r_max>              z: the 2D layer is one grain thick [m]
    ITEM: ATOMS id type x y z vx vy vz radius omegaz contact_stress

``id`` is the grain index + 1, ``type`` the grain group + 1 (1 free, 2 bottom wall, 3 top
wall); positions [m], velocities [m/s], ``radius`` [m], ``omegaz`` [rad/s] and
``contact_stress`` [Pa] (contact-borne mean normal stress of the grain). OVITO maps the
standard column names to its Position, Velocity, Radius and Angular Velocity properties
and keeps ``contact_stress`` as a user property (colour with *Color coding*). SI units
throughout (LAMMPS's ``units si``).

Contacts are not part of a dump (OVITO reads bonds only from data files); draw force
chains from the VTK export (:mod:`poregrain.write.vtk`).

Example:
    >>> from poregrain.write.lammps import export_lammps  # doctest: +SKIP
    >>> export_lammps("runs/demo")                          # doctest: +SKIP
    [PosixPath('runs/demo/lammps/grains.dump')]
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from poregrain.write.readers import find_output, read_snapshot, snapshot_indices

__all__ = ["COLUMNS", "export_lammps", "write_frame"]

#: Per-atom columns of every frame, in order.
COLUMNS = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "radius", "omegaz", "contact_stress")


def write_frame(stream: TextIO, snapshot: dict[str, Any]) -> None:
    """Write one snapshot as one LAMMPS dump frame.

    Args:
        stream: text stream to write to.
        snapshot: as returned by :func:`poregrain.write.hdf5.read_snapshot` (position
            (N, 2) [m] and radius (N,) [m] required; velocity [m/s], omega [rad/s],
            group, contact_stress [Pa], box_length, y_bottom, y_top [m], time [s] and
            iteration used when present).
    """
    position = np.asarray(snapshot["position"], dtype=float).reshape(-1, 2)
    radius = np.asarray(snapshot["radius"], dtype=float)
    n = len(position)
    velocity = np.asarray(snapshot.get("velocity", np.zeros((n, 2))), dtype=float).reshape(-1, 2)
    omega = np.asarray(snapshot.get("omega", np.zeros(n)), dtype=float)
    group = np.asarray(snapshot.get("group", np.zeros(n)), dtype=np.int64)
    stress = np.asarray(snapshot.get("contact_stress", np.zeros(n)), dtype=float)
    r_max = float(radius.max()) if n else 0.0
    lx = snapshot.get("box_length")
    if lx:
        x_lo, x_hi = 0.0, float(lx)
    else:
        x_lo = float(np.min(position[:, 0] - radius)) if n else 0.0
        x_hi = float(np.max(position[:, 0] + radius)) if n else 1.0
    y_lo = float(snapshot.get("y_bottom", np.min(position[:, 1]) if n else 0.0)) - r_max
    y_hi = float(snapshot.get("y_top", np.max(position[:, 1]) if n else 1.0)) + r_max
    if n:  # every centre inside the fixed y bounds (free grains may poke past the wall line)
        y_lo = min(y_lo, float(np.min(position[:, 1] - radius)))
        y_hi = max(y_hi, float(np.max(position[:, 1] + radius)))
    z = r_max if r_max > 0 else 0.5 * (y_hi - y_lo)
    stream.write(f"ITEM: TIME\n{float(snapshot.get('time', 0.0)):.17g}\n")
    stream.write(f"ITEM: TIMESTEP\n{int(snapshot.get('iteration', 0))}\n")
    stream.write(f"ITEM: NUMBER OF ATOMS\n{n}\n")
    stream.write("ITEM: BOX BOUNDS pp ff pp\n")
    stream.write(f"{x_lo:.17g} {x_hi:.17g}\n{y_lo:.17g} {y_hi:.17g}\n{-z:.17g} {z:.17g}\n")
    stream.write("ITEM: ATOMS " + " ".join(COLUMNS) + "\n")
    table = np.column_stack(
        [
            np.arange(1, n + 1),
            group + 1,
            position,
            np.zeros(n),
            velocity,
            np.zeros(n),
            radius,
            omega,
            stress,
        ]
    )
    np.savetxt(stream, table, fmt=["%d", "%d"] + ["%.9g"] * (len(COLUMNS) - 2))


def export_lammps(
    directory: str | os.PathLike,
    out_dir: str | os.PathLike | None = None,
    per_snapshot: bool = False,
) -> list[Path]:
    """Write the grains of every snapshot of a run as a LAMMPS text dump for OVITO.

    Args:
        directory: run folder holding ``output.h5`` (or the file itself).
        out_dir: where to write; default ``<run folder>/lammps``.
        per_snapshot: one file ``grains_<index:06d>.dump`` per snapshot (OVITO: open one
            with the wildcard ``grains_*.dump``) instead of one multi-frame
            ``grains.dump`` [default].

    Returns:
        The written paths.

    Raises:
        ValueError: if the run has no snapshots.
    """
    h5 = find_output(directory)
    indices = snapshot_indices(h5)
    if not indices:
        raise ValueError(f"{h5} holds no snapshots to export")
    out = Path(out_dir) if out_dir is not None else h5.parent / "lammps"
    out.mkdir(parents=True, exist_ok=True)
    if per_snapshot:
        written = []
        for index in indices:
            path = out / f"grains_{index:06d}.dump"
            with open(path, "w") as stream:
                write_frame(stream, read_snapshot(h5, index))
            written.append(path)
        return written
    path = out / "grains.dump"
    tmp = path.with_suffix(".dump.tmp")
    with open(tmp, "w") as stream:
        for index in indices:
            write_frame(stream, read_snapshot(h5, index))
    tmp.replace(path)
    return [path]
