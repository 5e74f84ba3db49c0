"""`PoreFluid`: the immutable parameters of the pore-fluid model.

The pore pressure P [Pa] (excess over hydrostatic) obeys Goren et al. (2011), Eq. 15

.. math::

    \\frac{\\partial P}{\\partial t} = \\frac{1}{\\beta\\Phi\\eta}\\nabla\\cdot(k\\nabla P)
        - \\frac{1}{\\beta\\Phi}\\nabla\\cdot\\mathbf{u}_s ,

or its porosity-rate form, Eq. 18 (forcing ``(1/(βΦ(1−Φ))) ∂Φ/∂t``), with the
Carman–Kozeny permeability of Eq. 24, ``k = k_c (1+2Φ)³/(1−Φ)²``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from poregrain.errors import ConfigError
from poregrain.fluid.boundary_conditions import (
    BoundaryCondition,
    Drained,
    PartiallyDrained,
    Undrained,
)
from poregrain.fluid.laws import carman_kozeny
from poregrain.parameters import parameter, validate_parameters

FORCINGS = ("porosity_rate", "velocity_divergence")
MODES = ("coupled", "prescribed")
GRAIN_FORCES = ("central", "adjoint")

#: Automatic sub-stepping (``substeps = 0``): the largest k with k·ω_f·Δt <= this phase,
#: ω_f = 1/(h √(ρ_s β Φ(1−Φ))) the grid-scale frequency of grains on the fluid's spring
#: (h the smaller grid spacing). Measured (docs/physics.md, "Sub-stepping the fluid"): at
#: k·ω_f·Δt <= 0.6 a locally undrained layer's P̄ response to a kick stays within 2 % of the
#: k = 1 response (0.17 % at 0.30, 1.7 % at 0.60, 16 % at 0.75, unstable at 1.05).
AUTO_SUBSTEPS_PHASE = 0.6
#: ... and never more than this many grain steps per solve.
AUTO_SUBSTEPS_MAX = 8
#: The porosity of the criterion is the layer's, but at most this (denser is stiffer; a
#: dilute layer may compact later).
AUTO_SUBSTEPS_POROSITY = 0.2


def fluid_frequency(compressibility: float, grain_density: float, porosity: float,
                    spacing: float) -> float:  # fmt: skip
    """ω_f = 1/(h √(ρ_s β Φ(1−Φ))) [1/s]: the grid-scale angular frequency of grains held by
    the locally undrained pore fluid (h = ``spacing`` [m], the smaller grid spacing; Φ is
    capped at `AUTO_SUBSTEPS_POROSITY`).

    >>> f"{fluid_frequency(4.5e-10, 2640.0, 0.1773, 1.984e-3):.4g}"
    '1.211e+06'
    """
    phi = min(float(porosity), AUTO_SUBSTEPS_POROSITY)
    phi = max(phi, 1e-3)
    return 1.0 / (spacing * math.sqrt(grain_density * compressibility * phi * (1.0 - phi)))


def auto_substeps(compressibility: float, grain_density: float, porosity: float, spacing: float,
                  dt: float) -> int:  # fmt: skip
    """The number of grain steps per fluid solve chosen by ``substeps = 0``: the largest
    k <= `AUTO_SUBSTEPS_MAX` with k·ω_f·Δt <= `AUTO_SUBSTEPS_PHASE` (`fluid_frequency`),
    at least 1.

    >>> auto_substeps(4.5e-10, 2640.0, 0.1773, 1.984e-3, 1.234e-7)  # 24x36 layer, 2.4 MPa
    4
    >>> auto_substeps(4.5e-10, 2640.0, 0.1667, 1.984e-3, 8.409e-8)  # bench layer, 24 MPa
    5
    """
    w = fluid_frequency(compressibility, grain_density, porosity, spacing)
    phase = w * dt
    if not phase * AUTO_SUBSTEPS_MAX > AUTO_SUBSTEPS_PHASE:  # tiny (or zero) steps
        return AUTO_SUBSTEPS_MAX
    return max(1, min(AUTO_SUBSTEPS_MAX, int(AUTO_SUBSTEPS_PHASE / phase)))


@dataclass(frozen=True)
class PoreFluid:
    """Pore-fluid parameters (validated at construction; SI units).

    Every keyword is declared once below with its unit, doc and range
    (:func:`poregrain.parameters.parameter`): the constructor checks itself from that, and
    the configuration's ``[fluid]`` table, ``docs/config.md`` and ``--set fluid.<key>=…`` are
    built from it (a new keyword with its metadata needs no edit in ``config`` or ``runner``).

    Args:
        compressibility: fluid compressibility β [1/Pa], default 4.5e-10 (water).
        viscosity: dynamic viscosity η [Pa s], default 1e-3.
        density: fluid density ρ_f [kg/m³], default 1000 (used by the grain engine for
            buoyancy; P is the excess over hydrostatic pressure).
        permeability_prefactor: Carman–Kozeny prefactor k_c [m²] of Eq. 24, default 4.6e-11
            (k = 1.97e-10 m² at Φ = 0.2).
        grid_spacing: target fluid grid spacing [mean grain diameters], >= 1, default 2.0.
        bottom: boundary condition on the bottom wall row, default ``Drained()``.
        top: boundary condition on the top wall row, default ``Drained()``.
        permeability_floor: lower clip on k [m²], ``None`` = off.
        permeability_cap: upper clip on k [m²], ``None`` = off.
        forcing: ``"velocity_divergence"`` (Eq. 15 form, default: conserves fluid mass) or
            ``"porosity_rate"`` (Eq. 18 form; drops the advection of porosity, Eq. 17, so it
            creates or destroys fluid where grains rearrange or move through the grid —
            measured: a loose undrained layer that dilates yet pressurizes).
        mode: ``"coupled"`` (two-way, default) or ``"prescribed"`` (infinitely stiff
            grains: the fluid responds to the grain motion, no force back; Goren et al. 2010).
        grain_force: ``"central"`` (default: Eq. 8, −V ∇P/(1−Φ) from central differences
            on the nodes) or ``"adjoint"`` (the transpose of the staggered ∇·u_s deposit:
            the force's work equals the forcing's p dV work; docs/physics.md).
        substeps: solve the fluid every ``substeps`` grain steps [-]; default 1 = every step
            (the paper's scheme, the one the convergence study supports: docs/physics.md);
            0 = automatic (coupled mode: `auto_substeps` from the fluid's stiffness and the
            time step, at most 8, chosen by the model at its first step; prescribed mode, and
            a `FluidField` stepped on its own: 1) — measured on D12 at k = 5: μ_a mean
            +0.014 ± 0.005, Fig. 18 slope −0.021 ± 0.010 against k = 1. With k > 1 the
            forcing uses the whole interval (mean velocity from the displacements) and the
            fluid forces on grains and walls are extrapolated linearly from the last two
            solves (docs/physics.md, "Sub-stepping the fluid").

    >>> f"{PoreFluid().permeability(0.2):.4g}"  # Eq. 24 at Φ = 0.2 [m²]
    '1.972e-10'
    >>> PoreFluid(compressibility=-1)
    Traceback (most recent call last):
    ...
    poregrain.errors.ConfigError: fluid.compressibility = -1: must be > 0 [1/Pa]
    """

    compressibility: float = parameter(4.5e-10, unit="1/Pa", doc="fluid compressibility β",
                                       minimum=0.0, exclusive_minimum=True)  # fmt: skip
    viscosity: float = parameter(1e-3, unit="Pa s", doc="dynamic viscosity η", minimum=0.0,
                                 exclusive_minimum=True)  # fmt: skip
    density: float = parameter(1000.0, unit="kg/m³", doc="fluid density ρ_f", minimum=0.0,
                               exclusive_minimum=True)  # fmt: skip
    permeability_prefactor: float = parameter(
        4.6e-11,
        unit="m²",
        doc="Carman–Kozeny prefactor k_c (k = 4.2875 k_c at Φ = 0.2)",
        minimum=0.0,
        exclusive_minimum=True,
    )
    grid_spacing: float = parameter(
        2.0,
        unit="mean diameters",
        doc="fluid grid spacing (at least one grain per cell: the porosity and grain "
        "velocity of a cell are averages over the grains in it, Eqs. 19–23)",
        minimum=1.0,
    )
    bottom: BoundaryCondition = parameter(
        default_factory=Drained, doc="boundary condition on the bottom wall row"
    )
    top: BoundaryCondition = parameter(
        default_factory=Drained, doc="boundary condition on the top wall row"
    )
    permeability_floor: float | None = parameter(
        None, unit="m²", doc="lower clip of the permeability", minimum=0.0,
        exclusive_minimum=True, off=0.0, note="0 = off",
    )  # fmt: skip
    permeability_cap: float | None = parameter(
        None, unit="m²", doc="upper clip of the permeability", minimum=0.0,
        exclusive_minimum=True, off=0.0, note="0 = off",
    )  # fmt: skip
    forcing: str = parameter(
        "velocity_divergence",
        doc="source term: ∇·u_s (Eq. 15, conserves fluid mass) or ∂Φ/∂t/(1−Φ) (Eq. 18)",
        choices=FORCINGS,
    )
    mode: str = parameter(
        "coupled", doc="two-way coupling, or pressure from the grains only", choices=MODES
    )
    substeps: int = parameter(
        1,
        doc="solve the fluid every k grain steps (1 = every step, the paper's scheme and "
        "the default the convergence study supports; k > 1 extrapolates the forces "
        "between solves and shifted mean mu_a by +0.014 +- 0.005 at k = 5 on D12: "
        "docs/physics.md)",
        minimum=0,
        note="0 = automatic from the fluid's stiffness and dt, at most 8",
    )
    grain_force: str = parameter(
        "central",
        doc="the fluid force on the grains: central = -V grad P/(1-Phi) from central "
        "differences on the nodes, interpolated to the grain (Eq. 8, the paper's); adjoint = "
        "the transpose of the staggered grad.u_s deposit, so the force's work on the grains "
        "and walls equals the p dV work of the Eq. 15 forcing (energy-consistent coupling; "
        "needs forcing = velocity_divergence: docs/physics.md, 'The adjoint force')",
        choices=GRAIN_FORCES,
    )
    cavitation_pressure: float | None = parameter(
        None,
        unit="Pa",
        doc="cavitation floor: the lowest excess pore pressure the fluid can reach, "
        "-(hydrostatic - vapour pressure) at the layer's depth (about -rho_f g z: -1.96e6 Pa "
        "at 200 m); below it the pore water cavitates and P stays at the floor",
        maximum=0.0,
        exclusive_maximum=True,
        off=0.0,
        note="0 = off (the paper's model: no floor)",
    )

    def __post_init__(self):
        validate_parameters(self, "fluid")
        for name in ("bottom", "top"):
            bc = getattr(self, name)
            if not isinstance(bc, Drained | Undrained | PartiallyDrained):
                raise ConfigError(
                    f"fluid.{name} = {bc!r}: must be Drained(), Undrained() or "
                    "PartiallyDrained(permeability, thickness, pressure)",
                    f"fluid.{name}",
                    bc,
                )
        if self.grain_force == "adjoint" and self.forcing != "velocity_divergence":
            raise ConfigError(
                f"fluid.grain_force = 'adjoint' needs fluid.forcing = 'velocity_divergence' "
                f"(it is the adjoint of the Eq. 15 divergence), not {self.forcing!r}",
                "fluid.grain_force",
                self.grain_force,
            )
        if (
            self.permeability_floor is not None
            and self.permeability_cap is not None
            and self.permeability_floor > self.permeability_cap
        ):
            raise ConfigError(
                f"fluid.permeability_floor = {self.permeability_floor:g}: must be <= "
                f"fluid.permeability_cap = {self.permeability_cap:g} [m²]",
                "fluid.permeability_floor",
                self.permeability_floor,
            )

    def permeability(self, porosity: float) -> float:
        """Carman–Kozeny permeability k(Φ) [m²], Eq. 24, with the floor/cap applied."""
        phi = float(porosity)
        k = carman_kozeny.py_func(phi, self.permeability_prefactor)
        if self.permeability_floor is not None:
            k = max(k, self.permeability_floor)
        if self.permeability_cap is not None:
            k = min(k, self.permeability_cap)
        return k

    def diffusivity(self, porosity: float) -> float:
        """Hydraulic diffusivity D = k/(βηΦ) [m²/s] (section 4)."""
        return self.permeability(porosity) / (
            self.compressibility * self.viscosity * float(porosity)
        )
