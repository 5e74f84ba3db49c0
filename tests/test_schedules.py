"""Schedules against a fake clock."""

from __future__ import annotations

import copy
from dataclasses import dataclass

import pytest

from poregrain.errors import ConfigError
from poregrain.schedules import (
    And,
    IterationInterval,
    Or,
    SpecifiedTimes,
    TimeInterval,
    WallTimeInterval,
    as_schedule,
    steps_until_time,
    time_reached,
)


@dataclass
class FakeClock:
    iteration: int = 0
    time: float = 0.0
    wall_time: float = 0.0


def walk(schedule, dt: float, n_steps: int) -> tuple[list[int], list[int | None]]:
    """Step a fake clock one step at a time; firings, and the predictions made before each."""
    clock = FakeClock()
    fired, predicted = [], []
    for i in range(n_steps + 1):
        clock.iteration, clock.time = i, i * dt
        if schedule(clock):
            fired.append(i)
            until = schedule.steps_until(clock, dt)
            predicted.append(None if until is None else i + until)
    return fired, predicted


def test_iteration_interval_fires_at_multiples_and_offset():
    assert walk(IterationInterval(5), 1.0, 20)[0] == [0, 5, 10, 15, 20]
    assert walk(IterationInterval(5, offset=2), 1.0, 20)[0] == [2, 7, 12, 17]


@pytest.mark.parametrize("iteration, expected", [(0, 5), (1, 4), (4, 1), (5, 5), (7, 3)])
def test_iteration_interval_steps_until(iteration, expected):
    assert IterationInterval(5).steps_until(FakeClock(iteration=iteration), 0.1) == expected


@pytest.mark.parametrize("n", [0, -1, 2.5, True, "3"])
def test_iteration_interval_rejects_bad_n(n):
    with pytest.raises(ConfigError) as info:
        IterationInterval(n)
    assert info.value.key == "n"


@pytest.mark.parametrize(
    "interval, dt",
    [(1.0, 0.1), (1e-3, 1e-4), (0.7, 0.1), (1.0, 0.3), (1e-3, 3.7e-5), (0.25, 0.25), (0.1, 0.3)],
)
def test_time_interval_predictions_match_firings(interval, dt):
    schedule = TimeInterval(interval)
    fired, predicted = walk(schedule, dt, 200)
    assert fired[0] == 0
    # every prediction made at a firing is exactly the next firing
    assert predicted[:-1] == fired[1:]
    # and each firing is the first step reaching the next multiple of the interval
    for i in fired[1:]:
        assert time_reached(i * dt, (i * dt // interval) * interval)
        assert i * dt >= (i - 1) * dt


def test_time_interval_hits_exact_multiples_of_dt():
    # 1e-3 / 1e-4 is exactly 10 steps in exact arithmetic; float rounding must not delay it
    fired, _ = walk(TimeInterval(1e-3), 1e-4, 100)
    assert fired == list(range(0, 101, 10))


def test_time_interval_skips_targets_jumped_over():
    schedule = TimeInterval(0.1)
    assert schedule(FakeClock(time=0.0))
    assert schedule(FakeClock(time=0.35))  # jumped over 0.1, 0.2, 0.3: fires once
    assert schedule.next_time() == pytest.approx(0.4)
    assert not schedule(FakeClock(time=0.39))


def test_time_interval_start():
    fired, _ = walk(TimeInterval(1.0, start=0.5), 0.25, 12)
    assert fired == [2, 6, 10]


def test_specified_times_sorted_merged_and_exhausted():
    schedule = SpecifiedTimes([0.3, 0.1, 0.3])
    assert schedule.times == (0.1, 0.3)
    fired, predicted = walk(schedule, 0.1, 10)
    assert fired == [1, 3]
    assert predicted == [3, None]  # None once exhausted


def test_wall_time_interval_uses_clock_wall_time_and_restarts():
    schedule = WallTimeInterval(10.0)
    hits = [w for w in (0, 5, 10, 15, 21, 25, 31) if schedule(FakeClock(wall_time=w))]
    assert hits == [10, 21, 31]
    assert schedule.steps_until(FakeClock(), 0.1) is None
    # a new run restarts wall time at 0: the schedule follows
    assert not schedule(FakeClock(wall_time=1.0))
    assert schedule(FakeClock(wall_time=10.0))


def test_and_or_evaluate_all_children():
    both = And(TimeInterval(0.2), IterationInterval(3))
    either = Or(TimeInterval(0.2), IterationInterval(3))
    assert walk(both, 0.1, 12)[0] == [0, 6, 12]
    assert walk(either, 0.1, 12)[0] == [0, 2, 3, 4, 6, 8, 9, 10, 12]
    # And's children were all stepped: its TimeInterval is at 1.4, not stuck at 0.2
    assert both.schedules[0].next_time() == pytest.approx(1.4)


def test_and_or_steps_until_are_lower_bounds():
    clock = FakeClock(iteration=1)
    assert And(IterationInterval(2), IterationInterval(3)).steps_until(clock, 1.0) == 2
    assert Or(IterationInterval(2), IterationInterval(3)).steps_until(clock, 1.0) == 1
    assert Or(WallTimeInterval(1), IterationInterval(3)).steps_until(clock, 1.0) == 2
    assert And(WallTimeInterval(1), WallTimeInterval(2)).steps_until(clock, 1.0) is None


def test_operators_build_composites():
    assert isinstance(IterationInterval(2) & TimeInterval(1.0), And)
    assert isinstance(IterationInterval(2) | 5, Or)


@pytest.mark.parametrize(
    "make",
    [
        lambda: TimeInterval(0.3),
        lambda: SpecifiedTimes([0.2, 0.5, 0.9, 1.3]),
        lambda: Or(TimeInterval(0.3), SpecifiedTimes([0.45])),
        lambda: And(TimeInterval(0.2), IterationInterval(2)),
    ],
)
def test_state_round_trip_restores_future(make):
    original = make()
    clock = FakeClock()
    for i in range(6):
        clock.iteration, clock.time = i, i * 0.1
        original(clock)
    restored = make()
    restored.set_state(copy.deepcopy(original.get_state()))
    for i in range(6, 30):
        clock.iteration, clock.time = i, i * 0.1
        assert restored(clock) == original(clock), i


def test_as_schedule():
    assert repr(as_schedule(7)) == "IterationInterval(7, offset=0)"
    schedule = TimeInterval(1.0)
    assert as_schedule(schedule) is schedule
    for bad in (True, "10", 1.5, None):
        with pytest.raises(ConfigError):
            as_schedule(bad)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), "x"])
def test_time_interval_rejects_bad_interval(bad):
    with pytest.raises(ConfigError):
        TimeInterval(bad)


def test_steps_until_time():
    assert steps_until_time(0.0, 1.0, 0.1) == 10
    assert steps_until_time(0.0, 1.0, 0.3) == 4
    assert steps_until_time(0.5, 0.2, 0.1) == 1  # already reached
    assert steps_until_time(0.0, 0.7, 0.1) == 7
