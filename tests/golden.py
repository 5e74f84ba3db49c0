"""Golden results of the stepping kernels: 2000 steps of a small layer in every physics mode
(dry, coupled drained, coupled undrained, coupled sub-stepped, prescribed) and every
execution mode (serial, two-region, team), saved before the stepping refactor of
2026-12-16 and compared bit for bit by ``tests/test_golden.py``.

The layer and the steps are the same on every CPU: the arrays that enter the dynamics go
through the C library (:mod:`poregrain.libm`), not NumPy's run-time SIMD ufuncs, which
made an AVX-512 machine prepare a different layer from the same seed until 2026-12-20.

Regenerate only for an intended change of the arithmetic (and say so in the commit):
``python tests/golden.py --write``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numba
import numpy as np

import poregrain as pg

GOLDEN = Path(__file__).parent / "data" / "golden_steps.npz"
STEPS = 2000
#: (name, fluid keywords or None for dry)
PHYSICS = {
    "dry": None,
    "drained": dict(bottom=pg.Drained(), top=pg.Drained()),
    "undrained": dict(bottom=pg.Undrained(), top=pg.Undrained()),
    "substeps3": dict(bottom=pg.Drained(), top=pg.Undrained(), substeps=3),
    "prescribed": dict(bottom=pg.Drained(), top=pg.Undrained(), mode="prescribed"),
}
#: (name, parallel, use_team, threads)
EXECUTION = {"serial": (False, False, 1), "regions": (True, False, 2), "team": (True, True, 2)}


def layer():
    """The 12×12 layer compacted at 2.4 MPa, seed 3 (from the packing cache when there)."""
    return pg.prepare_layer(12, 12, walls=pg.ShearWalls(2.4e6), seed=3)


def run_case(start, physics: str, execution: str) -> dict[str, np.ndarray]:
    """``STEPS`` steps of a shear at 0.76 m/s from ``start``; the arrays to compare."""
    state, box, _ = start
    kw = PHYSICS[physics]
    fluid = None if kw is None else pg.PoreFluid(permeability_prefactor=4.6e-13, **kw)
    parallel, use_team, threads = EXECUTION[execution]
    model = pg.Model(
        state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76), fluid=fluid,
        parallel=parallel,
    )  # fmt: skip
    model.use_team = use_team
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        dt = model.stable_dt()
        done = 0
        while done < STEPS:
            done += model.advance(STEPS - done, dt)
    finally:
        numba.set_num_threads(before)
    out = {
        "position": model.state.position.copy(),
        "velocity": model.state.velocity.copy(),
        "omega": model.state.omega.copy(),
        "wall": np.array([float(model.wall[k]) for k in range(4)]),
    }
    if fluid is not None:
        out["pressure"] = model.fluid.field.pressure.copy()
        out["porosity"] = model.fluid.field.porosity.copy()
    return out


def all_cases() -> dict[str, np.ndarray]:
    start = layer()
    out = {"start/position": start[0].position.copy(), "start/radius": start[0].radius.copy()}
    for physics in PHYSICS:
        for execution in EXECUTION:
            for key, value in run_case(start, physics, execution).items():
                out[f"{physics}/{execution}/{key}"] = value
    return out


if __name__ == "__main__":
    if "--write" not in sys.argv:
        sys.exit("python tests/golden.py --write  (regenerates tests/data/golden_steps.npz)")
    if numba.get_num_threads() < 2:
        sys.exit("the golden results need 2 Numba threads (team and two-region kernels)")
    GOLDEN.parent.mkdir(exist_ok=True)
    np.savez_compressed(GOLDEN, **all_cases())
    print(f"wrote {GOLDEN}")
