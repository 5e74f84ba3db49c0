"""Small helpers on sampled time series shared by the analyses and the figures."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np


def moving_average(values: np.ndarray, window: int) -> np.ndarray:
    """Centred moving average over ``window`` samples, the window shrinking at the ends
    (same length as the input, no edge bias toward zero); NaN samples are left out.

    Example:
        >>> moving_average(np.array([1.0, 2.0, 3.0, 4.0]), 3).tolist()
        [1.5, 2.0, 3.0, 3.5]
    """
    values = np.asarray(values, dtype=float)
    window = int(max(1, window))
    if window == 1 or values.size < 3:
        return values.copy()
    good = np.isfinite(values)
    kernel = np.ones(window)
    total = np.convolve(np.where(good, values, 0.0), kernel, mode="same")
    count = np.convolve(good.astype(float), kernel, mode="same")
    with np.errstate(invalid="ignore", divide="ignore"):
        return total / count


def runs_of(mask: np.ndarray) -> Iterator[tuple[int, int]]:
    """The maximal runs of True in ``mask`` as (first, last) indices, inclusive.

    Example:
        >>> list(runs_of(np.array([0, 1, 1, 0, 1], dtype=bool)))
        [(1, 2), (4, 4)]
    """
    mask = np.asarray(mask, dtype=bool)
    if not mask.size:
        return
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    for start, stop in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True):
        yield int(start), int(stop) - 1
