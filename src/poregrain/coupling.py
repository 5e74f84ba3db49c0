"""Two-way coupling of the grains and the pore fluid (Goren et al. 2011, section 2.3): the
`CoupledFluid` component of :class:`poregrain.model.Model`.

The coupled step itself — contact forces at x(t), grains advanced with contact and fluid
forces (Eqs. 8–9), then Φ and u_s to the grid, P by ADI and ∇P/(1−Φ) back for the next step —
is run by the drivers of :mod:`poregrain.stepping` (one per execution mode) through the one
fluid step of :mod:`poregrain.fluid.step`. This component owns the field, chooses the
sub-steps, hands the drivers the fluid's arrays, and measures and checks the fluid.
"""

from __future__ import annotations

import warnings
from dataclasses import asdict

import numpy as np

from . import state as st
from .fluid import layout as fl
from .fluid.field import FluidField
from .fluid.pore_fluid import AUTO_SUBSTEPS_PHASE, auto_substeps, fluid_frequency
from .fluid.pressure import wall_forces
from .fluid.step import refresh_gradient, wall_traction_forces
from .fluid.transfer import grain_fluid_force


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
        self._auto_dt = None
        self.fallbacks = 0  # times the node-phase check lowered the automatic sub-steps

    def initialize(self, model) -> None:
        s = model.state
        self.field.initialize(
            s.position,
            s.radius,
            s.n_free,
            s.n_bottom,
            model.wall[st.W_Y_BOTTOM],
            model.wall[st.W_Y_TOP],
            model.box.thickness,
        )
        self._refresh_forces(model)  # held until the first solve (sub-steps)

    @property
    def substeps(self) -> int:
        """Grain steps per fluid solve in use (``params.substeps``, or chosen by
        `resolve_substeps` when that is 0 = automatic); kept in the field's parameters."""
        return int(self.field.iparams[fl.IP_SUBSTEPS])

    def _stiffness_inputs(self, model) -> tuple[float, float]:
        """(mean grain density [kg/m³], smaller grid spacing [m]) of the sub-step rule."""
        s = model.state
        nf = s.n_free
        density = float(np.mean(1.0 / (s.inv_mass[:nf] * s.volume[:nf]))) if nf else 0.0
        f = self.field
        spacing = min(f.dx, f.dy(float(model.wall[st.W_Y_BOTTOM]), float(model.wall[st.W_Y_TOP])))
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
        k = self.substeps
        if self.params.substeps != 0 or self.params.mode != "coupled" or k <= 1:
            return k
        if self.field.clock[fl.C_COUNTER] != 0.0:
            return k
        phase = self.node_phase(model, dt)
        if phase <= AUTO_SUBSTEPS_PHASE:
            return k
        new = max(1, int(AUTO_SUBSTEPS_PHASE / (phase / k)))
        new = min(new, k - 1)
        self.field.iparams[fl.IP_SUBSTEPS] = new
        self.fallbacks += 1
        if self.fallbacks == 1:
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
        if f.clock[fl.C_COUNTER] != 0.0:
            return self.substeps
        self._auto_dt = dt
        f.iparams[fl.IP_SUBSTEPS] = self.resolve_substeps(model, dt)
        return self.substeps

    def before_chunk(self, model, dt: float) -> fl.FluidArrays:
        """Before a chunk of steps of ``dt`` [s]: settle the sub-steps (automatic: chosen
        once per ``dt``, checked against the stiffest node) and return the fluid's arrays
        for the driver."""
        self.use_time_step(model, dt)
        self.check_phase(model, dt)
        return self.field.arrays(model.box.thickness)

    def after_chunk(self, model) -> None:
        """After a chunk: the grid follows the walls."""
        self.field.y_bottom = float(model.wall[st.W_Y_BOTTOM])
        self.field.y_top = float(model.wall[st.W_Y_TOP])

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
        y0, y1 = float(model.wall[st.W_Y_BOTTOM]), float(model.wall[st.W_Y_TOP])
        refresh_gradient(f.pressure, f.work, f.iparams, f.Lx, y0, y1, model.box.thickness)
        model.ext[:] = 0.0
        model.wall[st.W_FLUID_TOP] = 0.0
        model.wall[st.W_FLUID_BOTTOM] = 0.0
        model.wall[st.W_FLUID_X_TOP] = 0.0
        model.wall[st.W_FLUID_X_BOTTOM] = 0.0
        f.clock[fl.C_FORCE_BOTTOM : fl.C_RATE_TOP + 1] = 0.0
        f.clock[fl.C_FORCE_X_BOTTOM : fl.C_RATE_X_TOP + 1] = 0.0
        if f.iparams[fl.IP_MODE] == fl.MODE_COUPLED:
            gx = fl._node_block(f.work, 0, f.nx, f.ny)
            gy = fl._node_block(f.work, 1, f.nx, f.ny)
            adjoint = f.iparams[fl.IP_COUPLING] == fl.COUPLING_ADJOINT
            grain_fluid_force(model.ext, gx, gy, s.position, s.volume, s.radius, s.n_free, f.Lx,
                              y0, y1, adjoint)  # fmt: skip
            uy = fl._velocity_blocks(f.work, f.nx, f.ny)[1]
            fb, ft = wall_forces(f.pressure, gy.reshape(-1), uy, f.Lx, model.box.thickness,
                                 adjoint)  # fmt: skip
            model.wall[st.W_FLUID_TOP] = ft
            model.wall[st.W_FLUID_BOTTOM] = fb
            f.clock[fl.C_FORCE_BOTTOM] = fb
            f.clock[fl.C_FORCE_TOP] = ft
            if adjoint:  # the x-traction on the wall grains (face sums of the last deposit)
                fxb, fxt = wall_traction_forces(gx.reshape(-1), f.work, f.nx, f.ny)
                model.wall[st.W_FLUID_X_TOP] = fxt
                model.wall[st.W_FLUID_X_BOTTOM] = fxb
                f.clock[fl.C_FORCE_X_BOTTOM] = fxb
                f.clock[fl.C_FORCE_X_TOP] = fxt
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
            "grid_y": f.grid_y(model.wall[st.W_Y_BOTTOM], model.wall[st.W_Y_TOP]),
        }

    def check(self, model) -> None:
        P = self.field.pressure
        if not np.isfinite(P).all():
            idx = np.argwhere(~np.isfinite(P))[0]
            _pressure_failure(
                f"pore pressure is not finite at grid cell (row {idx[0]}, column {idx[1]}) "
                f"at step {model.steps}; likely cause: time step too large for the grain "
                "contacts, which feeds NaN porosity to the fluid",
                model,
                idx,
            )
        bound = self.pressure_bound
        if bound is not None:
            peak = float(np.abs(P).max())
            if peak > bound:
                idx = np.unravel_index(int(np.abs(P).argmax()), P.shape)
                _pressure_failure(
                    f"|P| = {peak:.3e} Pa at grid cell (row {idx[0]}, column {idx[1]}) exceeds "
                    f"the physical bound {bound:.3e} Pa at step {model.steps}; likely cause: "
                    "time step too large or a porosity collapse (grains overlapping)",
                    model,
                    idx,
                )

    def describe(self) -> dict:
        out = asdict(self.params)
        out["bottom"] = {"type": type(self.params.bottom).__name__, **asdict(self.params.bottom)}
        out["top"] = {"type": type(self.params.top).__name__, **asdict(self.params.top)}
        out["grid"] = {"nx": self.field.nx, "ny": self.field.ny, "dx": self.field.dx}
        out["substeps_used"] = int(self.field.iparams[fl.IP_SUBSTEPS])
        out["substeps_fallbacks"] = int(self.fallbacks)
        return out

    def get_state(self) -> dict:
        out = self.field.get_state()
        # the time step the automatic sub-steps were chosen for (nan: not chosen yet)
        out["auto_dt"] = np.nan if self._auto_dt is None else float(self._auto_dt)
        return out

    def set_state(self, state: dict) -> None:
        self.field.set_state(state)  # (its iparams carry the sub-steps in use)
        dt = float(state["auto_dt"])
        self._auto_dt = None if not np.isfinite(dt) else dt


def _pressure_failure(message: str, model, idx) -> None:
    """Raise the instability of a pressure check at grid cell ``idx`` (row, column)."""
    from .errors import InstabilityError

    raise InstabilityError(
        message, step=model.steps, cell=(int(idx[0]), int(idx[1])), cause="pressure"
    )
