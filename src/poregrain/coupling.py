"""Two-way coupling of the grains and the pore fluid (Goren et al. 2011, section 2.3).

One coupled step, in the paper's order:

1. contact forces at x(t) (Eqs. 4–7);
2. grains advance with contact + fluid forces, Eqs. 8–9 (the fluid force −V_i∇P/(1−Φ) is
   the one computed at the end of the previous step); the top wall feels σ_n, its contacts
   and the fluid pressure on its face (an impermeable piston, model.md §4);
3. Φ and u_s to the grid (Eqs. 19–23), P by ADI (Eq. 15/18), ∇P/(1−Φ) back to the grains
   and P on the wall rows back to the walls, for the next step
   (:func:`poregrain.fluid.kernels.fluid_step`).
"""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
from numba import njit, prange

from .fluid import kernels as fk
from .fluid.field import FluidField
from .fluid.pore_fluid import auto_substeps
from .grains import engine, team
from .grains.engine import OK


@njit(cache=True)
def advance_coupled(
    n_steps,
    dt,
    pos,
    vel,
    omega,
    ref,
    held,
    radius,
    volume,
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
    P,
    phi,
    phi_prev,
    work,
    fip,
    frp,
    thickness,
):
    """Run up to ``n_steps`` coupled steps (serial kernels).

    (A version fusing the fluid's two grain passes into the integration loop was measured
    slower — 26 vs 17 µs for the two passes on the reference layer — and dropped.)
    """
    n_free = ip[1]
    n_bottom = ip[2]
    length = rp[4]
    for s in range(n_steps):
        st, bad = engine.contact_forces(
            pos, vel, omega, pair_i, pair_j, spring, pconst, m, rp, ip, dt, force, torque
        )
        if st != OK:
            info[0] = st
            info[1] = bad
            return s
        st, bad = engine.integrate(
            pos, vel, omega, inv_mass, inv_inertia, force, torque, ext, disp, rp, ip, wall, dt
        )
        fb, ft = fk.fluid_step(
            P,
            phi,
            phi_prev,
            work,
            fip,
            frp,
            pos,
            vel,
            ref,
            held,
            radius,
            volume,
            n_free,
            n_bottom,
            length,
            wall[0],
            wall[1],
            thickness,
            dt,
            ext,
        )
        wall[8] = ft
        wall[9] = fb
        if st != OK:
            info[0] = st
            info[1] = bad
            return s + 1
    info[0] = OK
    info[1] = -1
    return n_steps


@njit(cache=True)
def advance_coupled_parallel(
    n_steps,
    dt,
    pos,
    vel,
    omega,
    ref,
    held,
    radius,
    volume,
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
    P,
    phi,
    phi_prev,
    work,
    fip,
    frp,
    thickness,
    acc,
    bounds,
    d2buf,
):
    """Run up to ``n_steps`` coupled steps (multi-threaded grain kernels)."""
    acc[:] = 0.0  # (a team kernel may have left wall-grain entries)
    n_free = ip[1]
    n_bottom = ip[2]
    length = rp[4]
    for s in range(n_steps):
        st, bad = engine.pair_forces_blocks(
            pos, vel, omega, pair_i, pair_j, spring, pconst, m, rp, ip, dt, acc, bounds
        )
        if st != OK:
            info[0] = st
            info[1] = bad
            return s
        st, bad = engine.sum_integrate_parallel(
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
        fb, ft = fk.fluid_step(
            P,
            phi,
            phi_prev,
            work,
            fip,
            frp,
            pos,
            vel,
            ref,
            held,
            radius,
            volume,
            n_free,
            n_bottom,
            length,
            wall[0],
            wall[1],
            thickness,
            dt,
            ext,
        )
        wall[8] = ft
        wall[9] = fb
        if st != OK:
            info[0] = st
            info[1] = bad
            return s + 1
    info[0] = OK
    info[1] = -1
    return n_steps


class CoupledFluid:
    """The pore fluid as a component of :class:`poregrain.model.Model`.

    Args:
        params: a :class:`poregrain.fluid.PoreFluid`.
        model: the model it is attached to (its box and grains define the grid).
    """

    def __init__(self, params, model) -> None:
        self.params = params
        box = model.box
        self.field = FluidField(params, box.length, box.y_bottom, box.y_top, model.mean_diameter)
        self.pressure_bound = None
        self._deposits = None  # per-thread deposit copies of the team kernel
        self._split_key = None
        self._split = None
        self._auto_dt = None
        self.fallbacks = 0  # times the node-phase check lowered the automatic sub-steps

    def initialize(self, model) -> None:
        s = model.state
        self.field.initialize(
            s.position, s.radius, s.n_free, s.n_bottom, model.wall[0], model.wall[1]
        )
        self._refresh_forces(model)  # held until the first solve (sub-steps)

    @property
    def substeps(self) -> int:
        """Grain steps per fluid solve in use (``params.substeps``, or chosen by
        `resolve_substeps` when that is 0 = automatic); kept in the field's parameters."""
        return int(self.field.iparams[fk.IP_SUBSTEPS])

    def _stiffness_inputs(self, model) -> tuple[float, float]:
        """(mean grain density [kg/m³], smaller grid spacing [m]) of the sub-step rule."""
        s = model.state
        nf = s.n_free
        density = float(np.mean(1.0 / (s.inv_mass[:nf] * s.volume[:nf]))) if nf else 0.0
        f = self.field
        spacing = min(f.dx, f.dy(float(model.wall[0]), float(model.wall[1])))
        return density, spacing

    def resolve_substeps(self, model, dt: float) -> int:
        """The grain steps per fluid solve for time step ``dt`` [s]: ``params.substeps`` if
        set (>= 1); if 0 (automatic), :func:`poregrain.fluid.pore_fluid.auto_substeps` from
        the fluid's compressibility, the grains' density, the layer's grid porosity and the
        grid spacing (1 in prescribed mode: no force acts back on the grains)."""
        p = self.params
        if p.substeps >= 1:
            return p.substeps
        if p.mode != "coupled":
            return 1
        density, spacing = self._stiffness_inputs(model)
        porosity = self.field.diagnostics()["porosity_mean"]
        if not (density > 0.0 and np.isfinite(porosity)):
            return 1
        return auto_substeps(p.compressibility, density, porosity, spacing, dt)

    def node_phase(self, model, dt: float) -> float:
        """The largest grid-node phase k·ω_f(Φ_node)·Δt of the sub-steps in use: ω_f
        (:func:`poregrain.fluid.pore_fluid.fluid_frequency`) at the lowest porosity of the
        interior nodes, where the locally undrained fluid is stiffest (the automatic rule
        judges the layer's mean porosity, capped at 0.2; a node at Φ = 0.1 is 1.33× stiffer)."""
        from .fluid.pore_fluid import fluid_frequency

        phi = self.field.porosity
        inner = phi[1:-1] if phi.shape[0] > 2 else phi
        phi_min = float(np.min(inner)) if inner.size else float("nan")
        density, spacing = self._stiffness_inputs(model)
        if not (density > 0.0 and np.isfinite(phi_min)):
            return 0.0
        w = fluid_frequency(self.params.compressibility, density, phi_min, spacing)
        return self.substeps * w * dt

    def check_phase(self, model, dt: float) -> int:
        """Automatic sub-steps only: at a solve boundary, if the largest node phase
        (:meth:`node_phase`) exceeds `AUTO_SUBSTEPS_PHASE`, lower k to the largest value
        within it (at least 1), warn once, and count it in ``substeps_fallbacks``. Returns
        the sub-steps in use. Lowering k at a boundary keeps the scheme consistent: the
        next interval's forcing and force line use the new k (checkpointed with iparams)."""
        from .fluid.pore_fluid import AUTO_SUBSTEPS_PHASE

        k = self.substeps
        if self.params.substeps != 0 or self.params.mode != "coupled" or k <= 1:
            return k
        if self.field.work[fk.W_COUNTER] != 0.0:
            return k
        phase = self.node_phase(model, dt)
        if phase <= AUTO_SUBSTEPS_PHASE:
            return k
        new = max(1, int(AUTO_SUBSTEPS_PHASE / (phase / k)))
        new = min(new, k - 1)
        self.field.iparams[fk.IP_SUBSTEPS] = new
        self.fallbacks += 1
        if self.fallbacks == 1:
            import warnings

            warnings.warn(
                f"fluid sub-steps lowered from {k} to {new} at step {model.steps}: the stiffest "
                f"grid node (porosity {float(np.min(self.field.porosity[1:-1])):.3f}) has "
                f"k·ω_f·Δt = {phase:.2f} > {AUTO_SUBSTEPS_PHASE} (docs/physics.md)",
                RuntimeWarning,
                stacklevel=3,
            )
        return new

    def use_time_step(self, model, dt: float) -> int:
        """Choose the sub-steps for time step ``dt`` [s] (automatic: once per ``dt`` value, and
        only at a solve boundary; `advance` calls it) and return the number in use."""
        if self.params.substeps >= 1 or dt == self._auto_dt:
            return self.substeps
        f = self.field
        if f.work[fk.W_COUNTER] != 0.0:
            return self.substeps
        self._auto_dt = dt
        f.iparams[fk.IP_SUBSTEPS] = self.resolve_substeps(model, dt)
        return self.substeps

    def advance(self, model, n_steps: int, dt: float) -> int:
        self.use_time_step(model, dt)
        self.check_phase(model, dt)
        s = model.state
        p = model.pairs
        f = self.field
        common = (
            s.position,
            s.velocity,
            s.omega,
            f.reference,
            f.held,
            s.radius,
            s.volume,
            s.inv_mass,
            s.inv_inertia,
            p.pair_i,
            p.pair_j,
            p.spring,
            p.pconst,
            p.m,
            model.disp,
            model.force,
            model.torque,
            model.ext,
            model.rp,
            model.ip,
            model.wall,
            model.info,
            f.pressure,
            f.porosity,
            f.porosity_prev,
            f.work,
            f.iparams,
            f.rparams,
            model.box.thickness,
        )
        if model.parallel and model.team_ready():
            if self._deposits is None or self._deposits.shape[0] != model.block_acc.shape[0]:
                self._deposits = np.zeros(
                    (model.block_acc.shape[0], deposit_size(self.field.nx, self.field.ny))
                )
            pair_bounds, touch, even_bounds, even_touch, grain_bounds = self._team_split(model)
            k = advance_coupled_team(
                n_steps,
                dt,
                *common,
                model.block_acc,
                pair_bounds,
                grain_bounds,
                touch,
                even_bounds,
                even_touch,
                model.team_sync,
                model.team_slots,
                self._deposits,
            )
            if model.info[0] == engine.TEAM_FAIL:
                model._team_failed()
        elif model.parallel:
            k = advance_coupled_parallel(
                n_steps, dt, *common, model.block_acc, model.block_bounds, model.d2buf
            )
        else:
            k = advance_coupled(n_steps, dt, *common)
        f.y_bottom = float(model.wall[0])
        f.y_top = float(model.wall[1])
        return k

    #: Block 0 of the coupled team also solves the grid while the others compute contacts,
    #: so on the steps that solve it takes fewer pairs: (nb − 1)/nb of this many per grid
    #: node (measured best at substeps = 1 among 0–5: ≈ 4 % faster than an even split); on the
    #: other steps of a sub-stepped run the pairs are split evenly; free grains always are.
    SOLVE_PAIRS_PER_NODE = 2.0

    def _team_split(self, model) -> tuple[np.ndarray, ...]:
        """Pair ranges and the grains each pair block reaches, for the steps that solve the
        grid (block 0 lighter) and for the others (an even split), and the free-grain ranges
        of the coupled team's blocks: a fixed function of the pair list and the grid, so runs
        stay deterministic. (At substeps = 1 every step solves.)"""
        key = (model.pairs.builds, model.pairs.m)
        if self._split_key != key:
            nb = model.block_acc.shape[0]
            p = model.pairs
            n_free = model.state.n_free
            solve = self.SOLVE_PAIRS_PER_NODE * self.field.nx * self.field.ny
            out = []
            for reduce in (solve, 0.0):
                m = p.m
                first = max(m / nb - reduce * (nb - 1) / nb, 0.25 * m / nb)
                cuts = np.concatenate(([0.0], first + (m - first) * np.arange(nb) / max(nb - 1, 1)))
                pairs = np.round(cuts).astype(np.int64)
                pairs[-1] = m
                touch = np.zeros((nb, 2), dtype=np.int64)
                engine.touched_ranges(p.pair_i, p.pair_j, pairs, n_free, touch)
                out += [pairs, touch]
            grains = np.linspace(0, n_free, nb + 1).round().astype(np.int64)
            self._split = (out[0], out[1], out[2], out[3], grains)
            self._split_key = key
        return self._split

    # ------------------------------------------------------------ imposed pressure
    def set_uniform_pressure(self, model, pressure: float, hold: bool = True) -> None:
        """Impose P [Pa] inside (drained wall rows stay at P_b) and, with ``hold``, keep it
        (Eq. 15 not solved: the effective-stress test of section 3)."""
        self.field.set_uniform_pressure(pressure, hold)
        self._refresh_forces(model)

    def _refresh_forces(self, model) -> None:
        """Recompute the fluid forces on grains and walls from the current P (without a
        fluid step, which would also advance Φ_prev)."""
        s = model.state
        f = self.field
        y0, y1 = float(model.wall[0]), float(model.wall[1])
        fk._refresh_gradient(f.pressure, f.work, f.nx, f.ny, f.Lx, y0, y1)
        model.ext[:] = 0.0
        model.wall[8] = 0.0
        model.wall[9] = 0.0
        f.work[fk.W_FORCE_BOTTOM] = 0.0
        f.work[fk.W_FORCE_TOP] = 0.0
        f.work[fk.W_RATE_BOTTOM] = 0.0
        f.work[fk.W_RATE_TOP] = 0.0
        if f.iparams[fk.IP_MODE] == fk.MODE_COUPLED:
            gx = fk._node_block(f.work, 0, f.nx, f.ny)
            gy = fk._node_block(f.work, 1, f.nx, f.ny)
            fk.grain_fluid_force(model.ext, gx, gy, s.position, s.volume, s.n_free, f.Lx, y0, y1)
            fb, ft = fk.wall_fluid_forces(f.pressure, f.Lx, model.box.thickness)
            model.wall[8] = ft
            model.wall[9] = fb
            f.work[fk.W_FORCE_BOTTOM] = fb
            f.work[fk.W_FORCE_TOP] = ft
        f.held[0] = model.ext  # the line of the extrapolation starts here, flat
        f.held[1] = 0.0

    # ------------------------------------------------------------ measurements
    def diagnostics(self) -> dict[str, float]:
        d = self.field.diagnostics()
        P = self.field.pressure
        ny = P.shape[0]  # rows 0 and ny-1 on the wall lines: the centre is row (ny-1)/2
        centre = 0.5 * (float(P[(ny - 1) // 2].mean()) + float(P[ny // 2].mean()))
        return {
            "pressure_mean": d["pressure_mean"],
            "pressure_centre": centre,
            "pressure_min": d["pressure_min"],
            "pressure_max": d["pressure_max"],
            "porosity_rate": d["porosity_rate_mean"],
            "grid_porosity": d["porosity_mean"],
        }

    def snapshot(self, model) -> dict[str, np.ndarray]:
        f = self.field
        return {
            "pressure": f.pressure.copy(),
            "porosity_field": f.porosity.copy(),
            "grid_x": f.grid_x(),
            "grid_y": f.grid_y(model.wall[0], model.wall[1]),
        }

    def check(self, model) -> None:
        from .errors import InstabilityError

        P = self.field.pressure
        if not np.isfinite(P).all():
            idx = np.argwhere(~np.isfinite(P))[0]
            raise InstabilityError(
                f"pore pressure is not finite at grid cell (row {idx[0]}, column {idx[1]}) "
                f"at step {model.steps}; likely cause: time step too large for the grain "
                "contacts, which feeds NaN porosity to the fluid",
                step=model.steps,
                cell=(int(idx[0]), int(idx[1])),
                cause="pressure",
            )
        bound = self.pressure_bound
        if bound is not None:
            peak = float(np.abs(P).max())
            if peak > bound:
                idx = np.unravel_index(int(np.abs(P).argmax()), P.shape)
                raise InstabilityError(
                    f"|P| = {peak:.3e} Pa at grid cell (row {idx[0]}, column {idx[1]}) exceeds "
                    f"the physical bound {bound:.3e} Pa at step {model.steps}; likely cause: "
                    "time step too large or a porosity collapse (grains overlapping)",
                    step=model.steps,
                    cell=(int(idx[0]), int(idx[1])),
                    cause="pressure",
                )

    def describe(self) -> dict:
        out = asdict(self.params)
        out["bottom"] = {"type": type(self.params.bottom).__name__, **asdict(self.params.bottom)}
        out["top"] = {"type": type(self.params.top).__name__, **asdict(self.params.top)}
        out["grid"] = {"nx": self.field.nx, "ny": self.field.ny, "dx": self.field.dx}
        out["substeps_used"] = int(self.field.iparams[fk.IP_SUBSTEPS])
        out["substeps_fallbacks"] = int(self.fallbacks)
        return out

    def get_state(self) -> dict:
        out = self.field.get_state()
        # the time step the automatic sub-steps were chosen for (nan: not chosen yet)
        out["auto_dt"] = np.nan if self._auto_dt is None else float(self._auto_dt)
        return out

    def set_state(self, state: dict) -> None:
        self.field.set_state(state)  # (its iparams carry the sub-steps in use)
        dt = float(state.get("auto_dt", np.nan))
        self._auto_dt = None if not np.isfinite(dt) else dt


# ---------------------------------------------------------------------------------------------
# Multi-threaded coupled steps in one parallel region (a team, see grains/team.py)
# ---------------------------------------------------------------------------------------------
@njit(inline="always")
def _sum_deposits(dep, work, nx, ny):
    """Add the blocks' deposit copies ``dep[b]`` into the work array's solid block, wall lines
    and velocity blocks (overwriting them), in block order."""
    n = nx * ny
    m = max(nx, ny)
    solid = fk._flat_block(work, fk.B_SOLID, nx, ny)
    line = fk._line_block(work, nx, ny)
    ux, uy = fk._velocity_blocks(work, nx, ny)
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
    return nx * ny + 2 * nx + int(fk.velocity_size(nx, ny))


@njit(cache=True)
def _coupled_worker(
    b,
    n_steps,
    dt,
    pos,
    vel,
    omega,
    ref,
    held,
    radius,
    volume,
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
    P,
    phi,
    phi_prev,
    work,
    fip,
    frp,
    thickness,
    acc,
    bounds,
    gbounds,
    touch,
    bounds_even,
    touch_even,
    sync,
    slots,
    dep,
    result,
):
    """Block b of :func:`advance_coupled_team`.

    Per step: (A) block 0 solves the fluid if the last step deposited (sum of the blocks'
    deposit copies, `kernels.fluid_grid`), every block its pair forces; barrier; (B) every
    block gathers the fluid force −V g of its free grains (if a solve just happened; else,
    sub-stepping, extrapolates them by one step) and integrates them, block 0 also the
    walls; on a solve step every block deposits its grains into its own copy ``dep[b]``;
    barrier; every block takes the same stop decision. The top
    wall's new height, which the deposit's grid needs, is evaluated by every block from the
    same sums (the same arithmetic as the walls' own update). After the last step block 0
    completes a pending solve and gathers all forces, so the state is that of the serial
    kernel (up to the order of the deposit sums)."""
    nb = acc.shape[0]
    n = pos.shape[0]
    n_free = ip[1]
    n_bottom = ip[2]
    n_wall0 = n_free + n_bottom
    length = rp[4]
    nx = fip[fk.IP_NX]
    ny = fip[fk.IP_NY]
    substeps = fip[fk.IP_SUBSTEPS]
    velocity = fk.needs_velocity(fip)
    mean = substeps > 1
    coupled = fip[fk.IP_MODE] != fk.MODE_PRESCRIBED
    nn = nx * ny
    nu = fk.velocity_size(nx, ny)
    counter = work[fk.W_COUNTER]  # the fluid clock: read before the join, written by block 0
    elapsed = work[fk.W_ELAPSED]  # only after it
    acc[b] = 0.0  # only block b writes it (the kernels leave wall-grain entries behind)
    o_ux = nn + 2 * nx
    o_uy = o_ux + 2 * nn
    o_end = nn + 2 * nx + nu
    if not team.team_join(sync, b, nb):
        if b == 0:
            result[0] = 0
            result[1] = engine.TEAM_FAIL
            result[2] = -1
        return
    mine = dep[b]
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
        y_top = wall[1]
        y_bottom = wall[0]
        v_top_old = wall[2]  # block 0 updates it in phase B
        if pending:
            fresh = True
            pending = False
            if b == 0:
                _sum_deposits(dep, work, nx, ny)
                fb, ft = fk.fluid_grid(P, phi, phi_prev, work, fip, frp, vb, vt, length,
                                       y_bottom, y_top, thickness, dt_f)  # fmt: skip
                wall[8] = ft
                wall[9] = fb
        elif substeps > 1 and b == 0:  # between solves: the extrapolated wall forces
            fb, ft = fk.wall_forces_between(work)
            wall[8] = ft
            wall[9] = fb
        # (a solve step: block 0 has fewer pairs; otherwise an even split)
        bnd = bounds if fresh or substeps == 1 else bounds_even
        tch = touch if fresh or substeps == 1 else touch_even
        engine.team_pairs(b, bnd, tch, pos, vel, omega, pair_i, pair_j, spring, pconst, rp,
                          ip, dt, acc, n_free, slots)  # fmt: skip
        generation += 1
        if not team.barrier(sync, b, nb, generation):
            status = engine.TEAM_FAIL
            done = s
            break
        if engine.team_overlaps(slots, nb):
            status = engine.OVERLAP
            done = s
            break
        g0 = gbounds[b]
        g1 = gbounds[b + 1]
        if fresh:
            fresh = False
            if coupled:
                fk.gather_range(g0, g1, ext, fk._flat_block(work, fk.B_GX, nx, ny),
                                fk._flat_block(work, fk.B_GY, nx, ny), pos, volume, nx, ny,
                                nx / length, (ny - 1) / (y_top - y_bottom), y_bottom)  # fmt: skip
                if substeps > 1:
                    fk.rate_range(g0, g1, ext, held, 1.0 / substeps)
            else:
                for g in range(g0, g1):
                    ext[g, 0] = 0.0
                    ext[g, 1] = 0.0
        elif between:
            between = False
            if coupled:
                fk.extrapolate_range(g0, g1, ext, held)
        # the top wall's contact force and new height, as the walls' own update computes them
        fyt = engine.team_top_contact_force(acc, n_wall0, n)
        y_top_new = y_top + engine.top_wall_velocity(v_top_old, wall[8], rp, ip, dt, fyt) * dt
        lo_y = rp[13]
        hi_y = y_top + rp[14]
        d2max, nbad = engine.team_integrate(
            g0, g1, acc, tch, pos, vel, omega, inv_mass, inv_inertia, force, torque, ext,
            disp, rp, dt, lo_y, hi_y,
        )  # fmt: skip
        counter += 1.0
        elapsed += dt
        deposit = counter >= substeps
        if deposit:
            dt_f = elapsed
            counter = 0.0
            elapsed = 0.0
            mine[:] = 0.0
            inv_dy = (ny - 1) / (y_top_new - y_bottom)
            fk.deposit_range(g0, g1, mine[0:nn], mine[nn : nn + nx], mine[nn + nx : o_ux],
                             mine[o_ux:o_uy], mine[o_uy:o_end], pos, vel, ref, radius, n_free,
                             n_bottom, nx, ny, nx / length, inv_dy, y_bottom, velocity, mean,
                             1.0 / dt_f, length)  # fmt: skip
        if b == 0:
            d2w = engine.team_walls(acc, pos, vel, omega, disp, force, torque, rp, ip, wall, dt)
            d2max = max(d2max, d2w)
            work[fk.W_COUNTER] = counter
            work[fk.W_ELAPSED] = elapsed
            if deposit:
                vb, vt = fk.deposit_range(n_free, n, mine[0:nn], mine[nn : nn + nx],
                                          mine[nn + nx : o_ux], mine[o_ux:o_uy],
                                          mine[o_uy:o_end], pos, vel,
                                          ref, radius, n_free, n_bottom, nx, ny, nx / length,
                                          (ny - 1) / (wall[1] - y_bottom), y_bottom, velocity,
                                          mean, 1.0 / dt_f, length)  # fmt: skip
        pending = deposit
        between = substeps > 1 and not deposit  # extrapolate the forces at the next step
        slots[b, 1] = d2max
        slots[b, 2] = nbad
        generation += 1
        if not team.barrier(sync, b, nb, generation):
            status = engine.TEAM_FAIL
            done = s + 1
            break
        status, where = engine.team_decision(b, slots, nb, pos, n_free, lo_y, hi_y, wall, rp)
        if status != OK:
            done = s + 1
            break
    if b == 0:
        if status != engine.TEAM_FAIL:
            y_top = wall[1]
            if pending:
                _sum_deposits(dep, work, nx, ny)
                fb, ft = fk.fluid_grid(P, phi, phi_prev, work, fip, frp, vb, vt, length,
                                       wall[0], y_top, thickness, dt_f)  # fmt: skip
                wall[8] = ft
                wall[9] = fb
                fresh = True
            if fresh:
                if coupled:
                    fk.gather_forces(ext, fk._flat_block(work, fk.B_GX, nx, ny),
                                     fk._flat_block(work, fk.B_GY, nx, ny), pos, volume, n_free,
                                     nx, ny, nx / length, (ny - 1) / (y_top - wall[0]),
                                     wall[0])  # fmt: skip
                    if substeps > 1:
                        fk.rate_range(0, n_free, ext, held, 1.0 / substeps)
                else:
                    ext[:, :] = 0.0
            elif between:
                if coupled:
                    fk.extrapolate_range(0, n_free, ext, held)
                fb, ft = fk.wall_forces_between(work)
                wall[8] = ft
                wall[9] = fb
        result[0] = done
        result[1] = status
        result[2] = where


@njit(cache=True, parallel=True)
def advance_coupled_team(
    n_steps,
    dt,
    pos,
    vel,
    omega,
    ref,
    held,
    radius,
    volume,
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
    P,
    phi,
    phi_prev,
    work,
    fip,
    frp,
    thickness,
    acc,
    bounds,
    gbounds,
    touch,
    bounds_even,
    touch_even,
    sync,
    slots,
    dep,
):
    """Multi-threaded coupled steps in one parallel region (see `_coupled_worker`); the same
    physics and order of operations as :func:`advance_coupled`. Returns the steps done;
    ``info`` as the serial kernel, ``TEAM_FAIL`` (no step done) when the blocks could not run
    concurrently."""
    nb = acc.shape[0]
    for k in range(sync.shape[0]):
        sync[k] = 0
    result = sync[8 * nb + 1 : 8 * nb + 4]
    for b in prange(nb):
        _coupled_worker(
            b,
            n_steps,
            dt,
            pos,
            vel,
            omega,
            ref,
            held,
            radius,
            volume,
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
            P,
            phi,
            phi_prev,
            work,
            fip,
            frp,
            thickness,
            acc,
            bounds,
            gbounds,
            touch,
            bounds_even,
            touch_even,
            sync,
            slots,
            dep,
            result,
        )
    info[0] = result[1]
    info[1] = result[2]
    return result[0]
