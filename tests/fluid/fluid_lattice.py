"""Synthetic grain arrays for the fluid tests (no grain engine needed)."""

import numpy as np


def make_lattice(mx=24, my=20, a=1e-3, radius_factor=0.5, shift=0.0, ay=None):
    """Square (or rectangular, spacing ``ay`` in y) lattice between two walls of half grains.

    Free grains at x = (k + shift) a, y = m ay (m = 1..my−1); bottom wall grains at y = 0,
    top wall grains at y = my·ay, same x. Returns a dict of contiguous arrays in the
    docs/architecture.md layout plus the exact lattice porosity 1 − πR²/(a·ay).
    """
    ay = a if ay is None else ay
    R = radius_factor * a
    xs = (np.arange(mx) + shift) * a
    rows = np.arange(1, my) * ay
    fx, fy = np.meshgrid(xs, rows)
    free = np.column_stack([fx.ravel(), fy.ravel()])
    bottom = np.column_stack([xs, np.zeros(mx)])
    top = np.column_stack([xs, np.full(mx, my * ay)])
    pos = np.ascontiguousarray(np.vstack([free, bottom, top]))
    n = len(pos)
    radius = np.full(n, R)
    volume = 4.0 / 3.0 * np.pi * radius**3
    h = volume[: len(free)].sum() / (np.pi * radius[: len(free)] ** 2).sum()
    return dict(
        pos=pos,
        vel=np.zeros((n, 2)),
        radius=radius,
        volume=volume,
        n_free=len(free),
        n_bottom=mx,
        Lx=mx * a,
        y_bottom=0.0,
        y_top=my * ay,
        thickness=h,
        phi_exact=1.0 - np.pi * R**2 / (a * ay),
        a=a,
    )


def compacted(lat, height, rate):
    """Lattice ``lat`` uniformly strained in y to wall height ``height`` [m] with
    dH/dt = ``rate`` [m/s]: positions and velocities (affine, bottom wall fixed)."""
    H0 = lat["y_top"] - lat["y_bottom"]
    pos = lat["pos"].copy()
    pos[:, 1] = lat["y_bottom"] + (lat["pos"][:, 1] - lat["y_bottom"]) * height / H0
    vel = np.zeros_like(pos)
    vel[:, 1] = (pos[:, 1] - lat["y_bottom"]) * rate / height
    return pos, vel
