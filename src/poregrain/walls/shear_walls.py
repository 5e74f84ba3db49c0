"""Rigid rough shear walls (Goren et al. 2011, section 5, Fig. 7; model.md §4)."""

from __future__ import annotations

from dataclasses import dataclass

from ..parameters import parameter, validate_parameters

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

    The keywords are declared once below with unit, doc and range; the configuration's
    ``[walls]`` table is built from those marked as configuration keys (``top`` and
    ``max_compaction_speed`` are for the preparation and the validation setups only).
    """

    normal_stress: float = parameter(
        2.4e6, unit="Pa", doc="normal stress σ_n on the top wall", minimum=0.0
    )
    shear_velocity: float = parameter(
        0.76, unit="m/s", doc="shear velocity V_sh of the top wall along +x"
    )
    wall_mass: float | None = parameter(
        None, unit="kg", doc="top wall mass", minimum=0.0, exclusive_minimum=True, off=0.0,
        note="0 = mass of its grains",
    )  # fmt: skip
    top: str = parameter(
        "stress", doc="vertical motion of the top wall", choices=tuple(TOP_MODES), config=False
    )
    max_compaction_speed: float = parameter(
        2.0,
        unit="m/s",
        doc='speed cap of the "compact" mode',
        minimum=0.0,
        exclusive_minimum=True,
        config=False,
    )

    def __post_init__(self) -> None:
        validate_parameters(self, "walls")

    @property
    def top_code(self) -> int:
        return TOP_MODES[self.top]
