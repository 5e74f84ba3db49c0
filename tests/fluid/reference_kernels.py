"""Reference (straightforward) forms of the fluid kernels, used only by the tests: each is the
plain version a fast kernel of ``poregrain.fluid`` is checked against. The module also
re-exports the package's fluid kernels and layout, so tests read ``K.<name>`` for both."""

from __future__ import annotations

# ruff: noqa: F403, F405  (re-exports the package kernels for the tests)
import numpy as np
from numba import njit

from poregrain.fluid.laws import *  # noqa: F403
from poregrain.fluid.laws import _permeability
from poregrain.fluid.layout import *  # noqa: F403
from poregrain.fluid.layout import _flat_block, _line_block, _node_block, _velocity_blocks  # noqa: F401
from poregrain.fluid.pressure import *  # noqa: F403
from poregrain.fluid.step import *  # noqa: F403
from poregrain.fluid.transfer import *  # noqa: F403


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


@njit(cache=True)
def permeability_field(perm, phi, kc, use_floor, k_floor, use_cap, k_cap):
    """Node permeability k(Φ) [m²] by Eq. 24, optionally clipped to [k_floor, k_cap]."""
    ny, nx = phi.shape
    for i in range(ny):
        for j in range(nx):
            perm[i, j] = _permeability(phi[i, j], kc, use_floor, k_floor, use_cap, k_cap)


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
