"""Uniform suspensions and gravity-settled beds between rough walls (sedimentation and
fluidization setups)."""

from __future__ import annotations

import math

import numpy as np

from ..grains.packing import grain_diameters, layer_thickness, wall_row
from ..state import Box, GrainState


def uniform_suspension(
    columns: int,
    height: float,
    solid_fraction: float,
    diameter: float = 1e-3,
    seed: int = 1,
    density: float = 2640.0,
) -> tuple[GrainState, Box]:
    """Free grains on a jittered triangular lattice of uniform 2D solid fraction.

    Args:
        columns: wall grains per wall (L_x ≈ ``columns`` d).
        height: distance between the wall lines [diameters].
        solid_fraction: 2D solid fraction 1 − Φ of the lattice [-]; at most about 0.6
            (nearest lattice neighbours must stay 1.2 d apart, the largest diameter).
        diameter: mean diameter d [m]; sizes as ``grain_diameters`` (0.8–1.2 d).
        seed: RNG seed; density: ρ_s [kg/m³].

    Returns:
        (state, box), bottom wall line at y = 0, top at ``height·d``; thickness h = ΣV/ΣA.
    """
    rng = np.random.default_rng(seed)
    d = diameter
    xb, rb, length = wall_row(columns, None, d, rng)
    top = height * d
    mean_area = math.pi * 0.25 * d * d * 1.0133  # E[d²] of the truncated normal ≈ 1.0133 d²
    cell = mean_area / solid_fraction
    a0 = math.sqrt(2.0 * cell / math.sqrt(3.0))
    ncol = max(1, int(length / a0))
    a = length / ncol
    b = cell / a
    gap = min(a, math.hypot(0.5 * a, b)) - 1.2 * d
    if gap <= 0.0:
        raise ValueError(
            f"solid_fraction = {solid_fraction}: too dense for a non-overlapping lattice "
            f"(nearest neighbours {gap / d + 1.2:.3f} d apart, need > 1.2 d)"
        )
    jit = 0.45 * gap
    y0 = 1.2 * d + jit  # clear of the wall half grains (radius <= 0.6 d) after the jitter
    nrow = int((top - 1.2 * d - jit - y0) / b) + 1
    k = np.arange(ncol * nrow)
    row = k // ncol
    x = ((k % ncol) + 0.5 * (row % 2) + 0.25) * a
    y = y0 + row * b
    x = np.mod(x + rng.uniform(-jit, jit, k.size), length)
    y = y + rng.uniform(-jit, jit, k.size)
    n_free = k.size
    dfree = grain_diameters(n_free, d, rng)
    xt, rt, _ = wall_row(columns, length, d, rng)
    pos = np.zeros((n_free + 2 * columns, 2))
    pos[:n_free, 0] = x
    pos[:n_free, 1] = y
    pos[n_free : n_free + columns, 0] = xb
    pos[n_free + columns :, 0] = xt
    pos[n_free + columns :, 1] = top
    radius = np.concatenate([0.5 * dfree, rb, rt])
    state = GrainState(
        pos, np.zeros_like(pos), np.zeros(pos.shape[0]), radius, n_free, columns, columns, density
    )
    return state, Box(length, 0.0, top, layer_thickness(radius[:n_free]))
