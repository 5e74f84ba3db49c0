"""Rigid rough shear walls (Goren et al. 2011, section 5, Fig. 7; model.md §4)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..checks import require, require_choice

TOP_MODES = {"stress": 0, "fixed": 1, "compact": 2}


@dataclass(frozen=True)
class ShearWalls:
    """Bottom wall fixed; top wall under constant normal stress with imposed shear velocity.

    Both walls are rows of half grains glued along their centre lines. The top wall moves
    along x at ``shear_velocity``; along y it obeys ``M ÿ = F_contacts + F_fluid − σ_n L_x h``.

    Args:
        normal_stress: σ_n [Pa], the load on the top wall (initial effective stress).
        shear_velocity: V_sh [m/s] imposed on the top wall along +x.
        wall_mass: top-wall mass M [kg]; ``None`` takes the mass of its grains as full
            spheres (about 24 grain masses for the paper's layers), which is stated in every
            run's summary.
        top: ``"stress"`` (force balance, the default), ``"fixed"`` (no vertical motion, as in
            the sedimentation/fluidization tests) or ``"compact"`` (force balance with the
            wall speed capped, used while preparing a packing).
        max_compaction_speed: speed cap of the ``"compact"`` mode [m/s].
    """

    normal_stress: float = 2.4e6
    shear_velocity: float = 0.76
    wall_mass: float | None = None
    top: str = "stress"
    max_compaction_speed: float = 2.0

    def __post_init__(self) -> None:
        require("walls.normal_stress", self.normal_stress, self.normal_stress >= 0, ">= 0 [Pa]")
        require(
            "walls.shear_velocity",
            self.shear_velocity,
            math.isfinite(self.shear_velocity),
            "a finite number [m/s]",
        )
        if self.wall_mass is not None:
            require("walls.wall_mass", self.wall_mass, self.wall_mass > 0, "> 0 [kg] or None")
        require_choice("walls.top", self.top, tuple(TOP_MODES))
        require(
            "walls.max_compaction_speed",
            self.max_compaction_speed,
            self.max_compaction_speed > 0,
            "> 0 [m/s]",
        )

    @property
    def top_code(self) -> int:
        return TOP_MODES[self.top]
