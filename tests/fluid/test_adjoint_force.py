"""The adjoint fluid force (``fluid.grain_force = "adjoint"``, docs/physics.md): the transpose
of the staggered ∇·u_s deposit, so the fluid's power on the grains and walls is exactly
minus the p dV power of the Eq. 15 forcing, −Σ_n h V_n P_n ∇·u_s — for any pressure field
and any grain velocities (summation by parts, round-off). The central-difference force of
Eq. 8 is not: it misses the grid-scale part of P."""

import numpy as np
import pytest
from fluid_lattice import make_lattice

from poregrain.config import load_config
from poregrain.errors import ConfigError
from poregrain.fluid import layout as K
from poregrain.fluid.pore_fluid import PoreFluid
from poregrain.fluid.pressure import (
    face_gradient_field,
    gradient_field,
    row_height,
    staggered_divergence,
    wall_forces,
)
from poregrain.fluid.transfer import deposit_grains, gather_forces


def _layer(seed: int):
    """A jittered lattice (grains off the nodes, some beyond the wall lines' half cells)
    with random velocities; walls rigid (one velocity each, the top one also sheared)."""
    rng = np.random.default_rng(seed)
    lat = make_lattice(mx=12, my=10)
    nf, nb = lat["n_free"], lat["n_bottom"]
    pos = lat["pos"].copy()
    pos[:nf] += rng.uniform(-0.45, 0.45, (nf, 2)) * lat["a"]
    vel = np.zeros_like(pos)
    vel[:nf] = rng.normal(0.0, 0.3, (nf, 2))
    v_b, v_t = 0.07, -0.11
    vel[nf : nf + nb] = (0.0, v_b)
    vel[nf + nb :] = (0.76, v_t)  # the shear along x
    return lat, pos, vel, v_b, v_t


def _powers(seed: int, adjoint: bool, uniform_wall_rows: bool = True):
    """(p dV power into the fluid, the fluid force's power on grains and walls) [W]."""
    lat, pos, vel, v_b, v_t = _layer(seed)
    nx, ny = 6, 8  # grid spacing 2 a in x; the rows need not match the lattice
    Lx, y0, y1, h = lat["Lx"], lat["y_bottom"], lat["y_top"], lat["thickness"]
    dx, dy = Lx / nx, (y1 - y0) / (ny - 1)
    n = nx * ny
    solid, wall_b, wall_t = np.zeros(n), np.zeros(nx), np.zeros(nx)
    ux, uy = np.zeros(2 * n), np.zeros(2 * (ny + 1) * nx)
    vb, vt = deposit_grains(solid, wall_b, wall_t, ux, uy, pos, vel, pos.copy(), lat["radius"],
                            lat["n_free"], lat["n_bottom"], nx, ny, 1 / dx, 1 / dy, y0, True,
                            False, 0.0, Lx)  # fmt: skip
    assert (vb, vt) == (v_b, v_t)
    div = np.zeros(n)
    staggered_divergence(div, ux, uy, vb, vt, nx, ny, dx, dy)
    rng = np.random.default_rng(100 + seed)
    P = rng.normal(0.0, 1e6, (ny, nx))  # odd–even content included
    if uniform_wall_rows:  # drained walls: one pressure along each wall row
        P[0], P[-1] = 2e5, -3e5
    volume_n = np.array([dx * row_height(i, ny, dy) for i in range(ny)])
    p_dv = -h * float(np.sum(volume_n[:, None] * P * div.reshape(ny, nx)))
    gx, gy = np.zeros(n), np.zeros(n)
    if adjoint:
        face_gradient_field(gx, gy, P.reshape(n), ux, uy, nx, ny, dx, dy, h)
    else:
        solid_free = np.clip(solid / np.repeat(volume_n, nx), 1.0 - K.PHI_MAX, 1.0)
        gradient_field(gx, gy, P.reshape(n), solid_free, nx, ny, 1 / dx, 1 / dy)
    force = np.zeros_like(pos)
    gather_forces(force, gx, gy, pos, lat["volume"], lat["radius"], lat["n_free"], nx, ny,
                  1 / dx, 1 / dy, y0, adjoint)  # fmt: skip
    fb, ft = wall_forces(P, gy, uy, Lx, h, adjoint)
    nf = lat["n_free"]
    on_solids = float(np.sum(force[:nf] * vel[:nf])) + fb * v_b + ft * v_t
    return p_dv, on_solids


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_adjoint_force_returns_the_p_dv_work_to_round_off(seed: int) -> None:
    p_dv, on_solids = _powers(seed, adjoint=True)
    assert abs(p_dv) > 0.0
    assert on_solids == pytest.approx(-p_dv, rel=1e-10)


def test_central_force_misses_grid_scale_pressure() -> None:
    """The same fields with Eq. 8's node gradients: the books do not close (the finding of
    docs/physics.md, "Energy audit": the coupling residual)."""
    mismatch = []
    for seed in (1, 2, 3):
        p_dv, on_solids = _powers(seed, adjoint=False)
        mismatch.append(abs(on_solids + p_dv) / abs(p_dv))
    assert min(mismatch) > 0.05


def test_adjoint_force_needs_the_divergence_forcing() -> None:
    with pytest.raises(ConfigError, match="fluid.grain_force"):
        PoreFluid(grain_force="adjoint", forcing="porosity_rate")
    with pytest.raises(ConfigError, match="grain_force"):
        PoreFluid(grain_force="faces")
    cfg = load_config(None, preset="demo", overrides=["fluid.grain_force=adjoint"])
    assert cfg.fluid.grain_force == "adjoint"
