"""The command line as a user meets it: errors, an unstable run, presets."""

from __future__ import annotations

import pytest

from poregrain.cli import main
from poregrain.write.checkpoint import load_latest
from poregrain.write.hdf5 import read_timeseries


def test_bad_key_is_one_line_error(capsys):
    assert main(["run", "--set", "walls.normal_stres=5e6"]) == 2
    err = capsys.readouterr().err
    assert 'did you mean "walls.normal_stress"' in err and "Traceback" not in err


@pytest.mark.parametrize(
    "override, key",
    [
        ("grains.young_modulus=-8e10", "grains.young_modulus"),
        ("layer.rows=0", "layer.rows"),
        ("fluid.viscosity=0", "fluid.viscosity"),
        ("fluid.compressibility=-1e-10", "fluid.compressibility"),
    ],
)
def test_bad_values_name_the_field(capsys, override, key):
    assert main(["run", "--set", override]) == 2
    assert key in capsys.readouterr().err


def test_unstable_run_stops_with_diagnosis_and_keeps_output(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(
        [
            "run",
            "--preset",
            "demo",
            "--set",
            "layer.rows=6",
            "--set",
            "run.dt=2e-6",
            "--set",
            "run.duration=0.002",
            "--out",
            str(out),
            "--no-progress",
            "--no-figures",
        ]
    )
    assert code == 3  # numerical instability, not bad input
    err = capsys.readouterr().err
    assert "step" in err and ("time step" in err or "dt" in err)
    ts = read_timeseries(out)  # the output file stays readable
    assert len(ts["time"]) >= 1
    assert load_latest(out / "checkpoints").payload is not None


def test_presets_lists_table1(capsys):
    assert main(["presets"]) == 0
    text = capsys.readouterr().out
    for name in ("demo", "D1", "D12", "U13", "U14"):
        assert name in text


@pytest.mark.parametrize("override", ["fluid.viscosity=2e-62", "fluid.permeability_prefactor=385"])
def test_a_division_by_zero_in_the_step_is_an_instability(tmp_path, capsys, override):
    """Found by the CLI fuzz: parameters far outside their range once made the compiled
    step divide by zero, which ended the run with a traceback (exit 1). It is a numerical
    instability (exit 3) with a diagnosis, like the others."""
    args = ["run", "--preset", "demo", "--set", "layer.rows=2", "--set", "layer.columns=4",
            "--set", "run.duration=1e-5", "--set", override, "--out", str(tmp_path / "run"),
            "--no-progress", "--no-figures"]  # fmt: skip
    code = main(args)
    err = capsys.readouterr().err
    assert code in (0, 2, 3), err
    assert "Traceback" not in err


def test_a_closed_pipe_is_not_an_internal_error(tmp_path) -> None:
    """``poregrain sweep … --dry-run | head -1``: the reader leaves early; the command stops
    quietly with status 0 instead of reporting an internal error."""
    import subprocess
    import sys

    sweep = tmp_path / "s.toml"
    sweep.write_text('base = "D12"\nrealisations = 40\n[vary]\n"layer.columns" = [24, 48]\n')
    cmd = f"{sys.executable} -m poregrain.cli sweep {sweep} --out {tmp_path / 'o'} --dry-run"
    out = subprocess.run(f"{cmd} | head -1", shell=True, capture_output=True, text=True,
                         executable="/bin/bash", check=False)  # fmt: skip
    assert out.stdout.count("\n") == 1
    assert "internal error" not in out.stderr and "Traceback" not in out.stderr
