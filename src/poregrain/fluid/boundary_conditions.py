"""Boundary conditions for the pore pressure at the two wall lines.

All three are limits of one Robin condition (Goren et al. 2011, Eq. 27's boundary layer):
fluid leaves the layer through a thin boundary layer of permeability ``k_b`` [m²] and
thickness ``delta`` [m] into a reservoir held at ``pressure`` ``P_b`` [Pa], with Darcy flux

.. math::

    q = \\frac{k_b}{\\eta} \\, \\frac{P_{wall} - P_b}{\\delta}
    \\quad [\\mathrm{m/s}],

positive out of the layer. ``Drained`` is the limit ``k_b/δ → ∞`` (``P_wall = P_b``),
``Undrained`` the limit ``k_b → 0`` (zero flux, the wall is an impermeable piston).

Each class names its configuration ``kind`` (``[fluid.bottom] kind = "partially_drained"``)
and declares its keywords once, with unit, doc and range (:func:`poregrain.parameters.parameter`);
the configuration's ``[fluid.bottom]``/``[fluid.top]`` sub-tables are built from them
(:data:`BOUNDARY_KINDS`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from poregrain.parameters import parameter, validate_parameters

_PRESSURE_DOC = "reservoir (excess) pressure P_b beyond the wall"


@dataclass(frozen=True)
class Drained:
    """Drained wall: the pore pressure on the wall row is held at the reservoir pressure.

    Args:
        pressure: reservoir (excess) pressure ``P_b`` [Pa], default 0.

    >>> Drained().pressure
    0.0
    """

    kind: ClassVar[str] = "drained"

    pressure: float = parameter(0.0, unit="Pa", doc=_PRESSURE_DOC)

    def __post_init__(self):
        validate_parameters(self, "Drained")


@dataclass(frozen=True)
class Undrained:
    """Undrained wall: zero fluid flux through the wall (an impermeable piston).

    >>> Undrained()
    Undrained()
    """

    kind: ClassVar[str] = "undrained"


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

    kind: ClassVar[str] = "partially_drained"

    permeability: float = parameter(
        unit="m²",
        doc="permeability k_b of the boundary layer",
        minimum=0.0,
        exclusive_minimum=True,
        type=float,
    )
    thickness: float = parameter(
        unit="m",
        doc="thickness δ of the boundary layer",
        minimum=0.0,
        exclusive_minimum=True,
        type=float,
    )
    pressure: float = parameter(0.0, unit="Pa", doc=_PRESSURE_DOC)

    def __post_init__(self):
        validate_parameters(self, "PartiallyDrained")

    def conductance(self, viscosity: float) -> float:
        """Boundary-layer conductance ``k_b/(η δ)`` [m/(Pa s)] for viscosity η [Pa s]."""
        return self.permeability / (viscosity * self.thickness)


BoundaryCondition = Drained | Undrained | PartiallyDrained

#: The boundary conditions by configuration ``kind``, in documentation order.
BOUNDARY_KINDS: dict[str, type] = {c.kind: c for c in (Drained, Undrained, PartiallyDrained)}
