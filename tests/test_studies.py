"""The scripts that regenerate the tables in docs/physics.md (``studies/*/table.py``) run on
a tiny sweep: they read what the runs write today (they once broke silently when a private
helper they imported moved)."""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

from poregrain.ensemble.sweep import run_sweep

ROOT = Path(__file__).resolve().parents[1]

SWEEP = """
description = "tiny: the study scripts' smoke test"
base = "D12"
realisations = 2
[set]
"layer.rows" = 6
"run.duration" = 0.004
"run.output_interval" = 5e-5
"run.snapshot_interval" = 0.002
"run.energy_audit" = true
[vary]
"fluid.grain_force" = ["central", "adjoint"]
"""


def _script(name: str, file: str = "table.py"):
    spec = importlib.util.spec_from_file_location(
        f"study_{name}_{Path(file).stem}", ROOT / "studies" / name / file
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def sweep(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("study")
    (root / "tiny.toml").write_text(SWEEP)
    out = root / "runs"
    run_sweep(root / "tiny.toml", out, workers=2, log=lambda _: None)
    return out


def test_convergence_table_reads_a_sweep(sweep: Path) -> None:
    table = _script("convergence")
    study = table.tabulate(sweep, 0.001)
    assert study["values"] == ["'central'", "'adjoint'"]
    for runs in study["cells"].values():
        assert len(runs) == 2
        for m in runs:
            assert math.isfinite(m["friction_mean"]) and math.isfinite(m["pmax_q999"])
    text = "\n".join(table.markdown(study))
    assert "grain_force = 'adjoint' (n)" in text and "Δ" in text
    rows = [line for line in table.overview([study]) if line.startswith("| runs |")]
    assert len(rows) == 1 and "grain_force: 'adjoint' (vs 'central') | 2 |" in rows[0]
    cells = rows[0].strip("|").split("|")[3:]
    assert len(cells) == len(table.MEASURES)
    # the node-pressure quantile's paired z, from the same numbers by hand
    ref = {m["seed"]: m for m in study["cells"]["'central'"]}
    d = [m["pmax_q999"] - ref[m["seed"]]["pmax_q999"] for m in study["cells"]["'adjoint'"]]
    z = np.mean(d) / (np.std(d, ddof=1) / math.sqrt(len(d)))
    names = [name for name, _ in table.MEASURES]
    assert cells[names.index("pmax_q999")].strip().strip("*") == f"{z:+.1f}"
    table.overview_figure([study], str(sweep.parent / "overview.png"))
    assert (sweep.parent / "overview.png").stat().st_size > 10_000


def test_energy_table_reads_a_sweep(sweep: Path) -> None:
    table = _script("energy")
    data = table.table([sweep], "fluid.grain_force")
    assert list(data["cells"]) == ["central", "adjoint"]  # the sweep file's order
    for cell in data["cells"].values():
        mean, _, n = cell["coupling"]
        assert n == 2 and math.isfinite(mean)
    assert abs(data["cells"]["adjoint"]["coupling"][0]) < 0.05
    assert "grain_force = adjoint" in table.markdown(data)


def _published(root: Path, preset: str, slopes: list[float], gains: list[float]) -> Path:
    """A published campaign part with one analysis per realisation."""
    folder = root / "analyses"
    folder.mkdir(parents=True, exist_ok=True)
    for i, (slope, gain) in enumerate(zip(slopes, gains), start=1):
        analysis = {"extremum_slope": {"ratio_eq36": slope},
                    "transfer_function": {"low_band": {"gain_ratio_median": gain}}}  # fmt: skip
        (folder / f"{preset}_r{i}.json").write_text(json.dumps({"analysis": analysis}))
    return root


@pytest.mark.parametrize(
    ("oneway", "twoway", "gain", "verdict"),
    [
        ([0.9, 1.0, 1.1], [0.2, 0.15, 0.25], 1.0, "the feedback"),
        ([0.2, 0.3, 0.25], [0.2, 0.15, 0.25], 1.0, "something else"),
        ([0.9, 1.0, 1.1], [0.6, 0.7, 0.8], 1.0, "undecided"),  # two-way not below 0.5
        ([0.5, 0.2, 1.1], [0.2, 0.15, 0.25], 1.0, "undecided"),  # within 2 s.e.
        ([0.9, 1.0, 1.1], [0.2, 0.15, 0.25], 0.5, "the feedback (one-way gain 0.50"),
    ],
)
def test_oneway_reading_follows_the_rule(tmp_path, oneway, twoway, gain, verdict) -> None:
    """studies/coupling/oneway.py applies docs/physics.md's reading to published parts."""
    study = _script("coupling", "oneway.py")
    one = _published(tmp_path / "one", "D11", oneway, [gain] * 3)
    two = _published(tmp_path / "two", "D11", twoway, [0.2] * 3)
    (row,) = study.table(study.collect([one]), study.collect([two]))
    assert row["preset"] == "D11" and row["paired"] == ["r1", "r2", "r3"]
    assert row["reading"].startswith(verdict)
    d = np.subtract(oneway, twoway)
    assert row["slope_difference"][0] == pytest.approx(d.mean())
    assert row["slope_difference"][1] == pytest.approx(d.std(ddof=1) / math.sqrt(3))


def _refine_study(preset: str, coarse: list[float], fine: list[float], seeds=None) -> dict:
    """A convergence-table study of ``fluid.grid_spacing`` 2.0 → 1.5 with both measures of
    the default rule set to the given values per seed."""
    seeds = seeds or list(range(1, len(coarse) + 1))

    def runs(values):
        return [{"pmax_q999": v, "p_extremum": 2 * v, "seed": float(s)}
                for s, v in zip(seeds, values)]  # fmt: skip

    return {"base": preset, "key": "fluid.grid_spacing", "values": ["2.0", "1.5"],
            "cells": {"2.0": runs(coarse), "1.5": runs(fine)}}  # fmt: skip


def test_default_rule_follows_physics_md() -> None:
    """studies/coupling/default_rule.py: the adjoint force becomes the default only when it
    passes (a) and, at all of D9, D11 and D12 with 5 packings, neither measure moves beyond
    2 s.e. on refinement; a preset that moves keeps central; missing ones are incomplete."""
    rule = _script("coupling", "default_rule.py")
    exact = json.loads((ROOT / "studies/exact/results/exact.json").read_text())
    assert rule.part_a(exact, "adjoint")[0] and not rule.part_a(exact, "central")[0]
    coarse = [10.0, 11.0, 9.0, 10.5, 9.5]
    noise = [10.2, 10.8, 9.3, 10.4, 9.6]  # Δ +0.2, −0.2, +0.3, −0.1, +0.1: 0.9 s.e.
    moved = [12.0, 13.1, 10.9, 12.4, 11.6]  # Δ ≈ +2 each: far beyond 2 s.e.
    stable = [_refine_study(p, coarse, noise) for p in rule.PRESETS]
    assert rule.decide(exact, stable)["default"] == "adjoint"
    one_moves = stable[:2] + [_refine_study("D12", coarse, moved)]
    r = rule.decide(exact, one_moves)
    assert r["default"] == "central" and "fails (b) at D12" in r["verdict"]
    assert r["part_b_adjoint"]["D12"]["measures"]["pmax_q999"]["delta"] == pytest.approx(
        np.mean(np.subtract(moved, coarse))
    )
    r = rule.decide(exact, stable[1:])
    assert r["default"] == "central" and r["verdict"].startswith("incomplete")
    # a preset split over two sessions (seeds 1-3, then 4-5) merges to the same result
    split = stable[:2] + [
        _refine_study("D12", coarse[:3], noise[:3], seeds=[1, 2, 3]),
        _refine_study("D12", coarse[3:], noise[3:], seeds=[4, 5]),
    ]
    assert rule.decide(exact, split)["default"] == "adjoint"
    with pytest.raises(ValueError, match="twice"):
        rule.decide(exact, stable + [_refine_study("D12", coarse, noise)])


def test_width_study_measures_a_sweep(sweep: Path, tmp_path: Path) -> None:
    """studies/width/width.py measures the runs a sweep writes and assembles its report."""
    width = _script("width", "width.py")
    (run,) = [p for p in sorted(sweep.iterdir()) if p.name.endswith("central_r0")]
    rec = width.measure_run(run, t_from=0.001)
    assert rec["columns"] == 24 and rec["seed"] == 1 and rec["fluid"]
    assert math.isfinite(rec["pmean_std"]) and rec["pmean_std"] > 0
    # the decades hold the variance of P̄ above 10 Hz (the segment is 0.05 s: none here)
    assert len(rec["spectrum"]["power"]) == len(width.DECADES)
    c = rec["correlation"]
    assert c["snapshots"] >= 1 and c["c"][0] == 1.0 and 0 < c["xi"] <= c["half_period"]
    snap = rec["peak_snapshot"]
    assert np.asarray(snap["pressure"]).shape == (len(snap["grid_y"]), len(snap["grid_x"]))
    folder = tmp_path / "d12_width"
    folder.mkdir()
    (folder / "a.json").write_text(json.dumps(rec))
    out = width.report(tmp_path, figure_folder=None)
    (v,) = out["d12_width"]["verdicts"][:1]
    assert v["verdict"] == "incomplete"  # one width, one packing
    assert "No runs measured yet" in (tmp_path / "width.md").read_text()  # D11, stress


def _width_runs(rates: dict[int, list[float]], stds: dict[int, list[float]]) -> list[dict]:
    return [{"columns": w, "events_per_s": r, "pmean_std": s, "seed": i}
            for w in rates for i, (r, s) in enumerate(zip(rates[w], stds[w]))]  # fmt: skip


def test_width_rule_without_events_at_24_columns_is_undecided() -> None:
    """No event at either width is not liquefaction that survives the width: undecided."""
    width = _script("width", "width.py")
    rates = {24: [0.0] * 5, 96: [0.0] * 5}
    stds = {24: [0.6, 0.62, 0.58, 0.6, 0.6], 96: [0.3, 0.31, 0.29, 0.3, 0.3]}
    v = width.verdict(_width_runs(rates, stds))
    assert v["verdict"] == "undecided" and "cannot tell" in v["why"]
    assert not v["survives"] and not v["rate_drop"] and v["self_averaging"]


@pytest.mark.parametrize(
    ("r96", "std96", "verdict"),
    [
        ([0.0, 0.0, 2.0, 0.0, 0.0], [0.3, 0.31, 0.29, 0.3, 0.3], "finite-size effect"),
        ([0.0, 0.0, 2.0, 0.0, 0.0], [0.6, 0.61, 0.59, 0.6, 0.6], "undecided"),  # std flat
        ([20.0, 16.0, 24.0, 18.0, 22.0], [0.6, 0.61, 0.59, 0.6, 0.6], "survives the width"),
        ([0.0, 0.0, 2.0, 0.0], [0.3, 0.31, 0.29, 0.3], "incomplete"),  # 4 packings
    ],
)
def test_width_rule_follows_the_readme(r96, std96, verdict) -> None:
    """The width study's rule (studies/width/README.md) on synthetic runs."""
    width = _script("width", "width.py")
    rates = {24: [10.0, 8.0, 12.0, 9.0, 11.0], 48: [4.0] * 5, 96: r96}
    stds = {24: [0.6, 0.62, 0.58, 0.6, 0.6], 48: [0.42] * 5, 96: std96}
    stds[48] = [0.42, 0.43, 0.41, 0.42, 0.42] if std96[0] < 0.5 else [0.6] * 5
    v = width.verdict(_width_runs(rates, stds))
    assert v["verdict"] == verdict
    if verdict != "incomplete":
        x = np.log([w for w in rates for _ in rates[w]])
        y = np.log([s for w in stds for s in stds[w]])
        assert v["slope"] == pytest.approx(np.polyfit(x, y, 1)[0])


@pytest.mark.parametrize(
    ("dry", "drained", "verdict"),
    [
        ([0.5, 0.52, 0.48, 0.51, 0.49], [0.3, 0.33, 0.29, 0.31, 0.3], "brings the runaway forward"),
        ([0.5, 0.52, 0.48, 0.51, 0.49], [0.6, 0.63, 0.59, 0.61, 0.6], "delays"),
        ([0.5, 0.52, 0.48, 0.51, 0.49], [0.51, 0.5, 0.5, 0.5, 0.5], "no measurable effect"),
    ],
)
def test_stress_rule_follows_the_readme(dry, drained, verdict) -> None:
    """Dry against drained runaway thresholds, paired by packing seed."""
    width = _script("width", "width.py")
    runs = [{"fluid": f, "seed": i, "runaway": {"runaway": True, "threshold_ratio": t,
                                                "creep_velocity": 0.01}}
            for f, arm in ((False, dry), (True, drained)) for i, t in enumerate(arm)]  # fmt: skip
    v = width.stress_verdict(runs)
    assert verdict in v["verdict"]
    assert v["paired"]["diff_mean"] == pytest.approx(np.mean(np.subtract(drained, dry)))
    assert v["dry"]["scatter_sd"] == pytest.approx(np.std(dry, ddof=1))
