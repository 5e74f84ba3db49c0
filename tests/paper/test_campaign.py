"""Campaign runner: a reduced campaign through the real code path, resume, claims, Dask."""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import numpy as np
import pytest

from poregrain.ensemble import plan
from poregrain.ensemble.legs import LEGS_FILE as LEGS
from poregrain.errors import ConfigError
from poregrain.paper import cli as campaign_cli
from poregrain.paper.campaign import run_campaign
from poregrain.paper.claims import CLAIMS, PAPER_CLAIMS, evaluate_claims

TINY = ("layer.rows=6", "run.output_interval=5e-5", "run.checkpoint_interval=0.05")
DURATION = 0.002
PRESETS = ("D1", "U13")


def _quiet(text: str) -> None:
    pass


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("campaign") / "table1"
    result = run_campaign(
        "table1",
        out,
        workers=2,
        duration=DURATION,
        presets=PRESETS,
        overrides=TINY,
        log=_quiet,
        doc=out.parent / "docs" / "reproduction.md",
    )
    return out, result


def test_reduced_campaign(finished) -> None:
    out, result = finished
    assert set(result["runs"]) == set(PRESETS)
    for p in PRESETS:
        summary = json.loads((out / p / "summary.json").read_text())
        assert summary["stop_reason"] == "stop_time"
        assert summary["config"]["run"]["duration"] == DURATION
        assert (out / p / "analysis.json").exists()
        assert result["runs"][p]["action"] == "fresh" and result["runs"][p]["error"] is None
    report = (out / "report.md").read_text()
    assert "| claim | runs | paper | ours | holds |" in report
    assert "U14 steady liquefaction" in report and "not evaluated" in report
    assert "figures/campaign_slope.png" in report and "D1/figures/timeseries.png" in report
    assert (out / "figures" / "campaign_undrained.png").exists()
    doc = (out.parent / "docs" / "reproduction.md").read_text()
    assert "](../table1/figures/campaign_slope.png)" in doc
    assert doc.split("## Figures")[0] == report.split("## Figures")[0]
    data = json.loads((out / "campaign.json").read_text())
    every = (*CLAIMS, *PAPER_CLAIMS)  # the seven and the paper's other statements
    assert {c["key"] for c in data["claims"]} == {c[0] for c in every}
    assert all(row["total_wall_s"] > 0 for row in data["table"])
    assert data["settings"]["duration"] == DURATION


def test_resume_after_interruption(finished) -> None:
    out, first = finished
    d1_summary = (out / "D1" / "summary.json").stat().st_mtime_ns
    u13 = out / "U13"
    rows_before = _rows(u13)
    # an interrupted run: no summary, output.h5 past the newest checkpoint it will resume from
    (u13 / "summary.json").unlink()
    checkpoints = sorted((u13 / "checkpoints").glob("checkpoint_*.npz"))
    assert checkpoints, "checkpoint_interval=0.05 s should have left checkpoints"
    for extra in checkpoints[1:]:
        extra.unlink()
    assert plan.plan_run(out / "D1", _config("D1")) == plan.SKIP
    assert plan.plan_run(u13, _config("U13")) == plan.RESUME
    result = run_campaign(
        "table1", out, workers=1, duration=DURATION, presets=PRESETS, overrides=TINY, log=_quiet
    )
    assert result["runs"]["D1"]["action"] == "skip"
    assert (out / "D1" / "summary.json").stat().st_mtime_ns == d1_summary
    assert result["runs"]["U13"]["action"] == "resume"
    assert json.loads((u13 / "summary.json").read_text())["stop_reason"] == "stop_time"
    assert _rows(u13) == rows_before  # the resumed file is the uninterrupted one
    legs = json.loads((u13 / LEGS).read_text())
    assert [leg["action"] for leg in legs] == ["fresh", "resume"]


def test_fresh_without_checkpoint_and_refused_mismatch(finished, tmp_path: Path) -> None:
    out, _ = finished
    import shutil

    copy = tmp_path / "D1"
    shutil.copytree(out / "D1", copy)
    (copy / "summary.json").unlink()
    shutil.rmtree(copy / "checkpoints")
    assert plan.plan_run(copy, _config("D1")) == plan.FRESH
    with pytest.raises(ConfigError, match="another configuration"):
        plan.plan_run(copy, _config("D1", duration=0.003))
    with pytest.raises(ConfigError, match="another configuration"):
        run_campaign("table1", out, duration=0.003, presets=["D1"], overrides=TINY, log=_quiet)


def _config(preset: str, duration: float = DURATION):
    return plan._config_for(preset, duration, TINY)


def _rows(run: Path) -> list[float]:
    from poregrain.write.hdf5 import read_timeseries

    return read_timeseries(run)["time"].tolist()


def test_bad_arguments(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="unknown campaign"):
        run_campaign("table2", tmp_path)
    with pytest.raises(ConfigError):
        run_campaign("table1", tmp_path, presets=["D99"])
    with pytest.raises(ConfigError, match="workers"):
        run_campaign("table1", tmp_path, workers=0, presets=["D1"])
    assert not any(tmp_path.iterdir())  # refused before anything ran


def _analysis(**parts) -> dict:
    base = {
        "parameters": {"drained": True, "undrained": False, "k0": 1e-12, "de": 1e-3},
        "correlations": {"r_rate": -0.9, "r_porosity": 0.1},
        "extremum_slope": {"slope": 100.0, "ratio_eq36": 1.2, "ratio_model": 1.0},
        "undrained": {},
        "liquefaction": {"count": 0, "friction_min": 0.2, "events": []},
        "steady": {
            "pressure_over_sigma_n": 0.0,
            "friction": 0.5,
            "pressure_mean_run": 0.0,
            "r_friction_pressure": 0.0,
        },
    }
    for key, value in parts.items():
        base[key] = {**base[key], **value}
    return base


def test_claims() -> None:
    analyses = {
        "D1": _analysis(),
        "D2": _analysis(correlations={"r_rate": -0.3, "r_porosity": 0.1}),
        "D9": _analysis(extremum_slope={"slope": 1.0, "ratio_eq36": 3.0, "ratio_model": 2.5}),
        "D11": _analysis(
            liquefaction={"count": 1, "events": [{"start": 0.32, "pressure_mean": 1.9e6}]}
        ),
        "U13": _analysis(
            undrained={"ratio": 1.05, "slope": 1.5e10, "phi_initial": 0.17},
            steady={"pressure_mean_run": -1e5, "r_friction_pressure": -0.8},
        ),
        "U14": _analysis(
            undrained={"ratio": 0.8}, steady={"pressure_over_sigma_n": 0.97, "friction": 0.01}
        ),
    }
    claims = {c["key"]: c for c in evaluate_claims(analyses)}
    assert claims["rate_not_porosity"]["holds"] == "no"  # D2's r is too weak
    assert "D2: r(P̄,dΦ/dt) -0.30" in claims["rate_not_porosity"]["ours"]
    assert claims["fig18_slope"]["holds"] == "no"  # D9 off by 3
    assert claims["eq34_undrained"]["holds"] == "no"  # U14 20 % off
    assert claims["liquefaction_d11_d12"]["holds"] == "yes"
    assert claims["liquefaction_d11_d12"]["missing"] == ["D12"]
    assert claims["no_liquefaction_d1_d5"]["holds"] == "yes"
    assert claims["u13_hardening"]["holds"] == "yes"
    assert claims["u14_steady_liquefaction"]["holds"] == "yes"
    none = evaluate_claims({})
    assert {c["holds"] for c in none} == {"not evaluated"}


def test_cli_registration(tmp_path: Path, capsys) -> None:
    parser = argparse.ArgumentParser(prog="poregrain")
    campaign_cli.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["campaign", "table1", "--out", str(tmp_path), "--duration", "-1"])
    assert args.func(args) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("poregrain campaign: error:") and "\n" not in err
    args = parser.parse_args(
        ["campaign", "table1", "--out", str(tmp_path), "--presets", "D1,X", "--set", "a.b=1"]
    )
    assert args.presets == "D1,X" and args.set == ["a.b=1"]
    assert args.func(args) == 2


def test_main_cli_knows_campaign() -> None:
    from poregrain.cli import build_parser

    args = build_parser().parse_args(["campaign", "table1", "--out", "x", "--workers", "3"])
    assert args.func is campaign_cli._campaign_command


@pytest.mark.slow  # a Dask cluster of worker processes (about 25 s); the sweep tests Dask too
def test_dask_local_cluster(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, processes=True, threads_per_worker=1, dashboard_address=None
    ) as cluster:
        result = run_campaign(
            "table1",
            tmp_path / "dask",
            duration=DURATION,
            presets=["D1"],
            scheduler=cluster.scheduler_address,
            overrides=TINY,
            log=_quiet,
        )
    rec = result["runs"]["D1"]
    assert rec["error"] is None and rec["stop_reason"] == "stop_time"
    assert rec["pid"] != __import__("os").getpid()  # ran on the cluster's worker
    assert (tmp_path / "dask" / "report.md").exists()


def test_claims_on_ensembles_use_means_and_show_the_spread() -> None:
    runs = {}
    for i, r in enumerate((-0.55, -0.65, -0.75), start=1):
        runs[f"D7/r{i}"] = _analysis(correlations={"r_rate": r, "r_porosity": 0.05})
    for i, count in enumerate((0, 2, 2), start=1):
        runs[f"D11/r{i}"] = _analysis(liquefaction={"count": count, "raw": {"count": 5}})
        runs[f"D12/r{i}"] = _analysis(liquefaction={"count": 1, "raw": {"count": 3}})
    runs["D3/r1"] = _analysis()
    runs["D3/r2"] = _analysis(liquefaction={"count": 1})
    claims = {c["key"]: c for c in evaluate_claims(runs)}
    rate = claims["rate_not_porosity"]
    assert rate["holds"] == "yes" and rate["realisations"]["D7"] == 3
    assert "D7 (n=3): r(P̄,dΦ/dt) -0.65 ± 0.06" in rate["ours"]
    assert claims["liquefaction_d11_d12"]["holds"] == "yes"  # mean counts 1.33 and 1
    assert "raw μ_a ≤ 0 dips 5" in claims["liquefaction_d11_d12"]["ours"]
    # one event in any realisation of D1-D5 breaks "no liquefaction"
    assert claims["no_liquefaction_d1_d5"]["holds"] == "no"
    runs["D11/r1"] = _analysis(liquefaction={"count": 0})
    runs["D11/r2"] = _analysis(liquefaction={"count": 0})
    assert evaluate_claims(runs)[3]["holds"] == "no"  # D11 mean 0.67 < 1


def test_mean_se() -> None:
    from poregrain.paper.claims import mean_se

    mean, se, n = mean_se([1.0, 3.0, float("nan")])
    assert (mean, n) == (2.0, 2) and se == pytest.approx(1.0)
    assert mean_se([])[2] == 0


@pytest.mark.slow  # a campaign of its own (about 20 s): make slow
def test_realisations_run_with_their_own_seeds(tmp_path: Path) -> None:
    out = tmp_path / "ens"
    result = run_campaign(
        "table1",
        out,
        workers=2,
        duration=0.001,
        presets=["D1"],
        overrides=TINY,
        log=_quiet,
        realisations=2,
    )
    assert set(result["runs"]) == {"D1/r1", "D1/r2"}
    seeds = [
        json.loads((out / "D1" / f"r{i}" / "summary.json").read_text())["config"]["run"]["seed"]
        for i in (1, 2)
    ]
    assert seeds == [1, 2]
    claims = {c["key"]: c for c in result["claims"]}
    assert claims["fig18_slope"]["realisations"] == {"D1": 2}
    assert "D1 (n=2)" in claims["fig18_slope"]["ours"]
    again = run_campaign(
        "table1", out, duration=0.001, presets=["D1"], overrides=TINY, log=_quiet, realisations=2
    )
    assert {r["action"] for r in again["runs"].values()} == {"skip"}
    with pytest.raises(ConfigError, match="realisations"):
        run_campaign("table1", out, presets=["D1"], realisations=0, log=_quiet)


def test_only_runs_the_named_realisation_with_its_planned_seed(tmp_path: Path) -> None:
    out = tmp_path / "part"
    with pytest.raises(ConfigError, match="D1/r3.*planned: D1/r1, D1/r2"):
        run_campaign("table1", out, presets=["D1"], realisations=2, only=["D1/r3"], log=_quiet)
    assert not out.exists()  # refused before anything ran
    result = run_campaign(
        "table1",
        out,
        duration=0.001,
        presets=["D1"],
        overrides=TINY,
        log=_quiet,
        realisations=2,
        only=["D1/r2"],
    )
    assert set(result["runs"]) == {"D1/r2"}
    assert not (out / "D1" / "r1").exists()
    summary = json.loads((out / "D1" / "r2" / "summary.json").read_text())
    assert summary["config"]["run"]["seed"] == 2


@pytest.mark.slow  # a campaign of its own with its figures (about 20 s): make slow
def test_report_draws_fig8_and_the_runs_analysis_figures(tmp_path: Path) -> None:
    out = tmp_path / "pair"
    result = run_campaign(
        "table1",
        out,
        workers=2,
        duration=0.001,
        presets=["D3", "D9"],
        overrides=TINY,
        log=_quiet,
        publish=tmp_path / "part",
    )
    assert (out / "figures" / "campaign_fig8.png").exists()
    report = Path(result["report"]).read_text()
    assert "campaign_fig8.png" in report
    assert "D9/figures/analysis_window_scan.png" in report
    for name in ("analysis_correlation.png", "analysis_slope.png"):  # Figs. 9/10 and 18
        assert f"D9/figures/{name}" in report
        assert (tmp_path / "part" / "figures" / f"D9_figures_{name}").exists()
    # a published part keeps each preset's Fig. 8 curves, and a combined report draws Fig. 8
    from poregrain.paper.publish import combine_published, read_series

    series = read_series(tmp_path / "part" / "series" / "D9.npz")
    assert set(series) == {"time", "porosity", "porosity_rate", "pressure_mean", "friction",
                           "rate_source"}  # fmt: skip
    assert series["rate_source"].startswith("window")
    assert series["time"].size <= 4000 and np.all(np.diff(series["time"]) > 0)
    path = combine_published([tmp_path / "part"], tmp_path / "all")
    assert (tmp_path / "all" / "figures" / "campaign_fig8.png").exists()
    assert "](figures/campaign_fig8.png)" in path.read_text()


@pytest.mark.slow  # report, publish and combine of a second campaign (about 15 s)
def test_report_only_publish_and_combine(finished, tmp_path: Path) -> None:
    """Judge what is finished without running, publish it, combine published parts."""
    out, _ = finished
    result = run_campaign(
        "table1",
        out,
        duration=DURATION,
        presets=[*PRESETS, "D3"],
        overrides=TINY,
        log=_quiet,
        report_only=True,
        publish=tmp_path / "part_a",
    )
    assert result["runs"]["D3"]["action"] == "not finished"
    assert not (out / "D3" / "summary.json").exists()  # nothing ran
    part_a = tmp_path / "part_a"
    assert sorted(p.name for p in (part_a / "analyses").glob("*.json")) == ["D1.json", "U13.json"]
    entry = json.loads((part_a / "analyses" / "U13.json").read_text())
    assert entry["run"] == "U13" and "undrained" in entry["analysis"]
    assert entry["summary"]["stop_reason"] == "stop_time"
    report = (part_a / "report.md").read_text()
    links = [line.split("](")[1].rstrip(")") for line in report.splitlines() if "![" in line]
    assert links and all((part_a / link).exists() for link in links)

    part_b = tmp_path / "runs_b"
    run_campaign(
        "table1", part_b, duration=0.001, presets=["D2"], overrides=TINY, log=_quiet,
        publish=tmp_path / "part_b",
    )  # fmt: skip
    from poregrain.paper.publish import combine_published

    path = combine_published([part_a, tmp_path / "part_b"], tmp_path / "all")
    claims = {c["key"]: c for c in json.loads((path.parent / "claims.json").read_text())["claims"]}
    assert claims["fig18_slope"]["realisations"] == {"D1": 1, "D2": 1}
    assert claims["eq34_undrained"]["source"] == "combined"
    assert (tmp_path / "all" / "figures" / "campaign_slope.png").exists()  # D1 and D2
    assert "](figures/campaign_slope.png)" in path.read_text()
    with pytest.raises(ConfigError, match="published in both"):
        combine_published([part_a, part_a], tmp_path / "twice")

    legacy = tmp_path / "legacy"  # published before analyses were: claim rows only
    legacy.mkdir()
    (legacy / "campaign.json").write_text((part_a / "campaign.json").read_text())
    path = combine_published([legacy, tmp_path / "part_b"], tmp_path / "mixed")
    claims = {c["key"]: c for c in json.loads((path.parent / "claims.json").read_text())["claims"]}
    assert claims["eq34_undrained"]["source"].startswith("carried over from")
    judged = json.loads((part_a / "campaign.json").read_text())["claims"]
    assert claims["eq34_undrained"]["holds"] == next(
        c["holds"] for c in judged if c["key"] == "eq34_undrained"
    )
    assert claims["fig18_slope"]["realisations"] == {"D2": 1}
    text = path.read_text()
    assert "carried over" in text
    assert "partial: " in text  # one realisation per preset: no verdict yet
    legacy_rows = [line for line in text.splitlines() if f"| {legacy} | stop_time" in line]
    assert legacy_rows and all("its part's claims (carried over)" in r for r in legacy_rows)
    assert f"| D3 | {legacy} | — | — | — | — |" in text  # not finished: judged by nothing
    # the legacy part's runs published again with analyses: those count, the old rows not
    path = combine_published([legacy, part_a], tmp_path / "again")
    rows = [line for line in path.read_text().splitlines() if line.startswith("| U13 |")]
    assert len(rows) == 2
    assert f"no: superseded by {part_a}" in next(r for r in rows if f"| {legacy} |" in r)
    assert next(r for r in rows if f"| {part_a} |" in r).endswith("| analysis |")
    from poregrain.paper.publish import verdict

    full = {"holds": "yes", "runs": ["D1"], "missing": [], "realisations": {"D1": 3}}
    assert verdict(full) == "**yes**"
    assert verdict({**full, "realisations": {"D1": 2}}).startswith("partial: yes so far")
    assert verdict({**full, "holds": "not evaluated"}) == "**not evaluated**"


def test_combine_fills_the_claims_table_of_a_doc(finished, tmp_path: Path, capsys) -> None:
    """``--combine … --doc`` replaces the table between the markers and keeps the rest."""
    from poregrain.cli import main
    from poregrain.paper.publish import CLAIMS_BEGIN, CLAIMS_END

    out, _ = finished
    part = tmp_path / "part"
    run_campaign(
        "table1", out, duration=DURATION, presets=list(PRESETS), overrides=TINY, log=_quiet,
        report_only=True, publish=part,
    )  # fmt: skip
    doc = tmp_path / "docs" / "repro.md"
    doc.parent.mkdir()
    doc.write_text(f"# Title\n\nkept above\n{CLAIMS_BEGIN}\nold table\n{CLAIMS_END}\nkept below\n")
    combined = tmp_path / "docs" / "all"
    args = ["campaign", "table1", "--combine", str(part), "--out", str(combined)]
    assert main([*args, "--doc", str(doc)]) == 0
    text = doc.read_text()
    assert "old table" not in text
    assert text.startswith("# Title\n\nkept above\n") and text.endswith(
        f"{CLAIMS_END}\nkept below\n"
    )
    assert "From [`all/report.md`](all/report.md): every claim judged once" in text
    assert not re.search(r"\d{4}-\d{2}-\d{2}", text)  # no date in the doc
    table = [line for line in text.splitlines() if line.startswith("|")]
    report = (combined / "report.md").read_text().splitlines()
    assert table[0] == "| claim | runs | paper | ours | holds | why | judged |"
    assert table[1] == "|---|---|---|---|---|---|---|"
    n_claims = len(CLAIMS) + len(PAPER_CLAIMS)
    assert all(row in report for row in table) and len(table) == 2 + n_claims  # header, rule
    bare = tmp_path / "bare.md"
    bare.write_text("no markers\n")
    elsewhere = tmp_path / "elsewhere"
    assert main([*args[:-1], str(elsewhere), "--doc", str(bare)]) == 2
    assert "has no claims section to fill" in capsys.readouterr().err
    assert not elsewhere.exists() and bare.read_text() == "no markers\n"  # refused first


def test_the_why_column_comes_from_causes_toml_for_the_verdict_it_explains(
    tmp_path: Path,
) -> None:
    """``causes.toml`` beside the combined report fills the *why* column: its links are
    rewritten for the doc's folder, and a cause written for another verdict is not shown."""
    from poregrain.paper.publish import (
        CLAIMS_BEGIN,
        CLAIMS_END,
        _why,
        fill_claims,
        read_causes,
    )

    dest = tmp_path / "studies" / "t1"
    dest.mkdir(parents=True)
    (dest / "causes.toml").write_text(
        '[a]\nholds = "no"\nwhy = "see [the replays](../coupling/oneway.md) | here"\n'
        '[b]\nholds = "no"\nwhy = "an old cause"\n'
    )
    causes = read_causes(dest)
    base = {"runs": ["D1"], "paper": "p", "ours": "o", "missing": [], "source": "combined"}
    base["realisations"] = {"D1": 3}
    claims = [{**base, "key": "a", "claim": "A", "holds": "no"}]
    claims += [{**base, "key": "b", "claim": "B", "holds": "yes"}]
    claims += [{**base, "key": "c", "claim": "C", "holds": "yes"}]
    for claim in claims:
        claim["why"] = _why(claim, causes.get(claim["key"]))
    assert claims[1]["why"].startswith("(the cause in causes.toml explains the verdict 'no'")
    assert claims[2]["why"] == ""
    (dest / "claims.json").write_text(json.dumps({"written": "2000-01-01", "claims": claims}))
    (dest / "report.md").write_text("report\n")
    doc = tmp_path / "docs" / "page.md"
    doc.parent.mkdir()
    doc.write_text(f"{CLAIMS_BEGIN}\n{CLAIMS_END}\n")
    text = fill_claims(doc, dest / "report.md").read_text()
    assert "2000" not in text and "`causes.toml` beside it" in text
    rows = [line for line in text.splitlines() if line.startswith("| ")][1:]
    assert "[the replays](../studies/coupling/oneway.md) \\| here | combined |" in rows[0]
    assert "an old cause" not in rows[1] and rows[2].endswith("| — | combined |")
    (dest / "causes.toml").write_text('[a]\nwhy = "no verdict"\n')
    with pytest.raises(ConfigError, match="needs holds"):
        read_causes(dest)


def test_trim_analysis_keeps_counts_and_the_first_events() -> None:
    from poregrain.paper.publish import MAX_EVENTS, trim_analysis

    events = [{"start": float(i)} for i in range(3 * MAX_EVENTS)]
    liq = {"count": len(events), "events": events, "raw": {"count": 5, "events": events[:5]}}
    out = trim_analysis({"liquefaction": liq, "profiles": [{"time": 0.1, "z": [0.0, 1.0]}]})
    assert out["liquefaction"]["count"] == 3 * MAX_EVENTS
    assert out["liquefaction"]["events"] == events[:MAX_EVENTS]
    assert out["liquefaction"]["raw"]["events"] == events[:5]  # short lists stay whole
    assert out["profiles"] == [{"time": 0.1}]
    assert any("liquefaction.events" in note for note in out["trimmed"])
    assert len(liq["events"]) == 3 * MAX_EVENTS  # the input is not changed


def test_a_held_run_folder_is_skipped_and_said(tmp_path: Path) -> None:
    import os
    import socket

    from poregrain.run_folder import acquire_run_folder

    out = tmp_path / "table1"
    lock = acquire_run_folder(out / "D1")  # another process's run, as far as workers can tell
    messages: list[str] = []
    try:
        result = run_campaign(
            "table1",
            out,
            duration=1e-4,
            presets=["D1"],
            overrides=("layer.rows=2", "layer.columns=4"),
            analyze=False,
            log=messages.append,
        )
    finally:
        lock.release()
    record = result["runs"]["D1"]
    holder = f"in use by PID {os.getpid()} on {socket.gethostname()} (started "
    assert record["action"] == "held" and record["error"] is None
    assert holder in record["held"] and record["held"].endswith("; not run here")
    said = [m for m in messages if m.startswith("campaign table1: D1 skipped: ")]
    assert len(said) == 1 and holder in said[0], messages
    assert list((out / "D1").iterdir()) == []  # the worker wrote nothing into it


@pytest.mark.slow  # a campaign killed and rerun (about 25 s); the sweep's kill test is in make test
def test_killed_campaign_rerun_runs_each_run_once(tmp_path: Path) -> None:
    """kill -9 of the whole campaign (parent and both workers) after two runs finished and
    while the third runs: the rerun skips the finished runs, takes over the third's stale
    lock and resumes it from its checkpoint; each run is run (to its end) once.

    Three runs on two workers: the third starts when a worker is free, so there is a run in
    progress after one finished (two runs started together also end together, each drawing
    its figures for seconds before its summary.json). The campaign runs in a subprocess
    of its own process group, through :func:`run_campaign` as ``poregrain
    campaign`` calls it, but without the run analysis (about 13 s a run of figures that have
    nothing to do with the locks). Each run is 3 ms of shear, long enough that the last one
    is still stepping, with a checkpoint, when the second has released its lock, also when
    pytest-xdist workers load the machine (at 1 ms the window could close unseen)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "table1"
    code = (
        "from poregrain.paper.campaign import run_campaign; "
        f"run_campaign('table1', {str(out)!r}, workers=2, duration=0.003, presets=['U13'], "
        f"realisations=3, overrides={list(TINY)!r}, analyze=False)"
    )

    def start(log_name: str) -> subprocess.Popen:
        with (tmp_path / log_name).open("w") as log:
            return subprocess.Popen(
                [sys.executable, "-c", code],
                stdout=log,
                stderr=log,
                start_new_session=True,  # its own process group: the parent and its workers
            )

    def finished(run: Path) -> bool:  # summary written, leg recorded, lock released
        return (run / "summary.json").exists() and not (run / "run.lock").exists()

    def running(run: Path) -> bool:  # holds its lock, has a checkpoint, not at its end
        return (
            (run / "run.lock").exists()
            and not (run / "summary.json").exists()
            and any((run / "checkpoints").glob("checkpoint_*.npz"))
        )

    runs = [out / "U13" / f"r{i}" for i in (1, 2, 3)]
    first = start("first.log")
    try:
        deadline = time.monotonic() + 120
        while True:
            done = [r for r in runs if finished(r)]
            busy = [r for r in runs if running(r)]
            if len(done) == 2 and busy:
                break
            assert first.poll() is None, (tmp_path / "first.log").read_text()[-2000:]
            assert time.monotonic() < deadline, "no run in progress after two finished"
            time.sleep(0.005)
        os.killpg(first.pid, signal.SIGKILL)
        first.wait(timeout=60)
    finally:
        if first.poll() is None:
            os.killpg(first.pid, signal.SIGKILL)
    (killed,) = busy
    assert not (killed / "summary.json").exists(), "the third run finished before the kill"
    stale = json.loads((killed / "run.lock").read_text())
    names = ("summary.json", "output.h5", "campaign_legs.json", "run.log")
    kept = {
        (run, name): ((run / name).read_bytes(), (run / name).stat().st_mtime_ns)
        for run in done
        for name in names
    }

    again = start("rerun.log")
    try:
        assert again.wait(timeout=120) == 0, (tmp_path / "rerun.log").read_text()[-2000:]
    finally:
        if again.poll() is None:
            os.killpg(again.pid, signal.SIGKILL)
    said = (tmp_path / "rerun.log").read_text()
    label = {run: f"U13/{run.name}" for run in runs}
    for run in done:
        assert f"campaign table1: {label[run]}: skip" in said
    assert f"campaign table1: {label[killed]}: resume" in said
    assert "skipped: in use by" not in said  # no run was found held by another process
    for (run, name), (data, mtime) in kept.items():  # the finished runs were not run again
        assert (run / name).read_bytes() == data, (run, name)
        assert (run / name).stat().st_mtime_ns == mtime, (run, name)
    log = (killed / "run.log").read_text()
    assert f"taking over the lock of PID {stale['pid']} on" in log
    assert "no checkpoint in" not in log  # resumed from the killed leg's checkpoint
    assert log.count("campaign: fresh ") == 1  # the killed leg
    assert log.count("campaign: resume ") == 1  # and the rerun's: no other worker ran it
    # the killed leg never ended, so it was never recorded
    assert [leg["action"] for leg in json.loads((killed / LEGS).read_text())] == ["resume"]
    for run in done:
        assert [leg["action"] for leg in json.loads((run / LEGS).read_text())] == ["fresh"]
        assert (run / "run.log").read_text().count("campaign: ") == 1
    assert not (killed / "run.lock").exists()
    report = json.loads((out / "campaign.json").read_text())
    rows = {row["preset"]: row for row in report["table"]}
    assert {p: (r["stop_reason"], r["legs"], r["error"]) for p, r in rows.items()} == {
        label[run]: ("stop_time", 1, None) for run in runs
    }
    assert {rows[label[run]]["action"] for run in done} == {"skip"}
    assert rows[label[killed]]["action"] == "resume"
