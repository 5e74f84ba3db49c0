"""Hertz–Mindlin contact law with damping and Coulomb friction (Goren et al. 2011, Eqs. 4–7).

Readings of the paper made explicit (docs/physics.md):

* Eq. 5 prints ``sqrt(2E)``; only ``sqrt(2)·E`` gives newtons, so
  ``k̃_n = √2 E / (3(1−ν²)) · (R_ij ξ)^½`` and ``k̃_s = 2√2 E / ((2−ν)(1+ν)) · (R_ij ξ)^½``
  (Schäfer, Dippel & Wolf 1996).
* ``R_ij`` and ``m_ij`` are the paper's *harmonic means* ``2ab/(a+b)``; a wall grain counts as
  infinitely heavy, so against a wall ``m_ij = 2 m_i``.
* Damping ``γ`` (Eq. 4, default 0.8) has two readings: ``"natural"`` (default) takes γ in
  units of the contact's natural frequency, damping force ``γ √(k̃_n m_ij) ξ̇``; ``"literal"``
  takes γ in s⁻¹, force ``γ m_ij ξ̇`` — negligible at contact frequencies of ~10⁶ s⁻¹, so
  collisions are nearly elastic. The default is the one that dissipates; the restitution
  coefficient of each reading is measured in ``tests/grains/test_contact.py`` and in the docs.
* Eq. 7 as printed gives k̃_s/k̃_n = 6(1−ν)/(2−ν) ≈ 2.57; Mindlin's tangential stiffness
  8G*a (G* = G/(2(2−ν)) for like grains) against the same secant normal stiffness
  k̃_n = F_n/ξ gives 3(1−ν)/(2−ν) ≈ 1.29. ``tangential_stiffness = "paper"`` (default)
  or ``"mindlin"`` (docs/physics.md says what the choice changes).
* The normal force is clipped at zero (no attraction). Sliding caps ``|k̃_s Δs|`` at
  ``μ F_n`` and keeps the spring at the Coulomb limit.
* Rolling resistance (not in the paper; ``rolling_friction`` μ_r, default 0 = none): a
  torque ``−μ_r R* F_n sign(ω_i − ω_j)`` on grain i and its opposite on j, with the
  effective radius R* = R_i R_j/(R_i + R_j) — the constant-torque ("type A") stand-in of 2D
  DEM for the rolling stiffness of angular grains. It reverses with the relative spin: near
  ω_i = ω_j it flickers by μ_r R* F_n Δt/I per step instead of holding the spin at zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from ..parameters import parameter, validate_parameters

DAMPING_MODES = {"natural": 0, "literal": 1}

#: Readings of Eq. 7: ``"paper"`` as printed, k̃_s/k̃_n = 6(1−ν)/(2−ν) (2.57 at ν = 0.25);
#: ``"mindlin"``, Mindlin's k_t = 8G*a against the same secant k̃_n = F_n/ξ,
#: k̃_s/k̃_n = 3(1−ν)/(2−ν) (1.29), i.e. half the printed value.
TANGENTIAL_STIFFNESS = ("paper", "mindlin")


@dataclass(frozen=True)
class HertzMindlin:
    """Grain material and contact parameters.

    Args:
        young_modulus: E [Pa] (the paper calls it the grains' bulk modulus), default 8e10.
        poisson_ratio: ν [-], default 0.25.
        friction: surface friction coefficient μ [-], default 0.5.
        damping: γ of Eq. 4, default 0.8 (units set by ``damping_mode``).
        damping_mode: ``"natural"`` (γ in units of √(k̃_n/m_ij)) or ``"literal"`` (γ in s⁻¹).
        density: ρ_s [kg/m³], default 2640 (quartz).
        tangential_stiffness: reading of Eq. 7, ``"paper"`` (as printed, default) or
            ``"mindlin"`` (8G*a, half of it).
        rolling_friction: rolling resistance μ_r [-] (default 0: none): a torque
            −μ_r R* F_n sign(ω_i − ω_j) at every contact (`rolling_torque`).

    Example:
        >>> c = HertzMindlin()
        >>> round(c.tangential_prefactor / c.normal_prefactor, 4)
        2.5714
        >>> m = HertzMindlin(tangential_stiffness="mindlin")
        >>> round(m.tangential_prefactor / m.normal_prefactor, 4)
        1.2857
    """

    young_modulus: float = parameter(
        8e10, unit="Pa", doc="Young's modulus E", minimum=0.0, exclusive_minimum=True
    )
    poisson_ratio: float = parameter(
        0.25,
        doc="Poisson ratio ν",
        minimum=-1.0,
        maximum=0.5,
        exclusive_minimum=True,
        exclusive_maximum=True,
    )
    friction: float = parameter(0.5, doc="Coulomb friction coefficient μ", minimum=0.0)
    damping: float = parameter(
        0.8, doc="normal damping γ of Eq. 4 (units set by damping_mode)", minimum=0.0
    )
    damping_mode: str = parameter(
        "natural",
        doc='γ in units of √(k_n/m) ("natural") or in 1/s ("literal")',
        choices=tuple(DAMPING_MODES),
    )
    density: float = parameter(
        2640.0, unit="kg/m³", doc="grain density ρ_s", minimum=0.0, exclusive_minimum=True
    )
    tangential_stiffness: str = parameter(
        "paper",
        doc='Eq. 7 as printed, k_s/k_n = 2.57 ("paper"), or Mindlin\'s 8G*a, 1.29 ("mindlin")',
        choices=TANGENTIAL_STIFFNESS,
    )
    rolling_friction: float = parameter(
        0.0,
        doc="rolling resistance μ_r: a torque −μ_r R* F_n sign(ω_i − ω_j), R* = R_iR_j/(R_i+R_j) "
        "(0: none, the paper's discs)",
        minimum=0.0,
    )

    def __post_init__(self) -> None:
        validate_parameters(self, "grains")

    @property
    def normal_prefactor(self) -> float:
        """K_n with k̃_n = K_n (R_ij ξ)^½ [Pa] (Eq. 5, √2·E reading)."""
        nu = self.poisson_ratio
        return math.sqrt(2.0) * self.young_modulus / (3.0 * (1.0 - nu * nu))

    @property
    def tangential_prefactor(self) -> float:
        """K_s with k̃_s = K_s (R_ij ξ)^½ [Pa] (Eq. 7; Mindlin's reading: half of it)."""
        nu = self.poisson_ratio
        printed = 2.0 * math.sqrt(2.0) * self.young_modulus / ((2.0 - nu) * (1.0 + nu))
        return printed if self.tangential_stiffness == "paper" else 0.5 * printed

    @property
    def damping_code(self) -> int:
        return DAMPING_MODES[self.damping_mode]


@njit(inline="always")
def pair_coefficients(ri, rj, inv_mi, inv_mj, kn_pre, ks_pre, gamma, mode, mu_roll):
    """Per-pair constants, computed once per neighbour-list build.

    Returns (R_i + R_j, K_n √R_ij, K_s √R_ij, damping coefficient, μ_r R* [m]). With R_ij
    and m_ij the harmonic means; the damping force is ``c ξ^¼ ξ̇`` (natural reading:
    γ√(k̃_n m_ij) with k̃_n = K_n√(R_ij ξ)) or ``c ξ̇`` (literal reading: γ m_ij); R* =
    R_i R_j/(R_i + R_j) the rolling resistance's effective radius.
    """
    rs = ri + rj
    r_ij = 2.0 * ri * rj / rs
    m_ij = 2.0 / (inv_mi + inv_mj)
    root = math.sqrt(r_ij)
    kn = kn_pre * root
    if mode == 0:
        c = gamma * math.sqrt(kn * m_ij)
    else:
        c = gamma * m_ij
    return rs, kn, ks_pre * root, c, mu_roll * ri * rj / rs


@njit(inline="always")
def hertz_mindlin(dx, dy, r2, dvx, dvy, spin, spring, rs, kn, ks, c, mu, mode, dt):
    """Contact force on grain i from grain j (Eqs. 4–7) for a touching pair.

    Args (SI): ``(dx, dy)`` = x_j − x_i [m], ``r2`` its squared length, ``(dvx, dvy)`` =
    u_i − u_j [m/s], ``spin`` = ω_i R_i + ω_j R_j [m/s], ``spring`` Δs [m], pair constants
    from :func:`pair_coefficients`, μ, damping mode, dt [s].

    Returns (F_x, F_y on i [N], F_t [N] (torques are R_i F_t and R_j F_t), new Δs [m],
    overlap ξ [m], F_n [N]). With ``dt = 0`` the spring keeps its value (the forces of the
    current state, `poregrain.grains.engine.pair_forces`).
    """
    r = math.sqrt(r2)
    inv = 1.0 / r
    nx = dx * inv
    ny = dy * inv
    overlap = rs - r
    sq = math.sqrt(overlap)
    rate = dvx * nx + dvy * ny  # dξ/dt, positive while approaching
    if mode == 0:
        fn = kn * sq * overlap + c * math.sqrt(sq) * rate
    else:
        fn = kn * sq * overlap + c * rate
    if fn < 0.0:
        fn = 0.0
    vt = -dvx * ny + dvy * nx + spin
    s = spring + vt * dt
    k = ks * sq
    ft = -k * s
    limit = mu * fn
    if ft > limit:
        ft = limit
        s = -limit / k
    elif ft < -limit:
        ft = -limit
        s = limit / k
    # force on i: -F_n n + F_t t with t = (-n_y, n_x)
    return -fn * nx - ft * ny, -fn * ny + ft * nx, ft, s, overlap, fn


@njit(inline="always")
def rolling_torque(roll, fn, w_rel):
    """The rolling resistance's torque on grain i [N m] (its opposite acts on j): ``roll`` =
    μ_r R* [m] (`pair_coefficients`), ``fn`` F_n [N], ``w_rel`` = ω_i − ω_j [1/s]; 0 when
    the grains do not spin relative to each other (and, exactly, when μ_r = 0)."""
    t = roll * fn
    if w_rel > 0.0:
        return -t
    if w_rel < 0.0:
        return t
    return 0.0
