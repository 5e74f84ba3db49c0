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
from poregrain.fluid.transfer import (
    deposit_grains,
    deposit_wall_faces,
    gather_forces,
    wall_tractions,
)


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


def _powers(seed: int, adjoint: bool, uniform_wall_rows: bool = True, details: bool = False):
    """(p dV power into the fluid, the fluid force's power on grains and walls) [W]; the
    adjoint force's walls get their x-tractions (`deposit_wall_faces`, `wall_tractions`).
    With ``details`` also a dict: the x-tractions' power [W], the x forces on the free
    grains (N,) and on the walls (bottom, top) [N]."""
    lat, pos, vel, v_b, v_t = _layer(seed)
    nx, ny = 6, 8  # grid spacing 2 a in x; the rows need not match the lattice
    Lx, y0, y1, h = lat["Lx"], lat["y_bottom"], lat["y_top"], lat["thickness"]
    dx, dy = Lx / nx, (y1 - y0) / (ny - 1)
    n = nx * ny
    solid, wall_b, wall_t = np.zeros(n), np.zeros(nx), np.zeros(nx)
    ux, uy = np.zeros(2 * n), np.zeros(2 * (ny + 1) * nx)
    faces = [np.zeros(nx) for _ in range(4)]  # the wall grains' x-face sums
    deposit_wall_faces(*faces, pos, vel, pos, lat["radius"], lat["n_free"], lat["n_bottom"],
                       nx, 1 / dx, False, 0.0, Lx)  # fmt: skip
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
    fxb, fxt, x_power = wall_tractions(gx, *faces, nx, ny) if adjoint else (0.0, 0.0, 0.0)
    nf = lat["n_free"]
    on_solids = float(np.sum(force[:nf] * vel[:nf])) + fb * v_b + ft * v_t + x_power
    if details:
        return p_dv, on_solids, {"x_power": x_power, "fx_grains": force[:nf, 0].copy(),
                                 "fx_walls": (fxb, fxt)}  # fmt: skip
    return p_dv, on_solids


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_adjoint_force_returns_the_p_dv_work_to_round_off(seed: int) -> None:
    p_dv, on_solids = _powers(seed, adjoint=True)
    assert abs(p_dv) > 0.0
    assert on_solids == pytest.approx(-p_dv, rel=1e-10)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_adjoint_force_with_the_walls_x_traction_closes_under_a_sheared_undrained_wall(
    seed: int,
) -> None:
    """Pressure varying along the wall rows (undrained walls) and the top wall sheared at
    0.76 m/s: the wall grains' x velocity enters the x faces of their rows, so the transpose
    hands them an x force, F_x = −Σ_j W_j G_j per wall (W_j the wall grains' share of face
    j's weight). With it the books close to round-off (summation by parts, as for the
    grains); without it they miss the x-traction's power (measured 1.0–16 % of the p dV
    power on these fields), more than 1e-3 of it on each."""
    p_dv, on_solids, d = _powers(seed, adjoint=True, uniform_wall_rows=False, details=True)
    assert on_solids == pytest.approx(-p_dv, rel=1e-10)
    assert abs(d["x_power"]) > 1e-3 * abs(p_dv)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_fluid_x_forces_on_grains_and_walls_sum_to_zero(seed: int) -> None:
    """Momentum along x: the adjoint force's x forces on all solids sum to
    −Σ_x faces W_f G_f = −h Σ_rows h_i Σ_j (P_{i,j+1} − P_{i,j}) = 0, each row's face
    differences telescoping around the period (the continuum's −∫∂P/∂x dV = 0 for P
    periodic in x). Round-off: |Σ F_x| ≤ 1e-12 Σ|F_x|. The free grains alone do not sum to
    zero where the wall rows' pressure varies along x: the walls take the rest."""
    _, _, d = _powers(seed, adjoint=True, uniform_wall_rows=False, details=True)
    fx = d["fx_grains"]
    fxb, fxt = d["fx_walls"]
    scale = float(np.abs(fx).sum()) + abs(fxb) + abs(fxt)
    assert abs(float(fx.sum()) + fxb + fxt) <= 1e-12 * scale
    assert abs(fxb) + abs(fxt) > 1e-6 * scale


def test_wall_traction_of_a_pressure_ramp_along_the_wall() -> None:
    """A known field: P = P_0 + g x on every node (g = 1e8 Pa/m, a ramp with its jump at the
    periodic seam, between columns nx − 1 and 0), grid 6 × 5 (dx = 1 mm, dy = 2 mm, h =
    0.8 mm). Free grains only within rows 1–3 (no weight on the wall rows' x faces); the top
    wall has a half grain at every face centre x = (j + ½) dx; the bottom wall's half grains
    at x = (j + 0.6) dx, j = 0 … 3, and 4.4 dx reach faces 0 … 4 only (a face's stencil
    spans one dx either side of its centre; none sits at a face centre, where round-off
    could hand a neighbour face a weight of 1e-16). So on the bottom row the wall grains are
    all the solid of faces j = 0 … 4 and none reaches the seam's face 5; on the top row they
    are all the solid of every face.

    Expected (G_f = h V_f ∂P_f / W_f, V_f = dx·dy/2 on a wall row, F_x = −Σ_j W_j G_j, W_j =
    W_f where the wall grains are a face's only solid): bottom, F_x = −h (dy/2) Σ_{j≤4}
    (P_{j+1} − P_j) = −g · 5 dx · (dy/2) · h — the fluid's gradient force over the walled
    5 mm of the row's control volume, −∂P/∂x V; top, the same sum over the whole period,
    which telescopes to 0 (the seam's face carries −5 g dx). Tolerance: round-off (1e-12
    relative to the bottom's value)."""
    nx, ny, dx, dy, h, g = 6, 5, 1e-3, 2e-3, 0.8e-3, 1e8
    Lx, H, r = nx * dx, (ny - 1) * dy, 0.4e-3
    free = [((j + 0.5) * dx, y) for j in range(nx) for y in (1.25 * dy, 2 * dy, 2.75 * dy)]
    bottom = [((j + 0.6) * dx, 0.0) for j in range(4)] + [(4.4 * dx, 0.0)]
    top = [((j + 0.5) * dx, H) for j in range(nx)]
    pos = np.ascontiguousarray(free + bottom + top, dtype=float)
    nf, nb = len(free), len(bottom)
    radius = np.full(len(pos), r)
    vel = np.zeros_like(pos)
    n = nx * ny
    solid, wall_b, wall_t = np.zeros(n), np.zeros(nx), np.zeros(nx)
    ux, uy = np.zeros(2 * n), np.zeros(2 * (ny + 1) * nx)
    faces = [np.zeros(nx) for _ in range(4)]
    deposit_wall_faces(*faces, pos, vel, pos, radius, nf, nb, nx, 1 / dx, False, 0.0, Lx)
    deposit_grains(solid, wall_b, wall_t, ux, uy, pos, vel, pos.copy(), radius, nf, nb, nx, ny,
                   1 / dx, 1 / dy, 0.0, True, False, 0.0, Lx)  # fmt: skip
    staggered_divergence(np.zeros(n), ux, uy, 0.0, 0.0, nx, ny, dx, dy)
    assert np.array_equal(ux[1 : 2 * nx : 2], faces[0])  # row 0: only the wall's grains
    assert np.array_equal(ux[2 * (ny - 1) * nx + 1 :: 2], faces[2])
    P = np.tile(2e6 + g * dx * np.arange(nx), (ny, 1))
    gx, gy = np.zeros(n), np.zeros(n)
    face_gradient_field(gx, gy, P.reshape(n), ux, uy, nx, ny, dx, dy, h)
    fxb, fxt, _ = wall_tractions(gx, *faces, nx, ny)
    expected = -g * 5 * dx * (0.5 * dy) * h
    assert fxb == pytest.approx(expected, rel=1e-12)
    assert abs(fxt) <= 1e-12 * abs(expected)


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
