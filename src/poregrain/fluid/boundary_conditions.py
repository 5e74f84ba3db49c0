"""Boundary conditions for the pore pressure at the two wall lines.

All three are limits of one Robin condition (Goren et al. 2011, Eq. 27's boundary layer):
fluid leaves the layer through a thin boundary layer of permeability ``k_b`` [m²] and
thickness ``delta`` [m] into a reservoir held at ``pressure`` ``P_b`` [Pa], with Darcy flux

.. math::

    q = \\frac{k_b}{\\eta} \\, \\frac{P_{wall} - P_b}{\\delta}
    \\quad [\\mathrm{m/s}],

positive out of the layer. ``Drained`` is the limit ``k_b/δ → ∞`` (``P_wall = P_b``),
``Undrained`` the limit ``k_b → 0`` (zero flux, the wall is an impermeable piston).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


def _check_finite(name: str, value: float, unit: str) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} = {value}: must be finite [{unit}]")
    return value


def _check_positive(name: str, value: float, unit: str) -> float:
    value = _check_finite(name, value, unit)
    if not value > 0.0:
        raise ValueError(f"{name} = {value:g}: must be > 0 [{unit}]")
    return value


@dataclass(frozen=True)
class Drained:
    """Drained wall: the pore pressure on the wall row is held at the reservoir pressure.

    Args:
        pressure: reservoir (excess) pressure ``P_b`` [Pa], default 0.

    >>> Drained().pressure
    0.0
    """

    pressure: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "pressure", _check_finite("Drained.pressure", self.pressure, "Pa"))


@dataclass(frozen=True)
class Undrained:
    """Undrained wall: zero fluid flux through the wall (an impermeable piston).

    >>> Undrained()
    Undrained()
    """


@dataclass(frozen=True)
class PartiallyDrained:
    """Partially drained wall: Robin condition through a boundary layer (Eq. 27).

    Args:
        permeability: boundary-layer permeability ``k_b`` [m²], > 0.
        thickness: boundary-layer thickness ``δ`` [m], > 0.
        pressure: reservoir (excess) pressure ``P_b`` [Pa], default 0.

    The flux out of the layer is ``q = (k_b/η)(P_wall − P_b)/δ`` [m/s].

    >>> PartiallyDrained(permeability=1e-14, thickness=1e-3).conductance(1e-3)
    1e-08
    """

    permeability: float
    thickness: float
    pressure: float = 0.0

    def __post_init__(self):
        object.__setattr__(
            self,
            "permeability",
            _check_positive("PartiallyDrained.permeability", self.permeability, "m²"),
        )
        object.__setattr__(
            self,
            "thickness",
            _check_positive("PartiallyDrained.thickness", self.thickness, "m"),
        )
        object.__setattr__(
            self, "pressure", _check_finite("PartiallyDrained.pressure", self.pressure, "Pa")
        )

    def conductance(self, viscosity: float) -> float:
        """Boundary-layer conductance ``k_b/(η δ)`` [m/(Pa s)] for viscosity η [Pa s]."""
        return self.permeability / (viscosity * self.thickness)


BoundaryCondition = Drained | Undrained | PartiallyDrained
