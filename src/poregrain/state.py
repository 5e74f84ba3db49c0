"""Model state: grains as a struct of arrays, the box they live in, and the walls' slots.

Shapes and units are documented per field; every array is contiguous float64 unless stated.
Grains are ordered in three blocks (see ``docs/architecture.md``): free grains, bottom-wall
half grains, top-wall half grains.

The walls' state is one float array, ``wall`` (float64, `N_WALL`), whose slots ``W_*`` are
named here (style rule 14: kernels read by name; Numba freezes the integers into the compiled
code): state — y_bottom, y_top [m], v_top [m/s], x travel of the top wall [m], the fluid
forces on the top and bottom walls along +y [N] (computed at the end of a step, used by the
next), the loading's time [s], the top wall's x velocity [m/s] and the spring-slider's load
point [m]; outputs of the last step — the contact forces (F_x, F_y) on the top and on the
bottom wall [N] and the loading's driving force along x [N]; then state again: the fluid's
x-traction on the top and bottom wall grains [N] (the adjoint force's, computed at the end of
a step for the next; 0 with the central force). `WallState` is their named view.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .libm import power

FREE, BOTTOM_WALL, TOP_WALL = 0, 1, 2

# wall: state (0–3, 8–12, 14–15) and the last step's outputs (4–7, 13)
W_Y_BOTTOM = 0
W_Y_TOP = 1
W_V_TOP = 2
W_TRAVEL = 3
W_FX_TOP = 4
W_FY_TOP = 5
W_FX_BOTTOM = 6
W_FY_BOTTOM = 7
W_FLUID_TOP = 8
W_FLUID_BOTTOM = 9
W_TIME = 10  # time since the loading started [s] (kinds other than constant V)
W_V_X = 11  # x velocity of the top wall [m/s]
W_LOAD_POINT = 12  # x of the spring-slider's load point [m]
W_DRIVE = 13  # the driving force along x of the spring or the imposed stress [N] (output)
W_FLUID_X_TOP = 14  # the adjoint force's x-traction on the top wall grains [N] (0: central)
W_FLUID_X_BOTTOM = 15  # the same on the bottom wall grains [N]
N_WALL = 16


@dataclass
class GrainState:
    """Grains as a struct of arrays.

    Args:
        position: (N, 2) centre coordinates [m]; x wrapped into [0, Lx).
        velocity: (N, 2) translational velocity [m/s].
        omega: (N,) spin about the out-of-plane axis [rad/s].
        radius: (N,) radius [m].
        density: solid density ρ_s [kg/m³] (grains are spheres moving in the plane).
        n_free, n_bottom, n_top: sizes of the three blocks.
        contacts: the contact history of the preparation (``pair_i``, ``pair_j``,
            ``pair_spring`` [m]) or None; a `Model` built with ``contact_history=True``
            starts from it (see :func:`poregrain.preparation.prepare_layer`).
    """

    position: np.ndarray
    velocity: np.ndarray
    omega: np.ndarray
    radius: np.ndarray
    n_free: int
    n_bottom: int
    n_top: int
    density: float = 2640.0
    contacts: dict | None = field(default=None, repr=False, compare=False)
    volume: np.ndarray = field(init=False)
    mass: np.ndarray = field(init=False)
    inertia: np.ndarray = field(init=False)
    inv_mass: np.ndarray = field(init=False)
    inv_inertia: np.ndarray = field(init=False)
    group: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.position = np.ascontiguousarray(self.position, dtype=np.float64)
        self.velocity = np.ascontiguousarray(self.velocity, dtype=np.float64)
        self.omega = np.ascontiguousarray(self.omega, dtype=np.float64)
        self.radius = np.ascontiguousarray(self.radius, dtype=np.float64)
        n = self.radius.shape[0]
        if self.n_free + self.n_bottom + self.n_top != n:
            raise ValueError(
                f"grain blocks {self.n_free}+{self.n_bottom}+{self.n_top} != {n} radii"
            )
        self.volume = 4.0 / 3.0 * np.pi * power(self.radius, 3)
        self.mass = self.density * self.volume
        self.inertia = 0.4 * self.mass * self.radius**2
        self.inv_mass = np.zeros(n)
        self.inv_inertia = np.zeros(n)
        self.inv_mass[: self.n_free] = 1.0 / self.mass[: self.n_free]
        self.inv_inertia[: self.n_free] = 1.0 / self.inertia[: self.n_free]
        self.group = np.zeros(n, dtype=np.int8)
        self.group[self.n_free : self.n_free + self.n_bottom] = 1
        self.group[self.n_free + self.n_bottom :] = 2

    @property
    def n(self) -> int:
        """Total number of grains, walls included."""
        return int(self.radius.shape[0])

    @property
    def free(self) -> slice:
        return slice(0, self.n_free)

    @property
    def bottom(self) -> slice:
        return slice(self.n_free, self.n_free + self.n_bottom)

    @property
    def top(self) -> slice:
        return slice(self.n_free + self.n_bottom, self.n)

    def copy(self) -> GrainState:
        """A deep copy (arrays copied)."""
        return GrainState(
            self.position.copy(),
            self.velocity.copy(),
            self.omega.copy(),
            self.radius.copy(),
            self.n_free,
            self.n_bottom,
            self.n_top,
            self.density,
            None if self.contacts is None else {k: np.copy(v) for k, v in self.contacts.items()},
        )


@dataclass
class Box:
    """The periodic box between the walls.

    Args:
        length: periodic length L_x [m].
        y_bottom: bottom wall line (centres of its half grains) [m].
        y_top: top wall line [m].
        thickness: out-of-plane thickness h = ΣV_i/ΣA_i of the free grains [m]; converts
            2D areas to 3D volumes and forces to stresses (stress = force / (L_x h)).
    """

    length: float
    y_bottom: float
    y_top: float
    thickness: float

    @property
    def height(self) -> float:
        """Distance between the wall lines [m]."""
        return self.y_top - self.y_bottom

    @property
    def area(self) -> float:
        """Wall area L_x h that converts forces to stresses [m²]."""
        return self.length * self.thickness


class WallState:
    """The walls' state, a named view of the model's ``wall`` array (the slots ``W_*``
    above, which the kernels read and write in place).

    State: ``y_bottom``, ``y_top`` [m], ``v_top`` [m/s] (vertical speed of the top wall),
    ``travel`` [m] (x travel of the top wall), ``fluid_top``, ``fluid_bottom`` [N] (fluid
    forces along +y on the walls, computed at the end of a step for the next),
    ``fluid_x_top``, ``fluid_x_bottom`` [N] (the adjoint grain force's x-traction on each
    wall's grains, likewise; 0 with the central force). Outputs of the last step:
    ``contact_top``, ``contact_bottom`` (F_x, F_y) [N] on each wall.
    """

    def __init__(self, array: np.ndarray) -> None:
        self.array = array

    def _get(self, slot: int) -> float:
        return float(self.array[slot])

    @property
    def y_bottom(self) -> float:
        return self._get(W_Y_BOTTOM)

    @property
    def y_top(self) -> float:
        return self._get(W_Y_TOP)

    @property
    def v_top(self) -> float:
        return self._get(W_V_TOP)

    @property
    def travel(self) -> float:
        return self._get(W_TRAVEL)

    @property
    def fluid_top(self) -> float:
        return self._get(W_FLUID_TOP)

    @property
    def fluid_bottom(self) -> float:
        return self._get(W_FLUID_BOTTOM)

    @property
    def fluid_x_top(self) -> float:
        return self._get(W_FLUID_X_TOP)

    @property
    def fluid_x_bottom(self) -> float:
        return self._get(W_FLUID_X_BOTTOM)

    @property
    def contact_top(self) -> tuple[float, float]:
        return self._get(W_FX_TOP), self._get(W_FY_TOP)

    @property
    def contact_bottom(self) -> tuple[float, float]:
        return self._get(W_FX_BOTTOM), self._get(W_FY_BOTTOM)
