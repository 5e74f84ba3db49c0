"""Named bundles of the arrays a driver reads (style rule 14).

Numba passes a named tuple of arrays like the arrays themselves (measured: the same speed,
and ``cache=True`` works); the drivers unpack them once and hand plain arrays to the phase
functions. Shapes and units:

- `GrainArrays`: ``pos`` (N, 2) [m], ``vel`` (N, 2) [m/s], ``omega`` (N,) [rad/s],
  ``inv_mass`` (N,) [1/kg], ``inv_inertia`` (N,) [1/(kg m²)], ``radius`` (N,) [m],
  ``volume`` (N,) [m³]; ``force`` (N, 3) contact F_x, F_y [N] and torque [N m] of the step
  (scratch, zero between steps); ``ext`` (N, 2) the fluid force on each grain [N] (state:
  computed at the end of a step, used by the next); ``disp`` (N, 2) the displacement since
  the last neighbour build [m]; ``energy`` the energy audit's running sums [J] (named slots
  ``E_*`` of :mod:`poregrain.grains.parameters`; empty when the audit is off; only the serial
  driver adds to it).
- `PairArrays`: ``pair_i``, ``pair_j`` (int64), ``spring`` Δs [m], ``pconst`` (M, `N_PCONST`)
  per-pair constants (columns ``PC_*`` of :mod:`poregrain.grains.parameters`), ``m`` the
  number of pairs in use.
- `FluidArrays` (defined in :mod:`poregrain.fluid.layout`): P, Φ, the clock, the work array,
  the packed parameters, reference positions and held forces of the fluid. A dry model
  passes `dry_fluid` (tiny arrays of the same types, so one compiled driver serves both).
- `TeamArrays`: the thread blocks' buffers (:class:`poregrain.stepping.execution.Team`).
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from poregrain.fluid.layout import FluidArrays

GrainArrays = namedtuple(
    "GrainArrays",
    ["pos", "vel", "omega", "inv_mass", "inv_inertia", "radius", "volume", "force", "ext",
     "disp", "energy"],
)  # fmt: skip
PairArrays = namedtuple("PairArrays", ["pair_i", "pair_j", "spring", "pconst", "m"])
TeamArrays = namedtuple(
    "TeamArrays",
    ["acc", "bounds", "gbounds", "touch", "bounds_even", "touch_even", "sync", "slots", "dep",
     "d2buf"],
)  # fmt: skip


def dry_fluid() -> FluidArrays:
    """Placeholder fluid arrays for a dry model (never read: ``fluid_on`` is False)."""
    z2 = np.zeros((1, 1))
    return FluidArrays(
        z2, z2.copy(), z2.copy(), np.zeros(8), np.zeros(1), np.zeros(16, dtype=np.int64),
        np.zeros(16), np.zeros((1, 2)), np.zeros((2, 1, 2)), 0.0,
    )  # fmt: skip
