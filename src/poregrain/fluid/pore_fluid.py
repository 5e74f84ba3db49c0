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
        substeps: solve the fluid every ``substeps`` grain steps [-], default 1 (the paper);
            with k > 1 the forcing uses the whole interval (mean velocity from the
            displacements) and the fluid forces are held between solves — cheaper, but it
            changes the coupled dynamics (docs/physics.md, "Sub-stepping the fluid").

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
            or self.substeps < 1
        ):
            raise ValueError(f"fluid.substeps = {self.substeps!r}: must be an integer >= 1 [-]")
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
