"""The serial driver: up to ``n_steps`` steps on one core, dry or with the pore fluid.

One step, in the paper's order (Goren et al. 2011, section 2.3): contact forces at x(t)
(Eqs. 4–7) → grains and top wall advance with the contact forces and the fluid forces of
the previous step (Eqs. 8–9; `integrate`: the free grains by :mod:`poregrain.grains.engine`,
the walls by :mod:`poregrain.walls.motion`) → with a fluid, the fluid step
(`poregrain.fluid.step.fluid_step`: Φ and u_s to the grid, P by ADI, ∇P/(1−Φ) back to the
grains and P on the wall rows to the walls, for the next step).
"""

from __future__ import annotations

from numba import njit

from poregrain.fluid.step import fluid_step, wall_tractions_between
from poregrain.grains import engine
from poregrain.grains.parameters import (
    E_WORK_WALLS,
    I_N_BOTTOM,
    I_N_FREE,
    R_LENGTH,
    R_Y_LOW,
    R_Y_MARGIN,
)
from poregrain.state import (
    W_FLUID_BOTTOM,
    W_FLUID_TOP,
    W_FLUID_X_BOTTOM,
    W_FLUID_X_TOP,
    W_Y_BOTTOM,
    W_Y_TOP,
)
from poregrain.walls.motion import move_walls, wall_sums, wall_work


@njit(cache=True, fastmath=engine.FASTMATH)
def integrate(pos, vel, omega, inv_mass, inv_inertia, force, ext, disp, rp, ip, wall, dt,
              energy):  # fmt: skip
    """Advance the free grains (`engine.integrate_free`) and the walls (`wall_sums`,
    `move_walls`) one step, zeroing the force buffer; with a non-empty ``energy`` the
    audit's works (`engine.integrate_grain`, `wall_work`).

    Returns (status, grain): REBUILD when some grain moved more than skin/2 since the last
    neighbour build, NAN / ESCAPE with the grain when the state went bad."""
    n = pos.shape[0]
    n_free = ip[I_N_FREE]
    n_bottom = ip[I_N_BOTTOM]
    length = rp[R_LENGTH]
    wall_sums(force, n_free, n_bottom, n, wall)
    lo = rp[R_Y_LOW]
    hi = wall[W_Y_TOP] + rp[R_Y_MARGIN]
    if energy.shape[0] > 0:
        d2max, bad = engine.integrate_free(pos, vel, omega, inv_mass, inv_inertia, force, ext, disp,
                                    rp, dt, length, lo, hi, n_free, energy, True)  # fmt: skip
    else:
        d2max, bad = engine.integrate_free(pos, vel, omega, inv_mass, inv_inertia, force, ext, disp,
                                    rp, dt, length, lo, hi, n_free, energy, False)  # fmt: skip
    d2w = move_walls(pos, vel, omega, disp, rp, ip, wall, dt, n_free, n_bottom, n, length)
    if energy.shape[0] > 0:
        energy[E_WORK_WALLS] += wall_work(vel, wall, n_free, n_bottom, n) * dt
    return engine.step_status(bad, d2max, d2w, pos, n_free, lo, hi, wall, rp)


@njit(inline="always")
def after_integration(g, rp, ip, wall, fl, fluid_on, dt):
    """The fluid step at the end of a grain step (a no-op when dry): the fluid forces on the
    grains (``g.ext``) and on the walls (along y and, the adjoint force's, along x) for the
    next step."""
    if fluid_on:
        fb, ft = fluid_step(fl, g.pos, g.vel, g.radius, g.volume, ip[I_N_FREE], ip[I_N_BOTTOM],
                            rp[R_LENGTH], wall[W_Y_BOTTOM], wall[W_Y_TOP], dt, g.ext)  # fmt: skip
        wall[W_FLUID_TOP] = ft
        wall[W_FLUID_BOTTOM] = fb
        fxb, fxt = wall_tractions_between(fl.clock)
        wall[W_FLUID_X_TOP] = fxt
        wall[W_FLUID_X_BOTTOM] = fxb


@njit(inline="always")
def stop(info, status, where, done):
    """Record why a chunk stopped in ``info`` and return the steps done."""
    info[0] = status
    info[1] = where
    return done


@njit(cache=True)
def advance_serial(n_steps, dt, g, p, rp, ip, wall, info, fl, fluid_on):
    """Run up to ``n_steps`` steps of ``dt`` [s]; returns the steps done. ``info[0]``: the
    status (`engine.OK`, or REBUILD after the step that needs a neighbour rebuild, or a
    failure with the grain or pair in ``info[1]``). ``g``, ``p``, ``fl``: the named arrays of
    :mod:`poregrain.stepping.arrays`; ``fluid_on``: run the fluid step."""
    pos, vel, omega, force, ext = g.pos, g.vel, g.omega, g.force, g.ext
    for s in range(n_steps):
        st, bad = engine.contact_forces(pos, vel, omega, p.pair_i, p.pair_j, p.spring,
                                        p.pconst, p.m, rp, ip, dt, force, g.energy)  # fmt: skip
        if st != engine.OK:
            return stop(info, st, bad, s)
        st, bad = integrate(pos, vel, omega, g.inv_mass, g.inv_inertia, force, ext, g.disp, rp,
                            ip, wall, dt, g.energy)  # fmt: skip
        after_integration(g, rp, ip, wall, fl, fluid_on, dt)
        if st != engine.OK:
            return stop(info, st, bad, s + 1)
    return stop(info, engine.OK, -1, n_steps)
