"""Sweeps: validation before any run, a 2×1 sweep into sweep.nc, resume, the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from poregrain.ensemble import sweep as sw
from poregrain.errors import ConfigError

TINY = {
    "run.duration": 0.0015,
    "layer.rows": 6,
    "run.output_interval": 5e-5,
    "run.checkpoint_interval": 0.05,
}
STRESSES = [1.2e6, 2.4e6]


def _quiet(text: str) -> None:
    pass


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ('base = "demo"\n[vari]\n"walls.normal_stress" = [1e6]\n', 'did you mean "vary"'),
        ('[vary]\n"walls.normal_stress" = []\n', "empty list"),
        ('[vary]\n"walls.normal_stress" = 1e6\n', "must be a list"),
        (
            '[vary]\n"walls.normal_stres" = [1e6]\n',
            'unknown key "walls.normal_stres"; did you mean "walls.normal_stress"',
        ),
        ('[set]\n"run.duraton" = 0.1\n', 'did you mean "run.duration"'),
        ('[vary]\n"walls.normal_stress" = [1e6, -1.0]\n', "walls.normal_stress = -1.0"),
        ('[vary]\n"layer.preparation" = ["dense", "lose"]\n', 'did you mean "loose"'),
        ('base = "dmeo"\n', 'did you mean "demo"'),
        ('base = "missing.toml"\n', "does not exist"),
        ("realisations = 0\n", "realisations"),
        ('realisations = 2\n[vary]\n"run.seed" = [1, 2]\n', "run.seed cannot be varied"),
        ('[set]\n"run.seed" = 3\n[vary]\n"run.seed" = [1, 2]\n', "both in [set] and in [vary]"),
        ('[vary]\n"run.dt" = [1.0]\n', "run.dt"),  # a cross-field check (dt > duration)
    ],
)
def test_validation_before_any_run(tmp_path: Path, text: str, match: str) -> None:
    path = _write(tmp_path / "sweep.toml", text)
    with pytest.raises(ConfigError, match=match.replace("[", r"\[").replace("]", r"\]")):
        sw.load_sweep(path)
    with pytest.raises(ConfigError):
        sw.run_sweep(path, tmp_path / "out", log=_quiet)
    assert not (tmp_path / "out").exists()


def test_grid_names_and_seeds(tmp_path: Path) -> None:
    base = _write(tmp_path / "base.toml", "[walls]\nshear_velocity = 0.5\n[run]\nseed = 7\n")
    spec = sw.load_sweep(
        {
            "base": "base.toml",
            "realisations": 2,
            "set": {"run": {"duration": 0.01}},
            "vary": {"walls.normal_stress": [1e6, 2e6], "fluid.top": ["drained", "undrained"]},
        },
        relative_to=tmp_path,
    )
    assert spec.base_is_file and spec.base == str(base)
    assert len(spec.runs) == 8 and len({r.name for r in spec.runs}) == 8
    assert spec.runs[0].name == "normal_stress=1e6_top=drained_r0"
    assert spec.runs[1].name == "normal_stress=1e6_top=drained_r1"
    configs = [spec.config(r) for r in spec.runs[:2]]
    assert [c["run"]["seed"] for c in configs] == [7, 8]  # realisation r: run.seed + r
    assert configs[0]["walls"]["shear_velocity"] == 0.5  # from the base file
    assert configs[0]["run"]["duration"] == 0.01  # [set], nested form
    top = spec.config(spec.runs[-1])["fluid"]
    assert top["top"]["kind"] == "undrained"  # the old flat key, read with a warning
    # two keys with the same leaf are named in full
    spec = sw.load_sweep({"vary": {"grains.density": [2600.0], "fluid.density": [1000.0]}})
    assert spec.runs[0].name == "grains.density=2600.0_fluid.density=1000.0_r0"


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> tuple[Path, Path, object]:
    root = tmp_path_factory.mktemp("sweep")
    lines = ['base = "demo"', "realisations = 1", "[set]"]
    lines += [f'"{k}" = {v!r}' for k, v in TINY.items()]
    lines += ["[vary]", f'"walls.normal_stress" = [{", ".join(map(repr, STRESSES))}]']
    path = _write(root / "sweep.toml", "\n".join(lines) + "\n")
    out = root / "out"
    ds = sw.run_sweep(path, out, workers=2, log=_quiet)
    return path, out, ds


def test_two_by_one_sweep_writes_sweep_nc(finished) -> None:
    import xarray as xr

    _, out, returned = finished
    with xr.open_dataset(out / sw.SWEEP_FILE, engine="h5netcdf") as ds:
        ds.load()
    assert dict(ds.sizes) == {"walls.normal_stress": 2, "realisation": 1}
    assert ds["walls.normal_stress"].values.tolist() == STRESSES
    assert ds["seed"].values.tolist() == [1]
    assert ds["pressure_mean"].attrs["units"] == "Pa"
    assert ds["run"].values.ravel().tolist() == ["normal_stress=1.2e6_r0", "normal_stress=2.4e6_r0"]
    assert (ds["stop_reason"] == "stop_time").all() and (ds["error"] == "").all()
    for i, stress in enumerate(STRESSES):
        run = out / str(ds["run"].values[i, 0])
        summary = json.loads((run / "summary.json").read_text())
        assert summary["config"]["walls"]["normal_stress"] == stress
        head = summary["headline"]
        cell = ds.isel({"walls.normal_stress": i, "realisation": 0})
        assert float(cell["friction_mean"]) == head["friction"]["mean"]
        assert float(cell["friction_std"]) == head["friction"]["std"]
        assert float(cell["pressure_mean"]) == head["pressure_mean"]["mean"]
        assert float(cell["porosity_mean"]) == head["porosity"]["mean"]
        assert float(cell["wall_time"]) == pytest.approx(summary["wall_time_s"])
        assert int(cell["events"]) >= 0 and int(cell["steps"]) == summary["steps"]
    assert returned["friction_mean"].values.tolist() == ds["friction_mean"].values.tolist()
    assert (out / "sweep.toml").exists()


def test_resume_does_no_new_runs(finished) -> None:
    import xarray as xr

    path, out, first = finished
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("*/summary.json")}
    assert len(stamps) == 2
    messages: list[str] = []
    ds = sw.run_sweep(path, out, workers=2, log=messages.append)
    assert "2 finished, 0 to run" in messages[0]
    assert not any("] normal_stress" in m for m in messages)  # no run was started
    assert {p: p.stat().st_mtime_ns for p in out.glob("*/summary.json")} == stamps
    xr.testing.assert_identical(ds, first)


def test_mismatched_folder_refused(finished, tmp_path: Path) -> None:
    path, out, _ = finished
    text = path.read_text().replace('"run.duration" = 0.0015', '"run.duration" = 0.002')
    other = _write(tmp_path / "other.toml", text)
    with pytest.raises(ConfigError, match="another configuration"):
        sw.run_sweep(other, out, log=_quiet)


def test_cli(finished, tmp_path: Path, capsys) -> None:
    from poregrain.cli import build_parser, main

    path, out, _ = finished
    args = build_parser().parse_args(["sweep", str(path), "--out", "x", "--workers", "2"])
    assert args.func is sw._sweep_command
    assert main(["sweep", str(path), "--out", str(out), "--dry-run"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2 and all(" skip " in line for line in lines)
    assert lines[0].split()[0] == "0" and "walls.normal_stress=1.2e6" in lines[0]
    bad = _write(tmp_path / "bad.toml", '[vary]\n"walls.normal_stres" = [1e6]\n')
    assert main(["sweep", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("poregrain sweep: error:") and "did you mean" in err
    assert "\n" not in err
    assert main(["sweep", str(path), "--out", str(out), "--only", "5"]) == 2
    assert "out of range" in capsys.readouterr().err
    assert main(["sweep", str(path), "--out", str(out), "--only", "1"]) == 0
    assert "results:" in capsys.readouterr().out


def test_dask_local_cluster(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    spec = sw.load_sweep({"set": TINY, "vary": {"walls.shear_velocity": [0.5]}})
    with distributed.LocalCluster(
        n_workers=1, processes=True, threads_per_worker=1, dashboard_address=None
    ) as cluster:
        ds = sw.run_sweep(spec, tmp_path / "dask", scheduler=cluster.scheduler_address, log=_quiet)
    assert dict(ds.sizes) == {"walls.shear_velocity": 1, "realisation": 1}
    assert str(ds["stop_reason"].values[0, 0]) == "stop_time"
    legs = json.loads(
        (tmp_path / "dask" / "shear_velocity=0.5_r0" / "campaign_legs.json").read_text()
    )
    assert legs[0]["host"] and legs[0]["action"] == "fresh"


SMALL = {"run.duration": 1e-4, "layer.rows": 2, "layer.columns": 4}


def test_a_held_run_folder_is_skipped_and_said(tmp_path: Path) -> None:
    import os
    import socket

    from poregrain.run_folder import acquire_run_folder

    spec = sw.load_sweep({"set": SMALL, "vary": {"walls.normal_stress": [1.2e6, 2.4e6]}})
    out = tmp_path / "sweep"
    held = out / spec.runs[1].name
    lock = acquire_run_folder(held)  # another process's run, as far as the workers can tell
    messages: list[str] = []
    try:
        ds = sw.run_sweep(spec, out, workers=1, log=messages.append)
    finally:
        lock.release()
    said = [m for m in messages if f"] {spec.runs[1].name} " in m]
    assert len(said) == 1, messages
    assert f"held: in use by PID {os.getpid()} on {socket.gethostname()} (started " in said[0]
    assert said[0].endswith("; not run here")
    assert list(held.iterdir()) == []  # the worker wrote nothing into it
    assert ds["stop_reason"].values.ravel().tolist() == ["stop_time", ""]
    assert ds["error"].values.ravel().tolist()[1] == sw._MISSING  # not failed: not run


def test_killed_sweep_rerun_runs_each_run_once(tmp_path: Path) -> None:
    """kill -9 of the whole pool (parent and worker) after the first run finished and while
    the second runs: the rerun skips the first, takes over the second's stale lock and
    resumes it from its checkpoint."""
    import os
    import signal
    import subprocess
    import sys
    import time

    lines = ['base = "demo"', "[set]", '"run.duration" = 0.0025', '"layer.rows" = 6']
    lines += ['"run.output_interval" = 5e-5', '"run.checkpoint_interval" = 0.05']
    lines += ["[vary]", '"walls.normal_stress" = [1.2e6, 2.4e6]']
    path = _write(tmp_path / "sweep.toml", "\n".join(lines) + "\n")
    out = tmp_path / "out"
    first, second = (out / run.name for run in sw.load_sweep(path).runs)
    with (tmp_path / "pool.log").open("w") as log:
        pool = subprocess.Popen(
            [sys.executable, "-m", "poregrain.cli", "sweep", str(path), "--out", str(out)],
            stdout=log,
            stderr=log,
            start_new_session=True,  # its own process group: the pool and its worker
        )
    deadline = time.monotonic() + 240
    while not ((first / "summary.json").exists() and list((second / "checkpoints").glob("*.npz"))):
        assert pool.poll() is None and time.monotonic() < deadline, "no run to kill"
        time.sleep(0.01)
    os.killpg(pool.pid, signal.SIGKILL)
    pool.wait(timeout=60)
    assert not (second / "summary.json").exists(), "the second run finished before the kill"
    stale = json.loads((second / "run.lock").read_text())
    finished_at = (first / "summary.json").stat().st_mtime_ns
    messages: list[str] = []
    ds = sw.run_sweep(path, out, workers=1, log=messages.append)
    assert "2 runs, 1 finished, 1 to run" in messages[0]
    assert (first / "summary.json").stat().st_mtime_ns == finished_at  # not run twice
    assert [leg["action"] for leg in json.loads((second / "campaign_legs.json").read_text())] == [
        "resume"
    ]
    assert f"taking over the lock of PID {stale['pid']} on" in (second / "run.log").read_text()
    assert ds["stop_reason"].values.ravel().tolist() == ["stop_time", "stop_time"]
    assert not (second / "run.lock").exists()
