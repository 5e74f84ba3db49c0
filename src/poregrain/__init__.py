"""poregrain — fluid-filled granular layers under shear.

A discrete-element model of 2D soft grains (Hertz–Mindlin contacts, rough shear walls)
coupled both ways to a continuum model of excess pore-fluid pressure (Goren, Aharonov,
Sparks & Toussaint 2011, Pure Appl. Geophys.). SI units throughout.

Example (a small dry shear; the names are the ones the CLI builds)::

    import poregrain as pg
    state, box, report = pg.prepare_layer(columns=24, rows=8, normal_stress=2.4e6)
    model = pg.Model(state, box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76),
                     fluid=pg.PoreFluid())
    sim = pg.Simulation(model, dt=model.stable_dt(), stop_time=1e-3)
    sim.add(pg.HDF5Writer("run/output.h5", schedule=pg.TimeInterval(1e-4)))
    sim.run()
"""

__version__ = "0.1.0"

import os as _os  # noqa: E402

# The multi-threaded kernels open one parallel region per chunk of steps (between neighbour-
# list rebuilds); OpenMP threads that spin between regions instead of sleeping are measured
# ≈ 10 % faster there (and 6× faster for the two-region fallback kernels). The price: after
# a multi-threaded run the idle threads keep spinning. Set OMP_WAIT_POLICY=PASSIVE before
# importing poregrain to give the cores back. Only effective if numba is not imported yet.
_os.environ.setdefault("OMP_WAIT_POLICY", "ACTIVE")

from .fluid.boundary_conditions import Drained, PartiallyDrained, Undrained  # noqa: E402
from .fluid.pore_fluid import PoreFluid  # noqa: E402
from .grains.hertz_mindlin import HertzMindlin  # noqa: E402
from .grains.preparation import prepare_layer  # noqa: E402
from .model import Model, time_step  # noqa: E402
from .schedules import (  # noqa: E402
    And,
    IterationInterval,
    Or,
    SpecifiedTimes,
    TimeInterval,
    WallTimeInterval,
)
from .simulation import Callback, Simulation  # noqa: E402
from .state import Box, GrainState  # noqa: E402
from .walls.shear_walls import ShearWalls  # noqa: E402
from .write.checkpoint import Checkpointer  # noqa: E402
from .write.hdf5 import HDF5Writer  # noqa: E402
from .write.progress import ProgressBar  # noqa: E402

__all__ = [
    "And",
    "Box",
    "Callback",
    "Checkpointer",
    "Drained",
    "GrainState",
    "HDF5Writer",
    "HertzMindlin",
    "IterationInterval",
    "Model",
    "Or",
    "PartiallyDrained",
    "PoreFluid",
    "ProgressBar",
    "ShearWalls",
    "Simulation",
    "SpecifiedTimes",
    "TimeInterval",
    "Undrained",
    "WallTimeInterval",
    "prepare_layer",
    "time_step",
]
