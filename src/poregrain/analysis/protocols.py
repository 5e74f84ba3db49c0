"""Measures of the loading protocols (:mod:`poregrain.walls.loading`), from a run's time series.

The criteria were fixed here before any protocol run was looked at:

- **Velocity steps** (`velocity_steps`): the steady friction of a segment is the mean of
  μ_a = τ/σ_n over its second half (`STEADY_FRACTION`), with the standard error of the means
  of 5 equal blocks of that half; a − b = Δμ_ss / Δln V between consecutive segments with
  V > 0, its error from the two segments' errors; the direct effect a = (μ_peak − μ_ss,prev)
  / Δln V with μ_peak the largest |μ_a| excursion toward the new state within the first
  `DIRECT_FRACTION` of the new segment (smoothed over `SMOOTH` s). A hold (V = 0) segment
  gives the healing Δμ = μ_peak(after) − μ_ss(before) against the hold time.
- **Spring-slider** (`slip_events`): a slip event is a run of the wall's x velocity above
  `SLIP_FACTOR` × V_lp lasting ≥ 3 samples; per event: the drop of the spring's stress
  (drive_stress, Pa) from its start to its end, the slip (wall travel, m), the duration and
  the recurrence (start to start, s). Stick-slip is declared when ≥ 3 events have stress
  drops > 1 % of σ_n.
- **Stress control** (`runaway`): the layer runs away at the first sample after which the
  wall's x velocity stays above `RUNAWAY_VELOCITY` to the end of the run; the threshold is
  the imposed τ/σ_n at that sample; before it, the creep rate is the mean wall velocity.
- **Cyclic shear** (`cycles`): per cycle (period 1/f), the largest pore pressure ratio
  P̄/σ_n and the smallest contacts' share min(contact normal stress on the top wall,
  σ_n − P̄)/σ_n; liquefaction is the effective-stress part of the drained-claims criterion
  (:data:`poregrain.analysis.drained.EVENT_CRITERION`: contacts carrying ≤ 0.5 σ_n for
  ≥ 1e-4 s, smoothed over 5e-5 s) — its μ_a ≤ 0 part does not apply, μ_a changing sign every
  half cycle — and the cycles to liquefaction are the (fractional) cycles to its first event.

All functions return plain data (floats, lists, dicts); SI units.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import series
from .drained import EVENT_CRITERION

STEADY_FRACTION = 0.5
DIRECT_FRACTION = 0.25
SMOOTH = 2e-4
SLIP_FACTOR = 3.0
RUNAWAY_VELOCITY = 0.1  # m/s
BLOCKS = 5


def _mean_se(values: np.ndarray) -> tuple[float, float]:
    """Mean and the standard error of the means of `BLOCKS` equal blocks."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if values.size < BLOCKS:
        return float(np.mean(values)) if values.size else math.nan, math.nan
    blocks = [b.mean() for b in np.array_split(values, BLOCKS)]
    return float(np.mean(values)), float(np.std(blocks, ddof=1) / math.sqrt(BLOCKS))


def velocity_steps(ts: Mapping[str, np.ndarray], segments: Sequence[Sequence[float]]) -> dict:
    """Steady friction per segment, a − b and the direct effect between segments, healing
    after holds (criteria in the module docstring).

    Args:
        ts: time series with ``time`` [s] and ``friction`` (μ_a).
        segments: the loading's ((duration [s], V [m/s]), …).
    """
    t = np.asarray(ts["time"], dtype=float)
    mu = np.asarray(ts["friction"], dtype=float)
    dt = float(np.median(np.diff(t))) if t.size > 1 else math.nan
    smooth = series.moving_average(mu, max(1, int(round(SMOOTH / dt)))) if t.size > 1 else mu
    rows = []
    start = 0.0
    for duration, v in segments:
        end = start + duration
        steady = (t >= start + (1.0 - STEADY_FRACTION) * duration) & (t < end)
        first = (t >= start) & (t < start + DIRECT_FRACTION * duration)
        mean, se = _mean_se(mu[steady])
        rows.append(
            {
                "start": start,
                "end": end,
                "velocity": float(v),
                "mu_steady": mean,
                "mu_steady_se": se,
                "mu_first_max": float(np.max(smooth[first])) if first.any() else math.nan,
                "mu_first_min": float(np.min(smooth[first])) if first.any() else math.nan,
            }
        )
        start = end
    steps = []
    for a, b in zip(rows, rows[1:], strict=False):
        if a["velocity"] > 0 and b["velocity"] > 0 and a["velocity"] != b["velocity"]:
            dln = math.log(b["velocity"] / a["velocity"])
            up = dln > 0
            peak = b["mu_first_max"] if up else b["mu_first_min"]
            steps.append(
                {
                    "from": a["velocity"],
                    "to": b["velocity"],
                    "a_minus_b": (b["mu_steady"] - a["mu_steady"]) / dln,
                    "a_minus_b_se": math.hypot(a["mu_steady_se"], b["mu_steady_se"]) / abs(dln),
                    "direct_a": (peak - a["mu_steady"]) / dln,
                }
            )
    holds = []
    for i, r in enumerate(rows):
        if r["velocity"] == 0 and 0 < i < len(rows) - 1:
            holds.append(
                {
                    "hold_time": r["end"] - r["start"],
                    "healing": rows[i + 1]["mu_first_max"] - rows[i - 1]["mu_steady"],
                }
            )
    values = [s["a_minus_b"] for s in steps]
    return {
        "segments": rows,
        "steps": steps,
        "holds": holds,
        "a_minus_b": float(np.mean(values)) if values else math.nan,
    }


def slip_events(ts: Mapping[str, np.ndarray], load_velocity: float, normal_stress: float) -> dict:
    """Slip events of a spring-slider run (criteria in the module docstring)."""
    t = np.asarray(ts["time"], dtype=float)
    v = np.asarray(ts["top_velocity"], dtype=float)
    tau = np.asarray(ts["drive_stress"], dtype=float)
    x = np.asarray(ts["top_travel"], dtype=float)
    fast = v > SLIP_FACTOR * abs(load_velocity)
    events = []
    for i, j in series.runs_of(fast):
        if j - i + 1 < 3:
            continue
        lo = max(i - 1, 0)
        events.append(
            {
                "start": float(t[i]),
                "duration": float(t[j] - t[i]),
                "stress_drop": float(np.max(tau[lo : j + 1]) - tau[min(j + 1, t.size - 1)]),
                "slip": float(x[min(j + 1, t.size - 1)] - x[lo]),
                "peak_velocity": float(np.max(v[i : j + 1])),
            }
        )
    starts = [e["start"] for e in events]
    recurrence = np.diff(starts).tolist()
    big = [e for e in events if e["stress_drop"] > 0.01 * normal_stress]
    return {
        "events": events,
        "count": len(events),
        "recurrence": recurrence,
        "mean_stress_drop": float(np.mean([e["stress_drop"] for e in events]))
        if events
        else math.nan,
        "mean_slip": float(np.mean([e["slip"] for e in events])) if events else math.nan,
        "stick_slip": len(big) >= 3,
    }


def runaway(ts: Mapping[str, np.ndarray], normal_stress: float) -> dict:
    """Creep vs runaway under stress control (criteria in the module docstring)."""
    t = np.asarray(ts["time"], dtype=float)
    v = np.asarray(ts["top_velocity"], dtype=float)
    tau = np.asarray(ts["drive_stress"], dtype=float)
    above = v > RUNAWAY_VELOCITY
    # the first sample after which the velocity stays above the threshold
    stays = np.flip(np.logical_and.accumulate(np.flip(above)))
    idx = int(np.argmax(stays)) if stays.any() else -1
    out: dict[str, Any] = {"runaway": idx >= 0}
    if idx >= 0:
        out["time"] = float(t[idx])
        out["threshold_ratio"] = float(tau[idx] / normal_stress)
        creep = v[:idx]
    else:
        out["time"] = math.nan
        out["threshold_ratio"] = math.nan
        creep = v
    out["creep_velocity"] = float(np.mean(creep)) if creep.size else math.nan
    out["final_velocity"] = float(v[-1]) if v.size else math.nan
    return out


def cycles(ts: Mapping[str, np.ndarray], frequency: float, normal_stress: float) -> dict:
    """Pore-pressure ratio and contacts' share per cycle, cycles to liquefaction."""
    t = np.asarray(ts["time"], dtype=float)
    period = 1.0 / frequency
    p = np.asarray(ts.get("pressure_mean", np.zeros_like(t)), dtype=float)
    contact = np.asarray(ts["normal_stress"], dtype=float)
    share = np.minimum(contact, normal_stress - p) / normal_stress
    dt = float(np.median(np.diff(t))) if t.size > 1 else math.nan
    smooth = series.moving_average(share, max(1, int(round(EVENT_CRITERION["smooth"] / dt))))
    low = smooth <= EVENT_CRITERION["contact_share"]
    first = math.nan
    for i, j in series.runs_of(low):
        if t[j] - t[i] >= EVENT_CRITERION["duration"] and j - i + 1 >= EVENT_CRITERION["min_rows"]:
            first = float(t[i])
            break
    per = []
    # whole cycles in the run (its last sample is one output interval before its end)
    n = int(math.floor((t[-1] + dt) / period + 1e-6)) if t.size > 1 else 0
    for k in range(n):
        sel = (t >= k * period) & (t < (k + 1) * period)
        per.append(
            {
                "cycle": k + 1,
                "max_pressure_ratio": float(np.max(p[sel] / normal_stress)),
                "min_contact_share": float(np.min(smooth[sel])),
            }
        )
    return {
        "per_cycle": per,
        "liquefied": math.isfinite(first),
        "time_to_liquefaction": first,
        "cycles_to_liquefaction": first / period if math.isfinite(first) else math.nan,
    }


def analyze_protocol(ts: Mapping[str, np.ndarray], loading: Mapping[str, Any],
                     normal_stress: float) -> dict:  # fmt: skip
    """The measures of the run's loading kind (``loading``: the ``[loading]`` table)."""
    kind = loading.get("kind", "velocity")
    if kind == "velocity_steps":
        return {"kind": kind, **velocity_steps(ts, loading["segments"])}
    if kind == "spring_slider":
        return {"kind": kind, **slip_events(ts, loading["load_velocity"], normal_stress)}
    if kind == "stress":
        return {"kind": kind, **runaway(ts, normal_stress)}
    if kind == "cyclic":
        return {"kind": kind, **cycles(ts, loading["frequency"], normal_stress)}
    return {"kind": kind}
