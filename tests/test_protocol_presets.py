"""The loading-protocol presets: listed by `poregrain presets`, each runs a short while from
the command line, and its analysis holds the protocol's measures."""

from __future__ import annotations

import json

import pytest

from poregrain.cli import main

PROTOCOLS = ("velocity-steps", "spring-slider", "stress-ramp", "cyclic-soil")


def test_presets_lists_the_protocols(capsys):
    assert main(["presets"]) == 0
    out = capsys.readouterr().out
    for name in PROTOCOLS:
        assert name in out


@pytest.mark.parametrize("name", PROTOCOLS)
def test_protocol_preset_runs_with_a_short_duration(tmp_path, name):
    out = tmp_path / name
    # a thinner layer than the presets' (prepared in seconds, not a minute): the protocol
    # and its measures are what is tested, not the layer
    rc = main(["run", "--preset", name, "--set", "run.duration=0.005", "--set", "layer.rows=8",
               "--out", str(out), "--no-progress", "--no-figures"])  # fmt: skip
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stop_reason"] == "stop_time"
    from poregrain.analysis.run_analysis import analyze_run

    result = analyze_run(out)
    assert result["protocol"]["kind"] == summary["config"]["loading"]["kind"]
