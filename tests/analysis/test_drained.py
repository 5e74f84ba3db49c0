"""Drained measurements: windowed rate, transfer function against the exact layer response,
slope brackets, and the sustained liquefaction criterion — on exact synthetic series."""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest

from poregrain.analysis import drained as dr
from poregrain.analysis.series import pearson

ETA, BETA, PHI = 1e-3, 4.5e-10, 0.2
ZETA, K = 0.035, 1.97e-13  # D7: tau1 = 2.27e-4 s


def _params(**kw) -> dict:
    base = {"zeta": ZETA, "k0": K, "eta": ETA, "beta": BETA, "phi_mean": PHI, "sigma_n": 2.4e6}
    base.update(kw)
    return base


def test_doctests() -> None:
    assert doctest.testmod(dr).failed == 0


def test_drainage_time_and_default_window() -> None:
    tau1 = dr.drainage_time(_params())
    d = K / (BETA * ETA * PHI)
    assert tau1 == pytest.approx(4 * ZETA**2 / (math.pi**2 * d))
    t = np.arange(0, 0.1, 1e-5)
    w, text = dr.default_window(_params(), t)
    assert w == pytest.approx(dr.WINDOW_FACTOR * tau1)
    assert "tau1" in text
    # a fast-draining layer: the window is bounded below by two output intervals
    w, text = dr.default_window(_params(k0=1e-9), t)
    assert w == pytest.approx(2e-5) and "2 output intervals" in text
    # undrained: no drainage time
    assert math.isnan(dr.drainage_time(_params(k0=0.0)))
    assert dr.default_window(_params(k0=0.0), t)[0] == pytest.approx(1e-3)


def test_window_factor_is_the_half_power_match() -> None:
    # |sinc(w ω/2)|^2 = 1/2 at ω = 1/τ1 when w = WINDOW_FACTOR τ1
    x = dr.WINDOW_FACTOR / 2
    assert (math.sin(x) / x) ** 2 == pytest.approx(0.5, abs=2e-4)


def test_windowed_rate_exact_on_polynomials() -> None:
    t = np.linspace(0, 1, 1001)
    rate = dr.windowed_rate(t, 0.2 + 0.3 * t**2, 0.1)
    inside = np.isfinite(rate)
    # the centred difference of a quadratic is its derivative at the centre
    np.testing.assert_allclose(rate[inside], 0.6 * t[inside], rtol=1e-9, atol=1e-12)
    assert not inside[:49].any() and not inside[-49:].any() and inside[50:-50].all()


def _modal_response(freq: np.ndarray, zeta: float, d: float, modes: int = 4000) -> np.ndarray:
    """P̄/F by the sum over the layer's cosine modes (independent of the closed form)."""
    n = np.arange(1, modes + 1)[:, None]
    kn2 = ((2 * n - 1) * math.pi / (2 * zeta)) ** 2
    w = 2j * math.pi * freq[None, :]
    series = (8 / ((2 * n - 1) ** 2 * math.pi**2) / (w + d * kn2)).sum(axis=0)
    return series / (BETA * PHI * (1 - PHI))


def test_drained_response_closed_form_matches_modal_sum_and_limits() -> None:
    d = K / (BETA * ETA * PHI)
    f = np.geomspace(1.0, 1e6, 25)
    exact = dr.drained_response(f, ZETA, K, ETA, BETA, PHI)
    np.testing.assert_allclose(exact, _modal_response(f, ZETA, d), rtol=2e-4)
    low = ETA * ZETA**2 / (3 * K * (1 - PHI))
    assert abs(dr.drained_response(np.array([1e-3]), ZETA, K, ETA, BETA, PHI)[0]) == (
        pytest.approx(low, rel=1e-6)
    )
    # high frequency: the undrained (elastic) response 1/(iω βΦ(1−Φ))
    fh = np.array([1e9])
    undrained = 1 / (2j * math.pi * fh * BETA * PHI * (1 - PHI))
    assert dr.drained_response(fh, ZETA, K, ETA, BETA, PHI)[0] == pytest.approx(
        undrained[0], rel=1e-2
    )


def _forced_layer(seconds: float, step: float, seed: int = 0) -> dict[str, np.ndarray]:
    """Φ̄(t) from random compaction bursts and P̄(t) of the drained layer, integrated mode by
    mode exactly for piecewise-linear Φ̄ (constant forcing over each output interval)."""
    rng = np.random.default_rng(seed)
    n = int(round(seconds / step))
    t = np.arange(n + 1) * step
    forcing = np.convolve(rng.standard_normal(n), np.ones(5) / 5, mode="same")  # -dΦ/dt
    phi = PHI - np.concatenate([[0.0], np.cumsum(forcing) * step]) * 1e-3
    forcing = forcing * 1e-3
    d = K / (BETA * ETA * PHI)
    modes = np.arange(1, 400)
    lam = d * ((2 * modes - 1) * math.pi / (2 * ZETA)) ** 2
    weight = 8 / ((2 * modes - 1) ** 2 * math.pi**2) / (BETA * PHI * (1 - PHI))
    decay = np.exp(-lam * step)
    gain = (1 - decay) / lam
    b = np.zeros(modes.size)
    p = np.zeros(n + 1)
    for i in range(n):
        b = b * decay + weight * gain * forcing[i]
        p[i + 1] = b.sum()
    return {
        "time": t,
        "porosity": phi,
        "pressure_mean": p,
        "pressure_max": 1.5 * p,
        "pressure_min": 1.5 * p,
    }


def test_transfer_function_recovers_the_drained_layer() -> None:
    ts = _forced_layer(0.2, 1e-5)
    tf = dr.transfer_function(ts, _params())
    band = tf["low_band"]
    assert band["n_bins"] >= 3
    assert band["gain_ratio_median"] == pytest.approx(1.0, abs=0.05)
    assert band["coherence_mean"] > 0.95
    # and through the corner the estimate follows the theory's gain within 10 %
    f = np.asarray(tf["frequency"])
    sel = (f > 0) & (f <= 3 * tf["corner_frequency"])
    np.testing.assert_allclose(
        np.asarray(tf["gain"])[sel], np.asarray(tf["theory_gain"])[sel], rtol=0.1
    )


def test_window_scan_peaks_near_the_default_window() -> None:
    ts = _forced_layer(0.2, 1e-5, seed=1)
    scan = dr.window_scan(ts, _params())
    r = np.asarray(scan["r_rate"])
    w = np.asarray(scan["window"])
    assert w.min() >= 2e-5 * (1 - 1e-9)
    best = w[int(np.nanargmin(r))]
    default = dr.WINDOW_FACTOR * scan["tau1"]
    assert default / 4 <= best <= default * 4
    # the default window is within 5 % of the best |r|; a window 20x shorter is far worse
    p = ts["pressure_mean"]

    def r_at(window: float) -> float:
        rate = dr.windowed_rate(ts["time"], ts["porosity"], window)
        return pearson(p, rate)

    assert r_at(default) <= 0.95 * np.nanmin(r)
    assert r_at(default / 20) > 0.8 * r_at(default)


def test_slope_bracket_contains_the_true_slope_under_regressor_noise() -> None:
    rng = np.random.default_rng(3)
    x_true = rng.standard_normal(5000)
    y = 2.0 * x_true + 0.1 * rng.standard_normal(5000)
    x = x_true + 0.7 * rng.standard_normal(5000)
    fit = dr.slope_bracket(x, y)
    assert fit["slope"] < 2.0 < fit["slope_upper"]
    assert fit["slope_stderr"] > 0


def _events_series() -> dict[str, np.ndarray]:
    t = np.round(np.arange(0, 2001) * 1e-5, 12)  # 20 ms at 1e-5 s
    mu = np.full(t.size, 0.4)
    share = np.ones(t.size)
    mu[300] = -0.5  # one-sample elastic dip: too short
    mu[800:830] = -0.05  # 0.3 ms with the contacts still carrying the load
    mu[1400:1450] = -0.1  # 0.5 ms with the load on the fluid: an event
    share[1395:1455] = 0.2
    return {
        "time": t,
        "friction": mu,
        "normal_stress": share * 2.4e6,
        "pressure_mean": (1 - share) * 2.4e6,
    }


def test_sustained_events_separate_elastic_dips_from_liquefaction() -> None:
    out = dr.sustained_events(_events_series(), _params())
    assert out["count"] == 1
    ev = out["events"][0]
    assert ev["start"] == pytest.approx(0.0140, abs=6e-5)
    assert ev["duration"] == pytest.approx(5e-4, abs=1e-4)
    assert ev["contact_share_mean"] < 0.5 and ev["pressure_over_sigma_n"] > 0.5
    assert out["rejected_contacts"] == 1
    assert out["candidates"] == out["count"] + out["rejected_short"] + out["rejected_contacts"]
    assert out["friction_min"] == pytest.approx(-0.5)


def test_sustained_events_on_coarse_output_need_several_rows() -> None:
    # at 1e-4 s output a single low row spans one interval: not sustained
    t = np.round(np.arange(0, 201) * 1e-4, 12)
    mu = np.full(t.size, 0.4)
    mu[50] = -0.3
    mu[100:104] = -0.3
    ts = {"time": t, "friction": mu, "normal_stress": np.zeros(t.size)}
    out = dr.sustained_events(ts, _params())
    assert out["count"] == 1 and out["events"][0]["n_rows"] == 4


def test_analyze_run_reports_window_scan_and_transfer(tmp_path) -> None:
    import json

    import h5py

    from poregrain.analysis.dimensionless import carman_kozeny
    from poregrain.analysis.run_analysis import analyze_run

    ts = _forced_layer(0.1, 1e-5, seed=2)
    ts["wall_height"] = np.full(ts["time"].size, 2 * ZETA)
    ts["friction"] = np.full(ts["time"].size, 0.4)
    ts["normal_stress"] = np.full(ts["time"].size, 2.4e6)
    config = {
        "run": {"duration": 0.1},
        "walls": {"normal_stress": 2.4e6, "shear_velocity": 0.76},
        "fluid": {
            "enabled": True,
            "bottom": "drained",
            "top": "drained",
            "viscosity": ETA,
            "compressibility": BETA,
            "permeability_prefactor": K / carman_kozeny(0.2, 1.0),
        },
    }
    with h5py.File(tmp_path / "output.h5", "w") as f:
        f.attrs["format"] = "poregrain-output-1"
        f.attrs["config"] = json.dumps(config)
        f.attrs["units"] = "{}"
        group = f.create_group("timeseries")
        for name, values in ts.items():
            group[name] = values
        f.create_group("snapshots")
    result = analyze_run(tmp_path, figures=True)
    assert result["correlations"]["rate_source"].startswith("window")
    assert result["correlations"]["r_rate"] < -0.5
    assert result["transfer_function"]["low_band"]["gain_ratio_median"] == pytest.approx(
        1.0, abs=0.1
    )
    assert len(result["window_scan"]["window"]) >= 10
    names = {p.rsplit("/", 1)[-1] for p in result["figures"]}
    assert {"analysis_window_scan.png", "analysis_transfer.png"} <= names


def test_sustained_events_see_the_load_on_the_fluid_inside_a_drained_layer() -> None:
    # a drained wall has P = 0: its contacts carry σ_n, the interior's effective stress is low
    ts = _events_series()
    ts["normal_stress"] = np.full(ts["time"].size, 2.4e6)
    ts["pressure_mean"] = np.where(ts["friction"] <= 0, 0.8 * 2.4e6, 0.0)
    ts["pressure_mean"][300] = 0.0
    version2 = dr.sustained_events(ts, _params())
    assert version2["count"] == 2 and version2["criterion"]["version"] == 2
    assert version2["events"][0]["contact_share_mean"] == pytest.approx(0.2, abs=0.05)
    version1 = dr.sustained_events(ts, _params(), {**dr.EVENT_CRITERION, "version": 1})
    assert version1["count"] == 0  # the wall alone never shows it
