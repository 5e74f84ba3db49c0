"""Loading of the top wall along x: the protocols of fault and liquefaction studies.

The paper shears at constant velocity (Table 1). A `Loading` picks how the top wall moves
along x instead (its vertical motion stays the force balance under σ_n of
:class:`~poregrain.walls.shear_walls.ShearWalls`):

- ``"velocity"``: V_sh of the walls, constant (the paper's runs; the default);
- ``"velocity_steps"``: a velocity history of (duration [s], V [m/s]) segments — velocity
  steps and slide–hold–slide (V = 0 holds); after the last segment its V goes on;
- ``"spring_slider"``: a load point moving at ``load_velocity`` pulls the wall through a shear
  spring of ``stiffness`` K per unit area [Pa/m]:
  ``M ẍ = F_contacts + F_fluid + K A (x_lp − x)``;
- ``"stress"``: an imposed shear stress τ(t) = ``stress`` + ``stress_rate`` t [Pa]:
  ``M ẍ = F_contacts + F_fluid + τ A``;
- ``"cyclic"``: the displacement x(t) = X0 (1 − cos 2πft) with amplitude ``amplitude`` X0 [m]
  and ``frequency`` f [Hz] (peak velocity 2πf X0), optionally with the normal stress
  oscillating by ``normal_amplitude`` [Pa]: σ_n(t) = σ_n + Δσ sin 2πft (a P-wave).

A is the top wall's area L_x h, M its mass and F_fluid the pore fluid's x-traction on the
wall's grains (with ``fluid.grain_force = "adjoint"``; the central force gives the walls
none). The compiled law `shear_velocity` is called by the walls' update of every driver
(:func:`poregrain.walls.motion.move_walls`); the wall's time, x velocity, load point,
driving force and fluid x-traction are slots of the wall state (:mod:`poregrain.state`),
checkpointed with it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from poregrain.errors import ConfigError
from poregrain.grains.parameters import (
    I_LOADING,
    I_N_SEGMENTS,
    N_REAL,
    R_LOAD_A,
    R_LOAD_B,
    R_LOAD_C,
    R_SEGMENTS,
    R_SIGMA_N,
    R_V_SHEAR,
    R_WALL_AREA,
    R_WALL_MASS,
)
from poregrain.parameters import parameter, validate_parameters
from poregrain.state import W_DRIVE, W_FLUID_X_TOP, W_FX_TOP, W_LOAD_POINT, W_TIME, W_TRAVEL, W_V_X

#: kind → code of the kernels
KINDS = {"velocity": 0, "velocity_steps": 1, "spring_slider": 2, "stress": 3, "cyclic": 4}
VELOCITY, STEPS, SPRING, STRESS, CYCLIC = 0, 1, 2, 3, 4
#: an imposed shear stress above this many σ_n is more than any granular layer carries
#: (sheared granular friction is 0.2–0.7; the paper's μ_a peaks near 0.6)
MAX_STRESS_RATIO = 2.0


def _problem(key: str, value, what: str) -> ConfigError:
    return ConfigError(f"loading.{key} = {value!r}: {what}", f"loading.{key}", value)


@dataclass(frozen=True)
class Loading:
    """How the top wall is driven along x (see the module docstring for the kinds).

    Args:
        kind: ``"velocity"`` (default), ``"velocity_steps"``, ``"spring_slider"``,
            ``"stress"`` or ``"cyclic"``.
        segments: ``velocity_steps``: ((duration [s], V [m/s]), …), at least one, durations
            > 0.
        stiffness: ``spring_slider``: K, shear stiffness per unit area [Pa/m], > 0.
        load_velocity: ``spring_slider``: V_lp of the load point [m/s].
        stress: ``stress``: τ0 [Pa] at t = 0.
        stress_rate: ``stress``: dτ/dt [Pa/s] (0: constant τ).
        amplitude: ``cyclic``: displacement amplitude X0 [m], > 0.
        frequency: ``cyclic``: f [Hz], > 0.
        normal_amplitude: ``cyclic``: Δσ of σ_n(t) [Pa], |Δσ| < σ_n (0: σ_n constant).
        stop_velocity: end the run when |V_wall,x| exceeds this [m/s] (0: never).

    >>> Loading("spring_slider", stiffness=-1.0, load_velocity=0.1)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    poregrain.errors.ConfigError: loading.stiffness = -1.0: must be > 0 [Pa/m] for kind ...
    """

    kind: str = parameter(
        "velocity",
        doc="how the top wall is driven along x: constant V_sh (walls.shear_velocity), a "
        "velocity history, a spring from a load point, an imposed shear stress, or cycles",
        choices=tuple(KINDS),
    )
    segments: tuple = parameter(
        type=list,
        default_factory=list,
        unit="s, m/s",
        doc="velocity_steps: [[duration, V], ...] segments (V = 0 holds); the last V goes on",
    )
    stiffness: float = parameter(
        0.0, unit="Pa/m", doc="spring_slider: shear stiffness K of the spring per unit area"
    )
    load_velocity: float = parameter(
        0.0, unit="m/s", doc="spring_slider: velocity V_lp of the load point"
    )
    stress: float = parameter(0.0, unit="Pa", doc="stress: imposed shear stress τ0 at t = 0")
    stress_rate: float = parameter(0.0, unit="Pa/s", doc="stress: dτ/dt (0 = constant τ)")
    amplitude: float = parameter(
        0.0, unit="m", doc="cyclic: displacement amplitude X0 of x(t) = X0 (1 − cos 2πft)"
    )
    frequency: float = parameter(0.0, unit="Hz", doc="cyclic: frequency f", minimum=0.0)
    normal_amplitude: float = parameter(
        0.0, unit="Pa", doc="cyclic: amplitude Δσ of σ_n(t) = σ_n + Δσ sin 2πft (0 = constant)"
    )
    stop_velocity: float = parameter(
        0.0,
        unit="m/s",
        doc="end the run when the top wall's x speed exceeds this (a runaway under stress "
        "control or a spring; the layer then flows inertially, the wall accelerating without "
        "bound)",
        minimum=0.0,
        note="0 = never",
    )

    def __post_init__(self) -> None:
        validate_parameters(self, "loading")
        segs = tuple(tuple(float(x) for x in s) for s in self.segments)
        object.__setattr__(self, "segments", segs)
        k = self.kind
        if k == "velocity_steps":
            if not segs:
                raise _problem("segments", list(segs), 'must list at least one [duration, '
                               'velocity] pair for kind "velocity_steps"')  # fmt: skip
            for i, s in enumerate(segs):
                if len(s) != 2:
                    raise _problem("segments", list(s), f"segment {i}: must be [duration, V]")
                if s[0] <= 0.0:
                    raise _problem("segments", list(s), f"segment {i}: duration must be > 0 [s]")
        if k == "spring_slider" and not self.stiffness > 0.0:
            raise _problem(
                "stiffness", self.stiffness, 'must be > 0 [Pa/m] for kind "spring_slider"'
            )
        if k == "cyclic":
            if not self.amplitude > 0.0:
                raise _problem("amplitude", self.amplitude, 'must be > 0 [m] for kind "cyclic"')
            if not self.frequency > 0.0:
                raise _problem("frequency", self.frequency,
                               'must be > 0 [Hz] for kind "cyclic" (a zero period)')  # fmt: skip

    def check_against(self, normal_stress: float, duration: float | None = None) -> None:
        """Errors that need the walls and the run: an imposed stress above what a layer can
        carry (`MAX_STRESS_RATIO` σ_n) over the run, a normal stress oscillation reaching
        σ_n ≤ 0."""
        if self.kind == "stress":
            limit = MAX_STRESS_RATIO * normal_stress
            end = self.stress + self.stress_rate * (duration or 0.0)
            for key, tau in (("stress", self.stress), ("stress_rate", end)):
                if abs(tau) > limit:
                    raise _problem(key, getattr(self, key),
                                   f"τ reaches {tau:.4g} Pa, above {MAX_STRESS_RATIO:g} σ_n = "
                                   f"{limit:.4g} Pa that any granular layer carries")  # fmt: skip
        if self.kind == "cyclic" and abs(self.normal_amplitude) >= normal_stress:
            raise _problem("normal_amplitude", self.normal_amplitude,
                           f"must be below σ_n = {normal_stress:.4g} Pa in magnitude")  # fmt: skip

    def pack(self, rp: np.ndarray, ip: np.ndarray) -> np.ndarray:
        """Write the loading into the engine's parameters; returns ``rp`` extended by the
        segment table (``R_SEGMENTS``: end time [s], V [m/s] per segment)."""
        ip[I_LOADING] = KINDS[self.kind]
        ip[I_N_SEGMENTS] = len(self.segments)
        area = rp[R_WALL_AREA]
        if self.kind == "spring_slider":
            rp[R_LOAD_A] = self.stiffness * area
            rp[R_LOAD_B] = self.load_velocity
        elif self.kind == "stress":
            rp[R_LOAD_A] = self.stress * area
            rp[R_LOAD_B] = self.stress_rate * area
        elif self.kind == "cyclic":
            rp[R_LOAD_A] = self.amplitude
            rp[R_LOAD_B] = 2.0 * math.pi * self.frequency
            rp[R_LOAD_C] = self.normal_amplitude * area
        table = np.zeros(2 * len(self.segments))
        t = 0.0
        for i, (duration, v) in enumerate(self.segments):
            t += duration
            table[2 * i] = t
            table[2 * i + 1] = v
        return np.concatenate((rp[:N_REAL], table))

    @property
    def peak_velocity(self) -> float:
        """The largest imposed speed [m/s] (for the time step and the checks; 0 when the
        wall is driven by a force)."""
        if self.kind == "velocity_steps":
            return max(abs(v) for _, v in self.segments)
        if self.kind == "cyclic":
            return 2.0 * math.pi * self.frequency * self.amplitude
        if self.kind == "spring_slider":
            return abs(self.load_velocity)
        return 0.0


@njit(inline="always")
def shear_velocity(wall, rp, ip, dt):
    """The top wall's x velocity [m/s] over the step from ``wall[W_TIME]`` to + ``dt`` [s]:
    imposed (``velocity``, ``velocity_steps``, ``cyclic``: the displacement's exact
    increment over the step, so whole cycles return to zero to round-off) or integrated from
    the driving force, the contacts on the wall and the fluid's x-traction on its grains
    (``spring_slider``, ``stress``; symplectic Euler like the grains; the traction is the
    adjoint force's, 0 with the central force). Writes the driving force into
    ``wall[W_DRIVE]``."""
    kind = ip[I_LOADING]
    if kind == VELOCITY:
        return rp[R_V_SHEAR]
    t = wall[W_TIME]
    if kind == STEPS:
        n = ip[I_N_SEGMENTS]
        v = rp[R_SEGMENTS + 2 * (n - 1) + 1]
        for k in range(n):
            if t < rp[R_SEGMENTS + 2 * k]:
                v = rp[R_SEGMENTS + 2 * k + 1]
                break
        return v
    if kind == CYCLIC:
        w = rp[R_LOAD_B]
        return rp[R_LOAD_A] * (math.cos(w * t) - math.cos(w * (t + dt))) / dt
    if kind == SPRING:
        drive = rp[R_LOAD_A] * (wall[W_LOAD_POINT] - wall[W_TRAVEL])
    else:
        drive = rp[R_LOAD_A] + rp[R_LOAD_B] * t
    wall[W_DRIVE] = drive
    force = wall[W_FX_TOP] + drive
    force += wall[W_FLUID_X_TOP]  # the adjoint force's x-traction (0 with the central force)
    return wall[W_V_X] + force / rp[R_WALL_MASS] * dt


@njit(inline="always")
def normal_load(rp, ip, t):
    """The normal load on the top wall σ_n(t) A [N] (constant unless ``cyclic`` with a
    normal amplitude)."""
    load = rp[R_SIGMA_N] * rp[R_WALL_AREA]
    if ip[I_LOADING] == CYCLIC:
        load += rp[R_LOAD_C] * math.sin(rp[R_LOAD_B] * t)
    return load


@njit(inline="always")
def advance_loading(wall, rp, ip, vx, dt):
    """After the wall moved: the loading's clock and the spring's load point."""
    if ip[I_LOADING] == SPRING:
        wall[W_LOAD_POINT] += rp[R_LOAD_B] * dt
    wall[W_V_X] = vx
    wall[W_TIME] += dt
