"""The serial driver: up to ``n_steps`` steps on one core, dry or with the pore fluid.

One step, in the paper's order (Goren et al. 2011, section 2.3): contact forces at x(t)
(Eqs. 4–7) → grains and top wall advance with the contact forces and the fluid forces of
the previous step (Eqs. 8–9) → with a fluid, the fluid step (`poregrain.fluid.step.fluid_step`:
Φ and u_s to the grid, P by ADI, ∇P/(1−Φ) back to the grains and P on the wall rows to the
walls, for the next step).
"""

from __future__ import annotations

from numba import njit

from poregrain.fluid.step import fluid_step, wall_tractions_between
from poregrain.grains import engine
from poregrain.grains.parameters import (
    I_N_BOTTOM,
    I_N_FREE,
    R_LENGTH,
    W_FLUID_BOTTOM,
    W_FLUID_TOP,
    W_FLUID_X_BOTTOM,
    W_FLUID_X_TOP,
    W_Y_BOTTOM,
    W_Y_TOP,
)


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
        st, bad = engine.integrate(pos, vel, omega, g.inv_mass, g.inv_inertia, force, ext,
                                   g.disp, rp, ip, wall, dt, g.energy)  # fmt: skip
        after_integration(g, rp, ip, wall, fl, fluid_on, dt)
        if st != engine.OK:
            return stop(info, st, bad, s + 1)
    return stop(info, engine.OK, -1, n_steps)
