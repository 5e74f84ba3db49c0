"""The two-region driver: several threads, two parallel regions per step (pairs in blocks,
each into its own accumulator; then the sum and the integration), dry or with the fluid.

The same step as :mod:`poregrain.stepping.serial`; results depend on the number of blocks
(the order of the sums) but not on timing. Used when a team cannot run (fewer threads than
blocks, or a failed handshake).
"""

from __future__ import annotations

from numba import njit, prange

from poregrain.grains import engine
from poregrain.grains.parameters import I_N_BOTTOM, I_N_FREE, R_LENGTH, R_Y_LOW, R_Y_MARGIN
from poregrain.state import W_Y_TOP
from poregrain.walls.motion import move_walls, wall_sums

from .serial import after_integration, stop


@njit(cache=True, parallel=True, fastmath=engine.FASTMATH)
def sum_integrate_parallel(pos, vel, omega, inv_mass, inv_inertia, force, ext, disp, rp, ip,
                           wall, dt, d2buf, acc):  # fmt: skip
    """Sum the block accumulators per grain (zeroing them) and integrate, in one pass."""
    n = pos.shape[0]
    n_free = ip[I_N_FREE]
    n_bottom = ip[I_N_BOTTOM]
    length = rp[R_LENGTH]
    lo = rp[R_Y_LOW]
    hi = wall[W_Y_TOP] + rp[R_Y_MARGIN]
    nb = acc.shape[0]
    nbad = 0
    no_audit = d2buf[:0]  # an empty float view: the audit runs serial only
    for g in prange(n):
        fx = 0.0
        fy = 0.0
        tq = 0.0
        for b in range(nb):
            fx += acc[b, g, 0]
            fy += acc[b, g, 1]
            tq += acc[b, g, 2]
            acc[b, g, 0] = 0.0
            acc[b, g, 1] = 0.0
            acc[b, g, 2] = 0.0
        force[g, 0] = fx
        force[g, 1] = fy
        if g >= n_free:
            continue
        force[g, 2] = tq
        d2buf[g] = engine.integrate_grain(g, pos, vel, omega, inv_mass, inv_inertia, force,
                                          ext, disp, rp, dt, length, no_audit, False)  # fmt: skip
        y = pos[g, 1]
        if not (y > lo and y < hi):
            nbad += 1
    wall_sums(force, n_free, n_bottom, n, wall)
    d2max = 0.0
    for g in range(n_free):
        if d2buf[g] > d2max:
            d2max = d2buf[g]
    d2w = move_walls(pos, vel, omega, disp, rp, ip, wall, dt, n_free, n_bottom, n, length)
    return engine.step_status(nbad > 0, d2max, d2w, pos, n_free, lo, hi, wall, rp)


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
        st, bad = sum_integrate_parallel(pos, vel, omega, g.inv_mass, g.inv_inertia, force,
                                         ext, g.disp, rp, ip, wall, dt, t.d2buf, acc)  # fmt: skip
        after_integration(g, rp, ip, wall, fl, fluid_on, dt)
        if st != engine.OK:
            return stop(info, st, bad, s + 1)
    return stop(info, engine.OK, -1, n_steps)
