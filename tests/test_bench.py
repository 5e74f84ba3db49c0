"""`poregrain bench`: it runs and reports what the docs promise (speed is not asserted)."""

from __future__ import annotations

import json

from poregrain.bench import format_bench, main_json, run_bench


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
    text = format_bench(r)
    assert "coupled (serial)" in text and "parallel" in text and "sub-stepped" in text
    assert "adjoint" in text
    assert r["coupled_substeps"] == 1  # the default: every step
    assert 1 <= r["coupled_auto_substeps"] <= 8
    assert json.loads(main_json(r))["grains"] == r["grains"]
