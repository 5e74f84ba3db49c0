"""Compiled kernels of the pore fluid: laws, loops and the one entry point `fluid_step`.

Three layers (style.md rule 4):

* **Law** (scalar, ``@njit(inline="always")``): `carman_kozeny` (Eq. 24), `harmonic_mean`,
  `log_odds` (the exact integral of Eq. 18's porosity-rate forcing), `log1p_series`.
* **Loop** (``@njit(cache=True)``, arrays in, preallocated outputs written): grain → grid
  deposits (Eqs. 19–22), the implicit pressure solve (Eq. 15/18), grid → grain forces (Eq. 8).
* **Entry point**: `fluid_step` / `fluid_init`, called by the grain engine from its compiled
  loop with the arrays `FluidField.arrays()` hands out.

Grid
----
Nodes ``x_j = j dx`` (``j = 0..nx-1``, periodic, ``dx = Lx/nx``) and
``y_i = y_bottom + i dy`` (``i = 0..ny-1``, ``dy = (y_top - y_bottom)/(ny - 1)``): rows 0 and
ny-1 lie on the wall lines. The grid follows the top wall (node values stay attached to the row
index). Node control areas are ``dx dy`` inside and ``dx dy/2`` on the two wall rows.

Grain arrays follow docs/architecture.md: free grains ``[0, n_free)``, bottom wall half grains
``[n_free, n_free + n_bottom)``, top wall half grains ``[n_free + n_bottom, N)``.

Packing of ``iparams`` (int64) and ``rparams`` (float64): the ``IP_*`` and ``RP_*`` indices
below. ``work`` (float64, `work_size` long) holds the sub-step clock, the cached node field
``∇P/(1−Φ)`` and scratch; its layout is the ``W_*`` offsets and the node blocks listed at
``N_NODE_BLOCKS`` (each ``ny·nx``, row-major, node ``(i, j)`` at ``i·nx + j``).

Speed
-----
A solve makes two passes over the grains: `deposit_grains` (solid areas and the staggered
solid-velocity sums in one pass; the separate `deposit_areas` / `solid_velocity` are the
straightforward forms it is tested against) and the force gather of the new ∇P/(1−Φ) at the
same positions (the force must see the pressure solved at those positions, so the two
cannot share one pass); then a handful of passes over the nodes, each written so that it
vectorises: one fused pass for Φ, the forcing, k(Φ) and Φ_prev, one for the face
transmissibilities, the two ADI sweeps solved for all lines at once (the elimination runs
across the lines, so its chain of divisions is not serial) and one for the gradient. No
fast-math (see `FASTMATH`).
"""

from __future__ import annotations

import numpy as np
from numba import njit, uint64

# No fast-math: with reassociation/contraction the results depended on whether a kernel was
# compiled fresh or loaded from the cache (measured: a different demo run), which breaks
# determinism across processes.
FASTMATH = False

# --- iparams layout ------------------------------------------------------------------------
IP_NX = 0
IP_NY = 1
IP_BC_BOTTOM = 2
IP_BC_TOP = 3
IP_FORCING = 4
IP_MODE = 5
IP_SUBSTEPS = 6
IP_HOLD = 7
IP_USE_FLOOR = 8
IP_USE_CAP = 9
N_IPARAMS = 10

# --- rparams layout [SI] --------------------------------------------------------------------
RP_BETA = 0  # compressibility β [1/Pa]
RP_ETA = 1  # viscosity η [Pa s]
RP_KC = 2  # Carman–Kozeny prefactor k_c [m²]
RP_K_FLOOR = 3  # permeability floor [m²]
RP_K_CAP = 4  # permeability cap [m²]
RP_PB_BOTTOM = 5  # bottom reservoir pressure P_b [Pa]
RP_COND_BOTTOM = 6  # bottom boundary-layer conductance k_b/(η δ) [m/(Pa s)]
RP_PB_TOP = 7
RP_COND_TOP = 8
N_RPARAMS = 9

# --- codes ------------------------------------------------------------------------------------
BC_DRAINED = 0
BC_UNDRAINED = 1
BC_PARTIAL = 2
FORCING_POROSITY_RATE = 0
FORCING_VELOCITY_DIVERGENCE = 1
MODE_COUPLED = 0
MODE_PRESCRIBED = 1

# --- work layout ------------------------------------------------------------------------------
W_COUNTER = 0  # grain steps since the last fluid solve
W_ELAPSED = 1  # time since the last fluid solve [s]
W_MEAN_DPHIDT = 2  # area-weighted mean dΦ/dt over the last solve interval [1/s]
W_N_SOLVES = 3  # number of fluid solves so far
W_FORCE_BOTTOM = 4  # fluid force on the bottom wall along +y at the last solve [N] (held)
W_FORCE_TOP = 5  # fluid force on the top wall along +y at the last solve [N]
W_RATE_BOTTOM = 6  # its change per grain step, extrapolated between solves [N]
W_RATE_TOP = 7
W_HEADER = 8
#: Node blocks: 0 gx, 1 gy (the cached ∇P/(1−Φ), state), 2 perm, 3 div / x-face
#: transmissibilities, 4 ux_num / y-face transmissibilities, 5 ux_den / elimination factors,
#: 6 uy_num / cyclic correction vector, 7 uy_den / forcing increments, 8 solid_free (state;
#: the free-grain solid area while depositing). Blocks 2–7 are scratch of one solve.
N_NODE_BLOCKS = 9
#: Line scratch, each max(nx, ny) long: 0 bottom wall area, 1 top wall area, 2 row storage
#: factors, 3 row diagonals b_0 of the cyclic solve.
N_LINE_BLOCKS = 9
B_GX, B_GY, B_PERM, B_TX, B_TY, B_ELIM, B_CYC, B_DLOG, B_SOLID = 0, 1, 2, 3, 4, 5, 6, 7, 8

#: Porosity is clipped to [PHI_MIN, PHI_MAX] on the nodes (keeps k, 1/(1-Φ) and ln Φ finite).
PHI_MIN = 1e-3
PHI_MAX = 1.0 - 1e-3

#: |u| below which ln(1+u) is its degree-7 Taylor polynomial (relative error < u⁷/8 < 2e-22).
LOG1P_SERIES_MAX = 1e-3


@njit(cache=True)
def work_size(nx, ny):
    """Length of the float64 ``work`` array for an (ny, nx) grid."""
    return W_HEADER + N_NODE_BLOCKS * nx * ny + N_LINE_BLOCKS * max(nx, ny) + velocity_size(nx, ny)


@njit(inline="always")
def velocity_size(nx, ny):
    """Length of the staggered solid-velocity accumulators at the end of ``work``: u_x
    (num, den) interleaved per node, then u_y (num, den) on ny + 1 padded rows (see
    `deposit_grains`)."""
    return 2 * nx * ny + 2 * (ny + 1) * nx


# =============================================================================================
# Law layer
# =============================================================================================
@njit(inline="always")
def carman_kozeny(phi, kc):
    """Carman–Kozeny permeability [m²], Goren et al. (2011) Eq. 24.

    .. math:: k = k_c \\frac{(1 + 2\\Phi)^3}{(1 - \\Phi)^2}

    Args:
        phi: 2D porosity Φ [-].
        kc: prefactor k_c [m²].
    """
    return kc * (1.0 + 2.0 * phi) ** 3 / ((1.0 - phi) * (1.0 - phi))


@njit(inline="always")
def harmonic_mean(a, b):
    """Harmonic mean 2ab/(a+b) (face permeability between two nodes) [unit of a]."""
    s = a + b
    if s <= 0.0:
        return 0.0
    return 2.0 * a * b / s


@njit(inline="always")
def log_odds(phi):
    """ln(Φ/(1−Φ)) [-]: d/dΦ of it is 1/(Φ(1−Φ)), the factor of Eq. 18's forcing."""
    return np.log(phi / (1.0 - phi))


@njit(inline="always")
def log1p_series(u):
    """ln(1+u) by its Taylor polynomial to u⁷ [-]; accurate to < 2e-22 relative for
    |u| < `LOG1P_SERIES_MAX` (and, unlike ``log(1+u)``, not limited by the rounding of 1+u)."""
    q = 1.0 / 6.0 - u * (1.0 / 7.0)
    q = 0.2 - u * q
    q = 0.25 - u * q
    q = 1.0 / 3.0 - u * q
    q = 0.5 - u * q
    return u * (1.0 - u * q)


@njit(inline="always")
def clip(v, lo, hi):
    if v < lo:
        return lo
    if v > hi:
        return hi
    return v


@njit(inline="always")
def node_weights(x, y, nx, ny, inv_dx, inv_dy, y_bottom):
    """Bilinear weights s of Eq. 19 for a point (x, y) [m] on the node grid.

    Args:
        inv_dx, inv_dy: 1/dx, 1/dy [1/m].

    Returns (j0, j1, i0, i1, wx, wy): the point's weight on node (i, j) is
    ``(1-wx)`` for j0, ``wx`` for j1, times ``(1-wy)`` for i0, ``wy`` for i1. x is periodic
    (positions within one period of [0, Lx) are wrapped); y is clamped to the wall lines.
    A NaN coordinate gives NaN weights on valid nodes (never an index outside the grid).
    """
    fx = x * inv_dx
    fl = np.floor(fx)
    wx = fx - fl
    j0 = int(fl)
    if j0 >= nx:
        j0 -= nx
    elif j0 < 0:
        j0 += nx
    if j0 < 0 or j0 >= nx:  # NaN (or beyond one period)
        j0 = 0
    j1 = j0 + 1
    if j1 == nx:
        j1 = 0
    fy = (y - y_bottom) * inv_dy
    if fy < 0.0:
        fy = 0.0
    elif fy > ny - 1.0:
        fy = ny - 1.0
    i0 = int(fy)
    if i0 > ny - 2:
        i0 = ny - 2
    if i0 < 0:  # NaN
        i0 = 0
    wy = fy - i0
    return j0, j1, i0, i0 + 1, wx, wy


@njit(inline="always")
def _x_stencil(fx, nx):
    """Periodic linear stencil at fractional column ``fx``: (j0, j1, w1)."""
    fl = np.floor(fx)
    w = fx - fl
    j0 = int(fl)
    j0 = j0 - nx if j0 >= nx else j0
    j0 = j0 + nx if j0 < 0 else j0
    j0 = j0 if (j0 >= 0 and j0 < nx) else 0  # NaN (or beyond one period)
    j1 = j0 + 1 if j0 < nx - 1 else 0
    return j0, j1, w


@njit(inline="always")
def grain_cell(x, y, nx, ny, inv_dx, inv_dy, y_bottom):
    """`node_weights` as flat node indices: (k00, k01, k10, k11, wx, wy), ``k_ab`` the index
    ``i·nx + j`` (uint64, never outside the grid) of node (i0 + a, j0 + b)."""
    j0, j1, wx = _x_stencil(x * inv_dx, nx)
    d1 = j1 - j0
    fy = (y - y_bottom) * inv_dy
    if fy < 0.0:
        fy = 0.0
    elif fy > ny - 1.0:
        fy = ny - 1.0
    i0 = int(fy)
    i0 = ny - 2 if i0 > ny - 2 else i0
    i0 = 0 if i0 < 0 else i0  # NaN
    wy = fy - i0
    k = i0 * nx + j0
    return (uint64(k), uint64(k + d1), uint64(k + nx), uint64(k + nx + d1), wx, wy)


# =============================================================================================
# Loop layer: grain -> grid
# =============================================================================================
@njit(cache=True, fastmath=FASTMATH)
def deposit_areas(As, wall_b, wall_t, pos, radius, n_free, n_bottom, nx, ny, inv_dx, inv_dy,
                  y_bottom):  # fmt: skip
    """Solid areas on the nodes [m²], Eq. 21 (overwrites flat ``As`` (ny·nx), ``wall_b``,
    ``wall_t`` (nx)).

    Free grains deposit πR² with the bilinear weights of Eq. 19 into ``As``; bottom (top)
    wall half grains deposit their inner half πR²/2 onto row 0 (ny−1) with x weights only,
    into ``wall_b`` (``wall_t``).
    """
    As[:] = 0.0
    wall_b[:] = 0.0
    wall_t[:] = 0.0
    for p in range(n_free):
        k00, k01, k10, k11, wx, wy = grain_cell(pos[p, 0], pos[p, 1], nx, ny, inv_dx, inv_dy,
                                                y_bottom)  # fmt: skip
        a = np.pi * radius[p] * radius[p]
        a1 = a * wy
        a0 = a - a1
        As[k00] += a0 - a0 * wx
        As[k01] += a0 * wx
        As[k10] += a1 - a1 * wx
        As[k11] += a1 * wx
    n_wall0 = n_free + n_bottom
    for p in range(n_free, pos.shape[0]):
        k00, k01, k10, k11, wx, wy = grain_cell(pos[p, 0], y_bottom, nx, ny, inv_dx, inv_dy,
                                                y_bottom)  # fmt: skip
        a = 0.5 * np.pi * radius[p] * radius[p]
        if p < n_wall0:
            wall_b[k00] += a - a * wx
            wall_b[k01] += a * wx
        else:
            wall_t[k00] += a - a * wx
            wall_t[k01] += a * wx


@njit(cache=True)
def deposit_solid_area(As, As_wall, pos, radius, n_free, n_bottom, Lx, y_bottom, y_top):
    """Weighted solid area A_s on the nodes [m²], Eq. 21 (overwrites (ny, nx) ``As``, ``As_wall``).

    Free grains deposit πR² with the bilinear weights of Eq. 19 into ``As``; wall half grains
    deposit their inner half πR²/2 onto their own wall row (x weights only) into ``As_wall``.
    """
    ny, nx = As.shape
    As_wall[:, :] = 0.0
    deposit_areas(As.reshape(ny * nx), As_wall[0], As_wall[ny - 1], pos, radius, n_free,
                  n_bottom, nx, ny, nx / Lx, (ny - 1) / (y_top - y_bottom), y_bottom)  # fmt: skip


@njit(cache=True)
def porosity_from_area(phi, solid_free, As, As_wall, dx, dy, clip_lo, clip_hi):
    """Φ = 1 − A_s/A on the nodes, Eq. 20; A = dx dy inside, dx dy/2 on the wall rows.

    Also the free-grain solid fraction ``solid_free`` = A_s(free grains)/A, the share of the
    node's solid that takes the Eq. 8 force (equal to 1 − Φ off the wall rows).
    ``phi`` may alias ``As`` and ``solid_free`` may alias ``As_wall``. Both are clipped so that
    Φ ∈ [clip_lo, clip_hi] and solid_free >= 1 − clip_hi.
    """
    ny, nx = phi.shape
    for i in range(ny):
        inv_area = 1.0 / (dx * dy) if (i > 0 and i < ny - 1) else 2.0 / (dx * dy)
        for j in range(nx):
            free = As[i, j] * inv_area
            total = free + As_wall[i, j] * inv_area
            phi[i, j] = clip(1.0 - total, clip_lo, clip_hi)
            solid_free[i, j] = clip(free, 1.0 - clip_hi, 1.0)


@njit(cache=True)
def compute_porosity(phi, solid_free, pos, radius, n_free, n_bottom, Lx, y_bottom, y_top):
    """Porosity Φ [-] on the nodes from the grains (Eqs. 19–21), clipped to [PHI_MIN, PHI_MAX],
    and the free-grain solid fraction ``solid_free`` [-] (see `porosity_from_area`)."""
    ny, nx = phi.shape
    deposit_solid_area(phi, solid_free, pos, radius, n_free, n_bottom, Lx, y_bottom, y_top)
    porosity_from_area(
        phi, solid_free, phi, solid_free, Lx / nx, (y_top - y_bottom) / (ny - 1), PHI_MIN, PHI_MAX
    )


@njit(cache=True, fastmath=FASTMATH)
def solid_velocity(
    ux_num, ux_den, uy_num, uy_den, pos, vel, radius, n_free, n_bottom, Lx, y_bottom, y_top
):
    """Area-weighted solid velocity (Eq. 22) on the staggered grid [m/s] (reference form;
    the fluid step uses the fused `deposit_grains` + `staggered_divergence`).

    ``u_x`` lives on (y_i, x_{j+1/2}) -> ``ux_num[i, j]``; ``u_y`` on (y_{i+1/2}, x_j) ->
    ``uy_num[i, j]`` for i = 0..ny-2, so that ∇·u_s falls on the porosity nodes. On exit
    ``ux_num``/``uy_num`` hold the velocities (0 where no grain contributes). The wall lines are
    velocity boundaries for u_y: a grain closer than dy/2 to a wall also deposits an odd mirror
    image (velocity 2 v_wall − v) so that linear velocity fields are reproduced up to the walls.
    Wall grains take part with their inner half area and their (wall) velocity.
    """
    ny, nx = ux_num.shape
    dx = Lx / nx
    dy = (y_top - y_bottom) / (ny - 1)
    idx = 1.0 / dx
    idy = 1.0 / dy
    n = pos.shape[0]
    n_wall0 = n_free + n_bottom
    v_bottom = vel[n_free, 1] if n_bottom > 0 else 0.0
    v_top = vel[n_wall0, 1] if n > n_wall0 else 0.0
    ux_num[:, :] = 0.0
    ux_den[:, :] = 0.0
    uy_num[:, :] = 0.0
    uy_den[:, :] = 0.0
    for p in range(n):
        a = np.pi * radius[p] * radius[p]
        x = pos[p, 0]
        if p < n_free:
            y = pos[p, 1]
        else:
            a *= 0.5
            y = y_bottom if p < n_wall0 else y_top
        vx = vel[p, 0]
        vy = vel[p, 1]
        # u_x: x staggered by dx/2, y on node rows
        j0, j1, i0, i1, wx, wy = node_weights(x - 0.5 * dx, y, nx, ny, idx, idy, y_bottom)
        w = (1.0 - wx) * (1.0 - wy) * a
        ux_num[i0, j0] += w * vx
        ux_den[i0, j0] += w
        w = wx * (1.0 - wy) * a
        ux_num[i0, j1] += w * vx
        ux_den[i0, j1] += w
        w = (1.0 - wx) * wy * a
        ux_num[i1, j0] += w * vx
        ux_den[i1, j0] += w
        w = wx * wy * a
        ux_num[i1, j1] += w * vx
        ux_den[i1, j1] += w
        # u_y: x on node columns, y staggered by dy/2 (rows 0..ny-2)
        j0, j1, i0, i1, wx, wy = node_weights(x, y_bottom, nx, ny, idx, idy, y_bottom)
        fy = clip((y - y_bottom) / dy, 0.0, ny - 1.0) - 0.5
        k0 = int(np.floor(fy))
        wy = fy - k0
        for q in range(2):
            k = k0 + q
            wk = wy if q == 1 else 1.0 - wy
            if k >= 0 and k <= ny - 2 and wk > 0.0:
                uy_num[k, j0] += (1.0 - wx) * wk * a * vy
                uy_den[k, j0] += (1.0 - wx) * wk * a
                uy_num[k, j1] += wx * wk * a * vy
                uy_den[k, j1] += wx * wk * a
        # odd mirror images across the wall lines (distance < dy/2)
        db = (y - y_bottom) / dy
        if db < 0.5:
            wk = 0.5 - db
            vm = 2.0 * v_bottom - vy
            uy_num[0, j0] += (1.0 - wx) * wk * a * vm
            uy_den[0, j0] += (1.0 - wx) * wk * a
            uy_num[0, j1] += wx * wk * a * vm
            uy_den[0, j1] += wx * wk * a
        dt_ = (y_top - y) / dy
        if dt_ < 0.5:
            wk = 0.5 - dt_
            vm = 2.0 * v_top - vy
            uy_num[ny - 2, j0] += (1.0 - wx) * wk * a * vm
            uy_den[ny - 2, j0] += (1.0 - wx) * wk * a
            uy_num[ny - 2, j1] += wx * wk * a * vm
            uy_den[ny - 2, j1] += wx * wk * a
    for i in range(ny):
        for j in range(nx):
            ux_num[i, j] = ux_num[i, j] / ux_den[i, j] if ux_den[i, j] > 0.0 else 0.0
            if i < ny - 1:
                uy_num[i, j] = uy_num[i, j] / uy_den[i, j] if uy_den[i, j] > 0.0 else 0.0
    return v_bottom, v_top


@njit(inline="always")
def _add_velocity(acc, k, row, c0, c1, w1, a0, a1, v):
    """Add a grain's area-weighted velocity ``v`` and area to the (num, den) pairs of the
    four cells (rows k, k + row; columns c0, c1 with weights 1 − w1, w1; row areas a0, a1)."""
    w = a0 - a0 * w1
    acc[k + 2 * c0] += w * v
    acc[k + 2 * c0 + 1] += w
    w = a0 * w1
    acc[k + 2 * c1] += w * v
    acc[k + 2 * c1 + 1] += w
    k += row
    w = a1 - a1 * w1
    acc[k + 2 * c0] += w * v
    acc[k + 2 * c0 + 1] += w
    w = a1 * w1
    acc[k + 2 * c1] += w * v
    acc[k + 2 * c1 + 1] += w


@njit(cache=True, fastmath=FASTMATH)
def deposit_grains(solid, wall_b, wall_t, ux, uy, pos, vel, ref, radius, n_free, n_bottom, nx,
                   ny, inv_dx, inv_dy, y_bottom, velocity, mean, inv_dtf, length):  # fmt: skip
    """One pass over the grains: solid areas (Eq. 21) and, with ``velocity``, the
    area-weighted solid velocity sums of Eq. 22 on the staggered grid.

    Writes (overwriting) ``solid`` (ny·nx, free-grain area on the nodes), ``wall_b``,
    ``wall_t`` (nx, wall half-grain areas on the wall rows, x weights only) — exactly as
    `deposit_areas` — and, if ``velocity``, ``ux`` (2·ny·nx: Σ s A u_x and Σ s A per node
    (i, j+1/2), interleaved) and ``uy`` (2·(ny+1)·nx: the same for u_y at (i+1/2, j), padded
    row r = i + 1 for i = −1 … ny−1). The padded rows −1 and ny−1 collect the weight that
    falls beyond the wall lines; `staggered_divergence` turns them into the odd mirror images
    of `solid_velocity` (velocity 2 v_wall − v), so the result is that of `solid_velocity`.

    The grain velocity is ``vel`` or, with ``mean``, the mean velocity since the last solve,
    ``(pos − ref)·inv_dtf`` (x by the nearest periodic image), after which ``ref = pos``: with
    the fluid sub-stepped, ∇·u_s then measures the whole interval's displacement.

    Returns the mean velocities of the bottom and top wall (0 without wall grains) [m/s].
    """
    solid[:] = 0.0
    wall_b[:] = 0.0
    wall_t[:] = 0.0
    if velocity:
        ux[:] = 0.0
        uy[:] = 0.0
    return deposit_range(0, pos.shape[0], solid, wall_b, wall_t, ux, uy, pos, vel, ref, radius,
                         n_free, n_bottom, nx, ny, inv_dx, inv_dy, y_bottom, velocity, mean,
                         inv_dtf, length)  # fmt: skip


@njit(inline="always")
def deposit_range(lo, hi, solid, wall_b, wall_t, ux, uy, pos, vel, ref, radius, n_free,
                  n_bottom, nx, ny, inv_dx, inv_dy, y_bottom, velocity, mean, inv_dtf,
                  length):  # fmt: skip
    """The body of `deposit_grains` for grains ``lo:hi``, adding into the outputs (not
    zeroed). Wall grains are placed on their wall row; returns (v_bottom, v_top) of the wall
    grains met (0 otherwise)."""
    n_wall0 = n_free + n_bottom
    half = 0.5 * length
    v_bottom = 0.0
    v_top = 0.0
    top = ny - 1.0
    for p in range(lo, hi):
        x = pos[p, 0]
        a = np.pi * radius[p] * radius[p]
        if p < n_free:
            fy = (pos[p, 1] - y_bottom) * inv_dy
            fy = 0.0 if fy < 0.0 else fy
            fy = top if fy > top else fy
        else:
            a *= 0.5
            fy = 0.0 if p < n_wall0 else top
        fx = x * inv_dx
        j0, j1, wx = _x_stencil(fx, nx)
        i0 = int(fy)
        i0 = ny - 2 if i0 > ny - 2 else i0
        i0 = 0 if i0 < 0 else i0  # NaN
        wy = fy - i0
        a1 = a * wy
        a0 = a - a1
        if p < n_free:
            k = i0 * nx
            solid[k + j0] += a0 - a0 * wx
            solid[k + j1] += a0 * wx
            solid[k + nx + j0] += a1 - a1 * wx
            solid[k + nx + j1] += a1 * wx
        elif p < n_wall0:
            wall_b[j0] += a - a * wx
            wall_b[j1] += a * wx
        else:
            wall_t[j0] += a - a * wx
            wall_t[j1] += a * wx
        if mean:
            ddx = x - ref[p, 0]
            ddx = ddx - length if ddx > half else ddx
            ddx = ddx + length if ddx < -half else ddx
            vx = ddx * inv_dtf
            vy = (pos[p, 1] - ref[p, 1]) * inv_dtf
            ref[p, 0] = x
            ref[p, 1] = pos[p, 1]
        else:
            vx = vel[p, 0]
            vy = vel[p, 1]
        if not velocity:
            continue
        if p == n_free:
            v_bottom = vy
        elif p == n_wall0:
            v_top = vy
        # u_x at (i, j + 1/2): x stencil shifted by half a cell, y stencil of the nodes
        s0, s1, wxs = _x_stencil(fx - 0.5, nx)
        _add_velocity(ux, 2 * i0 * nx, 2 * nx, s0, s1, wxs, a0, a1, vx)
        # u_y at (i + 1/2, j): node x stencil, y stencil shifted by half a cell (padded rows)
        fys = fy + 0.5  # = (fy − 1/2) + 1, the padded row coordinate, in [0.5, ny − 0.5]
        r0 = int(fys)
        r0 = ny - 1 if r0 > ny - 1 else r0
        r0 = 0 if r0 < 0 else r0  # NaN
        wys = fys - r0
        b1 = a * wys
        _add_velocity(uy, 2 * r0 * nx, 2 * nx, j0, j1, wx, a - b1, b1, vy)
    return v_bottom, v_top


@njit(cache=True, fastmath=FASTMATH)
def staggered_divergence(div, ux, uy, v_bottom, v_top, nx, ny, dx, dy):
    """∇·u_s [1/s] on the (flat, ny·nx) porosity nodes from the sums of `deposit_grains`.

    First the padded rows are folded back as odd mirror images across the wall lines (weight
    w beyond a wall line adds w·(2 v_wall − u) to the first staggered row inside), then
    u = Σ s A u / Σ s A (0 where no grain contributes), then the divergence as in
    `velocity_divergence` (wall rows: (u_y(1/2) − v_wall)/(dy/2)). On exit the even entries
    of ``ux``/``uy`` hold the velocities.
    """
    # mirror images: padded row 0 (i = −1) onto row 1 (i = 0); padded row ny onto ny − 1
    lo = 2 * nx
    hi = 2 * (ny - 1) * nx
    top = 2 * ny * nx
    for j in range(nx):
        w = uy[2 * j + 1]
        uy[lo + 2 * j] += 2.0 * v_bottom * w - uy[2 * j]
        uy[lo + 2 * j + 1] += w
        w = uy[top + 2 * j + 1]
        uy[hi + 2 * j] += 2.0 * v_top * w - uy[top + 2 * j]
        uy[hi + 2 * j + 1] += w
    for k in range(nx * ny):
        d = ux[2 * k + 1]
        ux[2 * k] = ux[2 * k] / d if d > 0.0 else 0.0
    for k in range(nx, nx * ny):
        d = uy[2 * k + 1]
        uy[2 * k] = uy[2 * k] / d if d > 0.0 else 0.0
    idx = 1.0 / dx
    idy = 1.0 / dy
    ihy = 2.0 / dy
    for i in range(ny):
        o = i * nx
        for j in range(nx):
            jm = j - 1 if j > 0 else nx - 1
            d = (ux[2 * (o + j)] - ux[2 * (o + jm)]) * idx
            up = uy[2 * (o + nx + j)]  # u_y at i + 1/2 (padded row i + 1)
            dn = uy[2 * (o + j)]  # u_y at i − 1/2 (padded row i)
            if i == 0:
                d += (up - v_bottom) * ihy
            elif i == ny - 1:
                d += (v_top - dn) * ihy
            else:
                d += (up - dn) * idy
            div[o + j] = d


@njit(cache=True, fastmath=FASTMATH)
def velocity_divergence(div, ux, uy, v_bottom, v_top, dx, dy):
    """∇·u_s [1/s] on the porosity nodes from the staggered velocities (Eq. 15's forcing).

    Wall rows use their half control volume: (u_y(1/2) − v_wall)/(dy/2).
    """
    ny, nx = div.shape
    for i in range(ny):
        for j in range(nx):
            jm = j - 1 if j > 0 else nx - 1
            d = (ux[i, j] - ux[i, jm]) / dx
            if i == 0:
                d += (uy[0, j] - v_bottom) / (0.5 * dy)
            elif i == ny - 1:
                d += (v_top - uy[ny - 2, j]) / (0.5 * dy)
            else:
                d += (uy[i, j] - uy[i - 1, j]) / dy
            div[i, j] = d


# =============================================================================================
# Loop layer: node fields
# =============================================================================================
@njit(inline="always")
def _permeability(phi, kc, use_floor, k_floor, use_cap, k_cap):
    k = carman_kozeny(phi, kc)
    if use_floor and k < k_floor:
        k = k_floor
    if use_cap and k > k_cap:
        k = k_cap
    return k


@njit(cache=True)
def permeability_field(perm, phi, kc, use_floor, k_floor, use_cap, k_cap):
    """Node permeability k(Φ) [m²] by Eq. 24, optionally clipped to [k_floor, k_cap]."""
    ny, nx = phi.shape
    for i in range(ny):
        for j in range(nx):
            perm[i, j] = _permeability(phi[i, j], kc, use_floor, k_floor, use_cap, k_cap)


@njit(cache=True, fastmath=FASTMATH)
def update_nodes(phi, phi_prev, solid, P, div, dlog, perm, wall_b, wall_t, nx, ny, dx, dy,
                 dt_f, solve, forcing, beta, kc, use_floor, k_floor, use_cap, k_cap):  # fmt: skip
    """One fused pass over the (flat, ny·nx) nodes after the deposit; returns Σ_n w_n (Φ_n −
    Φ_prev,n) (w = 1 inside, 1/2 on the wall rows).

    On entry ``solid`` holds the free-grain solid area and ``wall_b``/``wall_t`` the wall
    half-grain areas. Writes Φ (Eq. 20, clipped to [PHI_MIN, PHI_MAX]), the free-grain solid
    fraction ``solid`` (clipped to >= 1 − PHI_MAX), and — if ``solve`` — adds the forcing
    increment to P and writes k(Φ) (Eq. 24) into ``perm``; then ``phi_prev = phi``.

    Forcing: porosity_rate (Eq. 18), ``ΔP = −(1/β)[ln(Φ/(1−Φ)) − ln(Φ_prev/(1−Φ_prev))]``
    evaluated as ln(1+u), u = (Φ − Φ_prev)/(Φ_prev (1−Φ)) (`log1p_series` for |u| <
    `LOG1P_SERIES_MAX`, else ``log1p``): exactly 0 where Φ = Φ_prev, accurate also where the
    odds ratio rounds to 1, and a closed porosity cycle returns P; velocity_divergence (Eq. 15),
    ``ΔP = −Δt ∇·u_s/(βΦ)`` with ``div`` = ∇·u_s. ``dlog`` is scratch (ny·nx).
    """
    n = nx * ny
    inv_area = 1.0 / (dx * dy)
    inv_half = 2.0 * inv_area
    lo = PHI_MIN
    hi = PHI_MAX
    s_lo = 1.0 - PHI_MAX
    # wall rows: free-grain and wall half-grain areas over the half control area
    for j in range(nx):
        free = solid[j] * inv_half
        solid[j] = free
        phi[j] = 1.0 - (free + wall_b[j] * inv_half)
        k = n - nx + j
        free = solid[k] * inv_half
        solid[k] = free
        phi[k] = 1.0 - (free + wall_t[j] * inv_half)
    for k in range(nx, n - nx):
        free = solid[k] * inv_area
        solid[k] = free
        phi[k] = 1.0 - free
    acc_wall = 0.0
    acc = 0.0
    for k in range(n):
        f = clip(phi[k], lo, hi)
        phi[k] = f
        solid[k] = clip(solid[k], s_lo, 1.0)
        d = f - phi_prev[k]
        if k < nx or k >= n - nx:
            acc_wall += d
        else:
            acc += d
    if solve:
        if forcing == FORCING_POROSITY_RATE:
            n_big = 0
            for k in range(n):
                p1 = phi[k]
                p0 = phi_prev[k]
                u = (p1 - p0) / (p0 * (1.0 - p1))
                dlog[k] = log1p_series(u)
                n_big += abs(u) >= LOG1P_SERIES_MAX
            if n_big > 0:
                for k in range(n):
                    p1 = phi[k]
                    p0 = phi_prev[k]
                    u = (p1 - p0) / (p0 * (1.0 - p1))
                    if abs(u) >= LOG1P_SERIES_MAX:
                        dlog[k] = np.log1p(u)
            inv_beta = 1.0 / beta
            for k in range(n):
                P[k] -= dlog[k] * inv_beta
        else:
            for k in range(n):
                P[k] -= dt_f * div[k] / (beta * phi[k])
        for k in range(n):
            perm[k] = _permeability(phi[k], kc, use_floor, k_floor, use_cap, k_cap)
    for k in range(n):
        phi_prev[k] = phi[k]
    return acc + 0.5 * acc_wall


# =============================================================================================
# Loop layer: pressure
# =============================================================================================
@njit(cache=True, fastmath=FASTMATH)
def face_transmissibilities(tx, ty, perm, nx, ny, dt, dx, dy, eta):
    """Face transmissibilities × Δt [m³/Pa] of the finite-volume Eq. 15 (flat ny·nx arrays).

    ``tx[i·nx + j]`` for the face (i, j)→(i, j+1) (periodic), ``Δt k_f h_i/(η dx)`` with
    h_i = dy inside and dy/2 on the wall rows; ``ty[i·nx + j]`` for (i, j)→(i+1, j)
    (i < ny−1), ``Δt k_f dx/(η dy)``; k_f is the harmonic mean of the two node values.
    """
    gx_in = dt * dy / (dx * eta)
    for i in range(ny):
        g = gx_in if (i > 0 and i < ny - 1) else 0.5 * gx_in
        o = i * nx
        for j in range(nx - 1):
            tx[o + j] = g * harmonic_mean(perm[o + j], perm[o + j + 1])
        tx[o + nx - 1] = g * harmonic_mean(perm[o + nx - 1], perm[o])
    gy = dt * dx / (dy * eta)
    for k in range(nx * (ny - 1)):
        ty[k] = gy * harmonic_mean(perm[k], perm[k + nx])
    for k in range(nx * (ny - 1), nx * ny):
        ty[k] = 0.0


@njit(cache=True, fastmath=FASTMATH)
def adi_sweeps(P, phi, tx, ty, e, z, sc, b0, nx, ny, dx, dy, dt, beta, bc_bottom, p_bottom,
               cond_bottom, bc_top, p_top, cond_top):  # fmt: skip
    """Backward-Euler x-sweep (periodic) then y-sweep of Eq. 15's diffusion on flat (ny·nx)
    arrays, in place in P, with `face_transmissibilities` ``tx``, ``ty`` (see
    `implicit_diffusion` for the scheme and the boundary rows).

    All lines of a sweep are eliminated together (Thomas' algorithm across the lines; the
    x-lines by Sherman–Morrison for the periodic corner), so the divisions of one line do not
    wait on each other. ``e``, ``z`` (ny·nx), ``sc``, ``b0`` (ny) are scratch.
    """
    n = nx * ny
    # storage factor β dx h_i per row
    for i in range(ny):
        sc[i] = beta * dx * (dy if (i > 0 and i < ny - 1) else 0.5 * dy)
    if bc_bottom == BC_DRAINED:
        for j in range(nx):
            P[j] = p_bottom
    if bc_top == BC_DRAINED:
        for j in range(nx):
            P[n - nx + j] = p_top
    i_lo = 1 if bc_bottom == BC_DRAINED else 0
    i_hi = ny - 1 if bc_top == BC_DRAINED else ny  # exclusive
    # ---- x-sweep (periodic; cyclic tridiagonal by Sherman–Morrison, NR's ``cyclic``) ----
    # row i: a_j = −t_{j−1}, c_j = −t_j, b_j = s_j + t_{j−1} + t_j; γ = −b_0,
    # modified b_0' = 2 b_0, b_{n−1}' = b_{n−1} + t_{n−1}²/b_0, u = (γ, 0, .., −t_{n−1}).
    # Elimination factor e_j = t_j / (pivot_j); back substitution x_j += e_j x_{j+1}.
    if nx >= 3:
        for i in range(i_lo, i_hi):
            k = i * nx
            tl = tx[k + nx - 1]
            s = sc[i] * phi[k]
            b = s + tl + tx[k]
            b0[i] = b
            inv = 1.0 / (2.0 * b)
            P[k] = s * P[k] * inv
            z[k] = -b * inv
            e[k] = tx[k] * inv
        for j in range(1, nx - 1):
            for i in range(i_lo, i_hi):
                k = i * nx + j
                tl = tx[k - 1]
                tj = tx[k]
                s = sc[i] * phi[k]
                inv = 1.0 / (s + tl + tj - tl * e[k - 1])
                P[k] = (s * P[k] + tl * P[k - 1]) * inv
                z[k] = tl * z[k - 1] * inv
                e[k] = tj * inv
        for i in range(i_lo, i_hi):
            k = i * nx + nx - 1
            tl = tx[k - 1]
            tj = tx[k]
            s = sc[i] * phi[k]
            inv = 1.0 / (s + tl + tj + tj * tj / b0[i] - tl * e[k - 1])
            P[k] = (s * P[k] + tl * P[k - 1]) * inv
            z[k] = (tl * z[k - 1] - tj) * inv
        for j in range(nx - 2, -1, -1):
            for i in range(i_lo, i_hi):
                k = i * nx + j
                P[k] += e[k] * P[k + 1]
                z[k] += e[k] * z[k + 1]
        for i in range(i_lo, i_hi):
            k = i * nx
            r = tx[k + nx - 1] / b0[i]  # β/γ of Sherman–Morrison
            fact = (P[k] + r * P[k + nx - 1]) / (1.0 + z[k] + r * z[k + nx - 1])
            for j in range(nx):
                P[k + j] -= fact * z[k + j]
    # ---- y-sweep (all columns at once; the inner loops run along the rows) ----
    s0 = sc[0]
    if bc_bottom == BC_DRAINED:
        for j in range(nx):
            P[j] = p_bottom
            e[j] = 0.0
    else:
        g = dt * cond_bottom * dx if bc_bottom == BC_PARTIAL else 0.0
        for j in range(nx):
            s = s0 * phi[j]
            inv = 1.0 / (s + ty[j] + g)
            P[j] = (s * P[j] + g * p_bottom) * inv
            e[j] = ty[j] * inv
    for i in range(1, ny - 1):
        si = sc[i]
        o = i * nx
        for k in range(o, o + nx):
            td = ty[k - nx]
            s = si * phi[k]
            inv = 1.0 / (s + td + ty[k] - td * e[k - nx])
            P[k] = (s * P[k] + td * P[k - nx]) * inv
            e[k] = ty[k] * inv
    o = n - nx
    if bc_top == BC_DRAINED:
        for k in range(o, n):
            P[k] = p_top
    else:
        g = dt * cond_top * dx if bc_top == BC_PARTIAL else 0.0
        st = sc[ny - 1]
        for k in range(o, n):
            td = ty[k - nx]
            s = st * phi[k]
            inv = 1.0 / (s + td + g - td * e[k - nx])
            P[k] = (s * P[k] + g * p_top + td * P[k - nx]) * inv
    for k in range(n - nx - 1, -1, -1):
        P[k] += e[k] * P[k + nx]


@njit(cache=True)
def implicit_diffusion(
    P,
    phi,
    perm,
    dt,
    dx,
    dy,
    beta,
    eta,
    bc_bottom,
    p_bottom,
    cond_bottom,
    bc_top,
    p_top,
    cond_top,
    line,
):
    """One implicit step of ∂P/∂t = (1/(βΦη)) ∇·(k∇P) (Eq. 15 without forcing), in place.

    Split (Lie) into a backward-Euler x-sweep (periodic: cyclic tridiagonal) followed by a
    backward-Euler y-sweep (tridiagonal), each written in conservative finite-volume form

    .. math:: \\beta\\Phi_n A_n (P_n' - P_n) = \\Delta t \\sum_f T_f (P'_{nb} - P'_n),

    with face transmissibilities ``T = (k_f/η)·(face length)/(node distance)`` and harmonic
    face permeabilities ``k_f``. Each sweep's matrix is an M-matrix, so the step is
    unconditionally stable, L-stable and monotone (no new extrema, no ringing) at any
    diffusion number, and conserves Σ βΦA P exactly with zero-flux walls. It is first order
    in time (the price of monotonicity at diffusion numbers up to 1e6 and beyond).

    Boundary rows (control area dx·dy/2): drained → P = P_b; undrained → zero flux; partially
    drained → Robin, an extra conductance ``cond·dx`` [m²/(Pa s)] to the reservoir P_b.

    This is the stand-alone form (it allocates its node scratch); `fluid_step` runs
    `face_transmissibilities` and `adi_sweeps` on its work array.

    Args:
        P: pressure (ny, nx) [Pa], updated in place.
        phi: porosity (ny, nx) [-] (storage βΦ).
        perm: node permeability (ny, nx) [m²].
        dt: time step [s]. dx, dy: grid spacings [m]. beta [1/Pa], eta [Pa s].
        bc_*: BC_DRAINED / BC_UNDRAINED / BC_PARTIAL; p_* [Pa]; cond_* = k_b/(ηδ) [m/(Pa s)].
        line: scratch of at least 4 max(nx, ny) float64.
    """
    ny, nx = P.shape
    m = max(nx, ny)
    n = nx * ny
    scratch = np.empty(4 * n)
    tx = scratch[0:n]
    ty = scratch[n : 2 * n]
    e = scratch[2 * n : 3 * n]
    z = scratch[3 * n : 4 * n]
    face_transmissibilities(tx, ty, perm.reshape(n), nx, ny, dt, dx, dy, eta)
    adi_sweeps(P.reshape(n), phi.reshape(n), tx, ty, e, z, line[0:m], line[m : 2 * m], nx, ny,
               dx, dy, dt, beta, bc_bottom, p_bottom, cond_bottom, bc_top, p_top,
               cond_top)  # fmt: skip


@njit(cache=True, fastmath=FASTMATH)
def gradient_field(gx, gy, P, solid_free, nx, ny, inv_dx, inv_dy):
    """Flat (ny·nx) form of `pressure_gradient_field` (``inv_dx``, ``inv_dy`` = 1/dx, 1/dy)."""
    hx = 0.5 * inv_dx
    hy = 0.5 * inv_dy
    for i in range(ny):
        o = i * nx
        if i == 0:
            for k in range(o, o + nx):
                gy[k] = (P[k + nx] - P[k]) * inv_dy / solid_free[k]
        elif i == ny - 1:
            for k in range(o, o + nx):
                gy[k] = (P[k] - P[k - nx]) * inv_dy / solid_free[k]
        else:
            for k in range(o, o + nx):
                gy[k] = (P[k + nx] - P[k - nx]) * hy / solid_free[k]
        gx[o] = (P[o + 1] - P[o + nx - 1]) * hx / solid_free[o]
        for k in range(o + 1, o + nx - 1):
            gx[k] = (P[k + 1] - P[k - 1]) * hx / solid_free[k]
        k = o + nx - 1
        gx[k] = (P[o] - P[k - 1]) * hx / solid_free[k]


@njit(cache=True)
def pressure_gradient_field(gx, gy, P, solid_free, dx, dy):
    """g = ∇P/(1−Φ) on the nodes [Pa/m] (the field Eq. 8 interpolates to the grains).

    Central differences inside (periodic in x), one-sided differences on the wall rows. The
    divisor is the free-grain solid fraction ``solid_free`` (= 1 − Φ off the wall rows): on a
    wall row the wall half grains take no grain force, so the free grains there carry the
    whole gradient force of the node. With P uniform inside and P_b on drained wall rows,
    Σ_n A_n solid_free_n g_n over the rows next to a wall is (P − P_b)·Lx per unit thickness,
    i.e. the free grains there feel (P − P_b)·Lx·h outward (h = V_i/A_i).
    """
    ny, nx = P.shape
    n = nx * ny
    gradient_field(gx.reshape(n), gy.reshape(n), P.reshape(n), solid_free.reshape(n), nx, ny,
                   1.0 / dx, 1.0 / dy)  # fmt: skip


@njit(cache=True)
def interpolate_to_grains(out, field, pos, n, Lx, y_bottom, y_top, scale):
    """out[p] = scale[p] · Σ_n s(x_p − x_n) field_n for p < n (Eq. 19 weights) [field·scale]."""
    ny, nx = field.shape
    idx = nx / Lx
    idy = (ny - 1) / (y_top - y_bottom)
    for p in range(n):
        j0, j1, i0, i1, wx, wy = node_weights(pos[p, 0], pos[p, 1], nx, ny, idx, idy, y_bottom)
        lo = field[i0, j0] + wx * (field[i0, j1] - field[i0, j0])
        up = field[i1, j0] + wx * (field[i1, j1] - field[i1, j0])
        out[p] = scale[p] * (lo + wy * (up - lo))


@njit(inline="always")
def gather_range(lo, hi, force_out, gx, gy, pos, volume, nx, ny, inv_dx, inv_dy, y_bottom):
    """``force_out[p] = −V_p g(x_p)`` for free grains ``lo:hi`` (Eq. 8 with the Eq. 19
    weights; ``gx``, ``gy`` the flat ∇P/(1−Φ) node fields)."""
    for p in range(lo, hi):
        k00, k01, k10, k11, wx, wy = grain_cell(pos[p, 0], pos[p, 1], nx, ny, inv_dx, inv_dy,
                                                y_bottom)  # fmt: skip
        a = gx[k00] + wx * (gx[k01] - gx[k00])
        b = gx[k10] + wx * (gx[k11] - gx[k10])
        fx = a + wy * (b - a)
        a = gy[k00] + wx * (gy[k01] - gy[k00])
        b = gy[k10] + wx * (gy[k11] - gy[k10])
        fy = a + wy * (b - a)
        v = volume[p]
        force_out[p, 0] = -v * fx
        force_out[p, 1] = -v * fy


@njit(cache=True, fastmath=FASTMATH)
def gather_forces(force_out, gx, gy, pos, volume, n_free, nx, ny, inv_dx, inv_dy, y_bottom):
    """Flat-grid (ny·nx ``gx``, ``gy``) form of `grain_fluid_force`."""
    gather_range(0, n_free, force_out, gx, gy, pos, volume, nx, ny, inv_dx, inv_dy, y_bottom)
    for p in range(n_free, force_out.shape[0]):
        force_out[p, 0] = 0.0
        force_out[p, 1] = 0.0


@njit(cache=True)
def grain_fluid_force(force_out, gx, gy, pos, volume, n_free, Lx, y_bottom, y_top):
    """Fluid force on each free grain [N], Eq. 8: ``F_i = −V_i ∇P/(1−Φ)`` at the grain.

    ``gx``, ``gy``: (ny, nx) ∇P/(1−Φ) [Pa/m]. ``force_out`` (N, 2) is overwritten; wall grains
    (p >= n_free) get zero.
    """
    ny, nx = gx.shape
    gather_forces(force_out, gx.reshape(nx * ny), gy.reshape(nx * ny), pos, volume, n_free, nx,
                  ny, nx / Lx, (ny - 1) / (y_top - y_bottom), y_bottom)  # fmt: skip


@njit(cache=True)
def wall_fluid_forces(P, Lx, thickness):
    """Fluid forces on the two walls along +y [N]: the walls are impermeable pistons pushed
    outward by the mean pressure on their row: (−P̄_0 Lx h, +P̄_{ny−1} Lx h)."""
    ny, nx = P.shape
    pb = 0.0
    pt = 0.0
    for j in range(nx):
        pb += P[0, j]
        pt += P[ny - 1, j]
    return -pb / nx * Lx * thickness, pt / nx * Lx * thickness


@njit(inline="always")
def _node_block(work, k, nx, ny):
    o = W_HEADER + k * nx * ny
    return work[o : o + nx * ny].reshape((ny, nx))


@njit(inline="always")
def _flat_block(work, k, nx, ny):
    o = W_HEADER + k * nx * ny
    return work[o : o + nx * ny]


@njit(inline="always")
def _line_block(work, nx, ny):
    o = W_HEADER + N_NODE_BLOCKS * nx * ny
    return work[o : o + N_LINE_BLOCKS * max(nx, ny)]


@njit(inline="always")
def _velocity_blocks(work, nx, ny):
    o = W_HEADER + N_NODE_BLOCKS * nx * ny + N_LINE_BLOCKS * max(nx, ny)
    return work[o : o + 2 * nx * ny], work[o + 2 * nx * ny : o + velocity_size(nx, ny)]


@njit(cache=True)
def _refresh_gradient(P, work, nx, ny, Lx, y_bottom, y_top):
    gradient_field(_flat_block(work, B_GX, nx, ny), _flat_block(work, B_GY, nx, ny),
                   P.reshape(nx * ny), _flat_block(work, B_SOLID, nx, ny), nx, ny, nx / Lx,
                   (ny - 1) / (y_top - y_bottom))  # fmt: skip


@njit(inline="always")
def extrapolate_range(lo, hi, force_out, held):
    """Between solves: advance the fluid forces of grains ``lo:hi`` by one grain step along
    their line through the last two solves (``held[1]``, the change per step [N]). Flat
    loop: ``force_out`` and ``held`` are C-contiguous."""
    f = force_out.reshape(force_out.size)
    r = held[1].reshape(force_out.size)
    for i in range(2 * lo, 2 * hi):
        f[i] += r[i]


@njit(inline="always")
def rate_range(lo, hi, force_out, held, inv_k):
    """After a solve: ``held[1] = (F_new − held[0])/k`` per grain step and ``held[0] =
    F_new`` for grains ``lo:hi`` (``inv_k`` = 1/substeps)."""
    f = force_out.reshape(force_out.size)
    last = held[0].reshape(force_out.size)
    r = held[1].reshape(force_out.size)
    for i in range(2 * lo, 2 * hi):
        v = f[i]
        r[i] = (v - last[i]) * inv_k
        last[i] = v


@njit(inline="always")
def wall_forces_between(work):
    """The walls' fluid forces (bottom, top) [N] ``W_COUNTER`` grain steps after the last
    solve, on the line through the last two solves."""
    c = work[W_COUNTER]
    return (work[W_FORCE_BOTTOM] + c * work[W_RATE_BOTTOM],
            work[W_FORCE_TOP] + c * work[W_RATE_TOP])  # fmt: skip


@njit(cache=True)
def fluid_init(
    P, phi, phi_prev, work, iparams, rparams, pos, radius, n_free, n_bottom, Lx, y_bottom, y_top
):
    """Prepare a fluid run: Φ from the grains, ``phi_prev = phi`` (no spurious first forcing),
    sub-step clock reset, cached ∇P/(1−Φ) from the current P. P itself is left as it is."""
    nx = iparams[IP_NX]
    ny = iparams[IP_NY]
    compute_porosity(
        phi, _node_block(work, B_SOLID, nx, ny), pos, radius, n_free, n_bottom, Lx, y_bottom,
        y_top,
    )  # fmt: skip
    phi_prev[:, :] = phi
    work[W_COUNTER] = 0.0
    work[W_ELAPSED] = 0.0
    work[W_MEAN_DPHIDT] = 0.0
    if iparams[IP_BC_BOTTOM] == BC_DRAINED and iparams[IP_HOLD] == 0:
        P[0, :] = rparams[RP_PB_BOTTOM]
    if iparams[IP_BC_TOP] == BC_DRAINED and iparams[IP_HOLD] == 0:
        P[ny - 1, :] = rparams[RP_PB_TOP]
    _refresh_gradient(P, work, nx, ny, Lx, y_bottom, y_top)


@njit(cache=True)
def fluid_step(
    P,
    phi,
    phi_prev,
    work,
    iparams,
    rparams,
    pos,
    vel,
    ref,
    held,
    radius,
    volume,
    n_free,
    n_bottom,
    Lx,
    y_bottom,
    y_top,
    thickness,
    dt,
    force_out,
):
    """Advance the pore fluid by one grain step; returns the fluid forces on the walls.

    Called once per grain step, after the grain positions and velocities are updated. Every
    ``substeps``-th call (``iparams[IP_SUBSTEPS]``, default 1: every step, the paper's scheme)
    solves the fluid over the whole elapsed interval Δt_f: one pass over the grains for the
    solid areas (Eqs. 19–21) and, with the Eq. 15 forcing, the staggered solid velocity
    (Eq. 22; with sub-steps the mean velocity over the interval, from the displacement since
    ``ref``); Φ, the forcing (Eq. 15: −Δt_f ∇·u_s/(βΦ); Eq. 18: the exact log-odds
    increment of Φ over the interval), backward-Euler x then y sweeps (Eq. 15's diffusion,
    Carman–Kozeny Eq. 24), g = ∇P/(1−Φ) on the nodes, and the fluid force −V_i g on each
    grain at its current position (Eq. 8). Between solves the fluid forces on grains and walls
    are extrapolated linearly from the last two solves (``held``; a held, constant force lags
    the grain motion and pumps energy into the packing where the fluid is stiff:
    docs/physics.md, "Sub-stepping the fluid").

    Args:
        P, phi, phi_prev: (ny, nx) pressure [Pa], porosity [-], porosity at the last solve.
        work: float64 scratch/state, `work_size(nx, ny)` long.
        iparams, rparams: packed parameters (``IP_*``, ``RP_*``).
        pos, vel: (N, 2) grain positions [m], velocities [m/s]; ``ref`` (N, 2) positions at
            the last solve [m] (used and updated when sub-stepping); ``held`` (2, N, 2): the
            fluid force of the last solve [N] and its change per grain step [N] (used and
            updated when sub-stepping); radius, volume (N,) [m], [m³].
        n_free, n_bottom: number of free grains and of bottom wall grains.
        Lx: periodic length [m]; y_bottom, y_top: wall lines [m]; thickness: h [m].
        dt: grain time step [s].
        force_out: (N, 2) fluid force on every grain [N] (zero for wall grains and in
            prescribed mode), written on solve steps and advanced between them.

    Returns:
        (f_bottom_y, f_top_y): fluid forces on the bottom and top walls along +y [N].
    """
    work[W_COUNTER] += 1.0
    work[W_ELAPSED] += dt
    substeps = iparams[IP_SUBSTEPS]
    if work[W_COUNTER] < substeps:
        if iparams[IP_MODE] != MODE_PRESCRIBED:
            extrapolate_range(0, n_free, force_out, held)
        return wall_forces_between(work)
    dt_f = work[W_ELAPSED]
    work[W_COUNTER] = 0.0
    work[W_ELAPSED] = 0.0
    nx = iparams[IP_NX]
    ny = iparams[IP_NY]
    m = max(nx, ny)
    line = _line_block(work, nx, ny)
    ux, uy = _velocity_blocks(work, nx, ny)
    inv_dx = nx / Lx
    inv_dy = (ny - 1) / (y_top - y_bottom)
    vb, vt = deposit_grains(_flat_block(work, B_SOLID, nx, ny), line[0:nx], line[m : m + nx],
                            ux, uy, pos, vel, ref, radius, n_free, n_bottom, nx, ny, inv_dx,
                            inv_dy, y_bottom, needs_velocity(iparams), substeps > 1, 1.0 / dt_f,
                            Lx)  # fmt: skip
    fb, ft = fluid_grid(P, phi, phi_prev, work, iparams, rparams, vb, vt, Lx, y_bottom, y_top,
                        thickness, dt_f)  # fmt: skip
    if iparams[IP_MODE] == MODE_PRESCRIBED:
        force_out[:, :] = 0.0
    else:
        gather_forces(force_out, _flat_block(work, B_GX, nx, ny), _flat_block(work, B_GY, nx, ny),
                      pos, volume, n_free, nx, ny, inv_dx, inv_dy, y_bottom)  # fmt: skip
        if substeps > 1:
            rate_range(0, n_free, force_out, held, 1.0 / substeps)
    return fb, ft


@njit(inline="always")
def needs_velocity(iparams):
    """True when a solve needs the staggered solid velocity (Eq. 15 forcing, not held)."""
    return iparams[IP_HOLD] == 0 and iparams[IP_FORCING] == FORCING_VELOCITY_DIVERGENCE


@njit(cache=True)
def fluid_grid(P, phi, phi_prev, work, iparams, rparams, v_bottom, v_top, Lx, y_bottom, y_top,
               thickness, dt_f):  # fmt: skip
    """The grid part of a solve over the interval ``dt_f`` [s], after the grain deposit (solid
    areas in the work array's solid block and wall lines, velocity sums in its velocity
    blocks, wall velocities ``v_bottom``, ``v_top`` [m/s]): ∇·u_s, Φ, forcing, k(Φ), the ADI
    sweeps, g = ∇P/(1−Φ) on the nodes; returns the fluid forces on the walls (also stored,
    with their change per grain step since the last solve, for the extrapolation between
    solves; 0 in prescribed mode)."""
    nx = iparams[IP_NX]
    ny = iparams[IP_NY]
    n = nx * ny
    dx = Lx / nx
    dy = (y_top - y_bottom) / (ny - 1)
    Pf = P.reshape(n)
    m = max(nx, ny)
    line = _line_block(work, nx, ny)
    solid = _flat_block(work, B_SOLID, nx, ny)
    solve = iparams[IP_HOLD] == 0
    forcing = iparams[IP_FORCING]
    beta = rparams[RP_BETA]
    work[W_N_SOLVES] += 1.0
    div = _flat_block(work, 3, nx, ny)
    if needs_velocity(iparams):
        ux, uy = _velocity_blocks(work, nx, ny)
        staggered_divergence(div, ux, uy, v_bottom, v_top, nx, ny, dx, dy)
    perm = _flat_block(work, B_PERM, nx, ny)
    acc = update_nodes(
        phi.reshape(n), phi_prev.reshape(n), solid, Pf, div, _flat_block(work, B_DLOG, nx, ny),
        perm, line[0:nx], line[m : m + nx], nx, ny, dx, dy, dt_f, solve, forcing, beta,
        rparams[RP_KC], iparams[IP_USE_FLOOR] != 0, rparams[RP_K_FLOOR],
        iparams[IP_USE_CAP] != 0, rparams[RP_K_CAP],
    )  # fmt: skip
    # area-weighted mean dΦ/dt over the interval (diagnostic)
    work[W_MEAN_DPHIDT] = acc / (nx * (ny - 1)) / dt_f
    if solve:
        tx = _flat_block(work, B_TX, nx, ny)
        ty = _flat_block(work, B_TY, nx, ny)
        face_transmissibilities(tx, ty, perm, nx, ny, dt_f, dx, dy, rparams[RP_ETA])
        adi_sweeps(
            Pf, phi.reshape(n), tx, ty, _flat_block(work, B_ELIM, nx, ny),
            _flat_block(work, B_CYC, nx, ny), line[2 * m : 3 * m], line[3 * m : 4 * m], nx,
            ny, dx, dy, dt_f, beta, iparams[IP_BC_BOTTOM], rparams[RP_PB_BOTTOM],
            rparams[RP_COND_BOTTOM], iparams[IP_BC_TOP], rparams[RP_PB_TOP],
            rparams[RP_COND_TOP],
        )  # fmt: skip
    gradient_field(_flat_block(work, B_GX, nx, ny), _flat_block(work, B_GY, nx, ny), Pf, solid,
                   nx, ny, nx / Lx, (ny - 1) / (y_top - y_bottom))  # fmt: skip
    fb = 0.0
    ft = 0.0
    if iparams[IP_MODE] != MODE_PRESCRIBED:
        fb, ft = wall_fluid_forces(P, Lx, thickness)
    substeps = iparams[IP_SUBSTEPS]
    rb = 0.0
    rt = 0.0
    if substeps > 1:  # change per grain step, for the extrapolation until the next solve
        rb = (fb - work[W_FORCE_BOTTOM]) / substeps
        rt = (ft - work[W_FORCE_TOP]) / substeps
    work[W_RATE_BOTTOM] = rb
    work[W_RATE_TOP] = rt
    work[W_FORCE_BOTTOM] = fb
    work[W_FORCE_TOP] = ft
    return fb, ft
