"""Safe run folders, configuration fingerprints, resume of a finished run, bad input as
one-line errors, exit codes and provenance; one run per folder (its lock) and storage
failures that keep the run's data — on a tiny layer (8 grains)."""

from __future__ import annotations

import errno
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from poregrain.cli import main
from poregrain.config import load_config
from poregrain.errors import ConfigError
from poregrain.run_folder import LOCK_FILE, acquire_run_folder
from poregrain.runner import (
    RESUMABLE_KEYS,
    check_memory,
    config_fingerprint,
    estimate_memory,
    run_case,
    use_wait_policy,
)
from poregrain.write.checkpoint import load_latest
from poregrain.write.hdf5 import read_timeseries

TINY = [
    "--preset",
    "demo",
    "--set",
    "layer.rows=2",
    "--set",
    "layer.columns=4",
    "--set",
    "run.duration=1e-4",
    "--no-progress",
    "--no-figures",
]


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("POREGRAIN_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def _run(capsys, *args: str) -> tuple[int, str]:
    code = main(["run", *args])
    err = capsys.readouterr().err
    return code, err


def _one_line_error(err: str) -> str:
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if "error:" in line]
    assert len(lines) == 1, err
    return lines[0]


def _refused_after_editing(capsys, out: Path, old: str, new: str) -> str:
    """Mark the run in ``out`` interrupted, replace ``old`` by ``new`` in its config.toml,
    resume it, and return the one-line error of the refusal (exit code 2)."""
    (out / "summary.json").unlink()
    text = (out / "config.toml").read_text()
    assert old in text
    (out / "config.toml").write_text(text.replace(old, new))
    code, err = _run(capsys, "--resume", str(out), "--no-progress", "--no-figures")
    assert code == 2
    return _one_line_error(err)


@pytest.fixture
def finished(tmp_path, capsys) -> Path:
    out = tmp_path / "run"
    code, err = _run(capsys, *TINY, "--out", str(out))
    assert code == 0, err
    return out


def test_second_run_into_the_same_folder_is_refused(finished, capsys):
    before = (finished / "output.h5").stat().st_mtime_ns
    code, err = _run(capsys, *TINY, "--out", str(finished))
    assert code == 2
    line = _one_line_error(err)
    assert "not empty" in line and "--overwrite" in line and "--resume" in line
    assert (finished / "output.h5").stat().st_mtime_ns == before  # untouched


def test_overwrite_clears_the_folder_first(finished, capsys):
    (finished / "figures").mkdir(exist_ok=True)
    (finished / "figures" / "stale.png").write_bytes(b"old")
    code, err = _run(capsys, *TINY, "--out", str(finished), "--overwrite")
    assert code == 0, err
    assert not (finished / "figures" / "stale.png").exists()
    assert json.loads((finished / "summary.json").read_text())["stop_reason"] == "stop_time"


def test_overwrite_refuses_a_folder_that_holds_no_run(tmp_path, capsys):
    other = tmp_path / "notes"
    other.mkdir()
    (other / "thesis.tex").write_text("precious")
    code, err = _run(capsys, *TINY, "--out", str(other), "--overwrite")
    assert code == 2 and "not clearing" in _one_line_error(err)
    assert (other / "thesis.tex").read_text() == "precious"


def test_out_naming_a_file_is_a_one_line_error(tmp_path, capsys):
    path = tmp_path / "afile"
    path.write_text("x")
    code, err = _run(capsys, *TINY, "--out", str(path))
    assert code == 2 and "is a file" in _one_line_error(err)
    code, err = _run(capsys, *TINY, "--out", str(path / "run"))  # a folder below a file
    assert code == 2 and "is a file" in _one_line_error(err)


def test_resume_of_a_finished_run_does_nothing(finished, capsys):
    h5 = finished / "output.h5"
    before = (h5.stat().st_mtime_ns, (finished / "summary.json").read_text())
    code = main(["run", "--resume", str(finished), "--no-progress", "--no-figures"])
    captured = capsys.readouterr()
    assert code == 0
    assert "already complete" in captured.out and "nothing to do" in captured.err
    assert "preparing" not in captured.err  # no layer built, nothing run
    assert (h5.stat().st_mtime_ns, (finished / "summary.json").read_text()) == before


def test_resume_refuses_another_configuration_naming_the_keys(finished, capsys):
    code, err = _run(
        capsys,
        "--resume",
        str(finished),
        "--set",
        "walls.normal_stress=1e6",
        "--set",
        "grains.friction=0.3",
    )
    assert code == 2
    line = _one_line_error(err)
    assert "walls.normal_stress" in line and "grains.friction" in line
    assert "run.duration" in line  # says what may change


def test_checkpoint_fingerprint_refuses_a_stale_checkpoint(tmp_path, capsys):
    out = tmp_path / "run"
    code, err = _run(capsys, *TINY, "--set", "run.checkpoint_interval=1e-6", "--out", str(out))
    assert code == 0, err
    meta = load_latest(out / "checkpoints").payload["metadata"]
    assert meta["config_fingerprint"] == config_fingerprint(load_config(out / "config.toml"))
    # an interrupted run whose config.toml was replaced by another configuration's
    line = _refused_after_editing(capsys, out, "\nfriction = 0.5\n", "\nfriction = 0.4\n")
    assert "checkpoint" in line and "grains.friction" in line and "0.4" in line


def test_resume_may_extend_the_duration(tmp_path, capsys):
    out = tmp_path / "run"
    code, err = _run(capsys, *TINY, "--set", "run.checkpoint_interval=1e-6", "--out", str(out))
    assert code == 0, err
    code, err = _run(
        capsys, "--resume", str(out), "--set", "run.duration=2e-4", "--no-progress", "--no-figures"
    )
    assert code == 0, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["simulated_time"] == pytest.approx(2e-4)
    assert load_config(out / "config.toml")["run"]["duration"] == 2e-4


def test_fingerprint_ignores_exactly_the_resumable_keys():
    base = load_config(preset="demo")
    assert "run.duration" in RESUMABLE_KEYS and "run.wall_time_limit" in RESUMABLE_KEYS
    same = load_config(preset="demo", overrides=["run.duration=1", "run.wall_time_limit=60"])
    assert config_fingerprint(same) == config_fingerprint(base)
    for override in ("run.dt=1e-8", "run.parallel=true", "layer.rows=3", "run.seed=2"):
        other = load_config(preset="demo", overrides=[override])
        assert config_fingerprint(other) != config_fingerprint(base), override


def test_huge_layer_is_refused_before_allocation(tmp_path, capsys):
    out = tmp_path / "huge"
    code, err = _run(capsys, *TINY, "--set", "layer.rows=1000000000", "--out", str(out))
    assert code == 2
    line = _one_line_error(err)
    assert "memory" in line and "available" in line and "TiB" in line
    assert not out.exists()  # refused before the folder is touched


def test_memory_estimate_scales_with_the_layer():
    small = estimate_memory(load_config(preset="demo"))
    big = estimate_memory(load_config(preset="demo", overrides=["layer.rows=1600"]))
    assert small["grains"] == 24 * 18 + 48  # free grains, two rows of margin, wall grains
    assert big["grains"] == 24 * 1602 + 48
    per_grain = (big["bytes"] - small["bytes"]) / (big["grains"] - small["grains"])
    assert 2048 <= per_grain < 4096  # >= the ~1.6 kB per grain measured, plus the fluid
    with pytest.raises(ConfigError, match="available"):
        check_memory(load_config(preset="demo"), available=1024)


@pytest.mark.parametrize("command", [["plot"], ["analyze"], ["export", "--vtk"]])
def test_commands_on_a_folder_without_output(tmp_path, capsys, command):
    code = main([*command, str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2
    assert "output.h5" in _one_line_error(err)


def test_forced_instability_exits_3_with_the_diagnosis(tmp_path, capsys):
    out = tmp_path / "run"
    code, err = _run(capsys, *TINY, "--set", "run.dt=2e-6", "--out", str(out))
    assert code == 3
    assert "Traceback" not in err
    assert "numerically unstable" in err and "step=" in err and "cause=" in err


def test_provenance_in_summary_and_output(finished):
    import h5py

    summary = json.loads((finished / "summary.json").read_text())
    prov = summary["provenance"]
    for key in (
        "numba_threads",
        "parallel",
        "python_version",
        "numpy_version",
        "numba_version",
        "h5py_version",
        "cpu_model",
        "poregrain_version",
    ):
        assert key in prov, key
    import numba
    import numpy

    assert prov["numba_threads"] == numba.get_num_threads() and prov["parallel"] is False
    assert prov["numpy_version"] == numpy.__version__
    import poregrain

    package = Path(poregrain.__file__).parent
    tracked = subprocess.run(
        ["git", "-C", str(package), "ls-files", "--error-unmatch", "__init__.py"],
        capture_output=True,
    )
    # a git checkout (CI, development) records its revision; an installed copy does not
    assert ("git_describe" in prov) == (tracked.returncode == 0)
    with h5py.File(finished / "output.h5") as f:
        stored = json.loads(f.attrs["provenance"])
        assert stored["numba_threads"] == prov["numba_threads"]
        assert int(f.attrs["numba_threads"]) == prov["numba_threads"]


def test_version_has_one_source():
    from importlib.metadata import version

    import poregrain

    assert poregrain.__version__ == version("poregrain")


def test_import_leaves_omp_wait_policy_alone():
    env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    code = "import os, poregrain; print(os.environ.get('OMP_WAIT_POLICY', 'unset'))"
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert done.stdout.strip() == "unset"
    env["OMP_WAIT_POLICY"] = "PASSIVE"  # a user's own setting is kept
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert done.stdout.strip() == "PASSIVE"


def test_wait_policy_only_for_parallel_runs(monkeypatch):
    monkeypatch.delenv("OMP_WAIT_POLICY", raising=False)
    use_wait_policy(False)
    assert "OMP_WAIT_POLICY" not in os.environ
    use_wait_policy(True)
    assert os.environ["OMP_WAIT_POLICY"] == "ACTIVE"
    monkeypatch.setenv("OMP_WAIT_POLICY", "PASSIVE")
    use_wait_policy(True)
    assert os.environ["OMP_WAIT_POLICY"] == "PASSIVE"


def test_internal_error_exits_1_with_the_traceback(monkeypatch, capsys):
    import poregrain.runner

    def broken(*args, **kwargs):
        raise RuntimeError("a bug")

    monkeypatch.setattr(poregrain.runner, "run_case", broken)
    assert main(["run", *TINY, "--out", "unused"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" in err and "internal error (RuntimeError: a bug)" in err


def test_sigterm_while_preparing_exits_143(tmp_path):
    import signal

    env = dict(os.environ, POREGRAIN_CACHE=str(tmp_path / "cold"))  # compaction takes seconds
    args = [*TINY, "--set", "layer.columns=12", "--set", "layer.rows=40"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "poregrain.cli", "run", *args, "--out", str(tmp_path / "r")],
        env=env,
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        text=True,
    )
    for line in proc.stderr:
        if line.startswith("preparing"):
            break
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert "terminated (SIGTERM)" in err and "Traceback" not in err
    leftovers = [p.name for p in (tmp_path / "cold").glob("*") if not p.name.endswith(".lock")]
    assert leftovers == []  # the layer was not finished: no cache file, no temporary


def test_sigint_exits_130(monkeypatch, capsys):
    import poregrain.runner

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt  # what Simulation.run raises after its SIGINT checkpoint

    monkeypatch.setattr(poregrain.runner, "run_case", interrupted)
    assert main(["run", *TINY, "--out", "unused"]) == 130
    assert "interrupted (SIGINT)" in capsys.readouterr().err


def test_resume_with_another_progress_setting(tmp_path, capsys):
    out = tmp_path / "run"
    code, err = _run(capsys, *TINY, "--set", "run.checkpoint_interval=1e-6", "--out", str(out))
    assert code == 0, err  # written with --no-progress
    (out / "summary.json").unlink()  # as if interrupted after its last checkpoint
    code, err = _run(capsys, "--resume", str(out), "--no-figures")  # run.progress = true
    assert code == 0, err
    assert json.loads((out / "summary.json").read_text())["stop_reason"] == "stop_time"


def test_resume_from_a_checkpoint_written_before_a_key_existed(tmp_path, capsys):
    """A checkpoint of an older poregrain lacks the keys added since (here
    ``fluid.grain_force``) and carries another fingerprint; it resumes when every key it has
    matches, the missing one reading as its default, and is refused when the run asks for
    another value of the missing key."""
    from poregrain.write.checkpoint import list_checkpoints, read_checkpoint, write_checkpoint

    out = tmp_path / "run"
    code, err = _run(capsys, *TINY, "--set", "run.checkpoint_interval=2e-5", "--out", str(out))
    assert code == 0, err
    full = json.loads((out / "summary.json").read_text())
    (out / "summary.json").unlink()
    for path in list_checkpoints(out / "checkpoints"):
        payload = read_checkpoint(path)
        meta = payload["metadata"]
        assert meta["config"].pop("fluid.grain_force") == "central"
        meta["config_fingerprint"] = "0" * 64  # as an older version's hash would differ
        write_checkpoint(out / "checkpoints", payload)
    code, err = _run(capsys, "--resume", str(out), "--no-progress", "--no-figures")
    assert code == 0, err
    again = json.loads((out / "summary.json").read_text())
    assert again["complete"] and again["simulated_time"] == full["simulated_time"]
    line = _refused_after_editing(
        capsys, out, '\ngrain_force = "central"\n', '\ngrain_force = "adjoint"\n'
    )
    assert "checkpoint" in line
    assert "fluid.grain_force: stored 'central', requested 'adjoint'" in line


# ----------------------------------------------------------------- one writer per folder
#: Imports poregrain, says it is ready, waits for the go file, then runs the CLI: two such
#: processes reach the run folder's lock within a millisecond of each other.
BARRIER = """
import sys, time
from pathlib import Path
import poregrain.cli, poregrain.runner
ready, go = Path(sys.argv[1]), Path(sys.argv[2])
ready.touch()
while not go.exists():
    time.sleep(0.001)
sys.exit(poregrain.cli.main(sys.argv[3:]))
"""

#: Takes a run folder's lock and dies by SIGKILL, leaving a stale lock file.
KILLED_HOLDER = """
import os, signal, sys
from poregrain.run_folder import acquire_run_folder
acquire_run_folder(sys.argv[1])
os.kill(os.getpid(), signal.SIGKILL)
"""


def _files(folder: Path) -> dict[str, int]:
    return {
        str(p.relative_to(folder)): p.stat().st_mtime_ns
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def test_two_runs_started_together_exactly_one_runs(tmp_path):
    out, go = tmp_path / "run", tmp_path / "go"
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", BARRIER, str(tmp_path / f"ready{k}"), str(go)]
            + ["run", *TINY, "--out", str(out), "--overwrite"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for k in range(2)
    ]
    deadline = time.monotonic() + 120
    while not all((tmp_path / f"ready{k}").exists() for k in range(2)):
        assert time.monotonic() < deadline and all(p.poll() is None for p in procs)
        time.sleep(0.01)
    go.touch()
    errs = [p.communicate(timeout=300)[1] for p in procs]
    codes = [p.returncode for p in procs]
    assert sorted(codes) == [0, 2], errs
    winner, loser = (0, 1) if codes[0] == 0 else (1, 0)
    line = _one_line_error(errs[loser])
    assert (
        f"run folder {out} is in use by PID {procs[winner].pid} on {socket.gethostname()}" in line
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] and summary["provenance"]  # the winner's run, whole
    assert not (out / LOCK_FILE).exists()  # released at the end


def test_overwrite_and_resume_of_a_held_folder_are_refused(finished, capsys):
    before = _files(finished)
    lock = acquire_run_folder(finished)  # another run holds it (another open file)
    try:
        for args in (
            [*TINY, "--out", str(finished), "--overwrite"],
            ["--resume", str(finished), "--no-progress", "--no-figures"],
        ):
            code, err = _run(capsys, *args)
            assert code == 2, args
            line = _one_line_error(err)
            assert f"is in use by PID {os.getpid()} on {socket.gethostname()} (started " in line
    finally:
        lock.release()
    assert _files(finished) == before  # nothing cleared, nothing written


def test_stale_lock_after_kill_9_is_taken_over(tmp_path, capsys):
    out = tmp_path / "run"
    code, err = _run(capsys, *TINY, "--set", "run.checkpoint_interval=1e-6", "--out", str(out))
    assert code == 0, err
    (out / "summary.json").unlink()  # as if interrupted after its last checkpoint
    holder = subprocess.Popen([sys.executable, "-c", KILLED_HOLDER, str(out)])
    assert holder.wait(timeout=60) == -signal.SIGKILL
    stale = json.loads((out / LOCK_FILE).read_text())
    assert stale["pid"] == holder.pid and stale["host"] == socket.gethostname()
    code, err = _run(capsys, "--resume", str(out), "--no-progress", "--no-figures")
    assert code == 0, err
    said = [line for line in err.splitlines() if "taking over" in line]
    assert said == [
        f"{out}: taking over the lock of PID {holder.pid} on {stale['host']} "
        f"(started {stale['started']}): its process is gone"
    ]
    assert json.loads((out / "summary.json").read_text())["complete"]
    assert not (out / LOCK_FILE).exists()


def test_run_case_refuses_a_non_empty_folder_like_the_cli(finished):
    config = load_config(finished / "config.toml")
    before = _files(finished)
    with pytest.raises(ConfigError, match="is not empty"):
        run_case(config, finished, progress=False, figures=False, log=_quiet)
    assert _files(finished) == before
    summary = run_case(config, finished, overwrite=True, progress=False, figures=False, log=_quiet)
    assert summary["complete"] and summary["stop_reason"] == "stop_time"
    again = run_case(None, finished, resume=True, progress=False, figures=False, log=_quiet)
    assert again["already_complete"]


def _quiet(text: str) -> None:
    pass


# ----------------------------------------------------------------- storage failures
STORE = [*TINY, "--set", "run.checkpoint_interval=1e-6"]  # a checkpoint every chunk


def _fail_at_call(monkeypatch, owner, name: str, n: int, before=None) -> None:
    """Make ``owner.name`` raise ENOSPC on its ``n``-th call (after ``before(*args)``)."""
    original = getattr(owner, name)
    calls = [0]

    def failing(*args, **kwargs):
        calls[0] += 1
        if calls[0] == n:
            if before is not None:
                return before(original, *args, **kwargs)
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return original(*args, **kwargs)

    monkeypatch.setattr(owner, name, failing)


def _storage_failure_then_resume(tmp_path, capsys, monkeypatch, inject) -> str:
    """Run STORE with ``inject(monkeypatch)`` in place: it must stop with exit 4 and one line,
    keep a valid checkpoint, and ``--resume`` (without the fault) must give the time series
    of an unbroken run bit for bit. Returns the error line."""
    reference = tmp_path / "reference"
    code, err = _run(capsys, *STORE, "--out", str(reference))
    assert code == 0, err
    out = tmp_path / "run"
    with monkeypatch.context() as patch:
        inject(patch)
        code, err = _run(capsys, *STORE, "--out", str(out))
    assert code == 4, err
    line = _one_line_error(err)
    assert line.startswith("poregrain run: storage error: ")
    assert f"continue with `poregrain run --resume {out}` once the cause is gone" in line
    assert not (out / "summary.json").exists() and not (out / LOCK_FILE).exists()
    kept = load_latest(out / "checkpoints")  # valid (no fallback warning: pytest would show it)
    assert kept.path.name in line
    assert not [p for p in (out / "checkpoints").iterdir() if p.name.endswith(".tmp")]
    code, err = _run(capsys, "--resume", str(out), "--no-progress", "--no-figures")
    assert code == 0, err
    assert json.loads((out / "summary.json").read_text())["complete"]
    ours, theirs = read_timeseries(out), read_timeseries(reference)
    assert set(ours) == set(theirs)
    for key in theirs:
        assert np.array_equal(ours[key], theirs[key], equal_nan=True), key
    return line


def test_disk_full_at_the_writer_stops_and_resumes(tmp_path, capsys, monkeypatch):
    from poregrain.write.hdf5 import HDF5Writer

    line = _storage_failure_then_resume(
        tmp_path, capsys, monkeypatch, lambda p: _fail_at_call(p, HDF5Writer, "_flush_rows", 4)
    )
    assert f"cannot write {tmp_path / 'run' / 'output.h5'}: No space left on device" in line


def test_disk_full_at_the_checkpoint_stops_and_resumes(tmp_path, capsys, monkeypatch):
    from poregrain.write import checkpoint

    line = _storage_failure_then_resume(
        tmp_path, capsys, monkeypatch, lambda p: _fail_at_call(p, checkpoint, "_save", 4)
    )
    assert "cannot write checkpoint" in line and "No space left on device" in line
    assert "the older checkpoints are kept" in line


def test_disk_full_at_the_summary_stops_and_resumes(tmp_path, capsys, monkeypatch):
    from poregrain.write import summary

    line = _storage_failure_then_resume(
        tmp_path, capsys, monkeypatch, lambda p: _fail_at_call(p, summary, "write_summary", 1)
    )
    assert f"cannot write {tmp_path / 'run' / 'summary.json'}: No space left on device" in line
    assert "output.h5 holds the run to t = 0.0001 s" in line


def test_output_deleted_under_the_run_stops_it(tmp_path, capsys, monkeypatch):
    from poregrain.write.hdf5 import HDF5Writer

    out = tmp_path / "run"

    def delete_first(original, writer):
        writer.filename.unlink()
        return original(writer)

    with monkeypatch.context() as patch:
        _fail_at_call(patch, HDF5Writer, "_flush_rows", 4, before=delete_first)
        code, err = _run(capsys, *STORE, "--out", str(out))
    assert code == 4, err
    line = _one_line_error(err)
    assert f"{out / 'output.h5'} was deleted or replaced while the run wrote it" in line
    load_latest(out / "checkpoints")
    code, err = _run(capsys, "--resume", str(out), "--no-progress", "--no-figures")
    assert code == 0, err
    assert "output.h5 is missing" in err  # said: the rows before the checkpoint are gone
    assert json.loads((out / "summary.json").read_text())["complete"]
