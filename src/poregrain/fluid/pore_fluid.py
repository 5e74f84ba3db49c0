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
from dataclasses import dataclass, field

from poregrain.fluid.boundary_conditions import (
    BoundaryCondition,
    Drained,
    PartiallyDrained,
    Undrained,
)

FORCINGS = ("porosity_rate", "velocity_divergence")
MODES = ("coupled", "prescribed")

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


def _positive(name: str, value, unit: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"fluid.{name} = {value!r}: must be a number > 0 [{unit}]") from None
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"fluid.{name} = {value:g}: must be > 0 [{unit}]")
    return v


@dataclass(frozen=True)
class PoreFluid:
    """Pore-fluid parameters (validated at construction; SI units).

    Args:
        compressibility: fluid compressibility β [1/Pa], default 4.5e-10 (water).
        viscosity: dynamic viscosity η [Pa s], default 1e-3.
        density: fluid density ρ_f [kg/m³], default 1000 (used by the grain engine for
            buoyancy; P is the excess over hydrostatic pressure).
        permeability_prefactor: Carman–Kozeny prefactor k_c [m²] of Eq. 24, default 4.6e-11
            (k = 1.97e-10 m² at Φ = 0.2).
        grid_spacing: target fluid grid spacing [mean grain diameters], default 2.0.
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
    ValueError: fluid.compressibility = -1: must be > 0 [1/Pa]
    """

    compressibility: float = 4.5e-10
    viscosity: float = 1e-3
    density: float = 1000.0
    permeability_prefactor: float = 4.6e-11
    grid_spacing: float = 2.0
    bottom: BoundaryCondition = field(default_factory=Drained)
    top: BoundaryCondition = field(default_factory=Drained)
    permeability_floor: float | None = None
    permeability_cap: float | None = None
    forcing: str = "velocity_divergence"
    mode: str = "coupled"
    substeps: int = 1

    def __post_init__(self):
        for name, unit in (
            ("compressibility", "1/Pa"),
            ("viscosity", "Pa s"),
            ("density", "kg/m³"),
            ("permeability_prefactor", "m²"),
            ("grid_spacing", "mean grain diameters"),
        ):
            object.__setattr__(self, name, _positive(name, getattr(self, name), unit))
        for name in ("bottom", "top"):
            bc = getattr(self, name)
            if not isinstance(bc, Drained | Undrained | PartiallyDrained):
                raise ValueError(
                    f"fluid.{name} = {bc!r}: must be Drained(), Undrained() or "
                    "PartiallyDrained(permeability, thickness, pressure)"
                )
        for name in ("permeability_floor", "permeability_cap"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, _positive(name, v, "m²"))
        if (
            self.permeability_floor is not None
            and self.permeability_cap is not None
            and self.permeability_floor > self.permeability_cap
        ):
            raise ValueError(
                f"fluid.permeability_floor = {self.permeability_floor:g}: must be <= "
                f"fluid.permeability_cap = {self.permeability_cap:g} [m²]"
            )
        if self.forcing not in FORCINGS:
            raise ValueError(f"fluid.forcing = {self.forcing!r}: must be one of {FORCINGS}")
        if self.mode not in MODES:
            raise ValueError(f"fluid.mode = {self.mode!r}: must be one of {MODES}")
        if (
            isinstance(self.substeps, bool)
            or not isinstance(self.substeps, int | float)
            or self.substeps != int(self.substeps)
            or self.substeps < 0
        ):
            raise ValueError(
                f"fluid.substeps = {self.substeps!r}: must be an integer >= 1, or 0 = automatic [-]"
            )
        object.__setattr__(self, "substeps", int(self.substeps))

    def permeability(self, porosity: float) -> float:
        """Carman–Kozeny permeability k(Φ) [m²], Eq. 24, with the floor/cap applied."""
        phi = float(porosity)
        k = self.permeability_prefactor * (1.0 + 2.0 * phi) ** 3 / (1.0 - phi) ** 2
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
