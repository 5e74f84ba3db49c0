"""poregrain — fluid-filled granular layers under shear.

A discrete-element model of 2D soft grains (Hertz–Mindlin contacts, rough shear walls)
coupled both ways to a continuum model of excess pore-fluid pressure (Goren, Aharonov,
Sparks & Toussaint 2011, Pure Appl. Geophys.). SI units throughout.

Example (a small dry shear; the names are the ones the CLI builds)::

    import poregrain as pg
    walls = pg.ShearWalls(normal_stress=2.4e6, shear_velocity=0.76)  # σ_n given once
    state, box, report = pg.prepare_layer(columns=24, rows=8, walls=walls)
    model = pg.Model(state, box, pg.HertzMindlin(), walls, fluid=pg.PoreFluid())
    sim = pg.Simulation(model, dt=model.stable_dt(), stop_time=1e-3)
    sim.add(pg.HDF5Writer("run/output.h5", schedule=pg.TimeInterval(1e-4)))
    sim.run()
"""

# The kernels' Numba cache is keyed by the package's source (poregrain.kernel_cache): set
# before the first kernel module is imported.
from .kernel_cache import use_kernel_cache

use_kernel_cache()

# OMP_WAIT_POLICY is not set here: importing poregrain leaves the environment alone. The
# runner (poregrain run, the campaign, poregrain bench) sets OMP_WAIT_POLICY=ACTIVE for
# run.parallel runs before the first Model starts Numba's threads; see docs/user_guide.md
# ("Using all cores") for Python users.
from .fluid.boundary_conditions import Drained, PartiallyDrained, Undrained  # noqa: E402
from .fluid.pore_fluid import PoreFluid  # noqa: E402
from .grains.hertz_mindlin import HertzMindlin  # noqa: E402
from .model import Model, time_step  # noqa: E402
from .preparation import prepare_layer  # noqa: E402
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
from .version import __version__ as __version__  # noqa: E402  (own module: no circle)
from .walls.loading import Loading  # noqa: E402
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
    "Loading",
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
