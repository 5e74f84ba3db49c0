"""Physics phases of the grain step: contact forces over pairs, symplectic integration.

Loop layer (style rule 4): every function takes plain arrays and scalars and writes into
preallocated outputs; no objects, I/O or raises. Problems are reported through integer
status codes that the orchestration layer (:class:`poregrain.model.Model`) turns into
diagnoses. The drivers that run these phases step after step — serial, two-region and team
— live in :mod:`poregrain.stepping`, and move the walls with :mod:`poregrain.walls.motion`
(this module imports nothing from the walls); the packed parameters and the per-pair
constants' columns are named in :mod:`poregrain.grains.parameters`.

Forces and torques of a step accumulate in one ``force`` (N, 3) array: F_x, F_y [N] and the
torque [N m]; the integration reads and zeroes it.

Integration is symplectic Euler (leapfrog with half-step velocities): ``v += a dt`` then
``x += v dt``; pair forces are equal and opposite, so momentum is conserved to round-off.
"""

from __future__ import annotations

import math

import numpy as np
from numba import int64, njit, prange, uint64

from ..state import W_Y_TOP
from .hertz_mindlin import hertz_mindlin, pair_coefficients, rolling_torque
from .parameters import (
    E_DAMPING,
    E_FRICTION,
    E_STIFFNESS,
    E_WORK_CONTACTS,
    E_WORK_DRAG,
    E_WORK_FLUID,
    E_WORK_GRAVITY,
    I_DAMPING,
    I_ROLLING,
    PC_DAMPING,
    PC_KN,
    PC_KS,
    PC_R_I,
    PC_R_J,
    PC_RADII,
    PC_ROLL,
    R_DRAG,
    R_GX,
    R_GY,
    R_HALF_SKIN2,
    R_LENGTH,
    R_MU,
    R_OVERLAP_LIMIT,
    R_Y_MARGIN,
)

OK, REBUILD, NAN, ESCAPE, OVERLAP = 0, 1, 2, 3, 4
#: a team's blocks did not run concurrently (no step done; see poregrain.stepping.barrier)
TEAM_FAIL = 5


# No fast-math: with reassociation/contraction the results depended on whether a kernel was
# compiled fresh or loaded from the cache (measured: a different demo run), which breaks
# determinism across processes.
FASTMATH = False


@njit(cache=True)
def pair_constants(pair_i, pair_j, m, radius, inv_mass, kn_pre, ks_pre, gamma, mode, mu_roll,
                   pconst):  # fmt: skip
    """Fill row p of ``pconst`` for every pair: R_i+R_j, K_n√R_ij, K_s√R_ij, c, R_i, R_j,
    μ_r R* (the columns ``PC_*`` of :mod:`poregrain.grains.parameters`)."""
    for p in range(m):
        i = pair_i[p]
        j = pair_j[p]
        rs, kn, ks, c, roll = pair_coefficients(
            radius[i], radius[j], inv_mass[i], inv_mass[j], kn_pre, ks_pre, gamma, mode, mu_roll
        )
        pconst[p, PC_RADII] = rs
        pconst[p, PC_KN] = kn
        pconst[p, PC_KS] = ks
        pconst[p, PC_DAMPING] = c
        pconst[p, PC_R_I] = radius[i]
        pconst[p, PC_R_J] = radius[j]
        pconst[p, PC_ROLL] = roll


@njit(inline="always")
def spring_stiffness_gain(ks, overlap, rate, dt, s):
    """½ (k̃_s(ξ) − k̃_s(ξ − ξ̇Δt)) Δs² [J]: what a held tangential spring Δs gains as its
    stiffness k̃_s = ``ks`` ξ^½ follows the overlap ξ over one step (ξ − ξ̇Δt: the last step's,
    the positions having moved by v Δt since); k̃_s = 0 where ξ ≤ 0, so a contact that
    opens gives its spring's energy up."""
    before = overlap - rate * dt
    k_before = ks * math.sqrt(before) if before > 0.0 else 0.0
    k_now = ks * math.sqrt(overlap) if overlap > 0.0 else 0.0
    return 0.5 * (k_now - k_before) * s * s


@njit(inline="always")
def block_forces(lo, hi, pos, vel, omega, pair_i, pair_j, spring, pconst, rp, ip, dt, out,
                 energy, audit, rolling):  # fmt: skip
    """The pair loop: forces and torques of pairs ``lo:hi`` (Eqs. 4–7, `hertz_mindlin`) added
    into ``out`` (N, 3); updates their springs Δs. Returns (pairs overlapping beyond the
    limit, the last of them or -1). With ``audit`` (a constant at every call site: the
    audit, serial only) it adds to ``energy`` what the contacts dissipate this step [J] —
    the normal damping, (F_n − F_elastic) dξ/dt Δt, the sliding, |F_t| times the slip
    the Coulomb cap removed from Δs, and the rolling resistance, |T_r (ω_i − ω_j)| Δt — and
    the energy ½ (k̃_s(ξ) − k̃_s(ξ − ξ̇Δt)) Δs² the
    held tangential spring gains as its stiffness changes.

    The loop is written out here rather than behind a per-pair helper returning a flag:
    Numba generated ~3× slower code for that form (measured: 76 vs 26 ns per grain). The
    audit is a literal flag, not a test of ``energy``'s size inside the loop: the audit's
    stores in the loop body, even never taken, cost the pair loop ~5–10 % and the integration
    loop ~10× (measured on the bench layer), so each caller branches once and inlines a
    loop with the audit compiled out. ``rolling`` (a literal too, `I_ROLLING`) compiles the
    rolling resistance's torque in: without it the loop is the paper's contact law alone
    (measured: the torque term, even multiplied by μ_r = 0, cost the dry step ~10 %)."""
    mode = ip[I_DAMPING]
    length = rp[R_LENGTH]
    half = 0.5 * length
    mu = rp[R_MU]
    limit = rp[R_OVERLAP_LIMIT]
    flags = 0
    bad = -1
    # uint64 indices: Numba then drops the negative-index wrap from every access (a
    # runtime ``lo`` and the loaded ``i``, ``j`` could be negative to it)
    for p in range(uint64(lo), uint64(hi)):
        i = uint64(pair_i[p])
        j = uint64(pair_j[p])
        dx = pos[j, 0] - pos[i, 0]
        if dx > half:
            dx -= length
        elif dx < -half:
            dx += length
        dy = pos[j, 1] - pos[i, 1]
        rs = pconst[p, PC_RADII]
        r2 = dx * dx + dy * dy
        if r2 >= rs * rs:
            if audit and spring[p] != 0.0:  # the held spring's energy goes with the contact
                inv_r = 1.0 / math.sqrt(r2)
                rate = ((vel[i, 0] - vel[j, 0]) * dx + (vel[i, 1] - vel[j, 1]) * dy) * inv_r
                energy[E_STIFFNESS] += spring_stiffness_gain(pconst[p, PC_KS], rs - r2 * inv_r,
                                                             rate, dt, spring[p])  # fmt: skip
            spring[p] = 0.0
            continue
        ri = pconst[p, PC_R_I]
        rj = pconst[p, PC_R_J]
        fx, fy, ft, sp, overlap, fn = hertz_mindlin(
            dx, dy, r2, vel[i, 0] - vel[j, 0], vel[i, 1] - vel[j, 1],
            omega[i] * ri + omega[j] * rj, spring[p], rs, pconst[p, PC_KN], pconst[p, PC_KS],
            pconst[p, PC_DAMPING], mu, mode, dt,
        )  # fmt: skip
        w_rel = omega[i] - omega[j]
        tr = 0.0
        if rolling:  # on i; −tr on j
            tr = rolling_torque(pconst[p, PC_ROLL], fn, w_rel)
        if audit:
            inv_r = 1.0 / math.sqrt(r2)
            dvx = vel[i, 0] - vel[j, 0]
            dvy = vel[i, 1] - vel[j, 1]
            rate = (dvx * dx + dvy * dy) * inv_r
            f_el = pconst[p, PC_KN] * math.sqrt(overlap) * overlap
            energy[E_DAMPING] += (fn - f_el) * rate * dt
            vt = (-dvx * dy + dvy * dx) * inv_r + omega[i] * ri + omega[j] * rj
            energy[E_FRICTION] += abs(ft) * abs(spring[p] + vt * dt - sp) + abs(tr * w_rel) * dt
            energy[E_STIFFNESS] += spring_stiffness_gain(pconst[p, PC_KS], overlap, rate, dt,
                                                         spring[p])  # fmt: skip
        spring[p] = sp
        if not overlap <= limit * min(ri, rj):
            flags += 1
            bad = int64(p)
        out[i, 0] += fx
        out[i, 1] += fy
        out[j, 0] -= fx
        out[j, 1] -= fy
        if rolling:
            out[i, 2] += ri * ft + tr
            out[j, 2] += rj * ft - tr
        else:
            out[i, 2] += ri * ft
            out[j, 2] += rj * ft
    return flags, bad


@njit(cache=True, fastmath=FASTMATH)
def contact_forces(pos, vel, omega, pair_i, pair_j, spring, pconst, m, rp, ip, dt, force,
                   energy):  # fmt: skip
    """Serial contact forces and torques of all ``m`` pairs, accumulated into ``force``
    (N, 3), which the integrator leaves zeroed; the audit's dissipation into ``energy`` when
    it is not empty. Returns (status, pair)."""
    if energy.shape[0] > 0:  # (the audit's variant has the rolling term: 0 without μ_r)
        flags, bad = block_forces(0, m, pos, vel, omega, pair_i, pair_j, spring, pconst, rp, ip,
                                  dt, force, energy, True, True)  # fmt: skip
    elif ip[I_ROLLING] != 0:
        flags, bad = block_forces(0, m, pos, vel, omega, pair_i, pair_j, spring, pconst, rp, ip,
                                  dt, force, energy, False, True)  # fmt: skip
    else:
        flags, bad = block_forces(0, m, pos, vel, omega, pair_i, pair_j, spring, pconst, rp, ip,
                                  dt, force, energy, False, False)  # fmt: skip
    if flags > 0:
        return OVERLAP, bad
    return OK, -1


@njit(cache=True, parallel=True, fastmath=FASTMATH)
def pair_forces_blocks(pos, vel, omega, pair_i, pair_j, spring, pconst, rp, ip, dt, acc, bounds):
    """Parallel pass over pairs in ``nb = acc.shape[0]`` contiguous blocks, block b adding
    its forces and torques into its own accumulator ``acc[b]`` (N, 3) — no shared writes, a
    fixed order per block (deterministic for a given thread count). Returns (status, pair)."""
    nb = acc.shape[0]
    flags = 0
    no_audit = acc[0, 0, :0]  # an empty float view: the audit runs serial only
    rolling = ip[I_ROLLING] != 0
    for b in prange(nb):
        if rolling:
            f, _ = block_forces(bounds[b], bounds[b + 1], pos, vel, omega, pair_i, pair_j,
                                spring, pconst, rp, ip, dt, acc[b], no_audit, False,
                                True)  # fmt: skip
        else:
            f, _ = block_forces(bounds[b], bounds[b + 1], pos, vel, omega, pair_i, pair_j,
                                spring, pconst, rp, ip, dt, acc[b], no_audit, False,
                                False)  # fmt: skip
        flags += f
    if flags > 0:
        return OVERLAP, -1
    return OK, -1


@njit(inline="always")
def integrate_grain(g, pos, vel, omega, inv_mass, inv_inertia, force, ext, disp, rp, dt, length,
                    energy, audit):  # fmt: skip
    """Symplectic Euler for free grain g (Eqs. 8–9) with contact force and torque
    ``force[g]`` and the fluid force ``ext[g]``; zeroes ``force[g]``; returns |disp|².

    With ``audit`` (a literal flag, see `block_forces`) it adds to ``energy`` each force's
    work on the grain [J] over the mean of the velocities before and after the kick,
    v̄ = (v_n + v*)/2 with v* = v_n + a Δt, and the drag's ½m(v_{n+1}² − v*²): their sum
    is the grain's change of kinetic energy, exactly in exact arithmetic
    (½m(v*² − v_n²) = m a·v̄ Δt)."""
    im = inv_mass[g]
    ax = (force[g, 0] + ext[g, 0]) * im + rp[R_GX]
    ay = (force[g, 1] + ext[g, 1]) * im + rp[R_GY]
    drag = 1.0 - rp[R_DRAG] * dt
    vx0 = vel[g, 0]
    vy0 = vel[g, 1]
    w0 = omega[g]
    sx = vx0 + ax * dt
    sy = vy0 + ay * dt
    sw = w0 + force[g, 2] * inv_inertia[g] * dt
    vx = sx * drag
    vy = sy * drag
    vel[g, 0] = vx
    vel[g, 1] = vy
    omega[g] = sw * drag
    if audit:
        mx = 0.5 * (vx0 + sx) * dt
        my = 0.5 * (vy0 + sy) * dt
        energy[E_WORK_CONTACTS] += force[g, 0] * mx + force[g, 1] * my
        energy[E_WORK_CONTACTS] += force[g, 2] * 0.5 * (w0 + sw) * dt
        energy[E_WORK_FLUID] += ext[g, 0] * mx + ext[g, 1] * my
        energy[E_WORK_GRAVITY] += (rp[R_GX] * mx + rp[R_GY] * my) / im
        spin = (omega[g] * omega[g] - sw * sw) / inv_inertia[g]
        energy[E_WORK_DRAG] += 0.5 * ((vx * vx + vy * vy - sx * sx - sy * sy) / im + spin)
    force[g, 0] = 0.0
    force[g, 1] = 0.0
    force[g, 2] = 0.0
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
def bounds_scan(pos, n_free, lo, hi):
    """(NAN or ESCAPE, grain) for the first free grain outside (lo, hi), or (OK, -1)."""
    for g in range(n_free):
        y = pos[g, 1]
        if not (y > lo and y < hi):
            if y != y or pos[g, 0] != pos[g, 0]:
                return NAN, g
            return ESCAPE, g
    return OK, -1


@njit(inline="always")
def step_status(bad, d2max, d2w, pos, n_free, lo, hi, wall, rp):
    """The status after an integration: NAN/ESCAPE when some grain left (lo, hi), REBUILD
    when some grain or wall moved more than skin/2 since the last neighbour build."""
    if bad:
        return bounds_scan(pos, n_free, lo, max(hi, wall[W_Y_TOP] + rp[R_Y_MARGIN]))
    if d2w > d2max:
        d2max = d2w
    if d2max > rp[R_HALF_SKIN2]:
        return REBUILD, -1
    return OK, -1


@njit(inline="always")
def integrate_free(pos, vel, omega, inv_mass, inv_inertia, force, ext, disp, rp, dt, length, lo,
                   hi, n_free, energy, audit):  # fmt: skip
    """`integrate_grain` over the free grains; returns (max |disp|², some grain outside
    (lo, hi)). ``audit``: a literal flag (see `block_forces`)."""
    return integrate_range(0, n_free, pos, vel, omega, inv_mass, inv_inertia, force, ext, disp,
                           rp, dt, length, lo, hi, energy, audit)  # fmt: skip


@njit(inline="always")
def integrate_range(g0, g1, pos, vel, omega, inv_mass, inv_inertia, force, ext, disp, rp, dt,
                    length, lo, hi, energy, audit):  # fmt: skip
    """`integrate_grain` over free grains ``g0:g1``; returns (max |disp|², some grain outside
    (lo, hi)). The index is uint64: with a runtime ``g0`` a signed one would carry the
    negative-index wrap into every access (measured: 2.4× slower per grain)."""
    d2max = 0.0
    bad = False
    for g in range(uint64(g0), uint64(g1)):
        d2 = integrate_grain(g, pos, vel, omega, inv_mass, inv_inertia, force, ext, disp, rp,
                             dt, length, energy, audit)  # fmt: skip
        if d2 > d2max:
            d2max = d2
        y = pos[g, 1]
        if not (y > lo and y < hi):
            bad = True
    return d2max, bad


@njit(inline="always")
def pair_vector(pos, i, j, length):
    """x_j − x_i [m] of a pair, the nearest periodic image along x."""
    dx = pos[j, 0] - pos[i, 0]
    if dx > 0.5 * length:
        dx -= length
    elif dx < -0.5 * length:
        dx += length
    return dx, pos[j, 1] - pos[i, 1]


@njit(cache=True)
def contact_energy(pos, pair_i, pair_j, spring, pconst, m, rp):
    """Elastic energy stored in the contacts [J]: Σ (2/5) K_n√R_ij ξ^{5/2} (the potential of
    the Hertz force K_n√R_ij ξ^{3/2}) + ½ k̃_s Δs² (k̃_s = K_s√R_ij ξ^½, the tangential
    spring)."""
    length = rp[R_LENGTH]
    total = 0.0
    for p in range(m):
        dx, dy = pair_vector(pos, pair_i[p], pair_j[p], length)
        rs = pconst[p, PC_RADII]
        r2 = dx * dx + dy * dy
        if r2 >= rs * rs:
            continue
        overlap = rs - math.sqrt(r2)
        sq = math.sqrt(overlap)
        total += 0.4 * pconst[p, PC_KN] * sq * overlap * overlap
        total += 0.5 * pconst[p, PC_KS] * sq * spring[p] * spring[p]
    return total


@njit(cache=True)
def pair_forces(pos, vel, omega, pair_i, pair_j, spring, pconst, m, rp, ip):
    """Normal and tangential force magnitudes of every listed pair [N] (no state change):
    `hertz_mindlin` with a zero time step, so the springs keep their values."""
    fn_out = np.zeros(m)
    ft_out = np.zeros(m)
    mode = ip[I_DAMPING]
    length = rp[R_LENGTH]
    for p in range(m):
        i = pair_i[p]
        j = pair_j[p]
        dx, dy = pair_vector(pos, i, j, length)
        rs = pconst[p, PC_RADII]
        r2 = dx * dx + dy * dy
        if r2 >= rs * rs:
            continue
        ri = pconst[p, PC_R_I]
        rj = pconst[p, PC_R_J]
        _, _, ft, _, _, fn = hertz_mindlin(
            dx, dy, r2, vel[i, 0] - vel[j, 0], vel[i, 1] - vel[j, 1],
            omega[i] * ri + omega[j] * rj, spring[p], rs, pconst[p, PC_KN], pconst[p, PC_KS],
            pconst[p, PC_DAMPING], rp[R_MU], mode, 0.0,
        )  # fmt: skip
        fn_out[p] = fn
        ft_out[p] = ft
    return fn_out, ft_out
