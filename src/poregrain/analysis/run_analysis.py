"""Post-processing of a run folder: the measurements of Goren et al. (2011), sections 5–6.

Every function returns plain data (floats, lists, dicts: JSON-ready); figures are drawn with
matplotlib's Agg canvas, imported inside the drawing functions only.

Measurements (all SI: Pa, s, m; "rate" is dΦ/dt [1/s]):

* :func:`correlations` — Pearson r of the mean excess pore pressure P̄ with dΦ/dt and with
  Φ̄ (Figs. 9, 10, 15a–b). Eq. 36 (De ≪ 1) predicts P̄ ∝ −dΦ/dt, i.e. r(P̄, dΦ/dt) → −1;
  Eq. 34 (undrained) predicts ΔP̄ ∝ −ΔΦ, i.e. r(P̄, Φ̄) → −1.
* :func:`extremum_slope` — the linear regression of the global extremum of P over the grid
  (per output time) on −dΦ/dt (Fig. 18), against Eq. 36 at the layer centre z = 0,
  ηζ²/(2k0), and against our model's own steady drained solution, which keeps the factor
  1/(1−Φ) of Eq. 47 that the printed Eq. 51 drops: ηζ²/(2k0(1−Φ)).
* :func:`undrained_response` — ΔP̄ against −ΔΦ with the fitted slope against Eq. 34,
  1/(βΦ0(1−Φ0)) with the initial porosity Φ0 (Figs. 15d, 16c).
* :func:`pressure_profiles` — horizontally averaged P(y) of each snapshot against Eq. 36,
  P(z) = −(η/2k0)(dΦ/dt)(ζ² − z²), and the 1/(1−Φ)-corrected form (Fig. 19).
* :func:`liquefaction_events` — intervals with μ_a ≤ 0 (section 5.1): start, duration, P̄
  during them, the share of σ_n carried by contacts (contact normal stress on the top
  wall / σ_n).
* :func:`steady_state` — late-time means (U13 hardening, U14 steady liquefaction).
* :func:`plot_analysis` — ``figures/analysis_*.png``: correlation panels, Fig. 18-style
  scatter, Fig. 15d/16c-style scatter, Fig. 19-style profiles, μ_a with events shaded
  (Figs. 11, 13), and snapshots before/during/after an event (Figs. 12, 14, 17).

:func:`analyze_run` gathers all of it; :func:`write_analysis` stores ``DIR/analysis.json``.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from poregrain.analysis.dimensionless import TABLE1_POROSITY, carman_kozeny, deborah
from poregrain.analysis.series import (
    _finite,
    linear_fit,
    moving_average,
    pearson,
    pressure_extremum,
    runs_of,
)

__all__ = [
    "analyze_run",
    "correlations",
    "extremum_slope",
    "linear_fit",
    "liquefaction_events",
    "pearson",
    "plot_analysis",
    "porosity_rate",
    "pressure_extremum",
    "pressure_profiles",
    "run_parameters",
    "save_analysis",
    "steady_state",
    "undrained_response",
    "write_analysis",
]

ANALYSIS_FILE = "analysis.json"


# ----------------------------------------------------------------------------- rates
# (pearson and linear_fit live in poregrain.analysis.series and are re-exported here)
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
    from poregrain.analysis.drained import default_window, windowed_rate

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


# ----------------------------------------------------------------------------- parameters
def _config(directory: Path) -> dict[str, Any]:
    from poregrain.write.readers import read_metadata

    try:
        config = read_metadata(directory)["config"]
        if config:
            return config
    except (OSError, KeyError, ValueError):
        pass
    from poregrain.config import load_config

    return load_config(directory / "config.toml").to_dict()


def run_parameters(config: Mapping[str, Any], ts: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """The quantities the paper's predictions need, from the resolved config and the run.

    Returns a dict with: ``sigma_n`` [Pa], ``v_sh`` [m/s], ``fluid`` (bool), ``drained`` /
    ``undrained`` (both walls), ``eta`` [Pa s], ``beta`` [1/Pa], ``k_c`` [m²], ``k_internal``
    = Eq. 24 at Φ = 0.2 [m²] (Table 1, footnote c), ``k0`` [m²] (Eq. 28: k_i drained, 0
    undrained, Eq. 27 for a partially drained wall), ``zeta`` = max wall height / 2 [m]
    (Table 1, footnote b), ``zeta_mean`` [m], ``phi_initial``, ``phi_mean`` (porosity at the
    first row and its mean), ``duration`` [s], ``de`` (Eq. 32, Φ = 0.2; None if undefined).
    """
    fluid = dict(config.get("fluid", {}))
    walls = dict(config.get("walls", {}))
    has_fluid = bool(fluid.get("enabled", False))
    sides = (fluid.get("bottom"), fluid.get("top"))
    height = np.asarray(ts.get("wall_height", np.full(1, math.nan)), dtype=float)
    phi = np.asarray(ts.get("porosity", np.full(1, math.nan)), dtype=float)
    zeta = float(np.nanmax(height)) / 2.0 if np.isfinite(height).any() else math.nan
    k_c = float(fluid.get("permeability_prefactor", math.nan))
    k_i = carman_kozeny(TABLE1_POROSITY, k_c) if has_fluid and k_c > 0 else math.nan
    if not has_fluid:
        k0 = math.nan
    elif all(s == "drained" for s in sides):
        k0 = k_i
    elif all(s == "undrained" for s in sides):
        k0 = 0.0
    else:  # Eq. 27 with the least permeable partially drained wall
        from poregrain.analysis.dimensionless import permeability_scale

        k0 = k_i
        for side, kind in zip(("bottom", "top"), sides, strict=True):
            if kind == "undrained":
                k0 = 0.0
            elif kind != "drained":
                k_b = float(fluid.get(f"{side}_permeability", math.inf))
                delta = float(fluid.get(f"{side}_thickness", 0.0)) or None
                try:
                    k0 = min(k0, permeability_scale(zeta, k_i, k_b, delta))
                except ValueError:
                    k0 = math.nan
    v_sh = float(walls.get("shear_velocity", math.nan))
    beta = float(fluid.get("compressibility", math.nan))
    eta = float(fluid.get("viscosity", math.nan))
    try:
        de = deborah(zeta, v_sh, k0, k_i=k_i, beta=beta, eta=eta) if has_fluid else None
    except (ValueError, TypeError):
        de = None
    return {
        "sigma_n": float(walls.get("normal_stress", math.nan)),
        "v_sh": v_sh,
        "fluid": has_fluid,
        "boundaries": list(sides) if has_fluid else None,
        "drained": has_fluid and all(s == "drained" for s in sides),
        "undrained": has_fluid and all(s == "undrained" for s in sides),
        "eta": eta,
        "beta": beta,
        "k_c": k_c,
        "k_internal": k_i,
        "k0": k0,
        "zeta": zeta,
        "zeta_mean": float(np.nanmean(height)) / 2.0 if np.isfinite(height).any() else math.nan,
        "phi_initial": float(phi[0]) if phi.size and np.isfinite(phi[0]) else math.nan,
        "phi_mean": float(np.nanmean(phi)) if np.isfinite(phi).any() else math.nan,
        "duration": float(config.get("run", {}).get("duration", math.nan)),
        "de": de,
    }


def _shearing(ts: Mapping[str, np.ndarray]) -> np.ndarray:
    """Rows after the initial state (t > first time): μ_a and rates are undefined at t0."""
    time = np.asarray(ts["time"], dtype=float)
    mask = np.zeros(time.shape, dtype=bool)
    if time.size:
        mask = time > time[0]
    return mask


# ----------------------------------------------------------------------------- measurements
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
    keep = _shearing(ts) & (np.asarray(ts["time"]) >= t_min)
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
    from poregrain.write.readers import read_snapshot, snapshot_indices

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
    keep = _shearing(ts) & np.isfinite(rate)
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
    from poregrain.write.readers import read_snapshot, snapshot_indices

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
    live = _shearing(ts) & np.isfinite(mu)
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
    live = _shearing(ts)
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


# ----------------------------------------------------------------------------- whole run
def analyze_run(
    directory: str | os.PathLike,
    rate_source: str = "auto",
    figures: bool = False,
) -> dict[str, Any]:
    """Every measurement of a run folder (or ``output.h5``) as plain data.

    Args:
        directory: run folder holding ``output.h5``.
        rate_source: where dΦ/dt comes from (:func:`porosity_rate`).
        figures: also draw ``figures/analysis_*.png`` (paths under ``"figures"``).

    Returns:
        ``{"run", "directory", "parameters", "correlations", "extremum_slope",
        "window_scan", "transfer_function", "undrained", "profiles", "liquefaction",
        "steady", "figures"}``; ``liquefaction`` holds the events by the sustained
        criterion (:func:`poregrain.analysis.drained.sustained_events`) and, under
        ``raw``, every μ_a ≤ 0 dip (:func:`liquefaction_events`).

    Raises:
        FileNotFoundError: no ``output.h5`` in ``directory``.
    """
    from poregrain.write.readers import find_output, read_timeseries

    if not Path(directory).exists():
        raise FileNotFoundError(f"{directory} does not exist")
    path = find_output(directory)
    root = path.parent
    ts = read_timeseries(path)
    if "time" not in ts or ts["time"].size == 0:
        raise ValueError(f"{path} holds no time-series rows")
    from poregrain.analysis.drained import (
        drainage_time,
        sustained_events,
        transfer_function,
        window_scan,
    )

    params = run_parameters(_config(root), ts)
    params["tau1"] = drainage_time(params)
    liquefaction = sustained_events(ts, params)
    liquefaction["raw"] = liquefaction_events(ts, params)
    result: dict[str, Any] = {
        "run": root.name,
        "directory": str(root),
        "parameters": params,
        "correlations": correlations(ts, rate_source, params=params),
        "extremum_slope": extremum_slope(ts, params, rate_source, directory=root),
        "window_scan": window_scan(ts, params),
        "transfer_function": transfer_function(ts, params),
        "undrained": undrained_response(ts, params),
        "profiles": pressure_profiles(root, ts, params, rate_source),
        "liquefaction": liquefaction,
        "steady": steady_state(ts, params),
        "figures": [],
    }
    if figures:
        result["figures"] = [str(p) for p in plot_analysis(root, result, ts)]
    return result


def write_analysis(
    directory: str | os.PathLike, figures: bool = True, rate_source: str = "auto"
) -> Path:
    """Analyse a run and write ``DIR/analysis.json`` (and ``DIR/figures/analysis_*.png``).

    Returns:
        The path of ``analysis.json`` (written atomically; NaN/inf become ``null``).
    """
    return save_analysis(analyze_run(directory, rate_source=rate_source, figures=figures))


def save_analysis(result: Mapping[str, Any]) -> Path:
    """Write an :func:`analyze_run` result to ``<its directory>/analysis.json`` (atomically;
    NaN/inf become ``null``); returns the path."""
    out = Path(result["directory"]) / ANALYSIS_FILE
    tmp = out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(jsonable(result), indent=1))
    os.replace(tmp, out)
    return out


def jsonable(value: Any) -> Any:
    """Plain JSON data: NumPy scalars/arrays to Python, NaN/inf to None."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


# ----------------------------------------------------------------------------- figures
def _event_snapshots(directory: Path, liquefaction: Mapping[str, Any]) -> list[int]:
    """Snapshot indices before, during and after the first liquefaction event (Figs. 12,
    14, 17), else the first (after t0), the one with the largest |P| and the last."""
    from poregrain.write.readers import read_snapshot, snapshot_indices

    indices = snapshot_indices(directory)
    if not indices:
        return []
    times = np.array([float(read_snapshot(directory, i)["time"]) for i in indices])
    events = liquefaction.get("events") or []
    if events:
        ev = events[0]
        picks = [
            int(np.argmin(np.abs(times - (ev["start"] - ev["duration"])))),
            int(np.argmin(np.abs(times - 0.5 * (ev["start"] + ev["end"])))),
            int(np.argmin(np.abs(times - (ev["end"] + ev["duration"])))),
        ]
    else:
        peak = []
        for i in indices:
            snap = read_snapshot(directory, i)
            p = np.asarray(snap.get("pressure", np.zeros(1)), dtype=float)
            peak.append(float(np.abs(p).max()))
        picks = [min(1, len(indices) - 1), int(np.argmax(peak)), len(indices) - 1]
    chosen: list[int] = []
    for k in picks:
        if indices[k] not in chosen:
            chosen.append(indices[k])
    return sorted(chosen)


def plot_analysis(
    directory: str | os.PathLike,
    result: Mapping[str, Any],
    ts: Mapping[str, np.ndarray] | None = None,
    dpi: float = 110,
) -> list[Path]:
    """Draw the analysis figures into ``DIR/figures/analysis_*.png``; returns the paths.

    ``analysis_correlation.png`` (P̄ with dΦ/dt and with Φ̄, P̄ axis inverted as Figs. 9,
    10, 15a–b), ``analysis_slope.png`` (P extremum vs −dΦ/dt with the fit and Eq. 36 /
    corrected lines, Fig. 18), ``analysis_undrained.png`` (ΔP̄ vs −ΔΦ with Eq. 34, Figs. 15d,
    16c; undrained runs), ``analysis_profiles.png`` (P(y) vs Eq. 36, Fig. 19; drained),
    ``analysis_friction.png`` (μ_a and P̄, events shaded, Figs. 11, 13),
    ``analysis_window_scan.png`` and ``analysis_transfer.png`` (:mod:`poregrain.plot.drained`),
    ``analysis_snapshots.png`` (Figs. 12, 14, 17).
    """
    from poregrain.plot._common import new_figure, save
    from poregrain.write.readers import read_timeseries

    root = Path(directory)
    fig_dir = root / "figures"
    ts = read_timeseries(root) if ts is None else ts
    params = result["parameters"]
    time = np.asarray(ts["time"], dtype=float)
    live = _shearing(ts)
    paths: list[Path] = []
    has_p = "pressure_mean" in ts
    rate, used = porosity_rate(ts, "auto", params=params)
    p_mpa = np.asarray(ts.get("pressure_mean", np.zeros_like(time)), dtype=float) * 1e-6

    if has_p:
        fig = new_figure(7.0, 5.0)
        axes = fig.subplots(2, 1, sharex=True)
        corr = result["correlations"]
        for ax, y, label, r in (
            (axes[0], rate, r"$d\bar\Phi/dt$ [1/s]", corr["r_rate"]),
            (axes[1], np.asarray(ts["porosity"], dtype=float), r"$\bar\Phi$", corr["r_porosity"]),
        ):
            ax.plot(time[live], y[live], color="tab:blue", lw=0.8)
            ax.set_ylabel(label, color="tab:blue")
            twin = ax.twinx()
            twin.plot(time[live], p_mpa[live], color="tab:green", lw=0.8)
            twin.set_ylabel(r"$\bar P$ [MPa] (down)", color="tab:green")
            twin.invert_yaxis()
            ax.set_title(f"r = {r:.3f}" if math.isfinite(r) else "r undefined", fontsize=9)
        axes[-1].set_xlabel("t [s]")
        paths.append(save(fig, fig_dir / "analysis_correlation.png", dpi=dpi))

        slope = result["extremum_slope"]
        if slope.get("source") == "timeseries":
            fig = new_figure(5.5, 4.2)
            ax = fig.add_subplot(1, 1, 1)
            x = -rate[live]
            y = pressure_extremum(ts)[live] * 1e-6
            ax.plot(x, y, ".", ms=2, color="0.4", label="P extremum")
            xs = np.linspace(np.nanmin(x), np.nanmax(x), 2) if np.isfinite(x).any() else x[:0]
            if math.isfinite(slope.get("slope", math.nan)):
                ax.plot(
                    xs,
                    (slope["slope"] * xs + slope["intercept"]) * 1e-6,
                    "k-",
                    label=f"fit {slope['slope']:.3g} Pa s",
                )
            for key, style, name in (
                ("predicted_eq36", "r--", r"$\eta\zeta^2/2k_0$"),
                ("predicted_model", "m:", r"$\eta\zeta^2/2k_0(1-\Phi)$"),
            ):
                if math.isfinite(slope.get(key, math.nan)):
                    ax.plot(xs, slope[key] * xs * 1e-6, style, label=f"{name} = {slope[key]:.3g}")
            ax.set_xlabel(r"$-d\Phi/dt$ [1/s]")
            ax.set_ylabel("P extremum [MPa]")
            ax.legend(fontsize=7)
            paths.append(save(fig, fig_dir / "analysis_slope.png", dpi=dpi))

        und = result["undrained"]
        if params.get("undrained") and "slope" in und:
            phi = np.asarray(ts["porosity"], dtype=float)
            p = np.asarray(ts["pressure_mean"], dtype=float)
            x, y = -(phi - phi[0]), (p - p[0]) * 1e-6
            fig = new_figure(5.5, 4.2)
            ax = fig.add_subplot(1, 1, 1)
            ax.plot(x, y, "o", mfc="none", ms=3, color="tab:blue", label="run")
            xs = np.array([np.nanmin(x), np.nanmax(x)])
            ax.plot(xs, und["predicted"] * xs * 1e-6, "r-", label="Eq. 34")
            ax.set_xlabel(r"$-\Delta\Phi$")
            ax.set_ylabel(r"$\Delta\bar P$ [MPa]")
            ax.set_title(f"slope ratio to Eq. 34: {und['ratio']:.3f}", fontsize=9)
            ax.legend(fontsize=7)
            paths.append(save(fig, fig_dir / "analysis_undrained.png", dpi=dpi))

        profiles = result["profiles"]
        if profiles:
            fig = new_figure(7.0, 4.2)
            ax = fig.add_subplot(1, 1, 1)
            for k, prof in enumerate(profiles[-6:]):
                colour = f"C{k}"
                z_mm = np.asarray(prof["z"]) * 1e3
                ax.plot(
                    np.asarray(prof["pressure"]) * 1e-6,
                    z_mm,
                    "-",
                    color=colour,
                    label=f"t = {prof['time']:.4g} s",
                )
                if params.get("drained"):
                    ax.plot(
                        np.asarray(prof["predicted_eq36"]) * 1e-6, z_mm, "--", color=colour, lw=0.8
                    )
            ax.set_xlabel("horizontally averaged P [MPa] (dashed: Eq. 36)")
            ax.set_ylabel("z [mm]")
            ax.legend(fontsize=6)
            paths.append(save(fig, fig_dir / "analysis_profiles.png", dpi=dpi))

    if "friction" in ts:
        fig = new_figure(7.0, 3.2)
        ax = fig.add_subplot(1, 1, 1)
        mu = np.asarray(ts["friction"], dtype=float)
        ax.plot(time[live], mu[live], color="tab:blue", lw=0.8)
        ax.axhline(0.0, color="k", ls="--", lw=0.6)
        ax.set_ylabel(r"$\mu_a$", color="tab:blue")
        ax.set_xlabel("t [s]")
        for ev in result["liquefaction"]["events"]:
            ax.axvspan(ev["start"], ev["end"], color="tab:red", alpha=0.25, lw=0)
        if has_p:
            twin = ax.twinx()
            twin.plot(time[live], p_mpa[live], color="tab:green", lw=0.8)
            twin.set_ylabel(r"$\bar P$ [MPa] (down)", color="tab:green")
            twin.invert_yaxis()
        paths.append(save(fig, fig_dir / "analysis_friction.png", dpi=dpi))

    if (result.get("window_scan") or {}).get("window"):
        from poregrain.plot.drained import plot_window_scan

        paths.append(save(plot_window_scan(result), fig_dir / "analysis_window_scan.png", dpi=dpi))
    if (result.get("transfer_function") or {}).get("frequency") is not None:
        from poregrain.plot.drained import plot_transfer

        paths.append(save(plot_transfer(result), fig_dir / "analysis_transfer.png", dpi=dpi))
    paths.extend(_plot_event_snapshots(root, result["liquefaction"], dpi))
    return paths


def _plot_event_snapshots(root: Path, liquefaction: Mapping[str, Any], dpi: float) -> list[Path]:
    from poregrain.plot._common import new_figure, save
    from poregrain.plot.snapshot import draw_snapshot, figure_size
    from poregrain.write.readers import read_snapshot

    try:
        chosen = _event_snapshots(root, liquefaction)
    except (OSError, IndexError):
        return []
    if not chosen:
        return []
    snaps = [read_snapshot(root, i) for i in chosen]
    width, height = figure_size(snaps[0], 4.0)
    fig = new_figure(width * len(snaps), height + 0.3)
    subs = fig.subfigures(1, len(snaps), squeeze=False)[0]
    for letter, sub, snap in zip("abcdefgh", subs, snaps, strict=False):
        draw_snapshot(sub, snap)
        sub.suptitle(f"{letter}: t = {snap['time']:.4g} s", fontsize=8)
    return [save(fig, root / "figures" / "analysis_snapshots.png", dpi=dpi)]
