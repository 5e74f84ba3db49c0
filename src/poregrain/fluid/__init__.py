"""Pore fluid: Eq. 15/18 by implicit ADI sweeps, Carman–Kozeny Eq. 24, grain↔grid coupling
Eqs. 19–23 and the Eq. 8 fluid force (Goren et al. 2011)."""

from poregrain.fluid.boundary_conditions import Drained, PartiallyDrained, Undrained
from poregrain.fluid.field import FluidField, pack_parameters, prescribed_motion
from poregrain.fluid.pore_fluid import PoreFluid

__all__ = [
    "Drained",
    "FluidField",
    "PartiallyDrained",
    "PoreFluid",
    "Undrained",
    "pack_parameters",
    "prescribed_motion",
]
