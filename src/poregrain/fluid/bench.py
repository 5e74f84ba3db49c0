"""Micro-benchmark of `poregrain.fluid.step.fluid_step` (for ``poregrain bench``).

`time_fluid_step` builds a synthetic layer (the jittered square lattice of
``tests/fluid/fluid_lattice.py``: free grains between two walls of half grains), packs the
default `PoreFluid` for an (ny, nx) grid and times `fluid_step` called from a compiled loop,
as the coupled engine calls it. Two position sets that differ by a small compaction are used
in turn, so every call sees a porosity change (the forcing's logs are really evaluated).
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit

from poregrain.fluid import layout as K
from poregrain.fluid.field import pack_parameters
from poregrain.fluid.pore_fluid import PoreFluid
from poregrain.fluid.step import fluid_init, fluid_step
from poregrain.grains.packing import layer_thickness
from poregrain.libm import power


def synthetic_layer(n_free=1680, nx=12, ny=35, seed=0):
    """Grain arrays for a layer of about ``n_free`` free grains (diameter a = 1 mm).

    Columns ``mx = 2 nx`` (grid spacing 2a in x), rows ``my = ceil(n_free/mx)`` of free
    grains jittered by ±0.1a, ``mx`` half grains on each wall line; the first ``n_free``
    lattice grains are kept. Returns a dict like ``fluid_lattice.make_lattice``.
    """
    a = 1e-3
    mx = 2 * nx
    my = -(-n_free // mx) + 1  # free rows 1..my-1
    rng = np.random.default_rng(seed)
    xs = np.arange(mx) * a
    fx, fy = np.meshgrid(xs, np.arange(1, my) * a)
    free = np.column_stack([fx.ravel(), fy.ravel()])[:n_free]
    free += rng.uniform(-0.1 * a, 0.1 * a, free.shape)
    free[:, 0] %= mx * a
    bottom = np.column_stack([xs, np.zeros(mx)])
    top = np.column_stack([xs, np.full(mx, my * a)])
    pos = np.ascontiguousarray(np.vstack([free, bottom, top]))
    n = len(pos)
    radius = 0.5 * a * rng.uniform(0.8, 1.2, n)
    volume = 4.0 / 3.0 * np.pi * power(radius, 3)
    h = layer_thickness(radius[:n_free])
    return dict(pos=pos, vel=np.zeros((n, 2)), radius=radius, volume=volume, n_free=n_free,
                n_bottom=mx, Lx=mx * a, y_bottom=0.0, y_top=my * a, thickness=h)  # fmt: skip


@njit(cache=True)
def fluid_step_loop(n, fl, pos_a, pos_b, vel, radius, volume, n_free, n_bottom, Lx, yb, yt_a,
                    yt_b, dt, force):  # fmt: skip
    """``n`` calls of `fluid_step` from a compiled loop, as the engine makes them, with the
    grains alternately at ``pos_a`` (top wall at ``yt_a``) and ``pos_b`` (``yt_b``) [m], so that
    every call sees a porosity change; returns the last bottom-wall force [N]."""
    fb = 0.0
    for s in range(n):
        if s % 2 == 0:
            fb, ft = fluid_step(fl, pos_a, vel, radius, volume, n_free, n_bottom, Lx, yb, yt_a, dt,
                                force)  # fmt: skip
        else:
            fb, ft = fluid_step(fl, pos_b, vel, radius, volume, n_free, n_bottom, Lx, yb, yt_b, dt,
                                force)  # fmt: skip
    return fb


def time_fluid_step(n_free=1680, nx=12, ny=35, repeats=7, calls=2000, fluid=None) -> float:
    """Time one `fluid_step` call [µs] for ``n_free`` free grains on an (ny, nx) grid.

    After a compile/warm-up run, ``repeats`` timings of ``calls`` consecutive calls each; the
    best (least disturbed) mean per call is returned. ``fluid`` defaults to `PoreFluid()`
    (``forcing="porosity_rate"``, ``substeps=1``, drained walls).
    """
    fluid = PoreFluid() if fluid is None else fluid
    lay = synthetic_layer(n_free, nx, ny)
    strain = 1e-6  # compaction between the two position sets
    pos_a = lay["pos"]
    pos_b = pos_a.copy()
    pos_b[:, 1] *= 1.0 - strain
    yt_a = lay["y_top"]
    yt_b = yt_a * (1.0 - strain)
    ip, rp = pack_parameters(fluid, nx, ny)
    P = np.zeros((ny, nx))
    phi = np.ones((ny, nx))
    phi_prev = np.ones((ny, nx))
    work = np.zeros(K.work_size(nx, ny))
    clock = np.zeros(K.N_CLOCK)
    force = np.zeros_like(pos_a)
    fluid_init(P, phi, phi_prev, clock, work, ip, rp, pos_a, lay["radius"], lay["n_free"],
               lay["n_bottom"], lay["Lx"], lay["y_bottom"], yt_a, lay["thickness"])  # fmt: skip
    fl = K.FluidArrays(P, phi, phi_prev, clock, work, ip, rp, pos_a.copy(),
                       np.zeros((2, len(pos_a), 2)), lay["thickness"])  # fmt: skip
    args = (fl, pos_a, pos_b, lay["vel"], lay["radius"], lay["volume"], lay["n_free"],
            lay["n_bottom"], lay["Lx"], lay["y_bottom"], yt_a, yt_b, 1e-7, force)  # fmt: skip
    fluid_step_loop(2, *args)
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fluid_step_loop(calls, *args)
        best = min(best, (time.perf_counter() - t0) / calls)
    return best * 1e6


if __name__ == "__main__":
    for nf, nx, ny in ((1680, 12, 35), (420, 6, 18), (6720, 24, 70)):
        print(f"fluid_step n_free={nf} grid {ny}x{nx}: {time_fluid_step(nf, nx, ny):.2f} us")
