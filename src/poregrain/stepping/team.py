"""The team driver: several threads in one parallel region for a whole chunk of steps.

``for b in prange(nb)`` with ``nb`` equal to the number of threads runs one block per
thread; the phases of a step are separated by the spin barrier of
:mod:`poregrain.stepping.barrier` (≈ 0.2 µs, against ≈ 1.8 µs for each extra parallel region
of the two-region driver). Per step:

(A) with a fluid, block 0 solves the grid if the last step deposited (sum of the blocks'
    deposit copies, `poregrain.fluid.pressure.fluid_grid`) while every block computes the
    forces of its pair block into its own accumulator; barrier;
(B) every block sums the accumulators of its free grains, gathers (after a solve) or
    extrapolates (between solves) their fluid forces and integrates them, block 0 also the
    walls; on a solve step every block deposits its grains into its own copy of the grid
    sums; barrier; every block takes the same stop decision.

The top wall's new height, which the deposit's grid needs before block 0 has moved the
wall, is evaluated by every block from the same sums with the walls' own arithmetic. After
the last step block 0 completes a pending solve and gathers all forces, so the state is
that of the serial driver (up to the order of the deposit sums). Without a fluid the team
reproduces the two-region driver bit for bit.
"""

from __future__ import annotations

from numba import njit, prange, uint64

from poregrain.fluid.layout import (
    B_GX,
    B_GY,
    B_SOLID,
    C_COUNTER,
    C_ELAPSED,
    COUPLING_ADJOINT,
    IP_COUPLING,
    IP_MODE,
    IP_NX,
    IP_NY,
    IP_SUBSTEPS,
    MODE_PRESCRIBED,
    _flat_block,
    _line_block,
    _velocity_blocks,
    needs_velocity,
    velocity_size,
)
from poregrain.fluid.pressure import fluid_grid
from poregrain.fluid.step import (
    adjoint_wall_faces,
    tick,
    wall_forces_between,
    wall_tractions_between,
)
from poregrain.fluid.transfer import (
    deposit_range,
    extrapolate_range,
    gather_forces,
    gather_range,
    rate_range,
)
from poregrain.grains import engine
from poregrain.grains.engine import OK, TEAM_FAIL
from poregrain.grains.parameters import (
    I_N_BOTTOM,
    I_N_FREE,
    I_ROLLING,
    R_HALF_SKIN2,
    R_LENGTH,
    R_Y_LOW,
    R_Y_MARGIN,
)
from poregrain.state import (
    W_FLUID_BOTTOM,
    W_FLUID_TOP,
    W_FLUID_X_BOTTOM,
    W_FLUID_X_TOP,
    W_TIME,
    W_V_TOP,
    W_Y_BOTTOM,
    W_Y_TOP,
)
from poregrain.walls.motion import move_walls, top_wall_velocity, wall_sums

from . import barrier


# ---------------------------------------------------------------------------- grain phases
@njit(cache=True)
def team_pairs(b, bounds, touch, pos, vel, omega, p, rp, ip, dt, acc, n_free, slots):
    """Phase A for block b: zero its accumulator where its pairs write (``touch[b]`` and the
    wall grains), add its pair block's forces into ``acc[b]`` and publish its overlap count
    in ``slots[b, 0]``."""
    out = acc[b]
    for g in range(uint64(touch[b, 0]), uint64(touch[b, 1])):
        out[g, 0] = 0.0
        out[g, 1] = 0.0
        out[g, 2] = 0.0
    for g in range(uint64(n_free), uint64(pos.shape[0])):
        out[g, 0] = 0.0
        out[g, 1] = 0.0
        out[g, 2] = 0.0
    no_audit = out[0, :0]  # an empty float view: the energy audit runs serial only
    if ip[I_ROLLING] != 0:
        flags, _ = engine.block_forces(bounds[b], bounds[b + 1], pos, vel, omega, p.pair_i,
                                       p.pair_j, p.spring, p.pconst, rp, ip, dt, out,
                                       no_audit, False, True)  # fmt: skip
    else:
        flags, _ = engine.block_forces(bounds[b], bounds[b + 1], pos, vel, omega, p.pair_i,
                                       p.pair_j, p.spring, p.pconst, rp, ip, dt, out,
                                       no_audit, False, False)  # fmt: skip
    slots[b, 0] = flags


@njit(inline="always")
def team_overlaps(slots, nb):
    """True when some block saw an overlap beyond the limit (after the first barrier)."""
    overlaps = 0.0
    for u in range(nb):
        overlaps += slots[u, 0]
    return overlaps > 0.0


@njit(cache=True)
def team_integrate(b, g0, g1, acc, touch, g, rp, dt, lo, hi):
    """Phase B for block b's free grains ``g0:g1``; returns (max |disp|², 1 if some grain is
    outside (lo, hi), else 0).

    A grain's contact force is the sum, in block order from 0.0, of the accumulators of the
    blocks whose pairs reach it (``touch``): the same bits as summing all, the others being
    zeros. The grains that only block b reaches, ``x0:x1`` (above every earlier block's
    range, below every later one's, inside b's own), are integrated straight from
    ``acc[b]``: an accumulator built from +0.0 by additions never holds −0.0, so
    0.0 + acc[b] is acc[b] bit for bit (the integration zeroes what it reads; ``g.force`` of
    free grains stays 0, as after a serial step). The others are summed into ``g.force``
    and integrated from it. Every loop index is uint64: no negative-index wrap (a signed
    index from a runtime bound made this phase 2.4× slower per grain than the serial
    integration)."""
    nb = acc.shape[0]
    x0 = max(g0, touch[b, 0])
    x1 = min(g1, touch[b, 1])
    for u in range(nb):
        if u < b:
            x0 = max(x0, touch[u, 1])
        elif u > b:
            x1 = min(x1, touch[u, 0])
    x0 = min(x0, g1)
    x1 = max(x1, x0)
    length = rp[R_LENGTH]
    no_audit = g.energy[:0]
    d2max, bad = engine.integrate_range(x0, x1, g.pos, g.vel, g.omega, g.inv_mass,
                                        g.inv_inertia, acc[b], g.ext, g.disp, rp, dt, length,
                                        lo, hi, no_audit, False)  # fmt: skip
    for r0, r1 in ((g0, x0), (x1, g1)):
        d2, out = _summed_range(r0, r1, acc, touch, g, rp, dt, length, lo, hi, no_audit)
        d2max = max(d2max, d2)
        bad = bad or out
    return d2max, 1 if bad else 0


@njit(inline="always")
def _summed_range(r0, r1, acc, touch, g, rp, dt, length, lo, hi, no_audit):
    """`team_integrate` for grains ``r0:r1`` that several blocks (or none) may reach: their
    accumulators summed into ``g.force`` in block order from 0.0, then integrated."""
    force = g.force
    for k in range(uint64(r0), uint64(r1)):
        force[k, 0] = 0.0
        force[k, 1] = 0.0
        force[k, 2] = 0.0
    for u in range(acc.shape[0]):
        a = acc[u]
        for k in range(uint64(max(r0, touch[u, 0])), uint64(max(r0, min(r1, touch[u, 1])))):
            force[k, 0] += a[k, 0]
            force[k, 1] += a[k, 1]
            force[k, 2] += a[k, 2]
    return engine.integrate_range(r0, r1, g.pos, g.vel, g.omega, g.inv_mass, g.inv_inertia,
                                  force, g.ext, g.disp, rp, dt, length, lo, hi, no_audit,
                                  False)  # fmt: skip


@njit(inline="always")
def team_top_contact_force(acc, n_top0, n):
    """Σ over the top wall grains of their y contact force, in the order `team_walls` (and
    `poregrain.walls.motion.wall_sums`) uses, so every block gets the same bits."""
    nb = acc.shape[0]
    fyt = 0.0
    for k in range(n_top0, n):
        fy = 0.0
        for u in range(nb):
            fy += acc[u, k, 1]
        fyt += fy
    return fyt


@njit(cache=True)
def team_walls(acc, g, rp, ip, wall, dt):
    """Block 0's part of phase B: wall contact forces from the accumulators, wall motion;
    returns the walls' max |disp|²."""
    nb = acc.shape[0]
    pos = g.pos
    force = g.force
    n = pos.shape[0]
    n_free = ip[I_N_FREE]
    n_bottom = ip[I_N_BOTTOM]
    for k in range(n_free, n):
        fx = 0.0
        fy = 0.0
        for u in range(nb):
            fx += acc[u, k, 0]
            fy += acc[u, k, 1]
        force[k, 0] = fx
        force[k, 1] = fy
    wall_sums(force, n_free, n_bottom, n, wall)
    return move_walls(pos, g.vel, g.omega, g.disp, rp, ip, wall, dt, n_free, n_bottom, n,
                      rp[R_LENGTH])  # fmt: skip


@njit(inline="always")
def team_decision(b, slots, nb, pos, n_free, lo, hi, wall, rp):
    """The stop decision every block takes after the second barrier from the published
    slots: (OK, -1), (REBUILD, -1), or NAN / ESCAPE with the grain (found by block 0)."""
    bad_grains = 0.0
    d2all = 0.0
    for u in range(nb):
        bad_grains += slots[u, 2]
        if slots[u, 1] > d2all:
            d2all = slots[u, 1]
    if bad_grains > 0.0:
        if b == 0:
            return engine.bounds_scan(pos, n_free, lo, max(hi, wall[W_Y_TOP] + rp[R_Y_MARGIN]))
        return engine.ESCAPE, -1
    if d2all > rp[R_HALF_SKIN2]:
        return engine.REBUILD, -1
    return OK, -1


# ---------------------------------------------------------------------------- fluid phases
@njit(inline="always")
def sum_deposits(dep, work, nx, ny):
    """Add the blocks' deposit copies ``dep[b]`` into the work array's solid block, wall lines
    and velocity blocks (overwriting them), in block order."""
    n = nx * ny
    m = max(nx, ny)
    solid = _flat_block(work, B_SOLID, nx, ny)
    line = _line_block(work, nx, ny)
    ux, uy = _velocity_blocks(work, nx, ny)
    nb = dep.shape[0]
    for k in range(n):
        v = 0.0
        for b in range(nb):
            v += dep[b, k]
        solid[k] = v
    for j in range(nx):
        vb = 0.0
        vt = 0.0
        for b in range(nb):
            vb += dep[b, n + j]
            vt += dep[b, n + nx + j]
        line[j] = vb
        line[m + j] = vt
    o = n + 2 * nx
    for k in range(ux.shape[0]):
        v = 0.0
        for b in range(nb):
            v += dep[b, o + k]
        ux[k] = v
    o += ux.shape[0]
    for k in range(uy.shape[0]):
        v = 0.0
        for b in range(nb):
            v += dep[b, o + k]
        uy[k] = v


def deposit_size(nx: int, ny: int) -> int:
    """Length of one block's deposit copy: solid (ny·nx), two wall lines (nx), velocities."""
    return nx * ny + 2 * nx + int(velocity_size(nx, ny))


@njit(cache=True)
def solve_grid(dep, g, fl, wall, length, y_bottom, y_top, vb, vt, dt_f):
    """Block 0: sum the deposit copies and solve the grid; the walls' fluid forces."""
    nx = fl.fip[IP_NX]
    ny = fl.fip[IP_NY]
    sum_deposits(dep, fl.work, nx, ny)
    fb, ft = fluid_grid(fl.P, fl.phi, fl.phi_prev, fl.clock, fl.work, fl.fip, fl.frp, vb, vt,
                        length, y_bottom, y_top, fl.thickness, dt_f)  # fmt: skip
    wall[W_FLUID_TOP] = ft
    wall[W_FLUID_BOTTOM] = fb
    wall_tractions_to(wall, fl.clock)


@njit(inline="always")
def wall_tractions_to(wall, clock):
    """The walls' x-tractions (the adjoint force's; `wall_tractions_between`) into ``wall``."""
    fxb, fxt = wall_tractions_between(clock)
    wall[W_FLUID_X_TOP] = fxt
    wall[W_FLUID_X_BOTTOM] = fxb


@njit(cache=True)
def deposit_block(g0, g1, mine, g, fl, n_free, n_bottom, length, y_bottom, y_top, dt_f):
    """Deposit grains ``g0:g1`` into the block's copy ``mine`` of the grid sums; returns the
    walls' velocities (meaningful for the wall grains)."""
    nx = fl.fip[IP_NX]
    ny = fl.fip[IP_NY]
    nn = nx * ny
    o_ux = nn + 2 * nx
    o_uy = o_ux + 2 * nn
    o_end = nn + 2 * nx + velocity_size(nx, ny)
    grid = (nx, ny, nx / length, (ny - 1) / (y_top - y_bottom), y_bottom)
    return deposit_range(g0, g1, mine[0:nn], mine[nn : nn + nx], mine[nn + nx : o_ux],
                         mine[o_ux:o_uy], mine[o_uy:o_end], g.pos, g.vel, fl.ref, g.radius,
                         n_free, n_bottom, grid, needs_velocity(fl.fip), fl.fip[IP_SUBSTEPS] > 1,
                         1.0 / dt_f, length)  # fmt: skip


@njit(cache=True)
def gather_block(g0, g1, g, fl, length, y_bottom, y_top):
    """After a solve: the fluid forces of free grains ``g0:g1`` (zero in prescribed mode)
    and, sub-stepping, their change per step for the extrapolation."""
    nx = fl.fip[IP_NX]
    ny = fl.fip[IP_NY]
    substeps = fl.fip[IP_SUBSTEPS]
    ext = g.ext
    if fl.fip[IP_MODE] != MODE_PRESCRIBED:
        gather_range(g0, g1, ext, _flat_block(fl.work, B_GX, nx, ny),
                     _flat_block(fl.work, B_GY, nx, ny), g.pos, g.volume, g.radius, nx, ny,
                     nx / length, (ny - 1) / (y_top - y_bottom), y_bottom,
                     fl.fip[IP_COUPLING] == COUPLING_ADJOINT)  # fmt: skip
        if substeps > 1:
            rate_range(g0, g1, ext, fl.held, 1.0 / substeps)
    else:
        for k in range(g0, g1):
            ext[k, 0] = 0.0
            ext[k, 1] = 0.0


# ---------------------------------------------------------------------------- the driver
@njit(cache=True)
def team_worker(b, n_steps, dt, g, p, rp, ip, wall, fl, fluid_on, t, result):
    """Block b of :func:`advance_team` (the steps of the module docstring)."""
    acc = t.acc
    slots = t.slots
    sync = t.sync
    nb = acc.shape[0]
    pos = g.pos
    n = pos.shape[0]
    n_free = ip[I_N_FREE]
    n_bottom = ip[I_N_BOTTOM]
    n_wall0 = n_free + n_bottom
    length = rp[R_LENGTH]
    substeps = fl.fip[IP_SUBSTEPS] if fluid_on else 1
    coupled = fl.fip[IP_MODE] != MODE_PRESCRIBED
    counter = fl.clock[C_COUNTER]  # the fluid clock: read before the join, written by block 0
    elapsed = fl.clock[C_ELAPSED]  # only after it
    acc[b] = 0.0  # only block b writes it (the kernels leave wall-grain entries behind)
    if not barrier.team_join(sync, b, nb):
        if b == 0:
            result[0] = 0
            result[1] = TEAM_FAIL
            result[2] = -1
        return
    mine = t.dep[b]
    generation = 0
    done = n_steps
    status = OK
    where = -1
    pending = False  # deposits made, fluid not solved yet
    fresh = False  # fluid solved, forces not gathered yet
    between = False  # a step without a solve: forces to extrapolate by one step
    dt_f = 0.0
    vb = 0.0
    vt = 0.0
    for s in range(n_steps):
        y_top = wall[W_Y_TOP]
        y_bottom = wall[W_Y_BOTTOM]
        v_top_old = wall[W_V_TOP]  # block 0 updates it (and the time) in phase B
        t_old = wall[W_TIME]
        if pending:
            fresh = True
            pending = False
            if b == 0:
                solve_grid(t.dep, g, fl, wall, length, y_bottom, y_top, vb, vt, dt_f)
        elif substeps > 1 and b == 0:  # between solves: the extrapolated wall forces
            fb, ft = wall_forces_between(fl.clock)
            wall[W_FLUID_TOP] = ft
            wall[W_FLUID_BOTTOM] = fb
            wall_tractions_to(wall, fl.clock)
        # (a solve step: block 0 has fewer pairs; otherwise an even split)
        split = not fluid_on or fresh or substeps == 1
        bnd = t.bounds if split else t.bounds_even
        tch = t.touch if split else t.touch_even
        team_pairs(b, bnd, tch, pos, g.vel, g.omega, p, rp, ip, dt, acc, n_free, slots)
        generation += 1
        if not barrier.barrier(sync, b, nb, generation):
            status = TEAM_FAIL
            done = s
            break
        if team_overlaps(slots, nb):
            status = engine.OVERLAP
            done = s
            break
        g0 = t.gbounds[b]
        g1 = t.gbounds[b + 1]
        if fresh:
            fresh = False
            gather_block(g0, g1, g, fl, length, y_bottom, y_top)
        elif between:
            between = False
            if coupled:
                extrapolate_range(g0, g1, g.ext, fl.held)
        y_top_new = y_top
        if fluid_on:  # the top wall's new height, as the walls' own update computes it
            fyt = team_top_contact_force(acc, n_wall0, n)
            y_top_new += top_wall_velocity(v_top_old, wall[W_FLUID_TOP], rp, ip, dt, fyt,
                                           t_old) * dt  # fmt: skip
        lo_y = rp[R_Y_LOW]
        hi_y = y_top + rp[R_Y_MARGIN]
        d2max, nbad = team_integrate(b, g0, g1, acc, tch, g, rp, dt, lo_y, hi_y)
        deposit = False
        if fluid_on:
            deposit, dt_solve, counter, elapsed = tick(counter, elapsed, dt, substeps)
            if deposit:
                dt_f = dt_solve
                mine[:] = 0.0
                deposit_block(g0, g1, mine, g, fl, n_free, n_bottom, length, y_bottom,
                              y_top_new, dt_f)  # fmt: skip
        if b == 0:
            d2w = team_walls(acc, g, rp, ip, wall, dt)
            d2max = max(d2max, d2w)
            if fluid_on:
                fl.clock[C_COUNTER] = counter
                fl.clock[C_ELAPSED] = elapsed
                if deposit:
                    adjoint_wall_faces(fl, pos, g.vel, g.radius, n_free, n_bottom, length,
                                        substeps > 1, 1.0 / dt_f)  # fmt: skip
                    vb, vt = deposit_block(n_free, n, mine, g, fl, n_free, n_bottom, length,
                                           y_bottom, wall[W_Y_TOP], dt_f)  # fmt: skip
        pending = deposit
        between = substeps > 1 and not deposit  # extrapolate the forces at the next step
        slots[b, 1] = d2max
        slots[b, 2] = nbad
        generation += 1
        if not barrier.barrier(sync, b, nb, generation):
            status = TEAM_FAIL
            done = s + 1
            break
        status, where = team_decision(b, slots, nb, pos, n_free, lo_y, hi_y, wall, rp)
        if status != OK:
            done = s + 1
            break
    if b == 0:
        if fluid_on and status != TEAM_FAIL:
            y_top = wall[W_Y_TOP]
            if pending:
                solve_grid(t.dep, g, fl, wall, length, wall[W_Y_BOTTOM], y_top, vb, vt, dt_f)
                fresh = True
            if fresh:
                if coupled:
                    nx = fl.fip[IP_NX]
                    ny = fl.fip[IP_NY]
                    gather_forces(g.ext, _flat_block(fl.work, B_GX, nx, ny),
                                  _flat_block(fl.work, B_GY, nx, ny), pos, g.volume, g.radius,
                                  n_free, nx, ny, nx / length,
                                  (ny - 1) / (y_top - wall[W_Y_BOTTOM]), wall[W_Y_BOTTOM],
                                  fl.fip[IP_COUPLING] == COUPLING_ADJOINT)  # fmt: skip
                    if substeps > 1:
                        rate_range(0, n_free, g.ext, fl.held, 1.0 / substeps)
                else:
                    g.ext[:, :] = 0.0
            elif between:
                if coupled:
                    extrapolate_range(0, n_free, g.ext, fl.held)
                fb, ft = wall_forces_between(fl.clock)
                wall[W_FLUID_TOP] = ft
                wall[W_FLUID_BOTTOM] = fb
                wall_tractions_to(wall, fl.clock)
        result[0] = done
        result[1] = status
        result[2] = where


@njit(cache=True, parallel=True)
def advance_team(n_steps, dt, g, p, rp, ip, wall, info, fl, fluid_on, t):
    """Up to ``n_steps`` steps in one parallel region of ``t.acc.shape[0]`` blocks; returns
    the steps done, ``info`` as :func:`poregrain.stepping.serial.advance_serial`, with
    ``TEAM_FAIL`` (and no step done) when the blocks could not run concurrently — the caller
    then uses the two-region driver."""
    sync = t.sync
    nb = t.acc.shape[0]
    for k in range(sync.shape[0]):
        sync[k] = 0
    # (``result`` lives in ``sync``: an array allocated here and written inside the prange
    # body through a call loses its writes — measured with numba 0.68)
    result = sync[8 * nb + 1 : 8 * nb + 4]
    for b in prange(nb):
        team_worker(b, n_steps, dt, g, p, rp, ip, wall, fl, fluid_on, t, result)
    info[0] = result[1]
    info[1] = result[2]
    return result[0]
