"""Measures of the loading protocols on synthetic series with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from poregrain.analysis import protocols

SEGMENTS = ((0.04, 0.3), (0.04, 1.0), (0.04, 0.3))


def _steps(amb, a, decay):
    """μ_a of rate-and-state-like steps: steady 0.3 + (a − b) ln V, a jump a Δln V at each
    step decaying to the new steady state over ``decay`` [s]."""
    t = np.arange(0.0, 0.12, 1e-5)
    mu = np.empty_like(t)
    start = 0.0
    prev = None
    for d, v in SEGMENTS:
        sel = (t >= start) & (t < start + d)
        ss = 0.3 + amb * math.log(v)
        mu[sel] = ss
        if prev is not None:
            jump = a * math.log(v / prev[1])
            mu[sel] += (prev[0] + jump - ss) * np.exp(-(t[sel] - start) / decay)
        prev = (ss, v)
        start += d
    return protocols.velocity_steps({"time": t, "friction": mu}, SEGMENTS)


def test_velocity_steps_recover_a_minus_b():
    out = _steps(-0.02, 0.01, 2e-3)
    # (the transient left in the second half: e^-10 of the jump, < 1e-6 in a - b)
    assert [s["a_minus_b"] for s in out["steps"]] == pytest.approx([-0.02, -0.02], abs=1e-6)
    assert out["a_minus_b"] == pytest.approx(-0.02, abs=1e-6)


def test_velocity_steps_direct_effect():
    """A transient slow against the 2e-4 s smoothing: the direct effect a within 3 % (the
    first step, which starts from a steady state; the slow transient has not settled by the
    second)."""
    out = _steps(-0.02, 0.01, 2e-2)
    assert out["steps"][0]["direct_a"] == pytest.approx(0.01, rel=0.03)


def test_slip_events_of_a_sawtooth():
    t = np.arange(0.0, 0.1, 1e-5)
    v = np.full_like(t, 0.01)
    tau = 1e5 + 1e7 * (t % 0.02)
    for k in range(1, 5):  # a slip at each stress drop
        sel = (t >= 0.02 * k - 2e-4) & (t < 0.02 * k)
        v[sel] = 1.0
    ts = {"time": t, "top_velocity": v, "drive_stress": tau, "top_travel": np.cumsum(v) * 1e-5}
    out = protocols.slip_events(ts, load_velocity=0.01, normal_stress=2.4e6)
    assert out["count"] == 4 and out["stick_slip"]
    assert out["recurrence"] == pytest.approx([0.02] * 3, abs=2e-5)
    assert out["mean_stress_drop"] == pytest.approx(2e5, rel=0.02)


def test_runaway_threshold_under_a_stress_ramp():
    t = np.arange(0.0, 0.1, 1e-5)
    tau = 2e7 * t
    v = np.where(t < 0.06, 1e-4, 10.0 * (t - 0.06) + 0.2)
    out = protocols.runaway({"time": t, "top_velocity": v, "drive_stress": tau}, 2.4e6)
    assert out["runaway"] and out["time"] == pytest.approx(0.06, abs=2e-5)
    assert out["threshold_ratio"] == pytest.approx(2e7 * 0.06 / 2.4e6, rel=1e-3)
    calm = protocols.runaway({"time": t, "top_velocity": v * 0 + 1e-4, "drive_stress": tau}, 2.4e6)
    assert not calm["runaway"]


def test_cycles_to_liquefaction_from_the_contacts_share():
    f, sigma = 20.0, 0.15e6
    t = np.arange(0.0, 0.25, 1e-5)
    p = np.minimum(sigma * t / 0.2, sigma)  # pressure reaches sigma_n at 0.2 s = 4 cycles
    ts = {"time": t, "pressure_mean": p, "normal_stress": sigma - p}
    out = protocols.cycles(ts, f, sigma)
    assert out["liquefied"]
    assert out["cycles_to_liquefaction"] == pytest.approx(2.0, abs=0.01)  # share 0.5 at 0.1 s
    assert len(out["per_cycle"]) == 5
    assert out["per_cycle"][0]["max_pressure_ratio"] == pytest.approx(0.25, abs=1e-3)
