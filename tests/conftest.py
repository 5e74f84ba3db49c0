"""Shared test configuration and fixtures.

``--slow``: tests marked ``@pytest.mark.slow`` (physics validation, long runs) and
``@pytest.mark.threads`` are skipped unless pytest is given ``--slow`` (``make slow``).

Tests marked ``@pytest.mark.threads`` run the multi-threaded drivers, whose first compilation
takes minutes of one core: they run with ``make slow`` (which CI runs), last, and at the
start of such a session a background process (``tests/warm_kernels.py``) compiles those
drivers into the kernel cache on the other core, so that they are loaded, not compiled,
when their tests come (``POREGRAIN_TEST_WARMUP=0`` turns this off; ``make slow`` compiles
them beforehand instead).

``random_walk_model``: a factory for :class:`RandomWalkModel`, a deterministic stand-in for
``poregrain.Model`` that follows its protocol (``advance`` may return early, RNG state in
``get_state``), for testing the simulation machinery without physics.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from poregrain.errors import InstabilityError


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--slow", action="store_true", default=False, help="also run tests marked slow"
    )


_WARMUP: list[subprocess.Popen] = []


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    # the multi-threaded tests last (stable order otherwise), their kernels warmed meanwhile
    items.sort(key=lambda item: "threads" in item.keywords)
    if not config.getoption("--slow"):
        skip = pytest.mark.skip(reason="slow or multi-threaded test: run with --slow")
        for item in items:
            if "slow" in item.keywords or "threads" in item.keywords:
                item.add_marker(skip)
    threaded = [i for i in items if "threads" in i.keywords and config.getoption("--slow")]
    if threaded and os.environ.get("POREGRAIN_TEST_WARMUP", "1") != "0" and not _WARMUP:
        warm = Path(__file__).with_name("warm_kernels.py")
        _WARMUP.append(
            subprocess.Popen(
                [sys.executable, str(warm)],
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                start_new_session=True,
            )
        )


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    for proc in _WARMUP:
        if proc.poll() is None:
            proc.terminate()
        proc.wait()


class RandomWalkModel:
    """N independent Brownian walkers, ``x += sqrt(dt) * N(0, 1)`` per step.

    Follows the ``Model`` protocol: ``advance`` stops early every ``rebuild_every`` steps
    (like a neighbour-list rebuild), and raises ``InstabilityError`` once ``fail_at_step``
    is reached (after poisoning the state with NaN, which ``check`` then also detects).

    Attributes:
        calls: ``(n_steps requested, n done, dt)`` for every ``advance`` call.
        log: Optional shared list; ``advance`` appends ``("advance", steps_before, n)``.
    """

    def __init__(
        self,
        n: int = 8,
        seed: int = 1,
        rebuild_every: int | None = None,
        fail_at_step: int | None = None,
        log: list[Any] | None = None,
    ) -> None:
        self.x = np.zeros(n)
        self.rng = np.random.default_rng(seed)
        self.steps = 0
        self.time = 0.0
        self.rebuild_every = rebuild_every
        self.fail_at_step = fail_at_step
        self.calls: list[tuple[int, int, float]] = []
        self.log = log

    def advance(self, n_steps: int, dt: float) -> int:
        todo = n_steps
        if self.rebuild_every:
            todo = min(todo, self.rebuild_every - self.steps % self.rebuild_every)
        if self.log is not None:
            self.log.append(("advance", self.steps, todo))
        for _ in range(todo):
            if self.fail_at_step is not None and self.steps >= self.fail_at_step:
                self.x[0] = np.nan
                raise InstabilityError("walker exploded", step=self.steps, grain=0, cause="nan")
            self.x += np.sqrt(dt) * self.rng.standard_normal(self.x.size)
            self.steps += 1
            self.time += dt
        self.calls.append((n_steps, todo, dt))
        return todo

    def diagnostics(self) -> dict[str, float]:
        return {"mean_x": float(self.x.mean()), "time": self.time}

    def get_state(self) -> dict[str, Any]:
        return {
            "x": self.x.copy(),
            "rng": self.rng.bit_generator.state,
            "steps": self.steps,
            "time": self.time,
        }

    def set_state(self, state: dict[str, Any]) -> None:
        self.x = np.array(state["x"], dtype=float)
        self.rng = np.random.default_rng()
        self.rng.bit_generator.state = state["rng"]
        self.steps = int(state["steps"])
        self.time = float(state["time"])

    def check(self) -> None:
        bad = np.flatnonzero(~np.isfinite(self.x))
        if bad.size:
            raise InstabilityError("non-finite position", grain=int(bad[0]), cause="nan")


@pytest.fixture
def random_walk_model() -> Callable[..., RandomWalkModel]:
    """Factory: ``random_walk_model(n=8, seed=1, rebuild_every=None, fail_at_step=None)``."""
    return RandomWalkModel
