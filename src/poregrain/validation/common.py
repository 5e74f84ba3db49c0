"""Helpers shared by the validation tests: fits, grid averages, result records."""

from __future__ import annotations

import numpy as np

from ..fluid.field import FluidField
from ..state import GrainState


def linear_fit(x: np.ndarray, y: np.ndarray) -> dict[str, float]:
    """Least-squares line ``y = a + b x``: slope b, intercept a and R² [-]."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    A = np.stack([np.ones_like(x), x], axis=1)
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    res = y - A @ coef
    ss_tot = float(((y - y.mean()) ** 2).sum())
    r2 = 1.0 - float((res**2).sum()) / ss_tot if ss_tot > 0 else float("nan")
    return {"slope": float(coef[1]), "intercept": float(coef[0]), "r2": r2}


def node_solid_velocity(state: GrainState, field: FluidField) -> np.ndarray:
    """Area-weighted granular velocity on the fluid nodes, Eq. 22 with Eq. 19 weights.

    Returns (ny, nx, 2) [m/s]; nodes no free grain touches get NaN. Only free grains
    count (the walls' velocity is imposed, not granular motion).
    """
    nf = state.n_free
    nx, ny = field.nx, field.ny
    pos = state.position[:nf]
    area = np.pi * state.radius[:nf] ** 2
    dy = field.dy()
    fx = pos[:, 0] / field.dx
    j0 = np.floor(fx).astype(int) % nx
    wx = fx - np.floor(fx)
    j1 = (j0 + 1) % nx
    fy = np.clip((pos[:, 1] - field.y_bottom) / dy, 0.0, ny - 1.0)
    i0 = np.minimum(fy.astype(int), ny - 2)
    wy = fy - i0
    num = np.zeros((ny, nx, 2))
    den = np.zeros((ny, nx))
    vel = state.velocity[:nf]
    for ii, jj, w in (
        (i0, j0, (1 - wx) * (1 - wy)),
        (i0, j1, wx * (1 - wy)),
        (i0 + 1, j0, (1 - wx) * wy),
        (i0 + 1, j1, wx * wy),
    ):
        wa = w * area
        np.add.at(den, (ii, jj), wa)
        np.add.at(num[..., 0], (ii, jj), wa * vel[:, 0])
        np.add.at(num[..., 1], (ii, jj), wa * vel[:, 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        out = num / den[..., None]
    out[den <= 0.0] = np.nan
    return out
