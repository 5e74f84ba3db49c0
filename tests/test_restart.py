"""Checkpoint/restart through the CLI: SIGKILL and SIGTERM mid-run, then ``--resume``; the
result must be bit-identical to an uninterrupted run of the same length."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from poregrain.write.hdf5 import read_snapshot, read_timeseries

ARGS = [
    "--preset",
    "demo",
    "--set",
    "layer.rows=8",
    "--set",
    "run.duration=0.012",
    "--set",
    "run.checkpoint_interval=0.25",
    "--set",
    "run.snapshot_interval=0.004",
    "--set",
    "run.output_interval=2e-4",
    "--no-progress",
    "--no-figures",
]


def _cmd(*extra: str) -> list[str]:
    return [sys.executable, "-m", "poregrain.cli", "run", *extra]


def _env(tmp: Path) -> dict:
    env = dict(os.environ)
    env.setdefault("POREGRAIN_CACHE", str(tmp / "cache"))
    return env


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("reference")
    out = tmp / "run"
    subprocess.run(_cmd(*ARGS, "--out", str(out)), check=True, env=_env(tmp), capture_output=True)
    return out


def _same(a: Path, b: Path) -> None:
    ta, tb = read_timeseries(a), read_timeseries(b)
    assert set(ta) == set(tb)
    for key in ta:
        assert np.array_equal(ta[key], tb[key], equal_nan=True), key
    sa, sb = read_snapshot(a, -1), read_snapshot(b, -1)
    for key in ("position", "velocity", "omega", "pressure", "contact_normal_force"):
        assert np.array_equal(sa[key], sb[key]), key


def _interrupt(tmp: Path, sig: int) -> Path:
    out = tmp / "run"
    proc = subprocess.Popen(
        _cmd(*ARGS, "--out", str(out)),
        env=_env(tmp),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if list((out / "checkpoints").glob("checkpoint_*.npz")):
            break
        time.sleep(0.05)
    time.sleep(0.3)
    assert proc.poll() is None, "run finished before it could be interrupted"
    proc.send_signal(sig)
    proc.wait(timeout=60)
    # the documented exit status: SIGTERM → 143 (128 + 15); SIGKILL cannot be caught
    assert proc.returncode == (143 if sig == signal.SIGTERM else -signal.SIGKILL)
    assert not (out / "summary.json").exists()
    lock = out / "run.lock"  # removed by a run that ends; a killed one leaves it, stale
    if sig == signal.SIGKILL:
        assert json.loads(lock.read_text())["pid"] == proc.pid
    else:
        assert not lock.exists()
    return out


def test_sigkill_then_resume_is_bit_identical(reference, tmp_path):
    out = _interrupt(tmp_path, signal.SIGKILL)
    res = subprocess.run(
        _cmd("--resume", str(out), "--no-progress", "--no-figures"),
        env=_env(tmp_path),
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr
    assert "taking over the lock of PID" in res.stderr and "its process is gone" in res.stderr
    _same(reference, out)


def test_sigterm_writes_checkpoint_and_resume_is_bit_identical(reference, tmp_path):
    out = _interrupt(tmp_path, signal.SIGTERM)
    assert list((out / "checkpoints").glob("checkpoint_*.npz"))
    res = subprocess.run(
        _cmd("--resume", str(out), "--no-progress", "--no-figures"),
        env=_env(tmp_path),
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr
    _same(reference, out)
