"""Long physics runs (``make slow``): a dry 24×36 shear reaches a steady state."""

from __future__ import annotations

import numpy as np
import pytest

from poregrain.config import load_config
from poregrain.runner import run_case
from poregrain.write.hdf5 import read_timeseries


@pytest.mark.slow
def test_dry_shear_reaches_steady_state(tmp_path):
    cfg = load_config(
        preset="demo",
        overrides=[
            "layer.rows=36",
            "fluid.enabled=false",
            "run.duration=0.1",
            "run.progress=false",
            "run.snapshot_interval=0.05",
        ],
    )
    summary = run_case(cfg, tmp_path / "dry", figures=False, log=lambda s: None)
    ts = read_timeseries(tmp_path / "dry")
    t, mu, phi = ts["time"], ts["friction"], ts["porosity"]
    q3 = (t >= 0.05) & (t < 0.075)
    q4 = t >= 0.075
    # steady: the two last quarters agree within the fluctuations
    se = np.hypot(mu[q3].std() / np.sqrt(q3.sum() / 25), mu[q4].std() / np.sqrt(q4.sum() / 25))
    assert abs(mu[q3].mean() - mu[q4].mean()) < 3 * se
    assert abs(phi[q3].mean() - phi[q4].mean()) < 3 * phi[q3 | q4].std()
    assert 0.0 < summary["headline"]["friction"]["mean"] < 0.5
