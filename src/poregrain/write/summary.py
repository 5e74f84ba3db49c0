"""``summary.json``: the sidecar record of a run and its headline figures.

The summary holds the resolved configuration, the poregrain version, the random seed, the
time step dt [s], the units of every reported quantity, and the mean and standard
deviation over the *steady* part of the run of the apparent friction μ_a, the mean
porosity Φ̄ and, with fluid, the mean excess pore pressure P̄.

How the steady part is chosen: sheared layers first compact or dilate (the paper's
"dilation stage", Goren et al. 2011, section 5.1) and then fluctuate around a critical
state, so by default the steady part is the **last half of the simulated time**,
``t ≥ t_0 + (t_end − t_0) / 2``. Pass ``steady_from`` [s] to choose it yourself (e.g. the
time after which the wall height stops growing).

Example:
    >>> import tempfile, json, numpy as np
    >>> d = tempfile.mkdtemp()
    >>> t = np.linspace(0.0, 1.0, 11)
    >>> p = write_summary(d, {"n": 10}, "0.1.0", 1, 1e-6,
    ...                   {"time": t, "friction": np.where(t < 0.5, 0.0, 0.6)})
    >>> json.loads(p.read_text())["headline"]["friction"]["mean"]
    0.6
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from poregrain.json_data import write_json
from poregrain.write.output_layout import UNITS

__all__ = ["HEADLINE", "default_steady_from", "headline_figures", "write_summary"]

#: Quantities given as headline figures, when present in the time series.
HEADLINE: tuple[str, ...] = ("friction", "porosity", "pressure_mean")

SUMMARY_FILENAME = "summary.json"


def default_steady_from(time: np.ndarray) -> float:
    """Start of the steady part [s]: the middle of the simulated time span.

    Args:
        time: times of the time-series rows [s].

    Returns:
        ``t_0 + (t_end − t_0)/2``, or NaN for an empty series.
    """
    time = np.asarray(time, dtype=float)
    if time.size == 0:
        return math.nan
    return float(time[0] + 0.5 * (time[-1] - time[0]))


def headline_figures(
    timeseries: Mapping[str, np.ndarray],
    steady_from: float | None = None,
    names: tuple[str, ...] = HEADLINE,
) -> dict[str, dict[str, float]]:
    """Mean, standard deviation, min and max of each ``names`` over ``t ≥ steady_from``.

    Args:
        timeseries: ``{name: (n,) array}`` with ``time`` [s].
        steady_from: start of the steady part [s]; default the last half.
        names: quantities to summarise (missing ones are skipped).

    Returns:
        ``{name: {"mean", "std", "min", "max", "n"}}`` (NaN rows ignored).
    """
    time = np.asarray(timeseries["time"], dtype=float)
    if steady_from is None:
        steady_from = default_steady_from(time)
    steady = time >= steady_from
    out: dict[str, dict[str, float]] = {}
    for name in names:
        if name not in timeseries:
            continue
        values = np.asarray(timeseries[name], dtype=float)[steady]
        values = values[np.isfinite(values)]
        if values.size == 0:
            stats = dict.fromkeys(("mean", "std", "min", "max"), None)
        else:
            stats = {
                "mean": float(values.mean()),
                "std": float(values.std()),
                "min": float(values.min()),
                "max": float(values.max()),
            }
        out[name] = {**stats, "n": int(values.size)}
    return out


def write_summary(
    directory: str | os.PathLike,
    config: Mapping[str, Any],
    version: str | None,
    seed: int | None,
    dt: float | None,
    timeseries: Mapping[str, np.ndarray],
    steady_from: float | None = None,
    units: Mapping[str, str] | None = None,
) -> Path:
    """Write ``<directory>/summary.json`` atomically (temporary file + rename).

    Args:
        directory: run folder (created if missing).
        config: resolved configuration (nested mapping).
        version: poregrain version string.
        seed: random seed of the packing/run.
        dt: time step [s].
        timeseries: ``{name: (n,) array}`` with at least ``time`` [s].
        steady_from: start of the steady part [s]; ``None`` [default] means the last half
            of the simulated time (see the module docstring).
        units: unit of each quantity; default :data:`poregrain.write.hdf5.UNITS`.

    Returns:
        Path of the written ``summary.json``.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    time = np.asarray(timeseries.get("time", []), dtype=float)
    rule = "given" if steady_from is not None else "last half of the simulated time"
    if steady_from is None:
        steady_from = default_steady_from(time)
    units = dict(units) if units is not None else dict(UNITS)
    record = {
        "poregrain_version": version,
        "seed": seed,
        "dt": dt,
        "dt_units": "s",
        "config": config,
        "units": {name: units.get(name, "") for name in sorted(set(timeseries) | set(HEADLINE))},
        "n_rows": int(time.size),
        "time_start": float(time[0]) if time.size else None,
        "time_end": float(time[-1]) if time.size else None,
        "steady_from": steady_from,
        "steady_from_rule": rule,
        "headline": headline_figures(timeseries, steady_from) if time.size else {},
    }
    path = write_json(directory / SUMMARY_FILENAME, record, indent=2, newline=True)
    return path
