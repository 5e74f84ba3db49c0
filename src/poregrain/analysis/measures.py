"""The measurements of a run, Goren et al. (2011), sections 5–6: plain data, no figures.

* :func:`porosity_rate` — dΦ̄/dt at the output rows (windowed, the model's, or smoothed).
* :func:`correlations` — Pearson r of the mean excess pore pressure P̄ with dΦ/dt and with
  Φ̄ (Figs. 9, 10, 15a–b).
* :func:`extremum_slope` — the P extremum against −dΦ/dt (Fig. 18) vs Eq. 36.
* :func:`undrained_response` — ΔP̄ against −ΔΦ vs Eq. 34 (Figs. 15d, 16c).
* :func:`pressure_profiles` — horizontally averaged P(y) vs Eq. 36 (Fig. 19).
* :func:`liquefaction_events` — intervals with μ_a ≤ 0 (section 5.1).
* :func:`steady_state` — late-time means (U13 hardening, U14 steady liquefaction).

All SI: Pa, s, m; "rate" is dΦ/dt [1/s]. :func:`poregrain.analysis.run_analysis.analyze_run`
gathers them for a run folder.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from poregrain.analysis.drained import default_window, windowed_rate
from poregrain.analysis.run_parameters import shearing
from poregrain.analysis.series import (
    _finite,
    linear_fit,
    moving_average,
    pearson,
    pressure_extremum,
    runs_of,
)
from poregrain.write.readers import read_snapshot, snapshot_indices

__all__ = [
    "correlations",
    "extremum_slope",
    "liquefaction_events",
    "porosity_rate",
    "pressure_profiles",
    "steady_state",
    "undrained_response",
]


def porosity_rate(
    ts: Mapping[str, np.ndarray],
    source: str = "auto",
    window: float | None = None,
    params: Mapping[str, Any] | None = None,
) -> tuple[np.ndarray, str]:
    """dΦ̄/dt [1/s] at the time-series rows.

    Args:
        ts: time series (:func:`poregrain.write.hdf5.read_timeseries`).
        source: ``"window"`` — the centred change of the layer porosity Φ̄ over a window
            of ``window`` seconds (:func:`poregrain.analysis.drained.windowed_rate`; default
            :func:`poregrain.analysis.drained.default_window`, 2.78 τ1 of the layer from
            ``params``); ``"model"`` — the model's own ``porosity_rate`` (the mean dΦ/dt the
            fluid was forced with over its last solve, Eq. 15: one solve, ≈ µs, dominated by
            the layer's elastic breathing); ``"derivative"`` — the time derivative of Φ̄
            after a centred moving average over ``window`` seconds (default 2 % of the run);
            ``"auto"`` — ``"window"``.
        window: the window [s] of ``"window"`` / ``"derivative"``.
        params: :func:`run_parameters` (for the default window).

    Returns:
        (rate, source used): for ``"window"`` the source names the window, e.g.
        ``"window 6.32e-04 s = 2.78 tau1 (tau1 = 2.27e-04 s)"``.
    """
    time = np.asarray(ts["time"], dtype=float)
    if source == "auto":
        source = "window"
    if source == "model":
        return np.asarray(ts["porosity_rate"], dtype=float), "model"
    phi = np.asarray(ts["porosity"], dtype=float)
    if source == "window":
        if window is None:
            window, text = default_window(params or {}, time)
        else:
            text = f"window {window:.3g} s (given)"
        return windowed_rate(time, phi, window), text
    if source != "derivative":
        raise ValueError(
            f"source must be 'auto', 'window', 'model' or 'derivative', not {source!r}"
        )
    if time.size < 3:
        return np.zeros_like(phi), "derivative"
    span = time[-1] - time[0]
    step = span / (time.size - 1)
    width = 0.02 * span if window is None else window
    samples = max(3, int(round(width / step))) if step > 0 else 1
    rate = np.gradient(moving_average(phi, samples), time)
    return moving_average(rate, samples), "derivative"


def correlations(
    ts: Mapping[str, np.ndarray],
    rate_source: str = "auto",
    t_min: float = 0.0,
    params: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Pearson r of P̄ with dΦ/dt and with Φ̄ (Goren et al. 2011, Figs. 9, 10, 15a–b).

    Rows with t ≤ t0 (the initial state) or t < ``t_min`` [s] are left out.

    Returns:
        ``r_rate`` = r(P̄, dΦ/dt) (Eq. 36 predicts −1; dΦ/dt by :func:`porosity_rate`, by
        default over the layer's window), ``r_porosity`` = r(P̄, Φ̄) (Eq. 34 predicts −1),
        ``r_rate_derivative`` (dΦ/dt from the smoothed Φ̄ whatever the source),
        ``r_rate_model`` (the one-solve rate the fluid was forced with, when stored),
        ``rate_source`` (names the window), ``dominant`` (``"rate"``, ``"porosity"`` or
        None), and ``n``. All NaN without a fluid.
    """
    out: dict[str, Any] = {
        "r_rate": math.nan,
        "r_porosity": math.nan,
        "r_rate_derivative": math.nan,
        "r_rate_model": math.nan,
        "rate_source": None,
        "dominant": None,
        "n": 0,
    }
    if "pressure_mean" not in ts:
        return out
    rate, used = porosity_rate(ts, rate_source, params=params)
    deriv, _ = porosity_rate(ts, "derivative")
    keep = shearing(ts) & (np.asarray(ts["time"]) >= t_min)
    if "porosity_rate" in ts:
        model_rate = np.asarray(ts["porosity_rate"], dtype=float)
        out["r_rate_model"] = pearson(np.asarray(ts["pressure_mean"])[keep], model_rate[keep])
    p = np.asarray(ts["pressure_mean"], dtype=float)[keep]
    out["rate_source"] = used
    out["r_rate"] = pearson(p, rate[keep])
    out["r_porosity"] = pearson(p, np.asarray(ts["porosity"], dtype=float)[keep])
    out["r_rate_derivative"] = pearson(p, deriv[keep])
    out["n"] = int(_finite(p).sum())
    a, b = abs(out["r_rate"]), abs(out["r_porosity"])
    if math.isfinite(a) and math.isfinite(b):
        out["dominant"] = "rate" if a > b else "porosity"
    return out


def _snapshot_extrema(directory: Path) -> tuple[np.ndarray, np.ndarray]:
    times, values = [], []
    for i in snapshot_indices(directory):
        snap = read_snapshot(directory, i)
        if "pressure" not in snap:
            continue
        p = np.asarray(snap["pressure"], dtype=float)
        times.append(float(snap["time"]))
        values.append(float(p.max() if abs(p.max()) >= abs(p.min()) else p.min()))
    return np.asarray(times), np.asarray(values)


def extremum_slope(
    ts: Mapping[str, np.ndarray],
    params: Mapping[str, Any],
    rate_source: str = "auto",
    directory: str | os.PathLike | None = None,
) -> dict[str, Any]:
    """Slope of the P extremum against −dΦ/dt (Goren et al. 2011, Fig. 18) vs Eq. 36.

    The extremum comes from ``pressure_max``/``pressure_min`` of the time series, or, if
    those are missing, from the snapshots' pressure grids (with dΦ/dt interpolated there).

    Returns:
        ``slope`` [Pa s] (ordinary least squares of P_ext on −dΦ/dt, with intercept),
        ``intercept`` [Pa], ``r``, ``n``, ``slope_stderr``; ``predicted_eq36`` = ηζ²/(2k0)
        [Pa s] (printed Eq. 36/51 at z = 0), ``predicted_model`` = ηζ²/(2k0(1−Φ̄)) (our
        model's steady drained solution, keeping Eq. 47's 1/(1−Φ)); the ratios
        slope/prediction; and the same for the mean pressure P̄, whose Eq. 36 prediction is
        2/3 of the centre value: ``mean_slope``, ``mean_predicted_eq36`` = ηζ²/(3k0),
        ``mean_predicted_model``. Noise in dΦ/dt biases the least-squares slope low, so the
        regression-dilution bracket is given too: ``slope_upper`` = slope/r² [Pa s],
        ``ratio_eq36_stderr``, ``ratio_eq36_upper``, and under ``fits`` the extremum, P̄
        and centre-row (``pressure_centre``) slopes, each against its own Eq. 36
        prediction (:func:`poregrain.analysis.drained.slopes`).
    """
    out: dict[str, Any] = {"source": None, "rate_source": None}
    eta, k0, zeta = params.get("eta"), params.get("k0"), params.get("zeta")
    phi = params.get("phi_mean", math.nan)
    if k0 and math.isfinite(k0) and k0 > 0:
        pred = eta * zeta**2 / (2.0 * k0)
    else:
        pred = math.nan
    pred_model = pred / (1.0 - phi) if math.isfinite(phi) else math.nan
    out.update(predicted_eq36=pred, predicted_model=pred_model)
    if "pressure_mean" not in ts and directory is None:
        return out
    rate, used = porosity_rate(ts, rate_source, params=params)
    out["rate_source"] = used
    keep = shearing(ts) & np.isfinite(rate)
    time = np.asarray(ts["time"], dtype=float)
    if "pressure_max" in ts and "pressure_min" in ts:
        x, y = -rate[keep], pressure_extremum(ts)[keep]
        out["source"] = "timeseries"
        from poregrain.analysis.drained import slopes

        out["fits"] = slopes(ts, params, rate, keep)
        ext = out["fits"].get("extremum", {})
        out["slope_upper"] = ext.get("slope_upper", math.nan)
        out["ratio_eq36_stderr"] = ext.get("ratio_stderr", math.nan)
        out["ratio_eq36_upper"] = ext.get("ratio_upper", math.nan)
    elif directory is not None:
        t_snap, y = _snapshot_extrema(Path(directory))
        x = -np.interp(t_snap, time, rate)
        out["source"] = "snapshots"
    else:
        return out
    fit = linear_fit(x, y)
    out.update(fit)
    out["ratio_eq36"] = fit["slope"] / pred if pred else math.nan
    out["ratio_model"] = fit["slope"] / pred_model if pred_model else math.nan
    if "pressure_mean" in ts:
        mean_fit = linear_fit(-rate[keep], np.asarray(ts["pressure_mean"], dtype=float)[keep])
        out["mean_slope"] = mean_fit["slope"]
        out["mean_r"] = mean_fit["r"]
        out["mean_predicted_eq36"] = 2.0 / 3.0 * pred
        out["mean_predicted_model"] = 2.0 / 3.0 * pred_model
        out["mean_ratio_eq36"] = (
            mean_fit["slope"] / out["mean_predicted_eq36"] if pred else math.nan
        )
        out["mean_ratio_model"] = (
            mean_fit["slope"] / out["mean_predicted_model"] if pred_model else math.nan
        )
    return out


def undrained_response(
    ts: Mapping[str, np.ndarray], params: Mapping[str, Any], porosity_key: str = "porosity"
) -> dict[str, Any]:
    """ΔP̄ = P̄(t) − P̄(t0) against −ΔΦ = −(Φ(t) − Φ(t0)) (Figs. 15d, 16c) vs Eq. 34.

    Eq. 34: ΔP̄ = −ΔΦ/(βΦ(1−Φ)), evaluated, as the paper does, with the initial porosity Φ0.

    Returns:
        ``slope`` [Pa] (least squares through the origin), ``slope_free`` (with intercept),
        ``r``, ``n``, ``predicted`` = 1/(βΦ0(1−Φ0)) [Pa], ``ratio`` = slope/predicted,
        ``phi_initial``, ``porosity_key`` and, when the grid porosity is stored, the same
        slope against it (``slope_grid``, ``ratio_grid``): the fluid conserves mass on the
        grid porosity, the paper plots the layer's.
    """
    out: dict[str, Any] = {"porosity_key": porosity_key}
    if "pressure_mean" not in ts or porosity_key not in ts:
        return out
    beta = params.get("beta", math.nan)
    p = np.asarray(ts["pressure_mean"], dtype=float)
    phi = np.asarray(ts[porosity_key], dtype=float)
    phi0 = float(phi[0])
    pred = 1.0 / (beta * phi0 * (1.0 - phi0))
    dx, dy = -(phi - phi0), p - p[0]
    fit = linear_fit(dx, dy, through_origin=True)
    free = linear_fit(dx, dy)
    out.update(
        slope=fit["slope"],
        slope_stderr=fit["slope_stderr"],
        r=fit["r"],
        n=fit["n"],
        slope_free=free["slope"],
        intercept_free=free["intercept"],
        predicted=pred,
        ratio=fit["slope"] / pred,
        phi_initial=phi0,
        delta_phi_range=[float(np.nanmin(dx)), float(np.nanmax(dx))],
    )
    if porosity_key != "grid_porosity" and "grid_porosity" in ts:
        grid = undrained_response(ts, params, "grid_porosity")
        if "slope" in grid:
            out["slope_grid"] = grid["slope"]
            out["predicted_grid"] = grid["predicted"]
            out["ratio_grid"] = grid["ratio"]
    return out


def _profile(snap: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Horizontally averaged P(y) [Pa] of a snapshot, node heights y [m], y_mid, ζ [m]."""
    p = np.asarray(snap["pressure"], dtype=float)
    y = np.asarray(snap["grid_y"], dtype=float)
    if y.ndim > 1:
        y = y.ravel()[: p.shape[0]]
    y_bottom = float(snap.get("y_bottom", y[0]))
    y_top = float(snap.get("y_top", y[-1]))
    return y, p.mean(axis=1), 0.5 * (y_bottom + y_top), 0.5 * (y_top - y_bottom)


def pressure_profiles(
    directory: str | os.PathLike,
    ts: Mapping[str, np.ndarray],
    params: Mapping[str, Any],
    rate_source: str = "auto",
    indices: Sequence[int] | None = None,
) -> list[dict[str, Any]]:
    """P(y) averaged over x of each snapshot against Eq. 36 (Goren et al. 2011, Fig. 19).

    For each snapshot (t > t0): node heights ``y`` [m], ``z`` = y − y_mid [m], ``pressure``
    [Pa] (row means), ``rate`` dΦ/dt at the snapshot time (interpolated) [1/s],
    ``predicted_eq36`` = −(η/2k0)(dΦ/dt)(ζ² − z²) [Pa], ``predicted_model`` (the same over
    (1−Φ̄)), ``fit_amplitude`` a [Pa/m²] of the best parabola a(ζ² − z²), its ``fit_r2``
    (1 for an exact parabola), ``ratio_eq36`` = a / (−(η/2k0)dΦ/dt) and ``ratio_model``.
    Empty without fluid snapshots; predictions NaN for undrained runs (k0 = 0).
    """
    directory = Path(directory)
    time = np.asarray(ts["time"], dtype=float)
    rate, _ = porosity_rate(ts, rate_source, params=params)
    keep = np.isfinite(rate)
    eta, k0 = params.get("eta", math.nan), params.get("k0", math.nan)
    phi = params.get("phi_mean", math.nan)
    out: list[dict[str, Any]] = []
    try:
        available = snapshot_indices(directory)
    except (OSError, FileNotFoundError):
        return out
    for i in available if indices is None else indices:
        snap = read_snapshot(directory, i)
        if "pressure" not in snap or "grid_y" not in snap:
            continue
        t = float(snap["time"])
        if time.size and t <= time[0]:
            continue
        y, p, y_mid, zeta = _profile(snap)
        z = y - y_mid
        shape = zeta**2 - z**2
        r = float(np.interp(t, time[keep], rate[keep])) if keep.any() else math.nan
        coef = -eta / (2.0 * k0) * r if k0 and math.isfinite(k0) and k0 > 0 else math.nan
        coef_model = coef / (1.0 - phi) if math.isfinite(phi) else math.nan
        sxx = float((shape * shape).sum())
        a = float((shape * p).sum()) / sxx if sxx > 0 else math.nan
        ss_tot = float(((p - p.mean()) ** 2).sum())
        ss_res = float(((p - a * shape) ** 2).sum())
        out.append(
            {
                "index": int(snap["index"]),
                "time": t,
                "zeta": zeta,
                "rate": r,
                "y": y.tolist(),
                "z": z.tolist(),
                "pressure": p.tolist(),
                "predicted_eq36": (coef * shape).tolist(),
                "predicted_model": (coef_model * shape).tolist(),
                "fit_amplitude": a,
                "fit_r2": 1.0 - ss_res / ss_tot if ss_tot > 0 else math.nan,
                "ratio_eq36": a / coef if coef else math.nan,
                "ratio_model": a / coef_model if coef_model else math.nan,
            }
        )
    return out


def liquefaction_events(
    ts: Mapping[str, np.ndarray], params: Mapping[str, Any], threshold: float = 0.0
) -> dict[str, Any]:
    """Liquefaction events: maximal runs of rows with μ_a ≤ ``threshold`` (section 5.1).

    An event starts at the first row with μ_a ≤ threshold and ends at the next row with
    μ_a > threshold (or the last row); ``duration`` = end − start [s] (at least one output
    interval). The initial row (t = t0, no shear yet) never counts.

    Returns:
        ``events``: list of ``{"start", "end", "duration" [s], "n_rows", "friction_min",
        "pressure_mean" / "pressure_max" (P̄ during it) [Pa], "pressure_over_sigma_n",
        "contact_share_mean" / "contact_share_min"}`` where the contact share is the contact
        normal stress on the top wall over σ_n; ``count``, ``total_duration`` [s],
        ``fraction_of_time``, ``threshold``, ``friction_min`` over the run.
    """
    time = np.asarray(ts["time"], dtype=float)
    mu = np.asarray(ts.get("friction", np.full(time.shape, math.nan)), dtype=float)
    sigma = params.get("sigma_n", math.nan)
    p = np.asarray(ts.get("pressure_mean", np.full(time.shape, math.nan)), dtype=float)
    contact = np.asarray(ts.get("normal_stress", np.full(time.shape, math.nan)), dtype=float)
    share = contact / sigma if sigma and math.isfinite(sigma) else np.full(time.shape, math.nan)
    live = shearing(ts) & np.isfinite(mu)
    low = live & (mu <= threshold)
    step = float(np.median(np.diff(time))) if time.size > 1 else 0.0
    events: list[dict[str, Any]] = []
    n = time.size
    for i, j in runs_of(low):
        end = float(time[j + 1]) if j + 1 < n else float(time[j]) + step
        sl = slice(i, j + 1)
        pm = p[sl]
        events.append(
            {
                "start": float(time[i]),
                "end": end,
                "duration": end - float(time[i]),
                "n_rows": j - i + 1,
                "friction_min": float(np.nanmin(mu[sl])),
                "pressure_mean": _nanmean(pm),
                "pressure_max": float(np.nanmax(pm)) if np.isfinite(pm).any() else math.nan,
                "pressure_over_sigma_n": _nanmean(pm) / sigma if sigma else math.nan,
                "contact_share_mean": _nanmean(share[sl]),
                "contact_share_min": (
                    float(np.nanmin(share[sl])) if np.isfinite(share[sl]).any() else math.nan
                ),
            }
        )
    total = float(sum(e["duration"] for e in events))
    span = float(time[-1] - time[0]) if time.size > 1 else math.nan
    return {
        "threshold": threshold,
        "count": len(events),
        "total_duration": total,
        "fraction_of_time": total / span if span else math.nan,
        "friction_min": float(np.nanmin(mu[live])) if live.any() else math.nan,
        "events": events,
    }


def _nanmean(values: np.ndarray) -> float:
    values = np.asarray(values, dtype=float)
    return float(np.nanmean(values)) if np.isfinite(values).any() else math.nan


def steady_state(
    ts: Mapping[str, np.ndarray], params: Mapping[str, Any], last: float = 0.2
) -> dict[str, Any]:
    """Means over the last ``last`` fraction of the run and whole-run hardening measures.

    Returns:
        ``t_from`` [s], ``pressure_mean`` [Pa], ``pressure_over_sigma_n``, ``friction``,
        ``contact_share`` (contacts' share of σ_n) over the late window; ``pressure_mean_run``
        and ``friction_run`` (means over t > t0); ``friction_initial`` (mean μ_a over the
        first 10 % of the shear); ``r_friction_pressure`` = r(μ_a, P̄) (dilatancy hardening:
        μ_a rises as P̄ falls, r < 0; Fig. 15c); ``porosity_change`` Φ̄(end) − Φ̄(t0).
    """
    time = np.asarray(ts["time"], dtype=float)
    if time.size == 0:
        return {}
    live = shearing(ts)
    t0, t1 = float(time[0]), float(time[-1])
    late = live & (time >= t1 - last * (t1 - t0))
    early = live & (time <= t0 + 0.1 * (t1 - t0))
    sigma = params.get("sigma_n", math.nan)
    nan = np.full(time.shape, math.nan)
    p = np.asarray(ts.get("pressure_mean", nan), dtype=float)
    mu = np.asarray(ts.get("friction", nan), dtype=float)
    contact = np.asarray(ts.get("normal_stress", nan), dtype=float)
    phi = np.asarray(ts.get("porosity", nan), dtype=float)
    return {
        "t_from": t1 - last * (t1 - t0),
        "pressure_mean": _nanmean(p[late]),
        "pressure_over_sigma_n": _nanmean(p[late]) / sigma if sigma else math.nan,
        "friction": _nanmean(mu[late]),
        "contact_share": _nanmean(contact[late]) / sigma if sigma else math.nan,
        "pressure_mean_run": _nanmean(p[live]),
        "friction_run": _nanmean(mu[live]),
        "friction_initial": _nanmean(mu[early]),
        "r_friction_pressure": pearson(mu[live], p[live]),
        "porosity_change": float(phi[-1] - phi[0]) if phi.size else math.nan,
    }
