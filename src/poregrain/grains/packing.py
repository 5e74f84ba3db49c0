"""Grain sizes, rough walls, loose packings and their compaction (section 5; model.md §2, §4).

Sizes: Gaussian with mean d and standard deviation d, truncated (redrawn) outside
``[0.8 d, 1.2 d]`` — "clipped at ±0.2 d" read as truncation, which makes the distribution
close to uniform on that interval (clamping would pile most grains onto the two bounds).
"""

from __future__ import annotations

import numpy as np

from ..libm import power
from ..state import Box, GrainState


def grain_diameters(
    n: int, diameter: float, rng: np.random.Generator, spread: float = 1.0, clip: float = 0.2
) -> np.ndarray:
    """``n`` diameters [m]: normal(d, spread·d) truncated to [(1−clip)d, (1+clip)d]."""
    out = np.empty(0)
    while out.size < n:
        draw = rng.normal(diameter, spread * diameter, size=max(64, 4 * (n - out.size)))
        keep = draw[np.abs(draw - diameter) <= clip * diameter]
        out = np.concatenate([out, keep])
    return out[:n]


def wall_row(n: int, length: float | None, diameter: float, rng: np.random.Generator):
    """A row of ``n`` touching half grains; returns (x centres, radii, length).

    With ``length=None`` the row sets the periodic length (sum of its diameters); otherwise
    its diameters are scaled to close the period exactly.
    """
    d = grain_diameters(n, diameter, rng)
    if length is not None:
        d *= length / d.sum()
    length = float(d.sum())
    x = np.cumsum(d) - 0.5 * d
    return x, 0.5 * d, length


def loose_packing(
    columns: int = 24,
    rows: int = 70,
    diameter: float = 1e-3,
    seed: int = 0,
    density: float = 2640.0,
    spacing: float = 1.3,
) -> tuple[GrainState, Box]:
    """Free grains on a jittered loose lattice between two rough walls.

    Args:
        columns: wall grains per wall (the layer is about ``columns`` diameters wide).
        rows: ``columns × rows`` free grains.
        diameter: mean grain diameter d [m].
        seed: RNG seed (the same seed gives the same packing).
        density: ρ_s [kg/m³].
        spacing: lattice spacing in units of the largest diameter (> 1: no overlaps).
    """
    rng = np.random.default_rng(seed)
    n_free = columns * rows
    xb, rb, length = wall_row(columns, None, diameter, rng)
    d = grain_diameters(n_free, diameter, rng)
    pitch = spacing * 1.2 * diameter
    ncol = max(1, int(length / pitch))
    pitch_x = length / ncol
    nrow = -(-n_free // ncol)
    jitter = 0.5 * (pitch - 1.2 * diameter)
    k = np.arange(n_free)
    x = (k % ncol + 0.5) * pitch_x + rng.uniform(-jitter, jitter, n_free) * (pitch_x > pitch)
    x = np.mod(x, length)
    y0 = 0.6 * diameter + 0.5 * pitch
    y = y0 + (k // ncol) * pitch + rng.uniform(-jitter, jitter, n_free)
    y_top = y0 + (nrow - 1) * pitch + 0.5 * pitch + 0.6 * diameter
    xt, rt, _ = wall_row(columns, length, diameter, rng)
    xt = np.mod(xt + 0.5 * rng.uniform() * length, length)
    pos = np.zeros((n_free + 2 * columns, 2))
    pos[:n_free, 0] = x
    pos[:n_free, 1] = y
    pos[n_free : n_free + columns, 0] = xb
    pos[n_free : n_free + columns, 1] = 0.0
    pos[n_free + columns :, 0] = xt
    pos[n_free + columns :, 1] = y_top
    radius = np.concatenate([0.5 * d, rb, rt])
    state = GrainState(
        pos, np.zeros_like(pos), np.zeros(pos.shape[0]), radius, n_free, columns, columns, density
    )
    return state, Box(length, 0.0, float(y_top), layer_thickness(radius[:n_free]))


def layer_thickness(radius: np.ndarray) -> float:
    """Out-of-plane thickness [m] that makes the discs' area × thickness the spheres' volume:
    Σ (4/3) r³ / Σ r² over the free grains' radii [m] (cubes through the C library)."""
    return float((4.0 / 3.0 * power(radius, 3)).sum() / (radius**2).sum())


def layer_porosity(state: GrainState, box: Box) -> float:
    """2D porosity between the wall lines: free grains whole, wall grains' inner halves."""
    area = np.pi * (state.radius[: state.n_free] ** 2).sum()
    area += 0.5 * np.pi * (state.radius[state.n_free :] ** 2).sum()
    return float(1.0 - area / (box.length * box.height))
