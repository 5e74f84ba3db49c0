"""Compile the multi-threaded drivers into the kernel cache, for ``conftest.py`` to run in
the background at the start of a test session.

Numba compiles single-threaded: on a 2-core machine the first compilation of the two-region
and team drivers (about two minutes) would otherwise add to the session's wall time. Run in
a second process while the serial tests run on the other core, it writes the compiled
kernels to the disk cache (the folder of :mod:`poregrain.kernel_cache`), which the tests
marked ``threads`` (ordered last) then load. It changes nothing a test sees: a kernel not
yet cached when its test runs is compiled by the test, as without it.

``python tests/warm_kernels.py`` (no arguments).
"""

from __future__ import annotations

import numba

import poregrain as pg


def main() -> None:
    state, box, _ = pg.prepare_layer(12, 12, walls=pg.ShearWalls(2.4e6), seed=3)  # golden layer
    fluids = (None, pg.PoreFluid(permeability_prefactor=4.6e-13))
    numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
    for use_team in (True, False):
        for fluid in fluids:
            model = pg.Model(state.copy(), box, pg.HertzMindlin(), pg.ShearWalls(2.4e6, 0.76),
                             fluid=fluid, parallel=True)  # fmt: skip
            model.use_team = use_team
            model.advance(20, model.stable_dt())


if __name__ == "__main__":
    main()
