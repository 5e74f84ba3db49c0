"""ProgressBar: the bar on terminals and in notebooks, status lines in batch logs."""

from __future__ import annotations

import io
import re

import pytest

from poregrain.clock import Clock
from poregrain.simulation import Simulation
from poregrain.write import progress
from poregrain.write.progress import ProgressBar, format_duration


class FakeTTY(io.StringIO):
    def isatty(self) -> bool:
        return True


class Model:
    def diagnostics(self) -> dict[str, float]:
        return {"friction": 0.612, "pressure_mean": -1234.0}


class Sim:
    """What ProgressBar reads of a Simulation; the wall clock is set by the test."""

    stop_time = 0.5
    stop_reason = "stop_time"
    run_start_iteration = 0

    def __init__(self) -> None:
        self.clock = Clock()
        self.model = Model()

    def at(self, wall: float, time: float) -> Sim:
        self.clock.wall_time, self.clock.time = wall, time
        self.clock.iteration = int(round(time / 1e-6))
        return self


def test_status_lines_every_n_seconds_when_not_a_terminal():
    stream = io.StringIO()
    bar = ProgressBar(file=stream, status_every=10.0)
    assert not bar.enabled
    sim = Sim()
    for wall in range(0, 31):  # called every second of wall time, 0.01 s simulated per s
        bar(sim.at(float(wall), 0.01 * wall))
    lines = stream.getvalue().splitlines()
    assert len(lines) == 3  # at 10, 20 and 30 s
    last = lines[-1]
    assert last.startswith("poregrain: t = 0.3/0.5 s (60.0 %)")
    assert "it = 300000" in last and "1e+04 steps/s" in last
    assert "ETA 0:00:20" in last  # 0.2 s left at 0.01 s per s
    assert "mu_a = 0.612" in last and "P = -1.23 kPa" in last
    bar.finalize(sim)
    assert "stopped (stop_time) at iteration 300000" in stream.getvalue().splitlines()[-1]


def test_status_lines_off_and_terminal_bar_unchanged():
    stream = io.StringIO()
    bar = ProgressBar(file=stream, status_every=None, final_line=False)
    sim = Sim()
    for wall in range(0, 200, 10):
        bar(sim.at(float(wall), 1e-3 * wall))
    assert stream.getvalue() == ""
    tty = FakeTTY()
    bar = ProgressBar(file=tty, status_every=1.0)
    assert bar.enabled
    bar(sim.at(5.0, 0.1))
    bar.finalize(sim.at(6.0, 0.2))
    text = tty.getvalue()
    assert "t=0.2/0.5 s" in text and "poregrain: t =" not in text  # the bar, no status lines
    with pytest.raises(ValueError):
        ProgressBar(status_every=0)


def test_status_line_in_a_real_simulation(random_walk_model):
    stream = io.StringIO()
    sim = Simulation(random_walk_model(), dt=0.1, stop_time=2.0)
    sim.add(ProgressBar(schedule=5, file=stream, status_every=1e-9))
    sim.run()
    lines = stream.getvalue().splitlines()
    assert len(lines) == 5  # iterations 5, 10, 15, 20, then the final line
    assert re.match(r"poregrain: t = 0\.5/2 s \(25\.0 %\), it = 5, .* steps/s, ETA ", lines[0])
    assert "mu_a" not in lines[0]  # the walkers have no friction
    assert lines[-1].startswith("poregrain: stopped (stop_time) at iteration 20")


def test_notebook_uses_the_auto_bar(monkeypatch):
    monkeypatch.setattr(progress, "_in_notebook", lambda: True)
    assert ProgressBar().enabled  # the kernel's stderr is no TTY, the bar is drawn anyway
    assert not ProgressBar(file=io.StringIO()).enabled  # an explicit stream decides


def test_format_duration():
    assert format_duration(3725.4) == "1:02:05"
    assert format_duration(float("nan")) == "?"
