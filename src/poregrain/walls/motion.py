"""The walls' phases of a grain step: contact forces on the walls, and their motion.

Loop layer (style rule 4), as :mod:`poregrain.grains.engine`: plain arrays and scalars in,
preallocated outputs written, no objects, I/O or raises. Every driver of
:mod:`poregrain.stepping` sums the walls' contact forces with `wall_sums` and moves them with
`move_walls` (along x by the loading's compiled law, :mod:`poregrain.walls.loading`; along y
by the force balance under σ_n of :class:`~poregrain.walls.shear_walls.ShearWalls`), so each
is written once. The wall state's slots (``W_*``) are named in :mod:`poregrain.state`, the
packed parameters (``R_*``, ``I_*``) in :mod:`poregrain.grains.parameters`.
"""

from __future__ import annotations

from numba import njit

from poregrain.grains.parameters import (
    I_LOADING,
    I_TOP_MODE,
    R_DRAG,
    R_SPEED_CAP,
    R_V_SHEAR,
    R_WALL_MASS,
)
from poregrain.state import (
    W_FLUID_TOP,
    W_FX_BOTTOM,
    W_FX_TOP,
    W_FY_BOTTOM,
    W_FY_TOP,
    W_TIME,
    W_TRAVEL,
    W_V_TOP,
    W_Y_TOP,
)

from .loading import advance_loading, normal_load, shear_velocity


@njit(inline="always")
def wall_sums(force, n_free, n_bottom, n, wall):
    """Sum the contact forces on each wall into ``wall`` (W_F*_TOP, W_F*_BOTTOM) and zero
    the wall grains' entries of ``force``."""
    fxt = 0.0
    fyt = 0.0
    for g in range(n_free + n_bottom, n):
        fxt += force[g, 0]
        fyt += force[g, 1]
        force[g, 0] = 0.0
        force[g, 1] = 0.0
        force[g, 2] = 0.0
    fxb = 0.0
    fyb = 0.0
    for g in range(n_free, n_free + n_bottom):
        fxb += force[g, 0]
        fyb += force[g, 1]
        force[g, 0] = 0.0
        force[g, 1] = 0.0
        force[g, 2] = 0.0
    wall[W_FX_TOP] = fxt
    wall[W_FY_TOP] = fyt
    wall[W_FX_BOTTOM] = fxb
    wall[W_FY_BOTTOM] = fyb


@njit(inline="always")
def top_wall_velocity(v_old, f_fluid, rp, ip, dt, fy_contacts, t):
    """The top wall's new vertical velocity [m/s] from its velocity ``v_old`` [m/s], the fluid
    force ``f_fluid`` and the contact force ``fy_contacts`` on it along y [N] under the normal
    load at the loading's time ``t`` [s] (see `move_walls`); pure, so every thread of a team
    can evaluate it."""
    mode = ip[I_TOP_MODE]
    if mode == 1:
        return 0.0
    load = normal_load(rp, ip, t)
    acc = (fy_contacts + f_fluid - load) / rp[R_WALL_MASS]
    v = v_old + acc * dt
    if mode == 2:
        v -= rp[R_DRAG] * v * dt
        cap = rp[R_SPEED_CAP]
        if v > cap:
            v = cap
        elif v < -cap:
            v = -cap
    return v


@njit(inline="always")
def move_walls(pos, vel, omega, disp, rp, ip, wall, dt, n_free, n_bottom, n, length):
    """Top wall: along x the loading's velocity (V_sh for the paper's runs); along y
    ``M ÿ = F_contacts + F_fluid − σ_n L_x h`` (mode 0), fixed (mode 1), or the same with
    drag and a speed cap (mode 2, preparation). Returns the walls' largest |disp|²."""
    wall[W_V_TOP] = top_wall_velocity(
        wall[W_V_TOP], wall[W_FLUID_TOP], rp, ip, dt, wall[W_FY_TOP], wall[W_TIME]
    )
    vy = wall[W_V_TOP]
    if ip[I_LOADING] == 0:  # constant V_sh (Table 1): nothing to integrate
        vx = rp[R_V_SHEAR]
        wall[W_TRAVEL] += vx * dt
    else:  # the loading's law (poregrain.walls.loading)
        vx = shear_velocity(wall, rp, ip, dt)
        wall[W_TRAVEL] += vx * dt
        advance_loading(wall, rp, ip, vx, dt)
    y_top = wall[W_Y_TOP] + vy * dt
    wall[W_Y_TOP] = y_top
    d2max = 0.0
    for g in range(n_free + n_bottom, n):
        vel[g, 0] = vx
        vel[g, 1] = vy
        omega[g] = 0.0
        x = pos[g, 0] + vx * dt
        if x >= length:
            x -= length
        elif x < 0.0:
            x += length
        pos[g, 0] = x
        pos[g, 1] = y_top
        ddx = disp[g, 0] + vx * dt
        ddy = disp[g, 1] + vy * dt
        disp[g, 0] = ddx
        disp[g, 1] = ddy
        d2 = ddx * ddx + ddy * ddy
        if d2 > d2max:
            d2max = d2
    return d2max


@njit(inline="always")
def wall_work(vel, wall, n_free, n_bottom, n):
    """The power the walls put into the layer's contacts [W]: −F·v of each wall, F the
    contact force on it (`wall_sums`), v the velocity it moved with this step."""
    power = 0.0
    if n > n_free + n_bottom:
        power -= wall[W_FX_TOP] * vel[n - 1, 0] + wall[W_FY_TOP] * vel[n - 1, 1]
    if n_bottom > 0:
        power -= wall[W_FX_BOTTOM] * vel[n_free, 0] + wall[W_FY_BOTTOM] * vel[n_free, 1]
    return power
