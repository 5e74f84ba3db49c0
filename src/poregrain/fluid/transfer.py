"""Grain ↔ grid transfer of the pore fluid: deposits of solid area and solid velocity onto the
nodes (Eqs. 19–22), porosity (Eq. 20), the fluid force −V_i ∇P/(1−Φ) gathered back onto the
grains (Eq. 8) or the adjoint force, the pressure on the wall rows onto the walls (and the adjoint
force's x-traction on the wall grains); the extrapolation of the grain forces between solves
(sub-steps)."""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import njit, types, uint64
from numba.core import cgutils
from numba.extending import intrinsic

from .laws import clip
from .layout import FASTMATH, PHI_MAX, PHI_MIN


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
    j0, j1, wx = _x_stencil(x * inv_dx, nx)
    i0, wy = _y_stencil(y, ny, inv_dy, y_bottom)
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
def _y_stencil(y, ny, inv_dy, y_bottom):
    """Linear stencil across the node rows at height ``y`` [m], clamped to the wall lines:
    (i0, w1), the point's weight ``1 − w1`` on row i0 and ``w1`` on row i0 + 1."""
    fy = (y - y_bottom) * inv_dy
    if fy < 0.0:
        fy = 0.0
    elif fy > ny - 1.0:
        fy = ny - 1.0
    i0 = int(fy)
    i0 = ny - 2 if i0 > ny - 2 else i0
    i0 = 0 if i0 < 0 else i0  # NaN
    return i0, fy - i0


@njit(inline="always")
def grain_cell(x, y, nx, ny, inv_dx, inv_dy, y_bottom):
    """`node_weights` as flat node indices: (k00, k01, k10, k11, wx, wy), ``k_ab`` the index
    ``i·nx + j`` (uint64, never outside the grid) of node (i0 + a, j0 + b)."""
    j0, j1, wx = _x_stencil(x * inv_dx, nx)
    d1 = j1 - j0
    i0, wy = _y_stencil(y, ny, inv_dy, y_bottom)
    k = i0 * nx + j0
    return (uint64(k), uint64(k + d1), uint64(k + nx), uint64(k + nx + d1), wx, wy)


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


@intrinsic
def _add_pair(typingctx, acc, k, a, b):
    """``acc[k] += a; acc[k + 1] += b`` as one two-lane vector load, add and store (each
    lane the same IEEE addition as the scalar one: the sums are the same bit for bit).
    ``acc``: a 1-D float64 array whose entries k, k + 1 are adjacent in memory (a unit-step
    slice of a contiguous array, as the work array's blocks are). LLVM does not pair the
    scalar read-modify-writes of a (num, den) pair itself; paired, the velocity deposit is
    ≈ 18 % faster (its 16 scatter-adds per grain become 8)."""
    if not (isinstance(acc, types.Array) and acc.ndim == 1 and acc.dtype == types.float64):
        return None
    sig = types.void(acc, k, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        idx = context.cast(builder, args[1], signature.args[1], types.intp)
        ptr = cgutils.get_item_pointer2(context, builder, ary.data, cgutils.unpack_tuple(
            builder, ary.shape), cgutils.unpack_tuple(builder, ary.strides), aryty.layout,
            [idx], wraparound=False)  # fmt: skip
        vty = ir.VectorType(ir.DoubleType(), 2)
        vptr = builder.bitcast(ptr, vty.as_pointer())
        add = ir.Constant(vty, ir.Undefined)
        add = builder.insert_element(add, args[2], ir.Constant(ir.IntType(32), 0))
        add = builder.insert_element(add, args[3], ir.Constant(ir.IntType(32), 1))
        builder.store(builder.fadd(builder.load(vptr, align=8), add), vptr, align=8)
        return context.get_dummy_value()

    return sig, codegen


@njit(inline="always")
def _add_velocity(acc, k, row, c0, c1, w1, a0, a1, v):
    """Add a grain's area-weighted velocity ``v`` and area to the (num, den) pairs
    ``acc[2c]``, ``acc[2c + 1]`` (flat, interleaved) of the four cells (rows k, k + row of
    cells; columns c0, c1 with weights 1 − w1, w1; row areas a0, a1), each pair in one
    vector add (`_add_pair`). Indices as uint64: no negative-index wrap."""
    w = a0 - a0 * w1
    _add_pair(acc, uint64(2 * (k + c0)), w * v, w)
    w = a0 * w1
    _add_pair(acc, uint64(2 * (k + c1)), w * v, w)
    k += row
    w = a1 - a1 * w1
    _add_pair(acc, uint64(2 * (k + c0)), w * v, w)
    w = a1 * w1
    _add_pair(acc, uint64(2 * (k + c1)), w * v, w)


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
                         n_free, n_bottom, (nx, ny, inv_dx, inv_dy, y_bottom), velocity, mean,
                         inv_dtf, length)  # fmt: skip


@njit(inline="always")
def deposit_range(lo, hi, solid, wall_b, wall_t, ux, uy, pos, vel, ref, radius, n_free,
                  n_bottom, grid, velocity, mean, inv_dtf, length):  # fmt: skip
    """The body of `deposit_grains` for grains ``lo:hi``, adding into the outputs (not
    zeroed). Wall grains are placed on their wall row; returns (v_bottom, v_top) of the wall
    grains met (0 otherwise)."""
    # the flags as literals (branched once here): a runtime flag tested inside the grain loop,
    # with a branch that writes another array (``ref``), slows the loop (`block_forces`)
    if velocity:
        if mean:
            return _deposit_body(lo, hi, solid, wall_b, wall_t, ux, uy, pos, vel, ref, radius,
                                 n_free, n_bottom, grid, True, True, inv_dtf, length)  # fmt: skip
        return _deposit_body(lo, hi, solid, wall_b, wall_t, ux, uy, pos, vel, ref, radius,
                             n_free, n_bottom, grid, True, False, inv_dtf, length)  # fmt: skip
    if mean:
        return _deposit_body(lo, hi, solid, wall_b, wall_t, ux, uy, pos, vel, ref, radius,
                             n_free, n_bottom, grid, False, True, inv_dtf, length)  # fmt: skip
    return _deposit_body(lo, hi, solid, wall_b, wall_t, ux, uy, pos, vel, ref, radius, n_free,
                         n_bottom, grid, False, False, inv_dtf, length)  # fmt: skip


@njit(inline="always")
def _grain_velocity(p, x, pos, vel, ref, mean, inv_dtf, length, half):
    """Grain p's velocity for the deposit: ``vel[p]`` or, with ``mean``, its mean velocity
    since the last solve (x by the nearest periodic image), after which ``ref[p] = pos[p]``."""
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
    return vx, vy


@njit(inline="always")
def _deposit_grain(x, fy, a, free, solid, wall, ux, uy, nx, ny, inv_dx, vx, vy, velocity):
    """One grain's deposit at (x [m], fractional row ``fy``) with area ``a`` [m²]: into
    ``solid`` (``free``) or its wall line ``wall`` (x weights only), and with ``velocity``
    the staggered sums ``ux``, ``uy`` (flat, (num, den) interleaved per cell)."""
    fx = x * inv_dx
    j0, j1, wx = _x_stencil(fx, nx)
    i0 = int(fy)
    i0 = ny - 2 if i0 > ny - 2 else i0
    i0 = 0 if i0 < 0 else i0  # NaN
    wy = fy - i0
    a1 = a * wy
    a0 = a - a1
    if free:
        k = i0 * nx
        solid[uint64(k + j0)] += a0 - a0 * wx
        solid[uint64(k + j1)] += a0 * wx
        solid[uint64(k + nx + j0)] += a1 - a1 * wx
        solid[uint64(k + nx + j1)] += a1 * wx
    else:
        wall[uint64(j0)] += a - a * wx
        wall[uint64(j1)] += a * wx
    if velocity:
        # u_x at (i, j + 1/2): x stencil shifted by half a cell, y stencil of the nodes
        s0, s1, wxs = _x_stencil(fx - 0.5, nx)
        _add_velocity(ux, i0 * nx, nx, s0, s1, wxs, a0, a1, vx)
        # u_y at (i + 1/2, j): node x stencil, y stencil shifted by half a cell (padded rows)
        fys = fy + 0.5  # = (fy − 1/2) + 1, the padded row coordinate, in [0.5, ny − 0.5]
        r0 = int(fys)
        r0 = ny - 1 if r0 > ny - 1 else r0
        r0 = 0 if r0 < 0 else r0  # NaN
        wys = fys - r0
        b1 = a * wys
        _add_velocity(uy, r0 * nx, nx, j0, j1, wx, a - b1, b1, vy)


@njit(cache=True, fastmath=FASTMATH)
def _deposit_body(lo, hi, solid, wall_b, wall_t, ux, uy, pos, vel, ref, radius, n_free,
                  n_bottom, grid, velocity, mean, inv_dtf, length):  # fmt: skip
    """`deposit_range`, one loop per grain group (free, bottom wall, top wall: no group
    branch per grain; each sum still receives the grains in index order).

    A compiled function of its own, called (not inlined) by `deposit_range` with literal
    ``velocity`` and ``mean``: Numba compiles one variant per pair of literals, once for every
    driver. Inlined at Numba's level, its four variants and their grain helpers made one
    function of ≈ 80 inlined calls that took ≈ 60 s per signature to compile (3–6 min of a
    fresh compile), 88 % of it in the deep copies of Numba's inliner (``copy_ir``, profiled);
    called, it runs as fast (one call per deposit)."""
    nx, ny, inv_dx, inv_dy, y_bottom = grid  # the grid: nodes, 1/spacings [1/m], y_0 [m]
    n_wall0 = n_free + n_bottom
    half = 0.5 * length
    v_bottom = 0.0
    v_top = 0.0
    top = ny - 1.0
    for p in range(uint64(lo), uint64(min(hi, n_free))):
        x = pos[p, 0]
        a = np.pi * radius[p] * radius[p]
        fy = (pos[p, 1] - y_bottom) * inv_dy
        fy = 0.0 if fy < 0.0 else fy
        fy = top if fy > top else fy
        vx, vy = _grain_velocity(p, x, pos, vel, ref, mean, inv_dtf, length, half)
        _deposit_grain(x, fy, a, True, solid, wall_b, ux, uy, nx, ny, inv_dx, vx, vy,
                       velocity)  # fmt: skip
    for p in range(uint64(max(lo, n_free)), uint64(min(hi, n_wall0))):
        x = pos[p, 0]
        a = np.pi * radius[p] * radius[p]
        a *= 0.5
        vx, vy = _grain_velocity(p, x, pos, vel, ref, mean, inv_dtf, length, half)
        if velocity and p == uint64(n_free):
            v_bottom = vy
        _deposit_grain(x, 0.0, a, False, solid, wall_b, ux, uy, nx, ny, inv_dx, vx, vy,
                       velocity)  # fmt: skip
    for p in range(uint64(max(lo, n_wall0)), uint64(hi)):
        x = pos[p, 0]
        a = np.pi * radius[p] * radius[p]
        a *= 0.5
        vx, vy = _grain_velocity(p, x, pos, vel, ref, mean, inv_dtf, length, half)
        if velocity and p == uint64(n_wall0):
            v_top = vy
        _deposit_grain(x, top, a, False, solid, wall_t, ux, uy, nx, ny, inv_dx, vx, vy,
                       velocity)  # fmt: skip
    return v_bottom, v_top


@njit(inline="always")
def deposit_wall_faces(wb, nb, wt, nt, pos, vel, ref, radius, n_free, n_bottom, nx, inv_dx,
                       mean, inv_dtf, length):  # fmt: skip
    """The wall grains' share of the x-face sums of `deposit_range`, kept apart per wall
    (overwrites the nx-long ``wb``, ``nb`` (bottom), ``wt``, ``nt`` (top)): on its wall's row
    (bottom: node row 0, top: row ny − 1) each wall grain p adds its inner half area a_p =
    πr_p²/2 with the shifted x stencil of the faces (j + ½), ``W_j`` += a_p w_jp, and
    ``N_j`` += a_p w_jp u_p,x — exactly the terms it adds to those faces' sums in
    `deposit_range` (u_p,x its velocity or, with ``mean``, (x − ref)·``inv_dtf``; call it
    before `deposit_range`, which moves ``ref``). The adjoint force's x-traction on a wall
    is then −Σ_j W_j G_j and its power −Σ_j N_j G_j (`wall_tractions`)."""
    wb[:] = 0.0
    nb[:] = 0.0
    wt[:] = 0.0
    nt[:] = 0.0
    n_wall0 = n_free + n_bottom
    half = 0.5 * length
    for p in range(n_free, pos.shape[0]):
        x = pos[p, 0]
        a = np.pi * radius[p] * radius[p]
        a *= 0.5
        if mean:
            ddx = x - ref[p, 0]
            ddx = ddx - length if ddx > half else ddx
            ddx = ddx + length if ddx < -half else ddx
            vx = ddx * inv_dtf
        else:
            vx = vel[p, 0]
        s0, s1, ws = _x_stencil(x * inv_dx - 0.5, nx)
        w0 = a - a * ws
        w1 = a * ws
        if p < n_wall0:
            wb[s0] += w0
            nb[s0] += w0 * vx
            wb[s1] += w1
            nb[s1] += w1 * vx
        else:
            wt[s0] += w0
            nt[s0] += w0 * vx
            wt[s1] += w1
            nt[s1] += w1 * vx


@njit(inline="always")
def wall_tractions(gx, wb, nb, wt, nt, nx, ny):
    """The adjoint force's x-traction on the walls [N] from the x-face fields ``gx`` (flat
    ny·nx, `poregrain.fluid.pressure.face_gradient_field` [Pa]) and the wall grains' face
    sums of `deposit_wall_faces`: (F_x,bottom, F_x,top, their power [W]) with F_x = −Σ_j W_j
    G_j on the wall's row and power −Σ_j N_j G_j (= F_x u_x,wall: the transpose of the wall
    grains' terms in the x-face velocities)."""
    o = (ny - 1) * nx
    fb = 0.0
    ft = 0.0
    power = 0.0
    for j in range(nx):
        fb -= wb[j] * gx[j]
        ft -= wt[j] * gx[o + j]
        power -= nb[j] * gx[j] + nt[j] * gx[o + j]
    return fb, ft, power


@njit(inline="always")
def gather_range(lo, hi, force_out, gx, gy, pos, volume, radius, nx, ny, inv_dx, inv_dy,
                 y_bottom, adjoint):  # fmt: skip
    """The fluid force on free grains ``lo:hi`` [N] from the cached fields ``gx``, ``gy``.

    Central (``adjoint`` False): ``force_out[p] = −V_p g(x_p)``, Eq. 8 with the Eq. 19
    weights, ``gx``, ``gy`` the flat ∇P/(1−Φ) node fields [Pa/m].

    Adjoint: the transpose of the staggered solid-velocity deposit (`deposit_range`): each
    face's field of `poregrain.fluid.pressure.face_gradient_field` [Pa] times the grain's
    area and its weight on the face (the deposit's stencils; weight folded across a wall
    line counts with the mirror image's sign), ``force_out[p] = −π r_p² Σ_f w_fp G_f``.
    """
    if adjoint:
        _gather_adjoint(lo, hi, force_out, gx, gy, pos, radius, nx, ny, inv_dx, inv_dy,
                        y_bottom)  # fmt: skip
        return
    for p in range(uint64(lo), uint64(hi)):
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


@njit(inline="always")
def _gather_adjoint(lo, hi, force_out, gx, gy, pos, radius, nx, ny, inv_dx, inv_dy, y_bottom):
    """The adjoint branch of `gather_range` (stencils exactly as `deposit_range`'s)."""
    top = ny - 1.0
    for p in range(uint64(lo), uint64(hi)):
        a = np.pi * radius[p] * radius[p]
        fy = (pos[p, 1] - y_bottom) * inv_dy
        fy = 0.0 if fy < 0.0 else fy
        fy = top if fy > top else fy
        fx = pos[p, 0] * inv_dx
        j0, j1, wx = _x_stencil(fx, nx)
        i0 = int(fy)
        i0 = ny - 2 if i0 > ny - 2 else i0
        i0 = 0 if i0 < 0 else i0  # NaN
        wy = fy - i0
        # x faces (i, j + 1/2): the shifted x stencil on the node rows i0, i0 + 1
        s0, s1, ws = _x_stencil(fx - 0.5, nx)
        o = i0 * nx
        g0 = gx[uint64(o + s0)]
        c = g0 + ws * (gx[uint64(o + s1)] - g0)
        o += nx
        g0 = gx[uint64(o + s0)]
        d = g0 + ws * (gx[uint64(o + s1)] - g0)
        force_out[p, 0] = -a * (c + wy * (d - c))
        # y faces (i + 1/2, j): padded rows r0, r0 + 1 (r = i + 1); face r is gy row r − 1;
        # padded rows 0 and ny lie beyond the wall lines, folded onto rows 1 and ny − 1
        fys = fy + 0.5
        r0 = int(fys)
        r0 = ny - 1 if r0 > ny - 1 else r0
        r0 = 0 if r0 < 0 else r0  # NaN
        wys = fys - r0
        w0 = 1.0 - wys
        w1 = wys
        fa = r0 if r0 > 0 else 1
        fb = r0 + 1 if r0 + 1 < ny else ny - 1
        o = (fa - 1) * nx
        g0 = gy[uint64(o + j0)]
        c = g0 + wx * (gy[uint64(o + j1)] - g0)
        if fa == fb:  # one face row: the part beyond the wall line is its mirror image
            w0 = -w0 if r0 == 0 else w0
            w1 = -w1 if r0 + 1 == ny else w1
            force_out[p, 1] = -a * (w0 + w1) * c
            continue
        o += nx
        g0 = gy[uint64(o + j0)]
        d = g0 + wx * (gy[uint64(o + j1)] - g0)
        force_out[p, 1] = -a * (w0 * c + w1 * d)


@njit(cache=True, fastmath=FASTMATH)
def gather_forces(force_out, gx, gy, pos, volume, radius, n_free, nx, ny, inv_dx, inv_dy,
                  y_bottom, adjoint):  # fmt: skip
    """Flat-grid (ny·nx ``gx``, ``gy``) form of `grain_fluid_force`."""
    gather_range(0, n_free, force_out, gx, gy, pos, volume, radius, nx, ny, inv_dx, inv_dy,
                 y_bottom, adjoint)  # fmt: skip
    for p in range(n_free, force_out.shape[0]):
        force_out[p, 0] = 0.0
        force_out[p, 1] = 0.0


@njit(cache=True)
def grain_fluid_force(force_out, gx, gy, pos, volume, radius, n_free, Lx, y_bottom, y_top,
                      adjoint=False):  # fmt: skip
    """Fluid force on each free grain [N], Eq. 8: ``F_i = −V_i ∇P/(1−Φ)`` at the grain
    (``adjoint``: the adjoint force of `gather_range` from the face fields).

    ``gx``, ``gy``: (ny, nx) ∇P/(1−Φ) [Pa/m] (adjoint: the face fields [Pa]). ``force_out``
    (N, 2) is overwritten; wall grains (p >= n_free) get zero.
    """
    ny, nx = gx.shape
    gather_forces(force_out, gx.reshape(nx * ny), gy.reshape(nx * ny), pos, volume, radius,
                  n_free, nx, ny, nx / Lx, (ny - 1) / (y_top - y_bottom), y_bottom,
                  adjoint)  # fmt: skip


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
def extrapolate_range(lo, hi, force_out, held):
    """Between solves: advance the fluid forces of grains ``lo:hi`` by one grain step along
    their line through the last two solves (``held[1]``, the change per step [N]). Flat
    loop: ``force_out`` and ``held`` are C-contiguous."""
    f = force_out.reshape(force_out.size)
    r = held[1].reshape(force_out.size)
    for i in range(uint64(2 * lo), uint64(2 * hi)):
        f[i] += r[i]


@njit(inline="always")
def rate_range(lo, hi, force_out, held, inv_k):
    """After a solve: ``held[1] = (F_new − held[0])/k`` per grain step and ``held[0] =
    F_new`` for grains ``lo:hi`` (``inv_k`` = 1/substeps)."""
    f = force_out.reshape(force_out.size)
    last = held[0].reshape(force_out.size)
    r = held[1].reshape(force_out.size)
    for i in range(uint64(2 * lo), uint64(2 * hi)):
        v = f[i]
        r[i] = (v - last[i]) * inv_k
        last[i] = v
