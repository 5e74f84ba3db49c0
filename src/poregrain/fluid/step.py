"""The one fluid step every driver calls: the sub-step clock (`tick`), `fluid_step` (deposit,
solve, gather, or the extrapolation between solves), `fluid_init` and `refresh_gradient`."""

from __future__ import annotations

from numba import njit

from .layout import (
    B_GX,
    B_GY,
    B_SOLID,
    B_TX,
    BC_DRAINED,
    C_COUNTER,
    C_ELAPSED,
    C_FORCE_BOTTOM,
    C_FORCE_TOP,
    C_FORCE_X_BOTTOM,
    C_FORCE_X_TOP,
    C_MEAN_DPHIDT,
    C_RATE_BOTTOM,
    C_RATE_TOP,
    C_RATE_X_BOTTOM,
    C_RATE_X_TOP,
    COUPLING_ADJOINT,
    IP_BC_BOTTOM,
    IP_BC_TOP,
    IP_COUPLING,
    IP_HOLD,
    IP_MODE,
    IP_NX,
    IP_NY,
    IP_SUBSTEPS,
    MODE_PRESCRIBED,
    RP_PB_BOTTOM,
    RP_PB_TOP,
    _flat_block,
    _line_block,
    _node_block,
    _velocity_blocks,
    _wall_face_lines,
    needs_velocity,
)
from .pressure import face_gradient_field, fluid_grid, gradient_field, staggered_divergence
from .transfer import (
    compute_porosity,
    deposit_grains,
    deposit_wall_faces,
    extrapolate_range,
    gather_forces,
    rate_range,
    wall_tractions,
)


@njit(inline="always")
def tick(counter, elapsed, dt, substeps):
    """The sub-step clock, advanced by one grain step of ``dt`` [s]: returns (solve now,
    the solve's interval Δt_f [s], new counter, new elapsed time [s]). Every ``substeps``-th
    step solves, over the time elapsed since the last solve."""
    counter += 1.0
    elapsed += dt
    if counter >= substeps:
        return True, elapsed, 0.0, 0.0
    return False, 0.0, counter, elapsed


@njit(inline="always")
def wall_forces_between(clock):
    """The walls' fluid forces (bottom, top) [N] ``C_COUNTER`` grain steps after the last
    solve, on the line through the last two solves."""
    c = clock[C_COUNTER]
    return (clock[C_FORCE_BOTTOM] + c * clock[C_RATE_BOTTOM],
            clock[C_FORCE_TOP] + c * clock[C_RATE_TOP])  # fmt: skip


@njit(inline="always")
def wall_tractions_between(clock):
    """The adjoint force's x-tractions on the walls (bottom, top) [N] ``C_COUNTER`` grain
    steps after the last solve, on the line through the last two solves (0 with the central
    force)."""
    c = clock[C_COUNTER]
    return (clock[C_FORCE_X_BOTTOM] + c * clock[C_RATE_X_BOTTOM],
            clock[C_FORCE_X_TOP] + c * clock[C_RATE_X_TOP])  # fmt: skip


@njit(inline="always")
def adjoint_wall_faces(fl, pos, vel, radius, n_free, n_bottom, Lx, mean, inv_dtf):
    """The adjoint force only: the wall grains' x-face sums into the work array
    (`deposit_wall_faces`), before the deposit moves the reference positions."""
    if fl.fip[IP_COUPLING] == COUPLING_ADJOINT:
        nx = fl.fip[IP_NX]
        wb, nb, wt, nt = _wall_face_lines(fl.work, nx, fl.fip[IP_NY])
        deposit_wall_faces(wb, nb, wt, nt, pos, vel, fl.ref, radius, n_free, n_bottom, nx,
                           nx / Lx, mean, inv_dtf, Lx)  # fmt: skip


@njit(cache=True)
def wall_traction_forces(gx, work, nx, ny):
    """The adjoint force's x-tractions (bottom, top) [N] on the walls from the x-face field
    ``gx`` (flat) and the wall grains' face sums of the last deposit in ``work``."""
    wb, nb, wt, nt = _wall_face_lines(work, nx, ny)
    fb, ft, _ = wall_tractions(gx, wb, nb, wt, nt, nx, ny)
    return fb, ft


@njit(cache=True)
def refresh_gradient(P, work, iparams, Lx, y_bottom, y_top, thickness):
    """Recompute the cached force fields from P: g = ∇P/(1−Φ) on the nodes with the solid
    fraction of the last solve, or (adjoint force) the face fields with the deposit weights of
    the last solve (`face_gradient_field`)."""
    nx = iparams[IP_NX]
    ny = iparams[IP_NY]
    gx = _flat_block(work, B_GX, nx, ny)
    gy = _flat_block(work, B_GY, nx, ny)
    if iparams[IP_COUPLING] == COUPLING_ADJOINT:
        ux, uy = _velocity_blocks(work, nx, ny)
        face_gradient_field(gx, gy, P.reshape(nx * ny), ux, uy, nx, ny, Lx / nx,
                            (y_top - y_bottom) / (ny - 1), thickness)  # fmt: skip
    else:
        gradient_field(gx, gy, P.reshape(nx * ny), _flat_block(work, B_SOLID, nx, ny), nx, ny,
                       nx / Lx, (ny - 1) / (y_top - y_bottom))  # fmt: skip


@njit(cache=True)
def fluid_init(P, phi, phi_prev, clock, work, iparams, rparams, pos, radius, n_free, n_bottom,
               Lx, y_bottom, y_top, thickness):  # fmt: skip
    """Prepare a fluid run: Φ from the grains, ``phi_prev = phi`` (no spurious first forcing),
    sub-step clock reset, the cached force fields from the current P (`refresh_gradient`;
    the adjoint force first deposits the grains for the faces' weights). P itself is left as
    it is. ``thickness``: the out-of-plane thickness h [m]."""
    nx = iparams[IP_NX]
    ny = iparams[IP_NY]
    if iparams[IP_COUPLING] == COUPLING_ADJOINT:
        # the deposit's weights, for the faces (the velocity sums are not read)
        line = _line_block(work, nx, ny)
        m = max(nx, ny)
        ux, uy = _velocity_blocks(work, nx, ny)
        wb, nb, wt, nt = _wall_face_lines(work, nx, ny)
        deposit_wall_faces(wb, nb, wt, nt, pos, pos, pos, radius, n_free, n_bottom, nx, nx / Lx,
                           False, 0.0, Lx)  # fmt: skip
        deposit_grains(_flat_block(work, B_SOLID, nx, ny), line[0:nx], line[m : m + nx], ux, uy,
                       pos, pos, pos, radius, n_free, n_bottom, nx, ny, nx / Lx,
                       (ny - 1) / (y_top - y_bottom), y_bottom, True, False, 0.0,
                       Lx)  # fmt: skip
        staggered_divergence(_flat_block(work, B_TX, nx, ny), ux, uy, 0.0, 0.0, nx, ny, Lx / nx,
                             (y_top - y_bottom) / (ny - 1))  # fmt: skip
    compute_porosity(
        phi, _node_block(work, B_SOLID, nx, ny), pos, radius, n_free, n_bottom, Lx, y_bottom,
        y_top,
    )  # fmt: skip
    phi_prev[:, :] = phi
    clock[C_COUNTER] = 0.0
    clock[C_ELAPSED] = 0.0
    clock[C_MEAN_DPHIDT] = 0.0
    if iparams[IP_BC_BOTTOM] == BC_DRAINED and iparams[IP_HOLD] == 0:
        P[0, :] = rparams[RP_PB_BOTTOM]
    if iparams[IP_BC_TOP] == BC_DRAINED and iparams[IP_HOLD] == 0:
        P[ny - 1, :] = rparams[RP_PB_TOP]
    refresh_gradient(P, work, iparams, Lx, y_bottom, y_top, thickness)


@njit(cache=True)
def fluid_step(fl, pos, vel, radius, volume, n_free, n_bottom, Lx, y_bottom, y_top, dt,
               force_out):  # fmt: skip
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
        fl: the fluid's arrays (`poregrain.fluid.layout.FluidArrays`: P, Φ, Φ at the last
            solve, clock, work, packed parameters, reference positions, held forces, h).
        pos, vel: (N, 2) grain positions [m], velocities [m/s]; radius, volume (N,) [m], [m³].
        n_free, n_bottom: number of free grains and of bottom wall grains.
        Lx: periodic length [m]; y_bottom, y_top: wall lines [m]; dt: grain time step [s].
        force_out: (N, 2) fluid force on every grain [N] (zero for wall grains and in
            prescribed mode), written on solve steps and advanced between them.

    Returns:
        (f_bottom_y, f_top_y): fluid forces on the bottom and top walls along +y [N]. The
        adjoint force's x-tractions on the walls are in the clock (`wall_tractions_between`).
    """
    clock = fl.clock
    work = fl.work
    iparams = fl.fip
    substeps = iparams[IP_SUBSTEPS]
    solve, dt_f, counter, elapsed = tick(clock[C_COUNTER], clock[C_ELAPSED], dt, substeps)
    clock[C_COUNTER] = counter
    clock[C_ELAPSED] = elapsed
    if not solve:
        if iparams[IP_MODE] != MODE_PRESCRIBED:
            extrapolate_range(0, n_free, force_out, fl.held)
        return wall_forces_between(clock)
    nx = iparams[IP_NX]
    ny = iparams[IP_NY]
    m = max(nx, ny)
    line = _line_block(work, nx, ny)
    ux, uy = _velocity_blocks(work, nx, ny)
    inv_dx = nx / Lx
    inv_dy = (ny - 1) / (y_top - y_bottom)
    adjoint_wall_faces(fl, pos, vel, radius, n_free, n_bottom, Lx, substeps > 1, 1.0 / dt_f)
    vb, vt = deposit_grains(_flat_block(work, B_SOLID, nx, ny), line[0:nx], line[m : m + nx],
                            ux, uy, pos, vel, fl.ref, radius, n_free, n_bottom, nx, ny, inv_dx,
                            inv_dy, y_bottom, needs_velocity(iparams), substeps > 1, 1.0 / dt_f,
                            Lx)  # fmt: skip
    fb, ft = fluid_grid(fl.P, fl.phi, fl.phi_prev, clock, work, iparams, fl.frp, vb, vt, Lx,
                        y_bottom, y_top, fl.thickness, dt_f)  # fmt: skip
    if iparams[IP_MODE] == MODE_PRESCRIBED:
        force_out[:, :] = 0.0
    else:
        gather_forces(force_out, _flat_block(work, B_GX, nx, ny), _flat_block(work, B_GY, nx, ny),
                      pos, volume, radius, n_free, nx, ny, inv_dx, inv_dy, y_bottom,
                      iparams[IP_COUPLING] == COUPLING_ADJOINT)  # fmt: skip
        if substeps > 1:
            rate_range(0, n_free, force_out, fl.held, 1.0 / substeps)
    return fb, ft
