"""Compiled kernels of the pore fluid: laws, loops and the one entry point `fluid_step`.

Three layers (style.md rule 4):

* **Law** (scalar, ``@njit(inline="always")``): `carman_kozeny` (Eq. 24), `harmonic_mean`,
  `log_odds` (the exact integral of Eq. 18's porosity-rate forcing).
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
``∇P/(1−Φ)`` and scratch; its layout is the ``W_*`` offsets.
"""

from __future__ import annotations

import numpy as np
from numba import njit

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
W_HEADER = 8
N_NODE_BLOCKS = 9  # gx, gy, perm, div, ux_num, ux_den, uy_num, uy_den, solid_free
N_LINE_BLOCKS = 9  # tridiagonal scratch, each max(nx, ny) long

#: Porosity is clipped to [PHI_MIN, PHI_MAX] on the nodes (keeps k, 1/(1-Φ) and ln Φ finite).
PHI_MIN = 1e-3
PHI_MAX = 1.0 - 1e-3


@njit(cache=True)
def work_size(nx, ny):
    """Length of the float64 ``work`` array for an (ny, nx) grid."""
    return W_HEADER + N_NODE_BLOCKS * nx * ny + N_LINE_BLOCKS * max(nx, ny)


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
    """
    fx = x * inv_dx
    fl = np.floor(fx)
    wx = fx - fl
    j0 = int(fl)
    if j0 >= nx:
        j0 -= nx
    elif j0 < 0:
        j0 += nx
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
    wy = fy - i0
    return j0, j1, i0, i0 + 1, wx, wy


# =============================================================================================
# Loop layer: grain -> grid
# =============================================================================================
@njit(cache=True)
def deposit_solid_area(As, As_wall, pos, radius, n_free, n_bottom, Lx, y_bottom, y_top):
    """Weighted solid area A_s on the nodes [m²], Eq. 21 (overwrites (ny, nx) ``As``, ``As_wall``).

    Free grains deposit πR² with the bilinear weights of Eq. 19 into ``As``; wall half grains
    deposit their inner half πR²/2 onto their own wall row (x weights only) into ``As_wall``.
    """
    ny, nx = As.shape
    dx = Lx / nx
    dy = (y_top - y_bottom) / (ny - 1)
    idx = 1.0 / dx
    idy = 1.0 / dy
    As[:, :] = 0.0
    As_wall[:, :] = 0.0
    n = pos.shape[0]
    for p in range(n):
        a = np.pi * radius[p] * radius[p]
        if p < n_free:
            j0, j1, i0, i1, wx, wy = node_weights(pos[p, 0], pos[p, 1], nx, ny, idx, idy, y_bottom)
            As[i0, j0] += (1.0 - wx) * (1.0 - wy) * a
            As[i0, j1] += wx * (1.0 - wy) * a
            As[i1, j0] += (1.0 - wx) * wy * a
            As[i1, j1] += wx * wy * a
        else:
            row = 0 if p < n_free + n_bottom else ny - 1
            j0, j1, i0, i1, wx, wy = node_weights(pos[p, 0], y_bottom, nx, ny, idx, idy, y_bottom)
            As_wall[row, j0] += (1.0 - wx) * 0.5 * a
            As_wall[row, j1] += wx * 0.5 * a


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
        area = dx * dy if (i > 0 and i < ny - 1) else 0.5 * dx * dy
        for j in range(nx):
            free = As[i, j] / area
            total = free + As_wall[i, j] / area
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


@njit(cache=True)
def solid_velocity(
    ux_num, ux_den, uy_num, uy_den, pos, vel, radius, n_free, n_bottom, Lx, y_bottom, y_top
):
    """Area-weighted solid velocity (Eq. 22) on the staggered grid [m/s].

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


@njit(cache=True)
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
# Loop layer: pressure
# =============================================================================================
@njit(cache=True)
def permeability_field(perm, phi, kc, use_floor, k_floor, use_cap, k_cap):
    """Node permeability k(Φ) [m²] by Eq. 24, optionally clipped to [k_floor, k_cap]."""
    ny, nx = phi.shape
    for i in range(ny):
        for j in range(nx):
            k = carman_kozeny(phi[i, j], kc)
            if use_floor and k < k_floor:
                k = k_floor
            if use_cap and k > k_cap:
                k = k_cap
            perm[i, j] = k


@njit(cache=True)
def thomas(a, b, c, d, x, cp, n):
    """Solve the tridiagonal system a_i x_{i-1} + b_i x_i + c_i x_{i+1} = d_i (i < n).

    ``cp`` is scratch (n). One division per row.
    """
    inv = 1.0 / b[0]
    x[0] = d[0] * inv
    for i in range(1, n):
        cp[i] = c[i - 1] * inv
        inv = 1.0 / (b[i] - a[i] * cp[i])
        x[i] = (d[i] - a[i] * x[i - 1]) * inv
    for i in range(n - 2, -1, -1):
        x[i] -= cp[i + 1] * x[i + 1]


@njit(cache=True)
def cyclic_thomas(a, b, c, d, x, z, cp, n):
    """Solve the periodic tridiagonal system a_i x_{i-1} + b_i x_i + c_i x_{i+1} = d_i with
    x_{-1} = x_{n-1}, x_n = x_0 (n >= 3), by Sherman–Morrison (Numerical Recipes' ``cyclic``):
    both right-hand sides (d and the rank-one vector u) share one forward elimination.
    ``z``, ``cp`` are scratch (n); ``b`` is not modified.
    """
    alpha = c[n - 1]
    beta = a[0]
    gamma = -b[0]
    # modified diagonal: b0 - gamma, b_{n-1} - alpha beta / gamma; rhs u = (gamma, 0.., alpha)
    inv = 1.0 / (b[0] - gamma)
    x[0] = d[0] * inv
    z[0] = gamma * inv
    for i in range(1, n):
        cp[i] = c[i - 1] * inv
        bi = b[i] - alpha * beta / gamma if i == n - 1 else b[i]
        inv = 1.0 / (bi - a[i] * cp[i])
        x[i] = (d[i] - a[i] * x[i - 1]) * inv
        ui = alpha if i == n - 1 else 0.0
        z[i] = (ui - a[i] * z[i - 1]) * inv
    for i in range(n - 2, -1, -1):
        x[i] -= cp[i + 1] * x[i + 1]
        z[i] -= cp[i + 1] * z[i + 1]
    fact = (x[0] + beta * x[n - 1] / gamma) / (1.0 + z[0] + beta * z[n - 1] / gamma)
    for i in range(n):
        x[i] -= fact * z[i]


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

    Args:
        P: pressure (ny, nx) [Pa], updated in place.
        phi: porosity (ny, nx) [-] (storage βΦ).
        perm: node permeability (ny, nx) [m²].
        dt: time step [s]. dx, dy: grid spacings [m]. beta [1/Pa], eta [Pa s].
        bc_*: BC_DRAINED / BC_UNDRAINED / BC_PARTIAL; p_* [Pa]; cond_* = k_b/(ηδ) [m/(Pa s)].
        line: scratch of at least 9 max(nx, ny) float64.
    """
    ny, nx = P.shape
    m = max(nx, ny)
    a = line[0:m]
    b = line[m : 2 * m]
    c = line[2 * m : 3 * m]
    d = line[3 * m : 4 * m]
    x = line[4 * m : 5 * m]
    z = line[5 * m : 6 * m]
    cp = line[6 * m : 7 * m]
    t = line[7 * m : 8 * m]
    if bc_bottom == BC_DRAINED:
        P[0, :] = p_bottom
    if bc_top == BC_DRAINED:
        P[ny - 1, :] = p_top
    # ---- x-sweep (periodic) ----
    if nx >= 3:
        for i in range(ny):
            if (i == 0 and bc_bottom == BC_DRAINED) or (i == ny - 1 and bc_top == BC_DRAINED):
                continue
            h = dy if (i > 0 and i < ny - 1) else 0.5 * dy
            geo = dt * h / (dx * eta)
            sc = beta * dx * h
            for j in range(nx):  # t[j]: face j -> j+1
                jp = j + 1 if j < nx - 1 else 0
                t[j] = geo * harmonic_mean(perm[i, j], perm[i, jp])
            for j in range(nx):
                tl = t[j - 1] if j > 0 else t[nx - 1]
                s = sc * phi[i, j]
                a[j] = -tl
                c[j] = -t[j]
                b[j] = s + tl + t[j]
                d[j] = s * P[i, j]
            cyclic_thomas(a, b, c, d, x, z, cp, nx)
            for j in range(nx):
                P[i, j] = x[j]
    # ---- y-sweep ----
    geo = dt * dx / (dy * eta)
    for j in range(nx):
        for i in range(ny - 1):  # t[i]: face i -> i+1
            t[i] = geo * harmonic_mean(perm[i, j], perm[i + 1, j])
        for i in range(ny):
            h = dy if (i > 0 and i < ny - 1) else 0.5 * dy
            s = beta * phi[i, j] * dx * h
            tu = t[i] if i < ny - 1 else 0.0
            td = t[i - 1] if i > 0 else 0.0
            a[i] = -td
            c[i] = -tu
            b[i] = s + td + tu
            d[i] = s * P[i, j]
        if bc_bottom == BC_DRAINED:
            b[0] = 1.0
            c[0] = 0.0
            d[0] = p_bottom
        elif bc_bottom == BC_PARTIAL:
            g = dt * cond_bottom * dx
            b[0] += g
            d[0] += g * p_bottom
        if bc_top == BC_DRAINED:
            a[ny - 1] = 0.0
            b[ny - 1] = 1.0
            d[ny - 1] = p_top
        elif bc_top == BC_PARTIAL:
            g = dt * cond_top * dx
            b[ny - 1] += g
            d[ny - 1] += g * p_top
        thomas(a, b, c, d, x, cp, ny)
        for i in range(ny):
            P[i, j] = x[i]


@njit(cache=True)
def apply_forcing(P, phi, phi_prev, div, dt, beta, forcing):
    """Add the forcing increment of Eq. 18 (or Eq. 15) to P [Pa], in place.

    porosity_rate (Eq. 18): ``ΔP = −(1/β)[ln(Φ/(1−Φ)) − ln(Φ_prev/(1−Φ_prev))]``, the exact
    integral of ``−(1/(βΦ(1−Φ))) dΦ`` — a closed porosity cycle returns P exactly.
    velocity_divergence (Eq. 15): ``ΔP = −Δt ∇·u_s/(βΦ)``.
    """
    ny, nx = P.shape
    if forcing == FORCING_POROSITY_RATE:
        inv_beta = 1.0 / beta
        for i in range(ny):
            for j in range(nx):
                p0 = phi_prev[i, j]
                p1 = phi[i, j]
                if p1 != p0:  # ln[Φ(1−Φ_prev)/(Φ_prev(1−Φ))]: one log per node
                    P[i, j] -= np.log(p1 * (1.0 - p0) / (p0 * (1.0 - p1))) * inv_beta
    else:
        for i in range(ny):
            for j in range(nx):
                P[i, j] -= dt * div[i, j] / (beta * phi[i, j])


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
    for i in range(ny):
        for j in range(nx):
            jp = j + 1 if j < nx - 1 else 0
            jm = j - 1 if j > 0 else nx - 1
            if i == 0:
                dpy = (P[1, j] - P[0, j]) / dy
            elif i == ny - 1:
                dpy = (P[ny - 1, j] - P[ny - 2, j]) / dy
            else:
                dpy = (P[i + 1, j] - P[i - 1, j]) / (2.0 * dy)
            inv = 1.0 / solid_free[i, j]
            gx[i, j] = (P[i, jp] - P[i, jm]) / (2.0 * dx) * inv
            gy[i, j] = dpy * inv


@njit(cache=True)
def interpolate_to_grains(out, field, pos, n, Lx, y_bottom, y_top, scale):
    """out[p] = scale[p] · Σ_n s(x_p − x_n) field_n for p < n (Eq. 19 weights) [field·scale]."""
    ny, nx = field.shape
    dx = Lx / nx
    dy = (y_top - y_bottom) / (ny - 1)
    idx = 1.0 / dx
    idy = 1.0 / dy
    for p in range(n):
        j0, j1, i0, i1, wx, wy = node_weights(pos[p, 0], pos[p, 1], nx, ny, idx, idy, y_bottom)
        v = (
            (1.0 - wx) * (1.0 - wy) * field[i0, j0]
            + wx * (1.0 - wy) * field[i0, j1]
            + (1.0 - wx) * wy * field[i1, j0]
            + wx * wy * field[i1, j1]
        )
        out[p] = scale[p] * v


@njit(cache=True)
def grain_fluid_force(force_out, gx, gy, pos, volume, n_free, Lx, y_bottom, y_top):
    """Fluid force on each free grain [N], Eq. 8: ``F_i = −V_i ∇P/(1−Φ)`` at the grain.

    ``force_out`` (N, 2) is overwritten; wall grains (p >= n_free) get zero.
    """
    ny, nx = gx.shape
    dx = Lx / nx
    dy = (y_top - y_bottom) / (ny - 1)
    idx = 1.0 / dx
    idy = 1.0 / dy
    n = force_out.shape[0]
    for p in range(n_free):
        j0, j1, i0, i1, wx, wy = node_weights(pos[p, 0], pos[p, 1], nx, ny, idx, idy, y_bottom)
        w00 = (1.0 - wx) * (1.0 - wy)
        w01 = wx * (1.0 - wy)
        w10 = (1.0 - wx) * wy
        w11 = wx * wy
        fx = w00 * gx[i0, j0] + w01 * gx[i0, j1] + w10 * gx[i1, j0] + w11 * gx[i1, j1]
        fy = w00 * gy[i0, j0] + w01 * gy[i0, j1] + w10 * gy[i1, j0] + w11 * gy[i1, j1]
        force_out[p, 0] = -volume[p] * fx
        force_out[p, 1] = -volume[p] * fy
    for p in range(n_free, n):
        force_out[p, 0] = 0.0
        force_out[p, 1] = 0.0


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
def _line_block(work, nx, ny):
    o = W_HEADER + N_NODE_BLOCKS * nx * ny
    return work[o : o + N_LINE_BLOCKS * max(nx, ny)]


@njit(cache=True)
def _refresh_gradient(P, work, nx, ny, Lx, y_bottom, y_top):
    gx = _node_block(work, 0, nx, ny)
    gy = _node_block(work, 1, nx, ny)
    solid = _node_block(work, 8, nx, ny)
    pressure_gradient_field(gx, gy, P, solid, Lx / nx, (y_top - y_bottom) / (ny - 1))


@njit(cache=True)
def fluid_init(
    P, phi, phi_prev, work, iparams, rparams, pos, radius, n_free, n_bottom, Lx, y_bottom, y_top
):
    """Prepare a fluid run: Φ from the grains, ``phi_prev = phi`` (no spurious first forcing),
    sub-step clock reset, cached ∇P/(1−Φ) from the current P. P itself is left as it is."""
    nx = iparams[IP_NX]
    ny = iparams[IP_NY]
    compute_porosity(
        phi, _node_block(work, 8, nx, ny), pos, radius, n_free, n_bottom, Lx, y_bottom, y_top
    )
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
    """Advance the pore fluid by one grain step and return the fluid forces.

    Called once per grain step, after the grain positions and velocities are updated. Every
    ``substeps``-th call (``iparams[IP_SUBSTEPS]``) solves the fluid over the whole elapsed
    interval Δt_f: Φ from the grains (Eqs. 19–21), forcing (Eq. 18 exact log-odds increment of
    Φ over the interval, or Eq. 15 with ∇·u_s of Eq. 22 on the staggered grid), backward-Euler
    x then y sweeps (Eq. 15's diffusion, Carman–Kozeny Eq. 24), then g = ∇P/(1−Φ) on the
    nodes. Every call interpolates g to the current grain positions (Eq. 8).

    Args:
        P, phi, phi_prev: (ny, nx) pressure [Pa], porosity [-], porosity at the last solve.
        work: float64 scratch/state, `work_size(nx, ny)` long.
        iparams, rparams: packed parameters (``IP_*``, ``RP_*``).
        pos, vel: (N, 2) grain positions [m], velocities [m/s]; radius, volume (N,) [m], [m³].
        n_free, n_bottom: number of free grains and of bottom wall grains.
        Lx: periodic length [m]; y_bottom, y_top: wall lines [m]; thickness: h [m].
        dt: grain time step [s].
        force_out: (N, 2) overwritten with the fluid force on every grain [N] (zero for wall
            grains and in prescribed mode).

    Returns:
        (f_bottom_y, f_top_y): fluid forces on the bottom and top walls along +y [N].
    """
    nx = iparams[IP_NX]
    ny = iparams[IP_NY]
    dx = Lx / nx
    dy = (y_top - y_bottom) / (ny - 1)
    work[W_COUNTER] += 1.0
    work[W_ELAPSED] += dt
    if work[W_COUNTER] >= iparams[IP_SUBSTEPS]:
        dt_f = work[W_ELAPSED]
        work[W_COUNTER] = 0.0
        work[W_ELAPSED] = 0.0
        work[W_N_SOLVES] += 1.0
        compute_porosity(
            phi, _node_block(work, 8, nx, ny), pos, radius, n_free, n_bottom, Lx, y_bottom, y_top
        )
        # area-weighted mean dΦ/dt over the interval (diagnostic)
        acc = 0.0
        for i in range(ny):
            wrow = 1.0 if (i > 0 and i < ny - 1) else 0.5
            for j in range(nx):
                acc += wrow * (phi[i, j] - phi_prev[i, j])
        work[W_MEAN_DPHIDT] = acc / (nx * (ny - 1)) / dt_f
        if iparams[IP_HOLD] == 0:
            beta = rparams[RP_BETA]
            div = _node_block(work, 3, nx, ny)
            if iparams[IP_FORCING] == FORCING_VELOCITY_DIVERGENCE:
                ux = _node_block(work, 4, nx, ny)
                uxd = _node_block(work, 5, nx, ny)
                uy = _node_block(work, 6, nx, ny)
                uyd = _node_block(work, 7, nx, ny)
                vb, vt = solid_velocity(
                    ux, uxd, uy, uyd, pos, vel, radius, n_free, n_bottom, Lx, y_bottom, y_top
                )
                velocity_divergence(div, ux, uy, vb, vt, dx, dy)
            apply_forcing(P, phi, phi_prev, div, dt_f, beta, iparams[IP_FORCING])
            perm = _node_block(work, 2, nx, ny)
            permeability_field(
                perm,
                phi,
                rparams[RP_KC],
                iparams[IP_USE_FLOOR] != 0,
                rparams[RP_K_FLOOR],
                iparams[IP_USE_CAP] != 0,
                rparams[RP_K_CAP],
            )
            implicit_diffusion(
                P,
                phi,
                perm,
                dt_f,
                dx,
                dy,
                beta,
                rparams[RP_ETA],
                iparams[IP_BC_BOTTOM],
                rparams[RP_PB_BOTTOM],
                rparams[RP_COND_BOTTOM],
                iparams[IP_BC_TOP],
                rparams[RP_PB_TOP],
                rparams[RP_COND_TOP],
                _line_block(work, nx, ny),
            )
        phi_prev[:, :] = phi
        _refresh_gradient(P, work, nx, ny, Lx, y_bottom, y_top)
    if iparams[IP_MODE] == MODE_PRESCRIBED:
        force_out[:, :] = 0.0
        return 0.0, 0.0
    gx = _node_block(work, 0, nx, ny)
    gy = _node_block(work, 1, nx, ny)
    grain_fluid_force(force_out, gx, gy, pos, volume, n_free, Lx, y_bottom, y_top)
    return wall_fluid_forces(P, Lx, thickness)
