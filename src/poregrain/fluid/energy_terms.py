"""The fluid side of the energy audit, per solve: the stored energy ½βΦP²V, the Darcy
dissipation, the boundaries' work and the forcing's p dV work (docs/physics.md, "Energy
audit"); `poregrain.fluid.pressure.fluid_grid` adds them to the clock when ``C_AUDIT`` is
set."""

from __future__ import annotations

from numba import njit

from .layout import BC_DRAINED, BC_PARTIAL, FASTMATH

__all__ = ["boundary_work", "darcy_dissipation", "forcing_work", "row_height", "stored_energy"]


@njit(inline="always")
def row_height(i, ny, dy):
    """Height of node row i's control volume [m]: dy inside, dy/2 on the wall rows."""
    return dy if (i > 0 and i < ny - 1) else 0.5 * dy


@njit(cache=True, fastmath=FASTMATH)
def stored_energy(P, phi, nx, ny, dx, dy, beta, thickness):
    """The fluid's stored (compression) energy ½ Σ_n β Φ_n P_n² V_n [J] on flat (ny·nx)
    arrays; V_n = dx h_i thickness, h_i = dy inside and dy/2 on the wall rows."""
    acc = 0.0
    for i in range(ny):
        h = row_height(i, ny, dy)
        row = 0.0
        for k in range(i * nx, (i + 1) * nx):
            row += phi[k] * P[k] * P[k]
        acc += row * h
    return 0.5 * beta * dx * thickness * acc


@njit(cache=True, fastmath=FASTMATH)
def darcy_dissipation(P, tx, ty, nx, ny):
    """Σ_faces t_f (ΔP_f)² [J per m of thickness] with the face transmissibilities × Δt of
    `face_transmissibilities`: the Darcy dissipation (k/η)|∇P|² V Δt of one solve."""
    acc = 0.0
    for i in range(ny):
        o = i * nx
        for j in range(nx - 1):
            d = P[o + j + 1] - P[o + j]
            acc += tx[o + j] * d * d
        d = P[o] - P[o + nx - 1]
        acc += tx[o + nx - 1] * d * d
    for k in range(nx * (ny - 1)):
        d = P[k + nx] - P[k]
        acc += ty[k] * d * d
    return acc


@njit(cache=True, fastmath=FASTMATH)
def boundary_work(P, ty, nx, ny, dx, dt, bc_bottom, p_bottom, cond_bottom, bc_top, p_top,
                  cond_top):  # fmt: skip
    """Work of the boundaries on the fluid over one solve [J per m of thickness], at the
    solved P: a drained row's flux into the layer times its pressure, Σ p_b t (p_b − P_adj);
    a partially drained wall's Δt c dx (p_b − P) P."""
    acc = 0.0
    o = nx * (ny - 1)
    if bc_bottom == BC_DRAINED:
        for j in range(nx):
            acc += p_bottom * ty[j] * (p_bottom - P[nx + j])
    elif bc_bottom == BC_PARTIAL:
        g = dt * cond_bottom * dx
        for j in range(nx):
            acc += g * (p_bottom - P[j]) * P[j]
    if bc_top == BC_DRAINED:
        for j in range(nx):
            acc += p_top * ty[o - nx + j] * (p_top - P[o - nx + j])
    elif bc_top == BC_PARTIAL:
        g = dt * cond_top * dx
        for j in range(nx):
            acc += g * (p_top - P[o + j]) * P[o + j]
    return acc


@njit(cache=True, fastmath=FASTMATH)
def forcing_work(P, p_old, phi, nx, ny, dx, dy, beta, bc_bottom, bc_top):
    """The forcing's work on the fluid over one solve [J per m of thickness]: Σ_n β Φ_n V_n
    (P_n − P_old,n) P_old,n = −Σ V Δt ∇·u_s P_old (Eq. 15), the p dV work of the solid at the
    pressure before the forcing, on the rows the sweeps solve (a drained row is reset). The
    rest of the stored-energy change, ½ Σ βΦV (ΔP)², is the forcing step's own O(Δt) term
    (it goes into the fluid's residual, as the backward-Euler damping that takes it out)."""
    acc = 0.0
    i_lo = 1 if bc_bottom == BC_DRAINED else 0
    i_hi = ny - 1 if bc_top == BC_DRAINED else ny
    for i in range(i_lo, i_hi):
        h = row_height(i, ny, dy)
        row = 0.0
        for k in range(i * nx, (i + 1) * nx):
            row += phi[k] * (P[k] - p_old[k]) * p_old[k]
        acc += row * h
    return beta * dx * acc
