"""The pressure solve of the pore fluid: ∇·u_s on the staggered grid, Φ and the forcing on the
nodes, Carman–Kozeny k(Φ), the implicit x then y sweeps of Eq. 15/18 (ADI, backward Euler,
cyclic in x) and g = ∇P/(1−Φ); `fluid_grid` runs them for one solve."""

from __future__ import annotations

import numpy as np
from numba import njit, uint64

from .energy_terms import boundary_work, darcy_dissipation, forcing_work, row_height, stored_energy
from .laws import _permeability, clip, harmonic_mean, log1p_series
from .layout import (
    B_CYC,
    B_DLOG,
    B_ELIM,
    B_GX,
    B_GY,
    B_PERM,
    B_SOLID,
    B_TX,
    B_TY,
    B_VAPOUR,
    BC_DRAINED,
    BC_PARTIAL,
    C_AUDIT,
    C_E_BOUNDARY,
    C_E_CAVITATION,
    C_E_DARCY,
    C_E_FORCING,
    C_E_LAST,
    C_E_STORAGE,
    C_E_WALLS,
    C_FORCE_BOTTOM,
    C_FORCE_TOP,
    C_FORCE_X_BOTTOM,
    C_FORCE_X_TOP,
    C_MEAN_DPHIDT,
    C_N_SOLVES,
    C_RATE_BOTTOM,
    C_RATE_TOP,
    C_RATE_X_BOTTOM,
    C_RATE_X_TOP,
    COUPLING_ADJOINT,
    FASTMATH,
    FORCING_POROSITY_RATE,
    IP_BC_BOTTOM,
    IP_BC_TOP,
    IP_COUPLING,
    IP_FORCING,
    IP_HOLD,
    IP_MODE,
    IP_NX,
    IP_NY,
    IP_SUBSTEPS,
    IP_USE_CAP,
    IP_USE_FLOOR,
    LOG1P_SERIES_MAX,
    MODE_PRESCRIBED,
    PHI_MAX,
    PHI_MIN,
    RP_BETA,
    RP_CAVITATION,
    RP_COND_BOTTOM,
    RP_COND_TOP,
    RP_ETA,
    RP_K_CAP,
    RP_K_FLOOR,
    RP_KC,
    RP_PB_BOTTOM,
    RP_PB_TOP,
    _flat_block,
    _line_block,
    _velocity_blocks,
    _wall_face_lines,
    needs_velocity,
)
from .transfer import wall_fluid_forces, wall_tractions


@njit(inline="always")
def cavitate(P, phi, vapour, floor, beta):
    """The cavitation floor after a solve: water cannot sustain a pressure below ``floor``
    [Pa]; where the solve went below it, the missing volume is vapour (``vapour`` += βΦ
    (floor − P), a fraction of the pore volume) and P = floor; where a node holds vapour and
    the solve went above the floor, the compression first closes the vapour (P stays at the
    floor while vapour is left), then compresses the water. The fluid's volume is conserved:
    the floor never creates water (βΦ is the pore water's storage per unit pressure)."""
    for k in range(P.shape[0]):
        store = beta * phi[k]
        p = P[k]
        if p < floor:
            vapour[k] += store * (floor - p)
            P[k] = floor
        elif vapour[k] > 0.0:
            room = store * (p - floor)
            if vapour[k] >= room:
                vapour[k] -= room
                P[k] = floor
            else:
                P[k] = p - vapour[k] / store
                vapour[k] = 0.0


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
        d = ux[uint64(2 * k + 1)]
        ux[uint64(2 * k)] = ux[uint64(2 * k)] / d if d > 0.0 else 0.0
    for k in range(nx, nx * ny):
        d = uy[uint64(2 * k + 1)]
        uy[uint64(2 * k)] = uy[uint64(2 * k)] / d if d > 0.0 else 0.0
    idx = 1.0 / dx
    idy = 1.0 / dy
    ihy = 2.0 / dy
    for i in range(ny):
        o = i * nx
        for j in range(nx):
            jm = j - 1 if j > 0 else nx - 1
            d = (ux[uint64(2 * (o + j))] - ux[uint64(2 * (o + jm))]) * idx
            up = uy[uint64(2 * (o + nx + j))]  # u_y at i + 1/2 (padded row i + 1)
            dn = uy[uint64(2 * (o + j))]  # u_y at i − 1/2 (padded row i)
            if i == 0:
                d += (up - v_bottom) * ihy
            elif i == ny - 1:
                d += (v_top - dn) * ihy
            else:
                d += (up - dn) * idy
            div[o + j] = d


@njit(cache=True, fastmath=FASTMATH)
def update_nodes(phi, phi_prev, solid, P, div, dlog, perm, wall_b, wall_t, nx, ny, dx, dy,
                 dt_f, solve, forcing, beta, law):  # fmt: skip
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
    kc, use_floor, k_floor, use_cap, k_cap = law  # Carman–Kozeny k_c, floor and cap
    n = nx * ny
    inv_area = 1.0 / (dx * dy)
    inv_half = 2.0 * inv_area
    lo = PHI_MIN
    hi = PHI_MAX
    s_lo = 1.0 - PHI_MAX
    # Φ (Eq. 20) and the clipped solid fraction, node by node, with the sums of Φ − Φ_prev
    # (wall rows: free-grain and wall half-grain areas over the half control area; the wall
    # rows' sum takes the bottom row, then the top row, each sum in node order)
    acc_wall = 0.0
    for j in range(nx):
        free = solid[j] * inv_half
        f = clip(1.0 - (free + wall_b[j] * inv_half), lo, hi)
        phi[j] = f
        solid[j] = clip(free, s_lo, 1.0)
        acc_wall += f - phi_prev[j]
    acc = 0.0
    for k in range(nx, n - nx):
        u = uint64(k)
        free = solid[u] * inv_area
        f = clip(1.0 - free, lo, hi)
        phi[u] = f
        solid[u] = clip(free, s_lo, 1.0)
        acc += f - phi_prev[u]
    for j in range(nx):
        u = uint64(n - nx + j)
        free = solid[u] * inv_half
        f = clip(1.0 - (free + wall_t[j] * inv_half), lo, hi)
        phi[u] = f
        solid[u] = clip(free, s_lo, 1.0)
        acc_wall += f - phi_prev[u]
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
                f = phi[k]
                P[k] -= dlog[k] * inv_beta
                perm[k] = _permeability(f, kc, use_floor, k_floor, use_cap, k_cap)
                phi_prev[k] = f
        else:
            for k in range(n):
                f = phi[k]
                P[k] -= dt_f * div[k] / (beta * f)
                perm[k] = _permeability(f, kc, use_floor, k_floor, use_cap, k_cap)
                phi_prev[k] = f
    else:
        for k in range(n):
            phi_prev[k] = phi[k]
    return acc + 0.5 * acc_wall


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
            tx[uint64(o + j)] = g * harmonic_mean(perm[uint64(o + j)], perm[uint64(o + j + 1)])
        tx[o + nx - 1] = g * harmonic_mean(perm[o + nx - 1], perm[o])
    gy = dt * dx / (dy * eta)
    for k in range(nx * (ny - 1)):
        ty[uint64(k)] = gy * harmonic_mean(perm[uint64(k)], perm[uint64(k + nx)])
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
    # (indices as uint64: no negative-index wrap in the loops)
    if nx >= 3:
        for i in range(i_lo, i_hi):
            k = uint64(i * nx)
            tl = tx[k + uint64(nx - 1)]
            s = sc[i] * phi[k]
            b = s + tl + tx[k]
            b0[i] = b
            inv = 1.0 / (2.0 * b)
            P[k] = s * P[k] * inv
            z[k] = -b * inv
            e[k] = tx[k] * inv
        for j in range(1, nx - 1):
            for i in range(i_lo, i_hi):
                k = uint64(i * nx + j)
                km = uint64(i * nx + j - 1)
                tl = tx[km]
                tj = tx[k]
                s = sc[i] * phi[k]
                inv = 1.0 / (s + tl + tj - tl * e[km])
                P[k] = (s * P[k] + tl * P[km]) * inv
                z[k] = tl * z[km] * inv
                e[k] = tj * inv
        for i in range(i_lo, i_hi):
            k = uint64(i * nx + nx - 1)
            km = uint64(i * nx + nx - 2)
            tl = tx[km]
            tj = tx[k]
            s = sc[i] * phi[k]
            inv = 1.0 / (s + tl + tj + tj * tj / b0[i] - tl * e[km])
            P[k] = (s * P[k] + tl * P[km]) * inv
            z[k] = (tl * z[km] - tj) * inv
        for j in range(nx - 2, -1, -1):
            for i in range(i_lo, i_hi):
                k = uint64(i * nx + j)
                kp = uint64(i * nx + j + 1)
                P[k] += e[k] * P[kp]
                z[k] += e[k] * z[kp]
        for i in range(i_lo, i_hi):
            k = uint64(i * nx)
            kl = uint64(i * nx + nx - 1)
            r = tx[kl] / b0[i]  # β/γ of Sherman–Morrison
            fact = (P[k] + r * P[kl]) / (1.0 + z[k] + r * z[kl])
            for j in range(nx):
                kj = uint64(i * nx + j)
                P[kj] -= fact * z[kj]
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
        for kk in range(o, o + nx):
            k = uint64(kk)
            kd = uint64(kk - nx)
            td = ty[kd]
            s = si * phi[k]
            inv = 1.0 / (s + td + ty[k] - td * e[kd])
            P[k] = (s * P[k] + td * P[kd]) * inv
            e[k] = ty[k] * inv
    o = n - nx
    if bc_top == BC_DRAINED:
        for k in range(o, n):
            P[k] = p_top
    else:
        g = dt * cond_top * dx if bc_top == BC_PARTIAL else 0.0
        st = sc[ny - 1]
        for kk in range(o, n):
            k = uint64(kk)
            kd = uint64(kk - nx)
            td = ty[kd]
            s = st * phi[k]
            inv = 1.0 / (s + td + g - td * e[kd])
            P[k] = (s * P[k] + g * p_top + td * P[kd]) * inv
    for kk in range(n - nx - 1, -1, -1):
        k = uint64(kk)
        P[k] += e[k] * P[uint64(kk + nx)]


@njit(cache=True, fastmath=FASTMATH)
def gradient_field(gx, gy, P, solid_free, nx, ny, inv_dx, inv_dy):
    """Flat (ny·nx) form of `pressure_gradient_field` (``inv_dx``, ``inv_dy`` = 1/dx, 1/dy)."""
    hx = 0.5 * inv_dx
    hy = 0.5 * inv_dy
    for i in range(ny):
        o = i * nx
        # (indices as uint64: no negative-index wrap)
        if i == 0:
            for k in range(o, o + nx):
                u = uint64(k)
                gy[u] = (P[uint64(k + nx)] - P[u]) * inv_dy / solid_free[u]
        elif i == ny - 1:
            for k in range(o, o + nx):
                u = uint64(k)
                gy[u] = (P[u] - P[uint64(k - nx)]) * inv_dy / solid_free[u]
        else:
            for k in range(o, o + nx):
                u = uint64(k)
                gy[u] = (P[uint64(k + nx)] - P[uint64(k - nx)]) * hy / solid_free[u]
        gx[o] = (P[o + 1] - P[o + nx - 1]) * hx / solid_free[o]
        for k in range(o + 1, o + nx - 1):
            u = uint64(k)
            gx[u] = (P[uint64(k + 1)] - P[uint64(k - 1)]) * hx / solid_free[u]
        k = o + nx - 1
        gx[k] = (P[o] - P[k - 1]) * hx / solid_free[k]


@njit(cache=True, fastmath=FASTMATH)
def face_gradient_field(gx, gy, P, ux, uy, nx, ny, dx, dy, thickness):
    """The adjoint force's face fields [Pa] (flat, ny·nx), from P and the weights W_f = Σ s A
    of the staggered deposit (the odd entries of ``ux``, ``uy`` after
    `staggered_divergence`, mirror weights folded in): ``G_f = h V_f ∂P_f / W_f``, 0 where no
    grain reaches the face.

    x faces (i, j + 1/2): ``gx[i·nx + j]``, ∂P = (P_{i,j+1} − P_{i,j})/dx, V_f = dx·h_i (h_i
    the row's height, dy/2 on the wall rows). y faces (i + 1/2, j), i = 0 … ny − 2:
    ``gy[i·nx + j]``, ∂P = (P_{i+1,j} − P_{i,j})/dy, V_f = dx·dy; row ny − 1 of ``gy`` is 0.
    ``h`` = ``thickness`` [m]. With these, the grains' power −Σ_p F_p·u_p and the walls'
    equal the p dV power Σ_n V_n P_n ∇·u_s of the Eq. 15 forcing term by term (summation by
    parts of `staggered_divergence`; `gather_range`, `wall_forces`).
    """
    for i in range(ny):
        o = i * nx
        h = thickness * row_height(i, ny, dy)
        for j in range(nx):
            jp = j + 1 if j < nx - 1 else 0
            u = uint64(o + j)
            w = ux[uint64(2 * (o + j) + 1)]
            gx[u] = h * (P[uint64(o + jp)] - P[u]) / w if w > 0.0 else 0.0
    hx = thickness * dx
    for i in range(ny - 1):
        o = i * nx
        for j in range(nx):
            u = uint64(o + j)
            w = uy[uint64(2 * (o + nx + j) + 1)]  # padded row i + 1
            gy[u] = hx * (P[uint64(o + nx + j)] - P[u]) / w if w > 0.0 else 0.0
    o = (ny - 1) * nx
    for j in range(nx):
        gy[o + j] = 0.0


@njit(cache=True)
def wall_forces(P, gy, uy, Lx, thickness, adjoint):
    """Fluid forces on the two walls along +y [N] (``P`` (ny, nx)): `wall_fluid_forces` (the
    pressure on the wall rows) and, for the adjoint force, the mirror images' share: the
    deposit weight W_out beyond a wall line enters its first face row with 2 v_wall, so the
    wall also takes −2 W_out G_f of that face (``gy``, ``uy`` flat, as in
    `face_gradient_field`)."""
    fb, ft = wall_fluid_forces(P, Lx, thickness)
    if adjoint:
        ny, nx = P.shape
        top = 2 * ny * nx  # padded row ny
        o = (ny - 2) * nx
        for j in range(nx):
            fb -= 2.0 * uy[2 * j + 1] * gy[j]
            ft -= 2.0 * uy[top + 2 * j + 1] * gy[o + j]
    return fb, ft


@njit(cache=True)
def fluid_grid(P, phi, phi_prev, clock, work, iparams, rparams, v_bottom, v_top, Lx, y_bottom,
               y_top, thickness, dt_f):  # fmt: skip
    """The grid part of a solve over the interval ``dt_f`` [s], after the grain deposit (solid
    areas in the work array's solid block and wall lines, velocity sums in its velocity
    blocks, wall velocities ``v_bottom``, ``v_top`` [m/s]): ∇·u_s, Φ, forcing, k(Φ), the ADI
    sweeps, g = ∇P/(1−Φ) on the nodes; returns the fluid forces on the walls (also stored,
    with their change per grain step since the last solve, for the extrapolation between
    solves; 0 in prescribed mode). With the adjoint force also the x-tractions on the wall
    grains (`poregrain.fluid.transfer.wall_tractions`, from the wall grains' face sums that
    `poregrain.fluid.transfer.deposit_wall_faces` left in the work array), into the clock
    (``C_FORCE_X_*``, ``C_RATE_X_*``), and their power into the audit's wall work."""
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
    clock[C_N_SOLVES] += 1.0
    div = _flat_block(work, 3, nx, ny)
    if needs_velocity(iparams):
        ux, uy = _velocity_blocks(work, nx, ny)
        staggered_divergence(div, ux, uy, v_bottom, v_top, nx, ny, dx, dy)
    perm = _flat_block(work, B_PERM, nx, ny)
    audit = clock[C_AUDIT] != 0.0
    p_old = _flat_block(work, B_ELIM, nx, ny)  # (scratch of the sweeps, free until then)
    if audit:
        p_old[:] = Pf
    acc = update_nodes(
        phi.reshape(n), phi_prev.reshape(n), solid, Pf, div, _flat_block(work, B_DLOG, nx, ny),
        perm, line[0:nx], line[m : m + nx], nx, ny, dx, dy, dt_f, solve, forcing, beta,
        (rparams[RP_KC], iparams[IP_USE_FLOOR] != 0, rparams[RP_K_FLOOR],
         iparams[IP_USE_CAP] != 0, rparams[RP_K_CAP]),
    )  # fmt: skip
    # area-weighted mean dΦ/dt over the interval (diagnostic)
    clock[C_MEAN_DPHIDT] = acc / (nx * (ny - 1)) / dt_f
    phf = phi.reshape(n)
    bcb = iparams[IP_BC_BOTTOM]
    bct = iparams[IP_BC_TOP]
    if audit:  # Φ and the cells changed at the old P; the forcing moved P
        e_old = stored_energy(p_old, phf, nx, ny, dx, dy, beta, thickness)
        clock[C_E_STORAGE] += e_old - clock[C_E_LAST]
        if solve:
            clock[C_E_FORCING] += thickness * forcing_work(
                Pf, p_old, phf, nx, ny, dx, dy, beta, bcb, bct
            )
    if solve:
        tx = _flat_block(work, B_TX, nx, ny)
        ty = _flat_block(work, B_TY, nx, ny)
        face_transmissibilities(tx, ty, perm, nx, ny, dt_f, dx, dy, rparams[RP_ETA])
        adi_sweeps(
            Pf, phf, tx, ty, _flat_block(work, B_ELIM, nx, ny),
            _flat_block(work, B_CYC, nx, ny), line[2 * m : 3 * m], line[3 * m : 4 * m], nx,
            ny, dx, dy, dt_f, beta, bcb, rparams[RP_PB_BOTTOM], rparams[RP_COND_BOTTOM], bct,
            rparams[RP_PB_TOP], rparams[RP_COND_TOP],
        )  # fmt: skip
        if audit:
            clock[C_E_DARCY] += thickness * darcy_dissipation(Pf, tx, ty, nx, ny)
            clock[C_E_BOUNDARY] += thickness * boundary_work(
                Pf, ty, nx, ny, dx, dt_f, bcb, rparams[RP_PB_BOTTOM], rparams[RP_COND_BOTTOM],
                bct, rparams[RP_PB_TOP], rparams[RP_COND_TOP],
            )  # fmt: skip
        floor = rparams[RP_CAVITATION]
        if floor == floor:  # the cavitation floor (NaN: off)
            e_before = stored_energy(Pf, phf, nx, ny, dx, dy, beta, thickness) if audit else 0.0
            cavitate(Pf, phf, _flat_block(work, B_VAPOUR, nx, ny), floor, beta)
            if audit:
                e_after = stored_energy(Pf, phf, nx, ny, dx, dy, beta, thickness)
                clock[C_E_CAVITATION] += e_after - e_before
    if audit:
        clock[C_E_LAST] = stored_energy(Pf, phf, nx, ny, dx, dy, beta, thickness)
    adjoint = iparams[IP_COUPLING] == COUPLING_ADJOINT
    gx = _flat_block(work, B_GX, nx, ny)
    gy = _flat_block(work, B_GY, nx, ny)
    if adjoint:
        ux, uy = _velocity_blocks(work, nx, ny)
        face_gradient_field(gx, gy, Pf, ux, uy, nx, ny, dx, dy, thickness)
    else:
        gradient_field(gx, gy, Pf, solid, nx, ny, nx / Lx, (ny - 1) / (y_top - y_bottom))
    fb = 0.0
    ft = 0.0
    if iparams[IP_MODE] != MODE_PRESCRIBED:
        fb, ft = wall_forces(P, gy, _velocity_blocks(work, nx, ny)[1], Lx, thickness, adjoint)
        if audit:
            clock[C_E_WALLS] += (fb * v_bottom + ft * v_top) * dt_f
    substeps = iparams[IP_SUBSTEPS]
    rb = 0.0
    rt = 0.0
    if substeps > 1:  # change per grain step, for the extrapolation until the next solve
        rb = (fb - clock[C_FORCE_BOTTOM]) / substeps
        rt = (ft - clock[C_FORCE_TOP]) / substeps
    clock[C_RATE_BOTTOM] = rb
    clock[C_RATE_TOP] = rt
    clock[C_FORCE_BOTTOM] = fb
    clock[C_FORCE_TOP] = ft
    if adjoint:  # the x-traction on the wall grains (the central force has none)
        fxb = 0.0
        fxt = 0.0
        if iparams[IP_MODE] != MODE_PRESCRIBED:
            wb, nb, wt, nt = _wall_face_lines(work, nx, ny)
            fxb, fxt, power = wall_tractions(gx, wb, nb, wt, nt, nx, ny)
            if audit:
                clock[C_E_WALLS] += power * dt_f
        rb = 0.0
        rt = 0.0
        if substeps > 1:
            rb = (fxb - clock[C_FORCE_X_BOTTOM]) / substeps
            rt = (fxt - clock[C_FORCE_X_TOP]) / substeps
        clock[C_RATE_X_BOTTOM] = rb
        clock[C_RATE_X_TOP] = rt
        clock[C_FORCE_X_BOTTOM] = fxb
        clock[C_FORCE_X_TOP] = fxt
    return fb, ft
