"""The two-region driver: several threads, two parallel regions per step (pairs in blocks,
each into its own accumulator; then the sum and the integration), dry or with the fluid.

The same step as :mod:`poregrain.stepping.serial`; results depend on the number of blocks
(the order of the sums) but not on timing. Used when a team cannot run (fewer threads than
blocks, or a failed handshake).
"""

from __future__ import annotations

from numba import njit

from poregrain.grains import engine

from .serial import after_integration, stop


@njit(cache=True)
def advance_regions(n_steps, dt, g, p, rp, ip, wall, info, fl, fluid_on, t):
    """As :func:`poregrain.stepping.serial.advance_serial`, with the pair blocks
    ``t.bounds`` and accumulators ``t.acc`` of the `TeamArrays` ``t``."""
    pos, vel, omega, force, ext = g.pos, g.vel, g.omega, g.force, g.ext
    acc = t.acc
    acc[:] = 0.0  # (a team kernel may have left wall-grain entries)
    for s in range(n_steps):
        st, bad = engine.pair_forces_blocks(pos, vel, omega, p.pair_i, p.pair_j, p.spring,
                                            p.pconst, rp, ip, dt, acc, t.bounds)  # fmt: skip
        if st != engine.OK:
            return stop(info, st, bad, s)
        st, bad = engine.sum_integrate_parallel(pos, vel, omega, g.inv_mass, g.inv_inertia,
                                                force, ext, g.disp, rp, ip, wall, dt, t.d2buf,
                                                acc)  # fmt: skip
        after_integration(g, rp, ip, wall, fl, fluid_on, dt)
        if st != engine.OK:
            return stop(info, st, bad, s + 1)
    return stop(info, engine.OK, -1, n_steps)
