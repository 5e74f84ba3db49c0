"""Determinism across processes: a run compiled fresh and the same run from the Numba cache
give identical results (fast-math reassociation once broke this; see docs/architecture.md)."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from poregrain.write.hdf5 import read_snapshot


@pytest.mark.slow  # compiles every kernel afresh in a subprocess (about a minute)
def test_fresh_compile_and_cached_give_identical_runs(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    env.setdefault("POREGRAIN_CACHE", str(tmp_path / "packings"))
    outs = []
    for k in range(2):  # first process compiles and fills the cache, second loads it
        out = tmp_path / f"run{k}"
        subprocess.run(
            [
                sys.executable,
                "-m",
                "poregrain.cli",
                "run",
                "--preset",
                "demo",
                "--set",
                "layer.rows=6",
                "--set",
                "run.duration=0.002",
                "--out",
                str(out),
                "--no-progress",
                "--no-figures",
            ],
            check=True,
            env=env,
            capture_output=True,
        )
        outs.append(read_snapshot(out, -1))
    for key in ("position", "velocity", "pressure"):
        assert np.array_equal(outs[0][key], outs[1][key]), key
