"""`FluidField`: the orchestration layer of the pore fluid (arrays, packing, calls).

It owns the fluid state — pressure P (ny, nx) [Pa], porosity Φ (ny, nx) [-], Φ at the last
solve, the clock, the cached ∇P/(1−Φ), the reference positions and held forces of the
sub-steps — and the scratch of a solve (:mod:`poregrain.fluid.layout`); packs a `PoreFluid`
into the ``iparams``/``rparams`` arrays, and calls `fluid_init` / `fluid_step`
(:mod:`poregrain.fluid.step`). The drivers of :mod:`poregrain.stepping` call `fluid_step`
from their compiled loops with the `FluidArrays` that `FluidField.arrays` returns.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from poregrain.fluid import layout as K
from poregrain.fluid.boundary_conditions import Drained, PartiallyDrained, Undrained
from poregrain.fluid.pore_fluid import PoreFluid
from poregrain.fluid.pressure import stored_energy
from poregrain.fluid.step import fluid_init, fluid_step, refresh_gradient

#: the fluid audit's running sums: time-series name and clock slot
AUDIT_SLOTS = (
    ("work_fluid_forcing", K.C_E_FORCING),
    ("work_fluid_storage", K.C_E_STORAGE),
    ("dissipation_darcy", K.C_E_DARCY),
    ("work_fluid_boundary", K.C_E_BOUNDARY),
    ("work_fluid_cavitation", K.C_E_CAVITATION),
    ("work_fluid_walls", K.C_E_WALLS),
)


@dataclass
class FluidState:
    """The pore fluid's state (what a checkpoint keeps; the rest of the work array is the
    scratch of one solve).

    Args:
        pressure: (ny, nx) excess pore pressure P [Pa].
        porosity: (ny, nx) Φ [-] at the last solve; ``porosity_prev`` the one before.
        clock: (`layout.N_CLOCK`,) sub-step counter, elapsed time [s], mean dΦ/dt [1/s],
            solves, the walls' fluid forces at the last solve [N] and their change per step.
        gradient: (2, ny, nx) the cached g = ∇P/(1−Φ) [Pa/m] (a view into the work array).
        solid: (ny, nx) free-grain solid fraction of the last solve [-] (a view).
        vapour: (ny, nx) vapour of the cavitation floor, a fraction of the pore volume [-]
            (a view; 0 without a floor).
        reference: (N, 2) grain positions at the last solve [m] (sub-steps).
        held: (2, N, 2) each grain's fluid force at the last solve and its change per
            grain step [N] (sub-steps).
    """

    pressure: np.ndarray
    porosity: np.ndarray
    porosity_prev: np.ndarray
    clock: np.ndarray
    gradient: np.ndarray
    solid: np.ndarray
    vapour: np.ndarray
    reference: np.ndarray
    held: np.ndarray


def _bc_code(bc, viscosity: float) -> tuple[int, float, float]:
    """(type code, reservoir pressure [Pa], conductance k_b/(ηδ) [m/(Pa s)])."""
    if isinstance(bc, Drained):
        return K.BC_DRAINED, bc.pressure, 0.0
    if isinstance(bc, Undrained):
        return K.BC_UNDRAINED, 0.0, 0.0
    if isinstance(bc, PartiallyDrained):
        return K.BC_PARTIAL, bc.pressure, bc.conductance(viscosity)
    raise TypeError(f"unknown boundary condition {bc!r}")


def pack_parameters(fluid: PoreFluid, nx: int, ny: int) -> tuple[np.ndarray, np.ndarray]:
    """Pack a `PoreFluid` into (iparams int64, rparams float64) for the kernels.

    iparams: [nx, ny, bc_bottom, bc_top, forcing, mode, substeps, hold, use_floor, use_cap,
    coupling] (codes ``kernels.BC_*``, ``FORCING_*``, ``MODE_*``, ``COUPLING_*``; hold = 0).
    rparams: [β [1/Pa], η [Pa s], k_c [m²], k_floor [m²], k_cap [m²], P_b bottom [Pa],
    k_b/(ηδ) bottom [m/(Pa s)], P_b top [Pa], k_b/(ηδ) top [m/(Pa s)], cavitation floor [Pa]
    (None → NaN)]. This is the one path from `PoreFluid` to the kernels: every slot of
    ``layout.IP_*``/``RP_*`` is set here (the arrays start as -1 and NaN, so a slot left
    unset shows; ``tests/fluid/test_field.py`` checks none is).
    """
    ip = np.full(K.N_IPARAMS, -1, dtype=np.int64)
    rp = np.full(K.N_RPARAMS, np.nan, dtype=np.float64)
    bcb, pbb, cb = _bc_code(fluid.bottom, fluid.viscosity)
    bct, pbt, ct = _bc_code(fluid.top, fluid.viscosity)
    ip[K.IP_NX] = nx
    ip[K.IP_NY] = ny
    ip[K.IP_BC_BOTTOM] = bcb
    ip[K.IP_BC_TOP] = bct
    ip[K.IP_FORCING] = (
        K.FORCING_POROSITY_RATE
        if fluid.forcing == "porosity_rate"
        else K.FORCING_VELOCITY_DIVERGENCE
    )
    ip[K.IP_MODE] = K.MODE_COUPLED if fluid.mode == "coupled" else K.MODE_PRESCRIBED
    ip[K.IP_SUBSTEPS] = max(fluid.substeps, 1)  # 0 (automatic) is resolved by the model
    ip[K.IP_HOLD] = 0
    ip[K.IP_USE_FLOOR] = fluid.permeability_floor is not None
    ip[K.IP_USE_CAP] = fluid.permeability_cap is not None
    ip[K.IP_COUPLING] = K.COUPLING_ADJOINT if fluid.grain_force == "adjoint" else K.COUPLING_CENTRAL
    rp[K.RP_BETA] = fluid.compressibility
    rp[K.RP_ETA] = fluid.viscosity
    rp[K.RP_KC] = fluid.permeability_prefactor
    rp[K.RP_K_FLOOR] = fluid.permeability_floor or 0.0
    rp[K.RP_K_CAP] = fluid.permeability_cap or 0.0
    rp[K.RP_PB_BOTTOM] = pbb
    rp[K.RP_COND_BOTTOM] = cb
    rp[K.RP_PB_TOP] = pbt
    rp[K.RP_COND_TOP] = ct
    cavitation = fluid.cavitation_pressure
    rp[K.RP_CAVITATION] = np.nan if cavitation is None else float(cavitation)
    return ip, rp


def grid_shape(fluid: PoreFluid, Lx: float, height: float, mean_diameter: float) -> tuple[int, int]:
    """(nx, ny) for spacing ``grid_spacing × mean_diameter``: nx >= 3 (cyclic solve),
    ny >= 4 (rows 0 and ny−1 on the walls; with ny = 3 the single interior row's central
    difference would cancel the wall-adjacent gradient, breaking the P·Lx·h force balance)."""
    spacing = fluid.grid_spacing * mean_diameter
    nx = max(3, int(round(Lx / spacing)))
    ny = max(4, int(round(height / spacing)) + 1)
    return nx, ny


class FluidField:
    """Pore-pressure field on a grid that spans the layer between the walls.

    Args:
        fluid: the `PoreFluid` parameters.
        Lx: periodic length of the box [m].
        y_bottom, y_top: initial wall lines [m] (the grid then follows ``y_top``).
        mean_diameter: mean grain diameter d [m] (grid spacing = ``fluid.grid_spacing·d``).

    >>> f = FluidField(PoreFluid(), Lx=0.024, y_bottom=0.0, y_top=0.034, mean_diameter=1e-3)
    >>> f.pressure.shape
    (18, 12)
    """

    def __init__(self, fluid: PoreFluid, Lx, y_bottom, y_top, mean_diameter):
        if not (Lx > 0 and y_top > y_bottom and mean_diameter > 0):
            raise ValueError(
                f"FluidField: need Lx > 0, y_top > y_bottom, mean_diameter > 0 [m]; got "
                f"Lx={Lx}, y_bottom={y_bottom}, y_top={y_top}, mean_diameter={mean_diameter}"
            )
        self.fluid = fluid
        self.Lx = float(Lx)
        self.y_bottom = float(y_bottom)
        self.y_top = float(y_top)
        self.nx, self.ny = grid_shape(fluid, self.Lx, self.y_top - self.y_bottom, mean_diameter)
        self.iparams, self.rparams = pack_parameters(fluid, self.nx, self.ny)
        shape = (self.ny, self.nx)
        self.pressure = np.zeros(shape)
        self.porosity = np.ones(shape)
        self.porosity_prev = np.ones(shape)
        #: the fluid's scalar state (``layout.C_*``: sub-step clock, solves, wall forces)
        self.clock = np.zeros(K.N_CLOCK)
        #: node blocks (the cached ∇P/(1−Φ) and solid fraction: state) and solve scratch
        self.work = np.zeros(K.work_size(self.nx, self.ny))
        n = self.nx * self.ny
        #: the state, by name (`FluidState`; ``pressure``, ``clock``… are the same arrays)
        self.state = FluidState(
            self.pressure,
            self.porosity,
            self.porosity_prev,
            self.clock,
            self.work[K.B_GX * n : (K.B_GY + 1) * n].reshape((2, self.ny, self.nx)),
            self.work[K.B_SOLID * n : (K.B_SOLID + 1) * n].reshape((self.ny, self.nx)),
            self.work[K.B_VAPOUR * n : (K.B_VAPOUR + 1) * n].reshape((self.ny, self.nx)),
            np.zeros((0, 2)),  # set by `initialize`
            np.zeros((2, 0, 2)),
        )
        self._force = None
        self.thickness = 1.0  #: h [m] of the adjoint force's face fields (`initialize`)

    @property
    def reference(self) -> np.ndarray:
        """Grain positions at the last solve (N, 2) [m]: with sub-steps, u_s is the mean
        velocity since then."""
        return self.state.reference

    @reference.setter
    def reference(self, value: np.ndarray) -> None:
        self.state.reference = value

    @property
    def held(self) -> np.ndarray:
        """(2, N, 2): each grain's fluid force at the last solve and its change per grain
        step [N] (sub-stepping extrapolates the forces between solves)."""
        return self.state.held

    @held.setter
    def held(self, value: np.ndarray) -> None:
        self.state.held = value

    # ---------------------------------------------------------------- geometry
    @property
    def dx(self) -> float:
        """Horizontal spacing [m]."""
        return self.Lx / self.nx

    def dy(self, y_bottom=None, y_top=None) -> float:
        """Vertical spacing [m] for the given (default: last seen) wall lines."""
        yb = self.y_bottom if y_bottom is None else y_bottom
        yt = self.y_top if y_top is None else y_top
        return (yt - yb) / (self.ny - 1)

    def grid_x(self) -> np.ndarray:
        """Node x positions (nx,) [m]."""
        return np.arange(self.nx) * self.dx

    def grid_y(self, y_bottom=None, y_top=None) -> np.ndarray:
        """Node y positions (ny,) [m]; rows 0 and ny−1 on the wall lines."""
        yb = self.y_bottom if y_bottom is None else y_bottom
        yt = self.y_top if y_top is None else y_top
        return np.linspace(yb, yt, self.ny)

    # ---------------------------------------------------------------- kernel interface
    def arrays(self, thickness: float = 0.0) -> K.FluidArrays:
        """The `FluidArrays` the drivers and `fluid_step` read (h = ``thickness`` [m])."""
        return K.FluidArrays(self.pressure, self.porosity, self.porosity_prev, self.clock,
                             self.work, self.iparams, self.rparams, self.reference, self.held,
                             float(thickness))  # fmt: skip

    def stored_energy(self, thickness: float) -> float:
        """The fluid's stored compression energy ½ Σ βΦP² V [J] now (Φ of the last solve,
        the cells of the last seen wall lines; h = ``thickness`` [m])."""
        n = self.nx * self.ny
        return float(
            stored_energy(self.pressure.reshape(n), self.porosity.reshape(n), self.nx,
                          self.ny, self.dx, self.dy(), self.rparams[K.RP_BETA],
                          float(thickness))
        )  # fmt: skip

    def start_audit(self, thickness: float) -> None:
        """Start the fluid side of the energy audit here: the running sums (``C_E_*``) from
        zero, the stored energy now as their reference."""
        self.clock[K.C_AUDIT : K.C_AUDIT_END] = 0.0
        self.clock[K.C_AUDIT] = 1.0
        self.clock[K.C_E_F0] = self.clock[K.C_E_LAST] = self.stored_energy(thickness)

    def audit_terms(self, thickness: float) -> dict[str, float]:
        """The fluid side of the energy audit since it started [J] (docs/physics.md)."""
        c = self.clock
        stored = self.stored_energy(thickness)
        inflow = c[K.C_E_FORCING] + c[K.C_E_STORAGE] + c[K.C_E_BOUNDARY] + c[K.C_E_CAVITATION]
        out = {"energy_fluid": stored}
        out.update((name, float(c[slot])) for name, slot in AUDIT_SLOTS)
        out["energy_fluid_residual"] = float(stored - c[K.C_E_F0] - inflow + c[K.C_E_DARCY])
        return out

    def initialize(self, position, radius, n_free, n_bottom, y_bottom=None, y_top=None,
                   thickness: float = 1.0):  # fmt: skip
        """Compute Φ from the grains and set Φ_prev = Φ (calls `kernels.fluid_init`); the
        grain positions become the reference of the first sub-step interval. ``thickness``:
        the out-of-plane thickness h [m] (scales the adjoint force's face fields)."""
        self.thickness = float(thickness)
        self.reference = np.array(position, dtype=np.float64, order="C", copy=True)
        self.held = np.zeros((2, len(self.reference), 2))
        if y_bottom is not None:
            self.y_bottom = float(y_bottom)
        if y_top is not None:
            self.y_top = float(y_top)
        fluid_init(
            self.pressure,
            self.porosity,
            self.porosity_prev,
            self.clock,
            self.work,
            self.iparams,
            self.rparams,
            np.ascontiguousarray(position, dtype=np.float64),
            np.ascontiguousarray(radius, dtype=np.float64),
            int(n_free),
            int(n_bottom),
            self.Lx,
            self.y_bottom,
            self.y_top,
            self.thickness,
        )

    def step(
        self,
        position,
        velocity,
        radius,
        volume,
        n_free,
        n_bottom,
        y_bottom,
        y_top,
        thickness,
        dt,
        force_out=None,
        prescribed=False,
    ):
        """One grain step of the fluid (calls `kernels.fluid_step`).

        Args:
            position, velocity: (N, 2) [m], [m/s]; radius, volume: (N,) [m], [m³].
            n_free, n_bottom: grain block sizes (docs/architecture.md).
            y_bottom, y_top: current wall lines [m]; thickness: h [m]; dt: grain step [s].
            force_out: optional (N, 2) output [N]; allocated if None.
            prescribed: if True, run this step in prescribed (infinitely stiff) mode.

        Returns:
            (force_out (N, 2) [N], f_bottom_y [N], f_top_y [N]).
        """
        n = len(radius)
        if force_out is None:
            if self._force is None or self._force.shape[0] != n:
                self._force = np.zeros((n, 2))
            force_out = self._force
        self.y_bottom = float(y_bottom)
        self.y_top = float(y_top)
        ip = self.iparams
        if prescribed and ip[K.IP_MODE] != K.MODE_PRESCRIBED:
            ip = ip.copy()
            ip[K.IP_MODE] = K.MODE_PRESCRIBED
        self._reference_for(position)
        arrays = self.arrays(thickness)._replace(fip=ip)
        fb, ft = fluid_step(arrays, position, velocity, radius, volume, int(n_free), int(n_bottom),
                            self.Lx, self.y_bottom, self.y_top, float(dt), force_out)  # fmt: skip
        return force_out, fb, ft

    def _reference_for(self, position) -> np.ndarray:
        if self.reference.shape != np.shape(position):
            self.reference = np.array(position, dtype=np.float64, order="C", copy=True)
            self.held = np.zeros((2, len(self.reference), 2))
        return self.reference

    # ---------------------------------------------------------------- imposed pressure
    def set_uniform_pressure(self, pressure: float, hold: bool = True):
        """Set P = ``pressure`` [Pa] inside; drained wall rows at their P_b, other wall rows at
        ``pressure``. With ``hold`` (default) Eq. 15 is no longer solved: the field stays
        fixed (the effective-stress validation, section 3) until `release_pressure`."""
        self.pressure[:, :] = pressure
        if isinstance(self.fluid.bottom, Drained):
            self.pressure[0, :] = self.fluid.bottom.pressure
        if isinstance(self.fluid.top, Drained):
            self.pressure[-1, :] = self.fluid.top.pressure
        self.hold_pressure(hold)

    def hold_pressure(self, hold: bool = True):
        """Hold the current P fixed (True) or solve Eq. 15 again (False)."""
        self.iparams[K.IP_HOLD] = 1 if hold else 0
        refresh_gradient(
            self.pressure,
            self.work,
            self.iparams,
            self.Lx,
            self.y_bottom,
            self.y_top,
            self.thickness,
        )

    def release_pressure(self):
        """Solve Eq. 15 again after `set_uniform_pressure`."""
        self.hold_pressure(False)

    # ---------------------------------------------------------------- diagnostics, state
    def diagnostics(self) -> dict:
        """Mean/min/max P [Pa] (area-weighted mean; wall rows count half) and the mean dΦ/dt
        [1/s] over the last fluid solve interval."""
        w = np.ones(self.ny)
        w[0] = w[-1] = 0.5
        P = self.pressure
        return {
            "pressure_mean": float((w[:, None] * P).sum() / (self.nx * (self.ny - 1))),
            "pressure_min": float(P.min()),
            "pressure_max": float(P.max()),
            "porosity_mean": float((w[:, None] * self.porosity).sum() / (self.nx * (self.ny - 1))),
            "porosity_rate_mean": float(self.clock[K.C_MEAN_DPHIDT]),
        }

    def get_state(self) -> dict:
        """Copies of the fluid's state (not the scratch of a solve): everything a
        bit-identical restart needs."""
        n = self.nx * self.ny
        return {
            "pressure": self.pressure.copy(),
            "porosity": self.porosity.copy(),
            "porosity_prev": self.porosity_prev.copy(),
            "clock": self.clock.copy(),
            "blocks": np.stack([self.work[k * n : (k + 1) * n] for k in K.STATE_BLOCKS]),
            "reference": self.reference.copy(),
            "held": self.held.copy(),
            "iparams": self.iparams.copy(),
            "y_bottom": self.y_bottom,
            "y_top": self.y_top,
        }

    def set_state(self, state: dict):
        """Restore from `get_state` (in place: arrays handed out by `arrays` stay valid).
        Today's layout only: a checkpoint written by an older version is upgraded as it is
        read (:mod:`poregrain.write.upgrade`)."""
        for name, arr in (
            ("pressure", self.pressure),
            ("porosity", self.porosity),
            ("porosity_prev", self.porosity_prev),
            ("clock", self.clock),
            ("iparams", self.iparams),
        ):
            src = np.asarray(state[name])
            if src.shape != arr.shape:
                raise ValueError(f"FluidField.set_state: {name} shape {src.shape} != {arr.shape}")
            arr[...] = src
        blocks = np.asarray(state["blocks"])
        n = self.nx * self.ny
        if blocks.shape != (len(K.STATE_BLOCKS), n):
            raise ValueError(f"FluidField.set_state: blocks shape {blocks.shape}")
        for row, k in enumerate(K.STATE_BLOCKS):
            self.work[k * n : (k + 1) * n] = blocks[row]
        self.reference = np.array(state["reference"], dtype=np.float64, order="C")
        self.held = np.array(state["held"], dtype=np.float64, order="C")
        self.y_bottom = float(state["y_bottom"])
        self.y_top = float(state["y_top"])


def prescribed_motion(
    field: FluidField,
    motion: Callable[[float], tuple],
    radius,
    volume,
    n_free: int,
    n_bottom: int,
    thickness: float,
    dt: float,
    n_steps: int,
    y_bottom: float = None,
    callback: Callable[[int, float, FluidField], None] | None = None,
) -> dict:
    """Advance the fluid alone under prescribed grain motion (infinitely stiff grains,
    Goren et al. 2010): no force goes back to the grains.

    Args:
        field: the `FluidField` (its state is advanced in place).
        motion: ``motion(t) -> (position (N, 2) [m], velocity (N, 2) [m/s], y_top [m])``.
        radius, volume: (N,) [m], [m³]; n_free, n_bottom: block sizes; thickness: h [m].
        dt: step [s]; n_steps: number of steps.
        y_bottom: bottom wall line [m] (default: the field's).
        callback: optional ``callback(step, t, field)`` after each step.

    Returns:
        dict of time series: ``time`` [s], ``pressure_mean``/``min``/``max`` [Pa],
        ``porosity_mean`` [-].
    """
    yb = field.y_bottom if y_bottom is None else y_bottom
    radius = np.ascontiguousarray(radius, dtype=np.float64)
    volume = np.ascontiguousarray(volume, dtype=np.float64)
    pos, vel, yt = motion(0.0)
    field.initialize(pos, radius, n_free, n_bottom, yb, yt, thickness)
    out = {k: np.zeros(n_steps) for k in ("time", "pressure_mean", "pressure_min",
                                           "pressure_max", "porosity_mean")}  # fmt: skip
    force = np.zeros((len(radius), 2))
    for s in range(n_steps):
        t = (s + 1) * dt
        pos, vel, yt = motion(t)
        field.step(
            np.ascontiguousarray(pos, dtype=np.float64),
            np.ascontiguousarray(vel, dtype=np.float64),
            radius, volume, n_free, n_bottom, yb, yt, thickness, dt, force, prescribed=True,
        )  # fmt: skip
        d = field.diagnostics()
        out["time"][s] = t
        for k in ("pressure_mean", "pressure_min", "pressure_max", "porosity_mean"):
            out[k][s] = d[k]
        if callback is not None:
            callback(s, t, field)
    return out
