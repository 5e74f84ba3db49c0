"""Helpers for the tests of the multi-threaded ("team") kernels."""

from __future__ import annotations

import numba
import pytest

#: the multi-threaded ("team") kernels need at least two Numba threads
needs_threads = pytest.mark.skipif(
    numba.get_num_threads() < 2, reason="the team kernels need 2 threads"
)


def advance_with_threads(model, steps: int, threads: int | None = None) -> None:
    """``model.advance(steps, model.stable_dt())`` with Numba limited to ``threads``."""
    before = numba.get_num_threads()
    numba.set_num_threads(threads or before)
    try:
        model.advance(steps, model.stable_dt())
    finally:
        numba.set_num_threads(before)
