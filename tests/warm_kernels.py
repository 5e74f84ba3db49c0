"""Compile poregrain's kernels into the kernel cache before or beside a test session.

Numba compiles single-threaded, and a fresh clone's first test session spends most of its
first two minutes compiling. This script compiles the kernels the tests use into the disk
cache (the folder of :mod:`poregrain.kernel_cache`), in two groups that share no kernel:

* ``serial``: the serial driver dry, with the pore fluid (both grain forces, prescribed
  mode, sub-steps, the energy audit), the preparation, a short run of the demo
  configuration through ``run_case`` (output, checkpoint, analysis), and the diagnostics;
* ``threads``: the two-region and team drivers, dry and coupled.

``make test`` runs the ``serial`` group before pytest, ``make slow`` both at once in two
processes (``all``, one per core), and pytest then loads the kernels from the cache.
``conftest.py`` runs the ``threads`` group in the background of a plain ``pytest --slow``
session (``POREGRAIN_TEST_WARMUP=0`` turns that off). It changes nothing a test
sees: a kernel not yet cached when its test runs is compiled by the test.

``python tests/warm_kernels.py [serial|threads|all]`` (default ``threads``).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def warm_serial() -> None:
    import poregrain as pg
    from poregrain.config import load_config
    from poregrain.runner import run_case

    state, box, _ = pg.prepare_layer(12, 12, walls=pg.ShearWalls(2.4e6), seed=3)  # golden layer
    fluids = (
        None,
        pg.PoreFluid(permeability_prefactor=4.6e-13),
        pg.PoreFluid(permeability_prefactor=4.6e-13, grain_force="adjoint"),
        pg.PoreFluid(mode="prescribed"),
        pg.PoreFluid(substeps=4),
    )
    for fluid in fluids:
        for audit in (False, True):
            model = pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76),
                             fluid=fluid, contact_history=audit, energy_audit=audit)  # fmt: skip
            model.advance(20, model.stable_dt())
            model.diagnostics()
            model.contact_forces()
    with tempfile.TemporaryDirectory() as tmp:
        config = load_config(
            preset="demo",
            overrides=["layer.rows=6", "run.duration=0.0005", "run.output_interval=2e-5",
                       "run.snapshot_interval=2.5e-4"],
        )  # fmt: skip
        run_case(config, Path(tmp) / "demo", progress=False, figures=False, log=lambda s: None)


def warm_threads() -> None:
    import numba

    import poregrain as pg

    state, box, _ = pg.prepare_layer(12, 12, walls=pg.ShearWalls(2.4e6), seed=3)  # golden layer
    fluids = (None, pg.PoreFluid(permeability_prefactor=4.6e-13))
    numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
    for use_team in (True, False):
        for fluid in fluids:
            model = pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76),
                             fluid=fluid, parallel=True)  # fmt: skip
            model.use_team = use_team
            model.advance(20, model.stable_dt())


def warm_all() -> int:
    """Both groups in two processes at once; the exit status of the first that failed."""
    t0 = time.perf_counter()
    procs = {
        group: subprocess.Popen([sys.executable, __file__, group], env=dict(os.environ))
        for group in ("serial", "threads")
    }
    status = 0
    for proc in procs.values():
        code = proc.wait()
        status = status or code
    print(f"kernels compiled or loaded in {time.perf_counter() - t0:.0f} s", flush=True)
    return status


def main(argv: list[str]) -> int:
    group = argv[0] if argv else "threads"
    if group == "all":
        return warm_all()
    t0 = time.perf_counter()
    {"serial": warm_serial, "threads": warm_threads}[group]()
    print(f"{group} kernels compiled or loaded in {time.perf_counter() - t0:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
