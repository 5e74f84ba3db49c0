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
from numba import njit

from .fluid import kernels as fk
from .fluid.field import FluidField
from .grains import engine
from .grains.engine import OK


@njit(cache=True)
def advance_coupled(
    n_steps,
    dt,
    pos,
    vel,
    omega,
    ref,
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


@njit(cache=True, parallel=True)
def advance_coupled_parallel(
    n_steps,
    dt,
    pos,
    vel,
    omega,
    ref,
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

    def initialize(self, model) -> None:
        s = model.state
        self.field.initialize(
            s.position, s.radius, s.n_free, s.n_bottom, model.wall[0], model.wall[1]
        )
        self._refresh_forces(model)  # held until the first solve (sub-steps)

    def advance(self, model, n_steps: int, dt: float) -> int:
        s = model.state
        p = model.pairs
        f = self.field
        common = (
            s.position,
            s.velocity,
            s.omega,
            f.reference,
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
        if model.parallel:
            k = advance_coupled_parallel(
                n_steps, dt, *common, model.block_acc, model.block_bounds, model.d2buf
            )
        else:
            k = advance_coupled(n_steps, dt, *common)
        f.y_bottom = float(model.wall[0])
        f.y_top = float(model.wall[1])
        return k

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
        if f.iparams[fk.IP_MODE] == fk.MODE_COUPLED:
            gx = fk._node_block(f.work, 0, f.nx, f.ny)
            gy = fk._node_block(f.work, 1, f.nx, f.ny)
            fk.grain_fluid_force(model.ext, gx, gy, s.position, s.volume, s.n_free, f.Lx, y0, y1)
            fb, ft = fk.wall_fluid_forces(f.pressure, f.Lx, model.box.thickness)
            model.wall[8] = ft
            model.wall[9] = fb
            f.work[fk.W_FORCE_BOTTOM] = fb
            f.work[fk.W_FORCE_TOP] = ft

    # ------------------------------------------------------------ measurements
    def diagnostics(self) -> dict[str, float]:
        d = self.field.diagnostics()
        return {
            "pressure_mean": d["pressure_mean"],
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
        return out

    def get_state(self) -> dict:
        return self.field.get_state()

    def set_state(self, state: dict) -> None:
        self.field.set_state(state)
