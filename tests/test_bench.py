"""`poregrain bench`: it runs and reports what the docs promise (speed is not asserted)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from poregrain.bench import compare, format_bench, main_json, run_bench
from poregrain.cli import main

BASELINE = Path(__file__).resolve().parents[1] / "bench" / "baseline.json"


@pytest.mark.threads
def test_bench_reports_the_documented_keys():
    r = run_bench(steps=300, warmup=300, repeats=1, rows=12)
    for key in (
        "grain_steps_per_s",
        "grain_steps_per_s_parallel",
        "coupled_grain_steps_per_s",
        "coupled_grain_steps_per_s_parallel",
        "coupled_over_dry",
        "coupled_over_dry_parallel",
        "coupled_substeps",
        "coupled_auto_grain_steps_per_s",
        "coupled_auto_over_dry",
        "coupled_auto_substeps",
        "coupled_adjoint_grain_steps_per_s",
        "coupled_adjoint_over_dry",
        "grains",
        "dt",
        "phases",
        "phase_us",
    ):
        assert key in r, key
    assert r["grains"] == r["free_grains"] + 48  # two rough walls of 24 half grains
    assert set(r["phases"]) == {"neighbours", "forces", "integration", "walls", "output", "fluid"}
    assert abs(sum(r["phases"].values()) - 1.0) < 1e-12
    assert all(v >= 0.0 for v in r["phase_us"].values())
    assert r["coupled_over_dry"] > 0 and r["dt"] > 0
    assert len(r["reference_us_samples"]) == 4  # spread through the bench, the least kept
    assert r["reference_us"] == min(r["reference_us_samples"]) > 0
    text = format_bench(r)
    assert "coupled (serial)" in text and "parallel" in text and "sub-stepped" in text
    assert "adjoint" in text
    assert r["coupled_substeps"] == 1  # the default: every step
    assert 1 <= r["coupled_auto_substeps"] <= 8
    assert json.loads(main_json(r))["grains"] == r["grains"]


def test_the_fluid_phase_times_the_fluid_step_alone_and_leaves_the_model_as_it_was():
    from poregrain.bench import _fluid_phase, reference_model
    from poregrain.fluid.pore_fluid import PoreFluid

    model = reference_model(fluid=PoreFluid(), rows=12)
    dt = model.stable_dt()
    model.advance(50, dt)
    snap = model.get_state()
    t = _fluid_phase(model, dt, calls=20, repeats=1)
    assert 0.0 < t < 1.0  # seconds per call
    after = model.get_state()
    assert set(after) == set(snap)
    for key, value in snap.items():
        assert np.array_equal(np.asarray(after[key]), np.asarray(value), equal_nan=True), key


def _result(scale: float, **phase_us: float) -> dict:
    """A bench result whose machine is ``scale`` times slower than the baseline's."""
    phases = {"neighbours": 1.0, "forces": 60.0, "integration": 9.0, "walls": 0.2, "output": 0.3}
    phases.update(phase_us)
    return {
        "reference_us": 100.0 * scale,
        "reference_version": 1,
        "phase_us": {k: v * scale for k, v in phases.items()},
        "step_us": sum(phases.values()) * scale,
        "coupled_over_dry": 1.5,
    }


def test_compare_normalises_by_the_reference_kernel():
    base = _result(1.0)
    report, ok = compare(_result(2.0), base)  # a machine twice as slow, the same code
    assert ok, report
    assert "+0.0 %" in report


def test_compare_fails_a_phase_more_than_15_percent_slower():
    base = _result(1.0)
    report, ok = compare(_result(1.3, integration=9.0 * 1.2), base)
    assert not ok
    line = next(x for x in report.splitlines() if x.strip().startswith("integration"))
    assert "+20.0 %" in line and "SLOWER" in line
    _, ok = compare(_result(1.0, integration=9.0 * 1.1), base)
    assert ok


def test_compare_reports_but_does_not_judge_tiny_phases():
    base = _result(1.0)
    report, ok = compare(_result(1.0, walls=0.4), base)  # +100 %, but 0.3 % of the step
    assert ok
    assert "not judged" in next(x for x in report.splitlines() if "walls" in x)


def test_compare_refuses_a_baseline_of_another_yardstick():
    base = _result(1.0)
    base["reference_version"] = 0
    with pytest.raises(ValueError, match="reference_version"):
        compare(_result(1.0), base)
    with pytest.raises(ValueError, match="reference_us"):
        compare(_result(1.0), {"phase_us": {}})


def test_cli_compare_with_an_unreadable_baseline_exits_2(tmp_path, capsys):
    bad = tmp_path / "baseline.json"
    bad.write_text("{not json")
    assert main(["bench", "--compare", str(bad)]) == 2
    assert "--compare" in capsys.readouterr().err
    assert main(["bench", "--compare", str(tmp_path / "missing.json")]) == 2


def test_the_committed_baseline_can_be_compared_with():
    baseline = json.loads(BASELINE.read_text())
    report, ok = compare(baseline, baseline)
    assert ok and "+0.0 %" in report
    assert baseline["rows"] == 70 and baseline["reference_version"] == 1
