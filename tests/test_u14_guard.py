"""Guard of the U14 claim against preparation changes (issue 12): a loose undrained layer
compacts under shear and its pore pressure rises to σ_n (steady liquefaction, Fig. 16).

The reduced check runs in CI (a 12×12 loose layer, 5 ms); the slow one is the paper's U14
(24×70, 0.5 s; `make slow`), judged by the report's own criterion (late P̄/σ_n ≥ 0.9,
|μ_a| ≤ 0.05, the last 20 % of the run).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from poregrain.config import load_config
from poregrain.paper.claims import U14_FRICTION, U14_PRESSURE_SHARE
from poregrain.runner import run_case
from poregrain.write.hdf5 import read_timeseries


def _run(tmp_path: Path, overrides: list[str]) -> tuple[dict, dict]:
    config = load_config(preset="U14", overrides=["run.progress=false", *overrides])
    summary = run_case(config, tmp_path / "u14", figures=False, log=lambda text: None)
    return summary, read_timeseries(tmp_path / "u14")


def _late(ts: dict, share: float = 0.2) -> np.ndarray:
    t = np.asarray(ts["time"])
    return t >= t[-1] - share * (t[-1] - t[0])


def test_small_loose_undrained_layer_compacts_and_liquefies(tmp_path: Path) -> None:
    summary, ts = _run(
        tmp_path,
        ["layer.columns=12", "layer.rows=12", "run.duration=0.005", "run.snapshot_interval=1"],
    )
    prep = summary["preparation"]
    assert prep["loose_rule"] == "least_loaded" and prep["removed_rattlers"] > 0
    assert summary["initial_porosity"] == pytest.approx(prep["loose_porosity"], abs=0.003)
    assert summary["initial_porosity"] == pytest.approx(float(ts["porosity"][0]), abs=1e-12)
    assert summary["initial_porosity"] > prep["dense_porosity"]
    phi, p, mu = (np.asarray(ts[k]) for k in ("porosity", "pressure_mean", "friction"))
    late = _late(ts, 0.4)
    sigma = 2.4e6
    assert phi[-1] < phi[0]  # compacted
    assert np.mean(p[late]) / sigma >= U14_PRESSURE_SHARE
    assert abs(np.mean(mu[late])) <= U14_FRICTION


@pytest.mark.slow
@pytest.mark.long  # the paper's U14 for 0.5 s: about 15 min on 2 cores
def test_u14_preset_starts_loose_and_liquefies(tmp_path: Path) -> None:
    summary, ts = _run(tmp_path, [])
    assert summary["initial_porosity"] == pytest.approx(0.2385, abs=0.01)
    late = _late(ts)
    p, mu = np.asarray(ts["pressure_mean"]), np.asarray(ts["friction"])
    assert np.mean(p[late]) / 2.4e6 >= U14_PRESSURE_SHARE
    assert abs(np.mean(mu[late])) <= U14_FRICTION
    print(json.dumps({"initial_porosity": summary["initial_porosity"]}))
