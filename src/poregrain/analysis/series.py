"""Small helpers on sampled time series shared by the analyses and the figures."""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence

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


def _finite(*arrays: np.ndarray) -> np.ndarray:
    mask = np.ones(np.asarray(arrays[0]).shape, dtype=bool)
    for a in arrays:
        mask &= np.isfinite(np.asarray(a, dtype=float))
    return mask


def pearson(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray) -> float:
    """Pearson correlation coefficient of the finite pairs (NaN if undefined).

    Example:
        >>> pearson([0, 1, 2, 3], [1, 3, 5, 7])
        1.0
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    m = _finite(x, y)
    x, y = x[m], y[m]
    if x.size < 3:
        return math.nan
    dx, dy = x - x.mean(), y - y.mean()
    den = math.sqrt(float((dx * dx).sum()) * float((dy * dy).sum()))
    if den == 0.0 or not math.isfinite(den):
        return math.nan
    return float(np.clip((dx * dy).sum() / den, -1.0, 1.0))


def linear_fit(
    x: Sequence[float] | np.ndarray,
    y: Sequence[float] | np.ndarray,
    through_origin: bool = False,
) -> dict[str, float]:
    """Least-squares line y = slope·x + intercept over the finite pairs.

    Returns:
        ``{"slope", "intercept", "r", "n", "slope_stderr"}`` (intercept 0 when
        ``through_origin``); NaN where undefined (fewer than 3 points, no spread in x).

    Example:
        >>> linear_fit([0, 1, 2], [1, 3, 5])["slope"]
        2.0
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    m = _finite(x, y)
    x, y = x[m], y[m]
    n = int(x.size)
    out = {
        "slope": math.nan,
        "intercept": math.nan,
        "r": math.nan,
        "n": n,
        "slope_stderr": math.nan,
    }
    if n < 3:
        return out
    if through_origin:
        sxx = float((x * x).sum())
        if sxx == 0.0:
            return out
        slope, intercept = float((x * y).sum()) / sxx, 0.0
        dof = n - 1
    else:
        dx = x - x.mean()
        sxx = float((dx * dx).sum())
        if sxx == 0.0:
            return out
        slope = float((dx * (y - y.mean())).sum()) / sxx
        intercept = float(y.mean() - slope * x.mean())
        dof = n - 2
    resid = y - (slope * x + intercept)
    stderr = math.sqrt(float((resid**2).sum()) / dof / sxx) if dof > 0 else math.nan
    out.update(slope=slope, intercept=intercept, r=pearson(x, y), slope_stderr=stderr)
    return out


def pressure_extremum(ts: Mapping[str, np.ndarray]) -> np.ndarray:
    """Global extremum of P over the grid per row [Pa]: ``pressure_max`` or ``pressure_min``,
    whichever is larger in magnitude (signed), as plotted in Fig. 18."""
    pmax = np.asarray(ts["pressure_max"], dtype=float)
    pmin = np.asarray(ts["pressure_min"], dtype=float)
    return np.where(np.abs(pmax) >= np.abs(pmin), pmax, pmin)
