"""Simulation: order of operations, stop criteria, the cut last step, errors and signals."""

from __future__ import annotations

import os
import signal
import warnings

import numpy as np
import pytest

from poregrain.errors import ConfigError, InstabilityError
from poregrain.schedules import IterationInterval, SpecifiedTimes, TimeInterval
from poregrain.simulation import Callback, InstabilityCheck, Simulation
from poregrain.write.checkpoint import Checkpointer, list_checkpoints, read_checkpoint
from poregrain.write.progress import ProgressBar


class Recorder:
    """An op of a given kind that logs (name, iteration) when it fires."""

    def __init__(self, log, name, schedule, kind="callback"):
        self.log, self.name, self.schedule, self.kind = log, name, schedule, kind
        self.finalized = 0

    def __call__(self, simulation):
        self.log.append((self.name, simulation.clock.iteration))

    def finalize(self, simulation):
        self.finalized += 1
        self.log.append((f"{self.name}.finalize", simulation.clock.iteration))


def test_documented_order_of_operations(random_walk_model, tmp_path):
    log: list = []
    model = random_walk_model(log=log)
    original_check = model.check

    def check():
        log.append(("check", model.steps))
        original_check()

    model.check = check
    sim = Simulation(model, dt=0.1, stop_iteration=4, instability_check=2)
    # added out of order on purpose: kind, not insertion order, decides
    sim.add(Recorder(log, "callback", 2, "callback"))
    sim.add(Recorder(log, "updater", 2, "updater"))
    sim.add(Checkpointer(tmp_path, schedule=2))
    sim.add(Recorder(log, "writer", 2, "writer"))
    sim.run()
    at_2 = log[log.index(("advance", 0, 2)) + 1 :]
    # after the model step to iteration 2: check -> writer -> checkpointer (checks) -> callback
    # -> updater -> next step
    assert at_2[:6] == [
        ("check", 2),
        ("writer", 2),
        ("check", 2),  # the checkpointer's own model.check()
        ("callback", 2),
        ("updater", 2),
        ("advance", 2, 2),
    ]
    assert list_checkpoints(tmp_path)[-1].name == "checkpoint_000000000004.npz"
    assert sim.stop_reason == "stop_iteration"
    # the run started by recording the initial state and ended with finalize of each op
    assert [e for e in log if e[0] == "writer"] == [("writer", 0), ("writer", 2), ("writer", 4)]
    assert log[-3:] == [("callback.finalize", 4), ("updater.finalize", 4), ("writer.finalize", 4)]


def test_advances_exactly_to_next_firing(random_walk_model):
    model = random_walk_model()
    sim = Simulation(model, dt=1e-3, stop_iteration=100)
    sim.add(Callback(lambda s: None, schedule=30))
    sim.add(Callback(lambda s: None, schedule=TimeInterval(0.025)))  # every 25 steps
    sim.run()
    requested = [call[0] for call in model.calls]
    assert np.cumsum(requested).tolist() == [16, 25, 30, 50, 60, 75, 90, 100]


def test_short_advances_are_continued(random_walk_model):
    log: list = []
    model = random_walk_model(rebuild_every=7)
    sim = Simulation(model, dt=0.01, stop_iteration=40)
    sim.add(Recorder(log, "writer", 10, "writer"))
    sim.run()
    assert log[:-1] == [("writer", i) for i in (0, 10, 20, 30, 40)]
    assert all(done <= 7 for _, done, _ in model.calls)
    assert sim.clock.iteration == model.steps == 40


def test_last_step_always_written_once(random_walk_model):
    log: list = []
    sim = Simulation(random_walk_model(), dt=0.1, stop_iteration=10)
    sim.add(Recorder(log, "writer", 7, "writer"))
    sim.add(Recorder(log, "callback", 7))
    sim.run()
    assert [e for e in log if e[0] == "writer"] == [("writer", 0), ("writer", 7), ("writer", 10)]
    assert [e for e in log if e[0] == "callback"] == [("callback", 0), ("callback", 7)]
    # running again when already stopped does not write iteration 10 twice
    sim.run()
    assert [e for e in log if e[0] == "writer"][-1] == ("writer", 7 + 3)
    assert len([e for e in log if e[0] == "writer"]) == 3


def test_stop_time_cuts_last_step(random_walk_model):
    model = random_walk_model()
    sim = Simulation(model, dt=0.3, stop_time=1.0)
    sim.run()
    assert sim.stop_reason == "stop_time"
    assert sim.clock.time == 1.0
    assert sim.clock.iteration == 4
    dts = [dt for _, _, dt in model.calls]
    assert dts[:-1] == [0.3] * (len(dts) - 1)
    assert dts[-1] == pytest.approx(0.1)
    assert model.time == pytest.approx(1.0)


@pytest.mark.parametrize(
    "dt, stop_time, steps", [(0.1, 1.0, 10), (1e-4, 1e-3, 10), (0.01, 0.07, 7)]
)
def test_stop_time_multiple_of_dt_needs_no_cut(random_walk_model, dt, stop_time, steps):
    model = random_walk_model()
    sim = Simulation(model, dt=dt, stop_time=stop_time)
    sim.run()
    assert sim.clock.iteration == steps
    assert {d for _, _, d in model.calls} == {dt}


def test_time_is_computed_not_accumulated(random_walk_model):
    sim = Simulation(random_walk_model(), dt=0.1, stop_iteration=1000)
    sim.add(Callback(lambda s: None, schedule=7))
    sim.run()
    assert sim.clock.time == 1000 * 0.1


def test_stop_iteration_and_continuation(random_walk_model):
    sim = Simulation(random_walk_model(), dt=0.1, stop_iteration=5)
    sim.run()
    assert sim.clock.iteration == 5
    sim.stop_iteration = 12
    sim.run()
    assert sim.clock.iteration == 12


def test_wall_time_limit(random_walk_model):
    class Slow:
        schedule = 1
        kind = "updater"

        def __call__(self, simulation):
            import time

            time.sleep(0.002)

    sim = Simulation(random_walk_model(), dt=0.1, wall_time_limit=0.05)
    sim.add(Slow())
    sim.run()
    assert sim.stop_reason == "wall_time_limit"
    assert 5 <= sim.clock.iteration <= 30


def test_warns_without_stop_criterion(random_walk_model):
    class Stop(Exception):
        pass

    def stop(simulation):
        raise Stop

    sim = Simulation(random_walk_model(), dt=0.1)
    sim.add(Callback(stop, schedule=SpecifiedTimes([0.5])))
    with pytest.warns(RuntimeWarning, match="no stop criterion"), pytest.raises(Stop):
        sim.run()
    assert sim.stop_reason == "error"


def test_no_warning_with_stop_criterion(random_walk_model):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Simulation(random_walk_model(), dt=0.1, stop_iteration=3).run()


def test_default_instability_check(random_walk_model):
    sim = Simulation(random_walk_model(), dt=0.1, stop_iteration=3)
    (check,) = sim.operations
    assert isinstance(check, InstabilityCheck)
    assert check.schedule.n == 1000
    assert Simulation(random_walk_model(), dt=0.1, instability_check=None).operations == ()


def test_instability_writes_last_good_checkpoint_and_reraises(random_walk_model, tmp_path):
    log: list = []
    model = random_walk_model(fail_at_step=25)
    sim = Simulation(model, dt=0.1, stop_iteration=100, instability_check=10)
    writer = sim.add(Recorder(log, "writer", 5, "writer"))
    sim.add(Checkpointer(tmp_path / "cp"))
    with pytest.raises(InstabilityError) as info:
        sim.run()
    assert sim.stop_reason == "instability"
    assert info.value.step == 25 and info.value.cause == "nan"
    assert any(
        "last state that passed model.check(): iteration 20" in n for n in info.value.__notes__
    )
    assert writer.finalized == 1
    (path,) = list_checkpoints(tmp_path / "cp")
    payload = read_checkpoint(path)
    assert payload["clock"]["iteration"] == 20
    assert np.isfinite(payload["model"]["x"]).all()
    # writers were finalized, and not asked to write the broken state
    assert log[-2:] == [("writer", 25), ("writer.finalize", 25)]


def test_instability_from_check(random_walk_model):
    model = random_walk_model()
    sim = Simulation(model, dt=0.1, stop_iteration=100, instability_check=10)

    def poison(simulation):
        if simulation.clock.iteration == 13:
            model.x[3] = np.inf

    sim.add(Callback(poison, schedule=1, kind="updater"))
    with pytest.raises(InstabilityError, match="grain=3"):
        sim.run()
    assert sim.clock.iteration == 20


def test_bad_advance_return_is_an_error(random_walk_model):
    model = random_walk_model()
    model.advance = lambda n, dt: 0
    with pytest.raises(RuntimeError, match="returned 0"):
        Simulation(model, dt=0.1, stop_iteration=5).run()


@pytest.mark.parametrize(
    "kwargs, key",
    [
        ({"dt": 0.0}, "dt"),
        ({"dt": float("nan")}, "dt"),
        ({"dt": 0.1, "stop_time": -1.0}, "stop_time"),
        ({"dt": 0.1, "stop_iteration": 2.5}, "stop_iteration"),
        ({"dt": 0.1, "poll_interval": 0}, "poll_interval"),
    ],
)
def test_config_errors(random_walk_model, kwargs, key):
    with pytest.raises(ConfigError) as info:
        Simulation(random_walk_model(), **kwargs)
    assert info.value.key == key


def test_add_validates_ops(random_walk_model):
    sim = Simulation(random_walk_model(), dt=0.1, stop_iteration=1)
    with pytest.raises(ConfigError, match="unknown kind"):
        sim.add(Callback(print, 1, kind="sometimes"))
    with pytest.raises(ConfigError, match="no schedule"):
        sim.add(print)
    op = sim.add(Callback(print, 1))
    with pytest.raises(ConfigError, match="already added"):
        sim.add(op)
    with pytest.raises(ConfigError, match="needs a Checkpointer"):
        Simulation(random_walk_model(), dt=0.1, stop_iteration=1, checkpoint_at_end=True).run()


def test_checkpoint_at_end(random_walk_model, tmp_path):
    sim = Simulation(random_walk_model(), dt=0.1, stop_iteration=7, checkpoint_at_end=True)
    sim.add(Checkpointer(tmp_path))
    sim.run()
    assert [p.name for p in list_checkpoints(tmp_path)] == ["checkpoint_000000000007.npz"]


def _signal_run(model, directory, signum, send=True):
    sent = []

    def kill(simulation):
        if not sent:
            sent.append(simulation.clock.iteration)
            os.kill(os.getpid(), signum)

    sim = Simulation(model, dt=0.01, stop_iteration=60)
    sim.add(Callback(kill, schedule=SpecifiedTimes([0.235] if send else [])))
    sim.add(Checkpointer(directory, schedule=IterationInterval(20)))
    return sim, sent


@pytest.mark.parametrize(
    "signum, exception", [(signal.SIGTERM, SystemExit), (signal.SIGINT, KeyboardInterrupt)]
)
def test_signal_checkpoints_and_resume_is_bit_identical(
    random_walk_model, tmp_path, signum, exception
):
    before = signal.getsignal(signum)
    model = random_walk_model(rebuild_every=9)
    reference, _ = _signal_run(model, tmp_path / "ref", signum, send=False)
    reference.run()

    sim, sent = _signal_run(random_walk_model(rebuild_every=9), tmp_path / "cp", signum)
    with pytest.raises(exception):
        sim.run()
    assert sim.stop_reason == "signal"
    assert sent == [24]
    assert signal.getsignal(signum) is before
    names = [p.name for p in list_checkpoints(tmp_path / "cp")]
    assert names == ["checkpoint_000000000020.npz", "checkpoint_000000000024.npz"]

    resumed, _ = _signal_run(random_walk_model(seed=99), tmp_path / "cp", signum, send=False)
    resumed.run(pickup=True)
    assert resumed.picked_up_from.name == "checkpoint_000000000024.npz"
    assert resumed.clock.iteration == reference.clock.iteration == 60
    assert resumed.clock.time == reference.clock.time
    np.testing.assert_array_equal(resumed.model.x, reference.model.x)
    assert resumed.model.rng.bit_generator.state == reference.model.rng.bit_generator.state


def test_progress_bar_final_line_and_silence(random_walk_model, capsys):
    import io

    stream = io.StringIO()
    sim = Simulation(random_walk_model(), dt=0.1, stop_time=2.0)
    sim.add(ProgressBar(schedule=5, file=stream))
    sim.run()
    text = stream.getvalue()
    assert text.count("\n") == 1
    assert "stopped (stop_time) at iteration 20, t = 2 s" in text
    assert "steps/s" in text


def test_progress_bar_forced(random_walk_model):
    import io

    stream = io.StringIO()
    sim = Simulation(random_walk_model(), dt=0.1, stop_time=2.0)
    sim.add(ProgressBar(schedule=5, file=stream, force=True))
    sim.run()
    text = stream.getvalue()
    assert "t=2/2 s" in text and "it=20" in text
