"""Loop layer of the grain engine: contact forces over pairs, symplectic integration, walls.

Every kernel takes plain arrays and scalars and writes into preallocated outputs; no objects,
I/O or raises (style rule 4). Problems are reported through integer status codes that the
orchestration layer (:class:`poregrain.model.Model`) turns into diagnoses.

Packed parameters (built by ``Model._pack``):

``rp`` (float64): 0 K_n [Pa], 1 K_s [Pa], 2 γ, 3 μ, 4 L_x [m], 5 σ_n [Pa], 6 wall area
L_x h [m²], 7 V_sh [m/s], 8 top-wall mass [kg], 9 g_x, 10 g_y [m/s²] (already multiplied by
the buoyancy factor 1 − ρ_f/ρ_s), 11 overlap limit (fraction of the smaller radius),
12 (skin/2)² [m²], 13 lower escape bound y [m], 14 upper escape margin [m], 15 background
drag rate [1/s] (packing preparation only; 0 in production), 16 wall speed cap of the
``"compact"`` top-wall mode [m/s].

``ip`` (int64): 0 damping mode (0 natural, 1 literal), 1 n_free, 2 n_bottom, 3 n_top,
4 top wall mode (0 stress-controlled, 1 fixed, 2 stress-controlled with capped speed and drag).

``wall`` (float64 state): 0 y_bottom, 1 y_top, 2 v_top [m/s], 3 x travel of the top wall [m],
4 F_x, 5 F_y of contacts on the top wall [N], 6 F_x, 7 F_y on the bottom wall [N],
8 fluid force on the top wall along +y [N], 9 fluid force on the bottom wall along +y [N].

Integration is symplectic Euler (leapfrog with half-step velocities): ``v += a dt`` then
``x += v dt``; pair forces are equal and opposite, so momentum is conserved to round-off.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from . import team
from .hertz_mindlin import hertz_mindlin, pair_coefficients

OK, REBUILD, NAN, ESCAPE, OVERLAP = 0, 1, 2, 3, 4


# No fast-math: with reassociation/contraction the results depended on whether a kernel was
# compiled fresh or loaded from the cache (measured: a different demo run), which breaks
# determinism across processes.
FASTMATH = False


@njit(cache=True)
def pair_constants(pair_i, pair_j, m, radius, inv_mass, kn_pre, ks_pre, gamma, mode, pconst):
    """Fill ``pconst[p] = (R_i+R_j, K_n√R_ij, K_s√R_ij, c, R_i, R_j)`` for every pair."""
    for p in range(m):
        i = pair_i[p]
        j = pair_j[p]
        rs, kn, ks, c = pair_coefficients(
            radius[i], radius[j], inv_mass[i], inv_mass[j], kn_pre, ks_pre, gamma, mode
        )
        pconst[p, 0] = rs
        pconst[p, 1] = kn
        pconst[p, 2] = ks
        pconst[p, 3] = c
        pconst[p, 4] = radius[i]
        pconst[p, 5] = radius[j]


@njit(cache=True, fastmath=FASTMATH)
def contact_forces(pos, vel, omega, pair_i, pair_j, spring, pconst, m, rp, ip, dt, force, torque):
    """Serial contact forces and torques, accumulated into ``force``/``torque`` (which the
    integrator leaves zeroed); updates the springs Δs. Returns (status, pair).

    The pair loop is written out here rather than behind a helper returning a flag: Numba
    generated ~3× slower code for that form (measured: 76 vs 26 ns per grain).
    """
    mode = ip[0]
    length = rp[4]
    half = 0.5 * length
    mu = rp[3]
    limit = rp[11]
    status = OK
    bad = -1
    for p in range(m):
        i = pair_i[p]
        j = pair_j[p]
        dx = pos[j, 0] - pos[i, 0]
        if dx > half:
            dx -= length
        elif dx < -half:
            dx += length
        dy = pos[j, 1] - pos[i, 1]
        rs = pconst[p, 0]
        r2 = dx * dx + dy * dy
        if r2 >= rs * rs:
            spring[p] = 0.0
            continue
        ri = pconst[p, 4]
        rj = pconst[p, 5]
        fx, fy, ft, sp, overlap = hertz_mindlin(
            dx,
            dy,
            r2,
            vel[i, 0] - vel[j, 0],
            vel[i, 1] - vel[j, 1],
            omega[i] * ri + omega[j] * rj,
            spring[p],
            rs,
            pconst[p, 1],
            pconst[p, 2],
            pconst[p, 3],
            mu,
            mode,
            dt,
        )
        spring[p] = sp
        if not overlap <= limit * min(ri, rj):
            status = OVERLAP
            bad = p
        force[i, 0] += fx
        force[i, 1] += fy
        force[j, 0] -= fx
        force[j, 1] -= fy
        torque[i] += ri * ft
        torque[j] += rj * ft
    return status, bad


@njit(inline="always")
def _wall_sums(force, torque, n_free, n_bottom, n, wall):
    """Sum the contact forces on each wall into ``wall[4:8]`` and zero them."""
    fxt = 0.0
    fyt = 0.0
    for g in range(n_free + n_bottom, n):
        fxt += force[g, 0]
        fyt += force[g, 1]
        force[g, 0] = 0.0
        force[g, 1] = 0.0
        torque[g] = 0.0
    fxb = 0.0
    fyb = 0.0
    for g in range(n_free, n_free + n_bottom):
        fxb += force[g, 0]
        fyb += force[g, 1]
        force[g, 0] = 0.0
        force[g, 1] = 0.0
        torque[g] = 0.0
    wall[4] = fxt
    wall[5] = fyt
    wall[6] = fxb
    wall[7] = fyb


@njit(inline="always")
def _integrate_body(
    g, pos, vel, omega, inv_mass, inv_inertia, force, torque, ext, disp, rp, dt, length
):
    """Symplectic Euler for free grain g (Eqs. 8–9); zeroes its force; returns |disp|²."""
    im = inv_mass[g]
    ax = (force[g, 0] + ext[g, 0]) * im + rp[9]
    ay = (force[g, 1] + ext[g, 1]) * im + rp[10]
    drag = 1.0 - rp[15] * dt
    vx = (vel[g, 0] + ax * dt) * drag
    vy = (vel[g, 1] + ay * dt) * drag
    vel[g, 0] = vx
    vel[g, 1] = vy
    omega[g] = (omega[g] + torque[g] * inv_inertia[g] * dt) * drag
    force[g, 0] = 0.0
    force[g, 1] = 0.0
    torque[g] = 0.0
    x = pos[g, 0] + vx * dt
    if x >= length:
        x -= length
    elif x < 0.0:
        x += length
    pos[g, 0] = x
    pos[g, 1] += vy * dt
    ddx = disp[g, 0] + vx * dt
    ddy = disp[g, 1] + vy * dt
    disp[g, 0] = ddx
    disp[g, 1] = ddy
    return ddx * ddx + ddy * ddy


@njit(inline="always")
def top_wall_velocity(v_old, f_fluid, rp, ip, dt, fy_contacts):
    """The top wall's new vertical velocity [m/s] from its velocity ``v_old`` [m/s], the fluid
    force ``f_fluid`` and the contact force ``fy_contacts`` on it along y [N] (see
    `_move_walls`); pure, so every thread of a team can evaluate it."""
    mode = ip[4]
    if mode == 1:
        return 0.0
    load = rp[5] * rp[6]
    acc = (fy_contacts + f_fluid - load) / rp[8]
    v = v_old + acc * dt
    if mode == 2:
        v -= rp[15] * v * dt
        cap = rp[16]
        if v > cap:
            v = cap
        elif v < -cap:
            v = -cap
    return v


@njit(inline="always")
def _move_walls(pos, vel, omega, disp, rp, ip, wall, dt, n_free, n_bottom, n, length):
    """Top wall: V_sh imposed along x; along y ``M ÿ = F_contacts + F_fluid − σ_n L_x h``
    (mode 0), fixed (mode 1), or the same with drag and a speed cap (mode 2, preparation)."""
    wall[2] = top_wall_velocity(wall[2], wall[8], rp, ip, dt, wall[5])
    vy = wall[2]
    vx = rp[7]
    wall[1] += vy * dt
    wall[3] += vx * dt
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
        pos[g, 1] = wall[1]
        ddx = disp[g, 0] + vx * dt
        ddy = disp[g, 1] + vy * dt
        disp[g, 0] = ddx
        disp[g, 1] = ddy
        d2 = ddx * ddx + ddy * ddy
        if d2 > d2max:
            d2max = d2
    return d2max


@njit(inline="always")
def _bounds_scan(pos, n_free, lo, hi):
    for g in range(n_free):
        y = pos[g, 1]
        if not (y > lo and y < hi):
            if y != y or pos[g, 0] != pos[g, 0]:
                return NAN, g
            return ESCAPE, g
    return OK, -1


@njit(cache=True, fastmath=FASTMATH)
def integrate(pos, vel, omega, inv_mass, inv_inertia, force, torque, ext, disp, rp, ip, wall, dt):
    """Advance velocities and positions one step, zeroing the force buffers.

    Returns (status, grain): REBUILD when some grain moved more than skin/2 since the last
    neighbour build, NAN / ESCAPE with the grain when the state went bad."""
    n = pos.shape[0]
    n_free = ip[1]
    n_bottom = ip[2]
    length = rp[4]
    _wall_sums(force, torque, n_free, n_bottom, n, wall)
    lo = rp[13]
    hi = wall[1] + rp[14]
    d2max = 0.0
    bad = False
    for g in range(n_free):
        d2 = _integrate_body(
            g, pos, vel, omega, inv_mass, inv_inertia, force, torque, ext, disp, rp, dt, length
        )
        if d2 > d2max:
            d2max = d2
        y = pos[g, 1]
        if not (y > lo and y < hi):
            bad = True
    d2w = _move_walls(pos, vel, omega, disp, rp, ip, wall, dt, n_free, n_bottom, n, length)
    if bad:
        return _bounds_scan(pos, n_free, lo, max(hi, wall[1] + rp[14]))
    if d2w > d2max:
        d2max = d2w
    if d2max > rp[12]:
        return REBUILD, -1
    return OK, -1


@njit(cache=True)
def advance_dry(
    n_steps,
    dt,
    pos,
    vel,
    omega,
    inv_mass,
    inv_inertia,
    pair_i,
    pair_j,
    spring,
    pconst,
    m,
    disp,
    force,
    torque,
    ext,
    rp,
    ip,
    wall,
    info,
):
    """Run up to ``n_steps`` dry steps. Returns the steps done; ``info[0]`` status,
    ``info[1]`` offending grain or pair. Stops after the step that needs a rebuild."""
    for s in range(n_steps):
        st, bad = contact_forces(
            pos, vel, omega, pair_i, pair_j, spring, pconst, m, rp, ip, dt, force, torque
        )
        if st != OK:
            info[0] = st
            info[1] = bad
            return s
        st, bad = integrate(
            pos, vel, omega, inv_mass, inv_inertia, force, torque, ext, disp, rp, ip, wall, dt
        )
        if st != OK:
            info[0] = st
            info[1] = bad
            return s + 1
    info[0] = OK
    info[1] = -1
    return n_steps


@njit(inline="always")
def _block_forces(lo, hi, pos, vel, omega, pair_i, pair_j, spring, pconst, rp, ip, dt, out):
    """Forces and torques of pairs ``lo:hi`` added into ``out`` (n, 3); updates their springs.
    Returns how many of them overlap beyond the limit."""
    mode = ip[0]
    length = rp[4]
    half = 0.5 * length
    mu = rp[3]
    limit = rp[11]
    flags = 0
    for p in range(lo, hi):
        i = pair_i[p]
        j = pair_j[p]
        dx = pos[j, 0] - pos[i, 0]
        if dx > half:
            dx -= length
        elif dx < -half:
            dx += length
        dy = pos[j, 1] - pos[i, 1]
        rs = pconst[p, 0]
        r2 = dx * dx + dy * dy
        if r2 >= rs * rs:
            spring[p] = 0.0
            continue
        ri = pconst[p, 4]
        rj = pconst[p, 5]
        fx, fy, ft, sp, overlap = hertz_mindlin(
            dx,
            dy,
            r2,
            vel[i, 0] - vel[j, 0],
            vel[i, 1] - vel[j, 1],
            omega[i] * ri + omega[j] * rj,
            spring[p],
            rs,
            pconst[p, 1],
            pconst[p, 2],
            pconst[p, 3],
            mu,
            mode,
            dt,
        )
        spring[p] = sp
        if not overlap <= limit * min(ri, rj):
            flags += 1
        out[i, 0] += fx
        out[i, 1] += fy
        out[j, 0] -= fx
        out[j, 1] -= fy
        out[i, 2] += ri * ft
        out[j, 2] += rj * ft
    return flags


@njit(cache=True, parallel=True, fastmath=FASTMATH)
def pair_forces_blocks(pos, vel, omega, pair_i, pair_j, spring, pconst, m, rp, ip, dt, acc, bounds):
    """Parallel pass over pairs in ``nb = acc.shape[0]`` contiguous blocks, block b adding
    its forces and torques into its own accumulator ``acc[b]`` (n, 3) — no shared writes, a
    fixed order per block (deterministic for a given thread count). Returns (status, pair)."""
    nb = acc.shape[0]
    flags = 0
    for b in prange(nb):
        flags += _block_forces(
            bounds[b],
            bounds[b + 1],
            pos,
            vel,
            omega,
            pair_i,
            pair_j,
            spring,
            pconst,
            rp,
            ip,
            dt,
            acc[b],
        )
    if flags > 0:
        return OVERLAP, -1
    return OK, -1


@njit(cache=True, parallel=True, fastmath=FASTMATH)
def sum_integrate_parallel(
    pos, vel, omega, inv_mass, inv_inertia, force, torque, ext, disp, rp, ip, wall, dt, d2buf, acc
):
    """Sum the block accumulators per grain (zeroing them) and integrate, in one pass."""
    n = pos.shape[0]
    n_free = ip[1]
    n_bottom = ip[2]
    length = rp[4]
    lo = rp[13]
    hi = wall[1] + rp[14]
    nb = acc.shape[0]
    nbad = 0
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
        torque[g] = tq
        d2buf[g] = _integrate_body(
            g, pos, vel, omega, inv_mass, inv_inertia, force, torque, ext, disp, rp, dt, length
        )
        y = pos[g, 1]
        if not (y > lo and y < hi):
            nbad += 1
    _wall_sums(force, torque, n_free, n_bottom, n, wall)
    d2max = 0.0
    for g in range(n_free):
        if d2buf[g] > d2max:
            d2max = d2buf[g]
    d2w = _move_walls(pos, vel, omega, disp, rp, ip, wall, dt, n_free, n_bottom, n, length)
    if nbad > 0:
        return _bounds_scan(pos, n_free, lo, max(hi, wall[1] + rp[14]))
    if d2w > d2max:
        d2max = d2w
    if d2max > rp[12]:
        return REBUILD, -1
    return OK, -1


@njit(cache=True)
def advance_dry_blocks(
    n_steps,
    dt,
    pos,
    vel,
    omega,
    inv_mass,
    inv_inertia,
    pair_i,
    pair_j,
    spring,
    pconst,
    m,
    disp,
    force,
    torque,
    ext,
    rp,
    ip,
    wall,
    info,
    acc,
    bounds,
    d2buf,
):
    """Multi-threaded dry steps with per-block force accumulators."""
    acc[:] = 0.0  # (a team kernel may have left wall-grain entries)
    for s in range(n_steps):
        st, bad = pair_forces_blocks(
            pos, vel, omega, pair_i, pair_j, spring, pconst, m, rp, ip, dt, acc, bounds
        )
        if st != OK:
            info[0] = st
            info[1] = bad
            return s
        st, bad = sum_integrate_parallel(
            pos,
            vel,
            omega,
            inv_mass,
            inv_inertia,
            force,
            torque,
            ext,
            disp,
            rp,
            ip,
            wall,
            dt,
            d2buf,
            acc,
        )
        if st != OK:
            info[0] = st
            info[1] = bad
            return s + 1
    info[0] = OK
    info[1] = -1
    return n_steps


@njit(cache=True)
def pair_forces(pos, vel, omega, pair_i, pair_j, spring, pconst, m, rp, ip):
    """Normal and tangential force magnitudes of every listed pair [N] (no state change)."""
    fn_out = np.zeros(m)
    ft_out = np.zeros(m)
    mode = ip[0]
    length = rp[4]
    for p in range(m):
        i = pair_i[p]
        j = pair_j[p]
        dx = pos[j, 0] - pos[i, 0]
        if dx > 0.5 * length:
            dx -= length
        elif dx < -0.5 * length:
            dx += length
        dy = pos[j, 1] - pos[i, 1]
        rs = pconst[p, 0]
        r2 = dx * dx + dy * dy
        if r2 >= rs * rs:
            continue
        r = math.sqrt(r2)
        nx = dx / r
        ny = dy / r
        rate = (vel[i, 0] - vel[j, 0]) * nx + (vel[i, 1] - vel[j, 1]) * ny
        overlap = rs - r
        sq = math.sqrt(overlap)
        damp = pconst[p, 3] * (math.sqrt(sq) if mode == 0 else 1.0) * rate
        fn = max(pconst[p, 1] * sq * overlap + damp, 0.0)
        ft = -pconst[p, 2] * sq * spring[p]
        lim = rp[3] * fn
        ft = min(max(ft, -lim), lim)
        fn_out[p] = fn
        ft_out[p] = ft
    return fn_out, ft_out


TEAM_FAIL = 5


@njit(cache=True)
def touched_ranges(pair_i, pair_j, bounds, n_free, out):
    """``out[b] = (lo, hi)``: the free grains ``lo:hi`` that pair block b can add force to
    (pairs have i < j; j beyond the free grains is a wall grain). Outside its range a
    block's accumulator is never written, so the team kernels neither zero nor read it."""
    for b in range(bounds.shape[0] - 1):
        lo = n_free
        hi = 0
        for p in range(bounds[b], bounds[b + 1]):
            i = pair_i[p]
            j = pair_j[p]
            lo = min(lo, i)
            hi = max(hi, i + 1)
            if j < n_free:
                hi = max(hi, j + 1)
        if hi < lo:
            lo = 0
            hi = 0
        out[b, 0] = lo
        out[b, 1] = hi


@njit(inline="always")
def team_pairs(b, bounds, touch, pos, vel, omega, pair_i, pair_j, spring, pconst, rp, ip, dt,
               acc, n_free, slots):  # fmt: skip
    """Phase A of a team step for block b: zero its accumulator where its pairs write
    (``touch[b]`` and the wall grains), add its pair block's forces into ``acc[b]`` and
    publish its overlap count in ``slots[b, 0]``."""
    out = acc[b]
    for g in range(touch[b, 0], touch[b, 1]):
        out[g, 0] = 0.0
        out[g, 1] = 0.0
        out[g, 2] = 0.0
    for g in range(n_free, pos.shape[0]):
        out[g, 0] = 0.0
        out[g, 1] = 0.0
        out[g, 2] = 0.0
    slots[b, 0] = _block_forces(bounds[b], bounds[b + 1], pos, vel, omega, pair_i, pair_j,
                                spring, pconst, rp, ip, dt, out)  # fmt: skip


@njit(inline="always")
def team_overlaps(slots, nb):
    """True when some block saw an overlap beyond the limit (after the first barrier)."""
    overlaps = 0.0
    for u in range(nb):
        overlaps += slots[u, 0]
    return overlaps > 0.0


@njit(inline="always")
def team_integrate(g0, g1, acc, touch, pos, vel, omega, inv_mass, inv_inertia, force, torque,
                   ext, disp, rp, dt, lo, hi):  # fmt: skip
    """Phase B for free grains ``g0:g1``: sum the accumulators of the blocks whose pairs
    reach the grain (in block order: the same bits as summing all, the others being zeros),
    integrate; returns (max |disp|², grains outside (lo, hi))."""
    nb = acc.shape[0]
    length = rp[4]
    d2max = 0.0
    nbad = 0
    for g in range(g0, g1):
        fx = 0.0
        fy = 0.0
        tq = 0.0
        for u in range(nb):
            if g >= touch[u, 0] and g < touch[u, 1]:
                fx += acc[u, g, 0]
                fy += acc[u, g, 1]
                tq += acc[u, g, 2]
        force[g, 0] = fx
        force[g, 1] = fy
        torque[g] = tq
        d2 = _integrate_body(
            g, pos, vel, omega, inv_mass, inv_inertia, force, torque, ext, disp, rp, dt, length
        )
        if d2 > d2max:
            d2max = d2
        y = pos[g, 1]
        if not (y > lo and y < hi):
            nbad += 1
    return d2max, nbad


@njit(inline="always")
def team_top_contact_force(acc, n_top0, n):
    """Σ over the top wall grains of their y contact force, in the order `team_walls` (and
    `_wall_sums`) uses, so every block gets the same bits."""
    nb = acc.shape[0]
    fyt = 0.0
    for g in range(n_top0, n):
        fy = 0.0
        for u in range(nb):
            fy += acc[u, g, 1]
        fyt += fy
    return fyt


@njit(inline="always")
def team_walls(acc, pos, vel, omega, disp, force, torque, rp, ip, wall, dt):
    """Block 0's part of phase B: wall contact forces from the accumulators, wall motion;
    returns the walls' max |disp|²."""
    nb = acc.shape[0]
    n = pos.shape[0]
    n_free = ip[1]
    n_bottom = ip[2]
    for g in range(n_free, n):
        fx = 0.0
        fy = 0.0
        for u in range(nb):
            fx += acc[u, g, 0]
            fy += acc[u, g, 1]
        force[g, 0] = fx
        force[g, 1] = fy
    _wall_sums(force, torque, n_free, n_bottom, n, wall)
    return _move_walls(pos, vel, omega, disp, rp, ip, wall, dt, n_free, n_bottom, n, rp[4])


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
            return _bounds_scan(pos, n_free, lo, max(hi, wall[1] + rp[14]))
        return ESCAPE, -1
    if d2all > rp[12]:
        return REBUILD, -1
    return OK, -1


@njit(cache=True, fastmath=FASTMATH)
def _team_worker(
    b,
    n_steps,
    dt,
    pos,
    vel,
    omega,
    inv_mass,
    inv_inertia,
    pair_i,
    pair_j,
    spring,
    pconst,
    disp,
    force,
    torque,
    ext,
    rp,
    ip,
    wall,
    acc,
    bounds,
    gbounds,
    touch,
    sync,
    slots,
    result,
):
    """Block b of :func:`advance_dry_team`. Per step: (A) forces of pair block b into acc[b];
    barrier; (B) sum the accumulators of free grains ``gbounds[b]:gbounds[b+1]`` and integrate
    them, block 0 also the walls; barrier; every block takes the same stop decision from the
    per-block ``slots`` (0 overlaps, 1 max |disp|², 2 grains out of bounds)."""
    nb = acc.shape[0]
    n_free = ip[1]
    acc[b] = 0.0  # only block b writes it (the kernels leave wall-grain entries behind)
    if not team.team_join(sync, b, nb):
        if b == 0:
            result[0] = 0
            result[1] = TEAM_FAIL
            result[2] = -1
        return
    generation = 0
    done = n_steps
    status = OK
    where = -1
    for s in range(n_steps):
        y_top = wall[1]
        team_pairs(b, bounds, touch, pos, vel, omega, pair_i, pair_j, spring, pconst, rp, ip,
                   dt, acc, n_free, slots)  # fmt: skip
        generation += 1
        if not team.barrier(sync, b, nb, generation):
            status = TEAM_FAIL
            done = s
            break
        if team_overlaps(slots, nb):
            status = OVERLAP
            done = s
            break
        lo = rp[13]
        hi = y_top + rp[14]
        d2max, nbad = team_integrate(
            gbounds[b], gbounds[b + 1], acc, touch, pos, vel, omega, inv_mass, inv_inertia,
            force, torque, ext, disp, rp, dt, lo, hi,
        )  # fmt: skip
        if b == 0:
            d2max = max(d2max, team_walls(acc, pos, vel, omega, disp, force, torque, rp, ip,
                                          wall, dt))  # fmt: skip
        slots[b, 1] = d2max
        slots[b, 2] = nbad
        generation += 1
        if not team.barrier(sync, b, nb, generation):
            status = TEAM_FAIL
            done = s + 1
            break
        status, where = team_decision(b, slots, nb, pos, n_free, lo, hi, wall, rp)
        if status != OK:
            done = s + 1
            break
    if b == 0:
        result[0] = done
        result[1] = status
        result[2] = where


@njit(cache=True, parallel=True)
def advance_dry_team(
    n_steps,
    dt,
    pos,
    vel,
    omega,
    inv_mass,
    inv_inertia,
    pair_i,
    pair_j,
    spring,
    pconst,
    m,
    disp,
    force,
    torque,
    ext,
    rp,
    ip,
    wall,
    info,
    acc,
    bounds,
    gbounds,
    touch,
    sync,
    slots,
):
    """Multi-threaded dry steps in one parallel region (a team of ``acc.shape[0]`` blocks
    separated by spin barriers, :mod:`poregrain.grains.team`); the same arithmetic and
    summation order as :func:`advance_dry_blocks`, so the two give identical trajectories.
    Returns the steps done; ``info`` as :func:`advance_dry`, with ``TEAM_FAIL`` (and no step
    done) when the blocks could not run concurrently — the caller then uses
    :func:`advance_dry_blocks`."""
    nb = acc.shape[0]
    # (``result`` lives in ``sync``: an array allocated here and written inside the prange
    # body through a call loses its writes — measured with numba 0.68)
    for k in range(sync.shape[0]):
        sync[k] = 0
    result = sync[8 * nb + 1 : 8 * nb + 4]
    for b in prange(nb):
        _team_worker(
            b,
            n_steps,
            dt,
            pos,
            vel,
            omega,
            inv_mass,
            inv_inertia,
            pair_i,
            pair_j,
            spring,
            pconst,
            disp,
            force,
            torque,
            ext,
            rp,
            ip,
            wall,
            acc,
            bounds,
            gbounds,
            touch,
            sync,
            slots,
            result,
        )
    info[0] = result[1]
    info[1] = result[2]
    return result[0]
