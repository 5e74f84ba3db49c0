"""The time step against the stress the contacts actually carry (`effective_safety`, the
runner's watch): an undrained layer that hardens by dilatancy loads its contacts far above
σ_n, the stress its automatic step was computed for (U13: ≈ 12x; docs/physics.md,
"Time step")."""

from __future__ import annotations

import json

import numpy as np
import pytest

from poregrain.cli import main
from poregrain.grains.hertz_mindlin import HertzMindlin
from poregrain.grains.stepsize import SAFETY_GROWTH_WARN, effective_safety, time_step
from poregrain.runner import _time_step_watch
from poregrain.state import Box, GrainState


def _step(stress: float) -> dict:
    rng = np.random.default_rng(3)
    n = 50
    radius = 0.5e-3 * (1.0 + 0.2 * rng.standard_normal(n)).clip(0.6, 1.4)
    state = GrainState(rng.random((n, 2)), np.zeros((n, 2)), np.zeros(n), radius, n, 0, 0)
    box = Box(1.0, 0.0, 1.0, thickness=1.0e-3)
    return time_step(HertzMindlin(), state, box, stress, 0.1)


@pytest.mark.parametrize("factor", [0.5, 1.0, 3.0, 12.0, 100.0])
def test_effective_safety_is_the_step_over_the_period_at_the_new_stress(factor):
    """Exact against `time_step` itself at the other stress (Hertz: period ∝ F^(-1/6))."""
    at = _step(2.4e6)
    there = _step(2.4e6 * factor)
    assert effective_safety(at["dt"], at, 2.4e6 * factor) == pytest.approx(
        at["dt"] / there["period"], rel=1e-12
    )


def test_the_watch_warns_only_beyond_its_threshold():
    step = _step(2.4e6)
    info = {"time_step": step, "dt": step["dt"]}
    said: list[str] = []
    calm = {"normal_stress": np.full(100, 2.4e6)}
    out = _time_step_watch(calm, info, said.append)
    assert out["effective_safety_q99"] == pytest.approx(0.1) and not said
    # the contacts of U13 (≈ 28 MPa median, 36 MPa at the 99th percentile)
    hard = {"normal_stress": np.linspace(20e6, 37e6, 1000)}
    out = _time_step_watch(hard, info, said.append)
    assert out["effective_safety_q99"] > SAFETY_GROWTH_WARN * 0.1
    assert len(said) == 1 and "run.dt_safety = 0.0" in said[0] and "MPa" in said[0]
    # the safety it suggests brings the step back to the one asked for, at that stress
    suggested = float(said[0].rsplit("=", 1)[1])
    assert effective_safety(step["dt"] * suggested / 0.1, step, out["contact_stress_q99"]) == (
        pytest.approx(0.1, rel=0.05)
    )
    assert _time_step_watch({}, info, said.append) == {}


def test_a_run_records_the_watch_in_its_summary(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("POREGRAIN_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "run"
    args = ["run", "--preset", "demo", "--set", "layer.rows=2", "--set", "layer.columns=4"]
    args += ["--set", "run.duration=1e-4", "--no-progress", "--no-figures", "--out", str(out)]
    assert main(args) == 0
    step = json.loads((out / "summary.json").read_text())["time_step"]
    assert step["effective_safety_max"] >= step["effective_safety_q99"] > 0
    assert step["contact_stress_q99"] > 0
