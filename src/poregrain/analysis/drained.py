"""The drained measurements of Goren et al. (2011) made as the paper means them.

The paper's drained claims (Figs. 9, 18, 19; Eq. 36) relate the excess pore pressure to the
*compaction rate* of the layer, d⟨Φ⟩/dt. Pore pressure in a drained layer does not follow
the instantaneous rate: it is the rate filtered by the layer's drainage, a low pass whose
time constant is the slowest drainage time

.. math::  \\tau_1 = \\frac{4\\zeta^2}{\\pi^2 D}, \\qquad D = \\frac{k_0}{\\beta\\eta\\Phi},

the decay time of the longest pressure mode of a layer of thickness 2ζ drained on both
walls. A rate taken over much less than τ1 is dominated by the layer's elastic breathing,
which P̄ filters out; correlating P̄ against it dilutes both r and the regression slope.
This module therefore measures:

* :func:`windowed_rate` — dΦ̄/dt as the centred change of Φ̄ over a stated window w,
  (Φ̄(t + w/2) − Φ̄(t − w/2))/w. :func:`default_window` chooses w = 2.78 τ1 (bounded below by
  two output intervals): the width at which a boxcar average has the half-power frequency
  of a first-order low pass with time constant τ1 (|sinc(ωw/2)|² = 1/2 at ωw/2 = 1.392,
  i.e. ω = 1/τ1 for w = 2.78 τ1). It is derived from the transfer function, not fitted to
  runs.
* :func:`window_scan` — r(P̄, dΦ̄/dt) and the Fig. 18 slope ratios over windows from 1e-5 to
  1e-2 s, so the choice of window can be seen.
* :func:`transfer_function` — the Welch estimate of P̄ ← −dΦ̄/dt as a function of
  frequency against the exact linear response of a uniformly forced layer drained at both
  walls (:func:`drained_response`): the test of Eq. 36 that needs no window.
* :func:`slope_bracket` — a regression slope with its standard error and the
  regression-dilution bracket [OLS, OLS/r²] (noise in the regressor biases OLS low; the
  reverse regression bounds it from above).
* :func:`sustained_events` — liquefaction as a state: μ_a ≤ 0 sustained for a stated time
  with the contacts carrying less than a stated share of σ_n (:data:`EVENT_CRITERION`).

All functions return plain data (floats, lists, dicts). SI units: s, Pa, m, 1/s, Hz.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from poregrain.analysis import series as series_ops
from poregrain.analysis.dimensionless import internal_diffusivity

__all__ = [
    "EVENT_CRITERION",
    "WINDOW_FACTOR",
    "default_window",
    "drainage_time",
    "drained_response",
    "sustained_events",
    "slope_bracket",
    "transfer_function",
    "welch_transfer",
    "window_scan",
    "windowed_rate",
]

#: Default window w = WINDOW_FACTOR · τ1 (half-power match of a boxcar to a first-order
#: low pass with time constant τ1: 2·1.3916).
WINDOW_FACTOR = 2.7832

#: The liquefaction-event criterion, its thresholds fixed before it was applied to any Table
#: 1 run (docs/physics.md, "Liquefaction as a state"): μ_a and the contacts' share of σ_n are
#: averaged over ``smooth`` [s] (centred), an event is a maximal interval of smoothed
#: μ_a ≤ ``friction`` lasting at least ``duration`` [s] and ``min_rows`` output rows, during
#: which the contacts carry on average at most ``contact_share`` of σ_n. Version 2: the
#: contacts' share is the smaller of the top wall's contact stress over σ_n and the layer's
#: mean effective stress (σ_n − P̄)/σ_n — at a drained wall P = 0, so the wall contacts
#: carry σ_n whatever happens inside, so a share read at the wall alone never fires in a
#: drained layer (every claim is judged with version 2).
EVENT_CRITERION: dict[str, float] = {
    "friction": 0.0,
    "duration": 1e-4,
    "min_rows": 3,
    "contact_share": 0.5,
    "smooth": 5e-5,
    "version": 2,
}

#: Windows of the scan [s].
SCAN_WINDOWS = tuple(float(w) for w in np.logspace(-5, -2, 16))


# ----------------------------------------------------------------------------- time scales
def drainage_time(params: Mapping[str, Any]) -> float:
    """Slowest drainage time τ1 = 4ζ²/(π²D), D = k0/(βηΦ) [s] of a layer drained at both
    walls (``params`` from :func:`poregrain.analysis.run_analysis.run_parameters`; Φ the
    run's mean porosity). NaN without a fluid or for an undrained layer (k0 = 0).

    Example:
        >>> p = {"zeta": 0.035, "k0": 1.97e-13, "eta": 1e-3, "beta": 4.5e-10, "phi_mean": 0.2}
        >>> round(drainage_time(p) * 1e4, 2)
        2.27
    """
    k0 = params.get("k0")
    try:
        zeta, eta, beta = float(params["zeta"]), float(params["eta"]), float(params["beta"])
        phi = float(params.get("phi_mean", math.nan))
        k0 = float(k0)
    except (KeyError, TypeError, ValueError):
        return math.nan
    if not all(math.isfinite(v) and v > 0 for v in (zeta, eta, beta, phi, k0)):
        return math.nan
    if phi >= 1.0:
        return math.nan
    return 4.0 * zeta**2 / (math.pi**2 * internal_diffusivity(k0, beta, eta, phi))


def _output_step(time: np.ndarray) -> float:
    if time.size < 2:
        return math.nan
    return float(np.median(np.diff(time)))


def default_window(params: Mapping[str, Any], time: np.ndarray) -> tuple[float, str]:
    """The default rate window [s] and a sentence saying where it came from.

    w = :data:`WINDOW_FACTOR` · τ1, at least two output intervals; for a layer with no
    drainage time (undrained, no fluid) 1e-3 s, also at least two output intervals.
    """
    time = np.asarray(time, dtype=float)
    step = _output_step(time)
    floor = 2.0 * step if math.isfinite(step) else 0.0
    tau1 = drainage_time(params)
    if math.isfinite(tau1):
        w = WINDOW_FACTOR * tau1
        if w >= floor:
            return w, f"window {w:.3g} s = {WINDOW_FACTOR:.2f} tau1 (tau1 = {tau1:.3g} s)"
        return floor, (
            f"window {floor:.3g} s = 2 output intervals ({WINDOW_FACTOR:.2f} tau1 = "
            f"{w:.3g} s is shorter; tau1 = {tau1:.3g} s)"
        )
    w = max(1e-3, floor)
    return w, f"window {w:.3g} s (no drainage time: undrained or no fluid)"


# ----------------------------------------------------------------------------- rates
def windowed_rate(time: np.ndarray, phi: np.ndarray, window: float) -> np.ndarray:
    """dΦ̄/dt [1/s] as (Φ̄(t + w/2) − Φ̄(t − w/2))/w, Φ̄ interpolated linearly between rows.

    Rows closer than w/2 to either end get NaN. A window below two output intervals is
    widened to two (the centred difference of neighbouring rows).

    Example:
        >>> t = np.linspace(0.0, 1.0, 11)
        >>> round(float(windowed_rate(t, 3.0 * t, 0.4)[5]), 12)
        3.0
    """
    time = np.asarray(time, dtype=float)
    phi = np.asarray(phi, dtype=float)
    out = np.full(time.shape, math.nan)
    good = np.isfinite(time) & np.isfinite(phi)
    if good.sum() < 3:
        return out
    t, p = time[good], phi[good]
    step = _output_step(t)
    w = max(float(window), 2.0 * step) if math.isfinite(step) else float(window)
    half = 0.5 * w
    inside = (time - half >= t[0] - 1e-12 * abs(t[0] + 1)) & (time + half <= t[-1] + 1e-15)
    inside &= good
    hi = np.interp(time[inside] + half, t, p)
    lo = np.interp(time[inside] - half, t, p)
    out[inside] = (hi - lo) / w
    return out


# ----------------------------------------------------------------------------- statistics
def slope_bracket(x: np.ndarray, y: np.ndarray) -> dict[str, float]:
    """OLS slope of y on x with its standard error, r, and the regression-dilution bracket.

    Noise in x biases the OLS slope towards 0 by the reliability ratio; the reverse
    regression (x on y, inverted) = OLS/r² is biased the other way when y is noisy. The
    true slope of a linear relation lies in [OLS, OLS/r²] when the noises are independent.

    Returns:
        ``slope``, ``slope_stderr``, ``intercept``, ``r``, ``n``, ``slope_upper`` =
        slope/r² (NaN where undefined).

    Example:
        >>> out = slope_bracket(np.array([0.0, 1, 2, 3]), np.array([0.0, 2, 4, 6]))
        >>> out["slope"], out["slope_upper"]
        (2.0, 2.0)
    """
    out = dict(series_ops.linear_fit(x, y))
    out["slope_upper"] = math.nan
    r = out["r"]
    if math.isfinite(out["slope"]) and math.isfinite(r) and r != 0.0:
        out["slope_upper"] = out["slope"] / r**2
    return out


def _ratio(value: float, prediction: float) -> float:
    if not (math.isfinite(value) and math.isfinite(prediction)) or prediction == 0:
        return math.nan
    return value / prediction


def slopes(
    ts: Mapping[str, np.ndarray],
    params: Mapping[str, Any],
    rate: np.ndarray,
    keep: np.ndarray,
) -> dict[str, Any]:
    """The Fig. 18 slopes against −dΦ̄/dt (``rate`` at the rows, ``keep`` the rows used),
    each with its bracket and the ratio to its own Eq. 36 prediction.

    * ``extremum``: the global P extremum (the paper's measure), predicted ηζ²/(2k0) (z = 0);
    * ``mean``: P̄, predicted ηζ²/(3k0) (the mean of Eq. 36's parabola);
    * ``centre``: the mean of the grid's centre row (``pressure_centre``), ηζ²/(2k0).

    Each entry: slope fields of :func:`slope_bracket`, ``predicted`` [Pa s], ``ratio``,
    ``ratio_stderr`` and ``ratio_upper`` (the bracket's upper end over the prediction).
    """
    eta, k0, zeta = params.get("eta"), params.get("k0"), params.get("zeta")
    try:
        base = float(eta) * float(zeta) ** 2 / float(k0) if float(k0) > 0 else math.nan
    except (TypeError, ValueError, ZeroDivisionError):
        base = math.nan
    x = -np.asarray(rate, dtype=float)[keep]
    out: dict[str, Any] = {}
    series = []
    if "pressure_max" in ts and "pressure_min" in ts:
        series.append(("extremum", series_ops.pressure_extremum(ts), base / 2.0))
    if "pressure_mean" in ts:
        series.append(("mean", np.asarray(ts["pressure_mean"], dtype=float), base / 3.0))
    if "pressure_centre" in ts:
        series.append(("centre", np.asarray(ts["pressure_centre"], dtype=float), base / 2.0))
    for name, y, pred in series:
        fit = slope_bracket(x, y[keep])
        fit["predicted"] = pred
        fit["ratio"] = _ratio(fit["slope"], pred)
        fit["ratio_stderr"] = _ratio(fit["slope_stderr"], pred)
        fit["ratio_upper"] = _ratio(fit["slope_upper"], pred)
        out[name] = fit
    return out


def _live(ts: Mapping[str, np.ndarray]) -> np.ndarray:
    time = np.asarray(ts["time"], dtype=float)
    return time > time[0] if time.size else np.zeros(0, dtype=bool)


def window_scan(
    ts: Mapping[str, np.ndarray],
    params: Mapping[str, Any],
    windows: Sequence[float] = SCAN_WINDOWS,
) -> dict[str, Any]:
    """r(P̄, dΦ̄/dt) and the Fig. 18 slope ratios for each window [s] of ``windows``.

    Windows below two output intervals are skipped (they would repeat the two-interval
    difference). Returns ``{"window", "r_rate", "r_porosity", "extremum_ratio",
    "extremum_ratio_upper", "mean_ratio", "n"}`` (lists, one entry per window), ``tau1``.
    """
    time = np.asarray(ts["time"], dtype=float)
    phi = np.asarray(ts["porosity"], dtype=float)
    step = _output_step(time)
    out: dict[str, Any] = {
        "tau1": drainage_time(params),
        "window": [],
        "r_rate": [],
        "extremum_ratio": [],
        "extremum_ratio_upper": [],
        "mean_ratio": [],
        "n": [],
    }
    if "pressure_mean" not in ts:
        return out
    p = np.asarray(ts["pressure_mean"], dtype=float)
    live = _live(ts)
    for w in windows:
        if math.isfinite(step) and w < 2.0 * step * (1 - 1e-9):
            continue
        rate = windowed_rate(time, phi, w)
        keep = live & np.isfinite(rate)
        fits = slopes(ts, params, rate, keep)
        out["window"].append(float(w))
        out["r_rate"].append(series_ops.pearson(p[keep], rate[keep]))
        out["extremum_ratio"].append(fits.get("extremum", {}).get("ratio", math.nan))
        out["extremum_ratio_upper"].append(fits.get("extremum", {}).get("ratio_upper", math.nan))
        out["mean_ratio"].append(fits.get("mean", {}).get("ratio", math.nan))
        out["n"].append(int(keep.sum()))
    return out


# ----------------------------------------------------------------------------- spectra
def welch_transfer(
    x: np.ndarray, y: np.ndarray, sample_rate: float, segment: int
) -> dict[str, np.ndarray]:
    """Welch estimate of the transfer function y ← x: H = S_xy/S_xx, and the coherence.

    Hann-windowed segments of ``segment`` samples with 50 % overlap, each detrended to
    zero mean. Frequencies [Hz] from 0 to the Nyquist frequency.

    Returns:
        ``frequency``, ``gain`` |H|, ``phase`` arg H [rad], ``coherence``
        |S_xy|²/(S_xx S_yy), ``segments`` (the count, as a 0-d array).

    Example:
        >>> rng = np.random.default_rng(0)
        >>> x = rng.standard_normal(4096)
        >>> est = welch_transfer(x, 3.0 * x, 1.0, 256)
        >>> bool(np.allclose(est["gain"][1:], 3.0))
        True
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    n = min(x.size, y.size)
    segment = int(min(segment, n))
    hop = max(1, segment // 2)
    window = np.hanning(segment)
    sxx = np.zeros(segment // 2 + 1)
    syy = np.zeros(segment // 2 + 1)
    sxy = np.zeros(segment // 2 + 1, dtype=complex)
    count = 0
    for start in range(0, n - segment + 1, hop):
        xs = x[start : start + segment]
        ys = y[start : start + segment]
        fx = np.fft.rfft((xs - xs.mean()) * window)
        fy = np.fft.rfft((ys - ys.mean()) * window)
        sxx += (fx * fx.conj()).real
        syy += (fy * fy.conj()).real
        sxy += fx.conj() * fy
        count += 1
    freq = np.fft.rfftfreq(segment, d=1.0 / sample_rate)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = sxy / sxx
        coherence = np.abs(sxy) ** 2 / (sxx * syy)
    return {
        "frequency": freq,
        "gain": np.abs(h),
        "phase": np.angle(h),
        "coherence": coherence,
        "segments": np.asarray(count),
        "sxx": sxx,
        "syy": syy,
        "sxy": sxy,
    }


def drained_response(
    frequency: np.ndarray, zeta: float, k: float, eta: float, beta: float, phi: float
) -> np.ndarray:
    """Exact linear response P̄/F of a layer of half thickness ζ drained at both walls.

    Forcing F = −dΦ/dt uniform in the layer; Eq. 15 with ∇·u_s = (1/(1−Φ)) dΦ/dt reads
    ∂P/∂t − D ∂²P/∂z² = F/(βΦ(1−Φ)), D = k/(βηΦ), P(±ζ) = 0. For F ∝ e^{iωt}:

    .. math::  \\frac{\\bar P}{F}(\\omega) = \\frac{1}{\\beta\\Phi(1-\\Phi)}
               \\frac{1}{i\\omega}\\left(1 - \\frac{\\tanh q\\zeta}{q\\zeta}\\right),
               \\quad q = \\sqrt{i\\omega/D},

    whose low-frequency limit is the gain ηζ²/(3k(1−Φ)) (Eq. 36 averaged over the layer,
    with Eq. 47's 1/(1−Φ)) and whose high-frequency limit is the undrained response
    1/(iωβΦ(1−Φ)) (Eq. 34 differentiated). Returns complex P̄/F [Pa s] at ``frequency`` [Hz]
    (the ω → 0 value at f = 0).

    Example:
        >>> h = drained_response(np.array([0.0, 1e-3]), 0.035, 1.97e-13, 1e-3, 4.5e-10, 0.2)
        >>> round(float(abs(h[1]) / (1e-3 * 0.035**2 / (3 * 1.97e-13 * 0.8))), 4)
        1.0
    """
    f = np.asarray(frequency, dtype=float)
    diffusivity = k / (beta * eta * phi)
    low = eta * zeta**2 / (3.0 * k * (1.0 - phi))
    out = np.full(f.shape, low, dtype=complex)
    nz = f > 0
    omega = 2.0 * math.pi * f[nz]
    qz = np.sqrt(1j * omega / diffusivity) * zeta
    small = np.abs(qz) < 1e-3
    ratio = np.where(small, 1.0 - qz**2 / 3.0 + 2.0 * qz**4 / 15.0, np.tanh(qz) / qz)
    resp = (1.0 - ratio) / (1j * omega) / (beta * phi * (1.0 - phi))
    resp = np.where(small, low * (1.0 - 0.4 * qz**2), resp)
    out[nz] = resp
    return out


def _log_bins(est: Mapping[str, np.ndarray], bins: int) -> dict[str, np.ndarray]:
    """Average the Welch spectra into ``bins`` log-spaced frequency bins (f > 0)."""
    freq = est["frequency"]
    edges = np.geomspace(freq[1], freq[-1] * (1 + 1e-12), bins + 1) if freq.size > 2 else []
    out: dict[str, list] = {k: [] for k in ("frequency", "gain", "phase", "coherence", "count")}
    for lo, hi in zip(edges[:-1], edges[1:], strict=False):
        sel = (freq >= lo) & (freq < hi)
        if not sel.any():
            continue
        sxx, syy, sxy = est["sxx"][sel].sum(), est["syy"][sel].sum(), est["sxy"][sel].sum()
        h = sxy / sxx if sxx > 0 else complex(math.nan, math.nan)
        out["frequency"].append(float(np.exp(np.log(freq[sel]).mean())))
        out["gain"].append(abs(h))
        out["phase"].append(float(np.angle(h)))
        out["coherence"].append(float(abs(sxy) ** 2 / (sxx * syy)) if sxx * syy > 0 else math.nan)
        out["count"].append(int(sel.sum()))
    arrays = {k: np.asarray(v, dtype=float) for k, v in out.items()}
    arrays["segments"] = est["segments"]
    return arrays


def transfer_function(
    ts: Mapping[str, np.ndarray],
    params: Mapping[str, Any],
    segments: int = 8,
    bins: int = 48,
) -> dict[str, Any]:
    """Welch estimate of P̄ ← −dΦ̄/dt against :func:`drained_response` (k = k0, Φ = Φ̄).

    The forcing is the two-interval centred difference of Φ̄ (the finest rate the output
    resolves); both series are taken over the shear (t > t0), resampled linearly onto the
    median output interval (rows fall on whole time steps, so their spacing jitters).
    ``segments`` sets the segment length (about 2·N/(segments+1) samples, 50 % overlap);
    the cross- and auto-spectra are then summed into ``bins`` log-spaced
    frequency bins (each bin's H = ΣS_xy/ΣS_xx, so the JSON stays small).

    Returns ``frequency`` [Hz], ``gain`` / ``phase`` / ``coherence`` (estimate),
    ``theory_gain`` / ``theory_phase`` (NaN where undefined), ``gain_ratio`` = estimate /
    theory per frequency, ``corner_frequency`` 1/(2π τ1) [Hz], and the summary numbers
    ``low_band`` (f ≤ corner/3, f > 0): ``gain_ratio_median``, ``coherence_mean``,
    ``n_bins``; ``low_frequency_gain`` = ηζ²/(3k0(1−Φ̄)) [Pa s]. Empty without a fluid.
    """
    out: dict[str, Any] = {}
    if "pressure_mean" not in ts:
        return out
    time = np.asarray(ts["time"], dtype=float)
    live = _live(ts) & np.isfinite(np.asarray(ts["pressure_mean"], dtype=float))
    t = time[live]
    if t.size < 64:
        return out
    step = _output_step(t)
    # rows land on whole time steps, so their spacing jitters by a step: resample both
    # series linearly onto the median interval
    grid = t[0] + step * np.arange(int(np.floor((t[-1] - t[0]) / step * (1 + 1e-9))) + 1)
    phi = np.interp(grid, t, np.asarray(ts["porosity"], dtype=float)[live])
    p = np.interp(grid, t, np.asarray(ts["pressure_mean"], dtype=float)[live])
    t = grid
    forcing = -np.gradient(phi, t)
    segment = max(16, int(2 * t.size / (segments + 1)))
    est = _log_bins(welch_transfer(forcing, p, 1.0 / step, segment), bins)
    freq = est["frequency"]
    tau1 = drainage_time(params)
    phi_mean = float(np.nanmean(phi))
    try:
        theory = drained_response(
            freq,
            float(params["zeta"]),
            float(params["k0"]),
            float(params["eta"]),
            float(params["beta"]),
            phi_mean,
        )
        if not math.isfinite(tau1):
            raise ValueError
        low_gain = (
            float(params["eta"])
            * float(params["zeta"]) ** 2
            / (3.0 * float(params["k0"]) * (1.0 - phi_mean))
        )
    except (KeyError, TypeError, ValueError, ZeroDivisionError):
        theory = np.full(freq.shape, complex(math.nan, math.nan))
        low_gain = math.nan
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = est["gain"] / np.abs(theory)
    corner = 1.0 / (2.0 * math.pi * tau1) if math.isfinite(tau1) else math.nan
    band = (freq > 0) & (freq <= corner / 3.0) if math.isfinite(corner) else freq < 0
    out.update(
        frequency=freq,
        gain=est["gain"],
        phase=est["phase"],
        coherence=est["coherence"],
        theory_gain=np.abs(theory),
        theory_phase=np.angle(theory),
        gain_ratio=ratio,
        segments=int(est["segments"]),
        segment_duration=segment * step,
        corner_frequency=corner,
        tau1=tau1,
        low_frequency_gain=low_gain,
        low_band={
            "max_frequency": corner / 3.0 if math.isfinite(corner) else math.nan,
            "n_bins": int(band.sum()),
            "gain_ratio_median": float(np.median(ratio[band])) if band.any() else math.nan,
            "coherence_mean": float(np.mean(est["coherence"][band])) if band.any() else math.nan,
        },
    )
    return out


# ----------------------------------------------------------------------------- events
def sustained_events(
    ts: Mapping[str, np.ndarray],
    params: Mapping[str, Any],
    criterion: Mapping[str, float] | None = None,
) -> dict[str, Any]:
    """Liquefaction events by :data:`EVENT_CRITERION` (or ``criterion``).

    μ_a and the contacts' share of σ_n — min(contact normal stress on the top wall / σ_n,
    (σ_n − P̄)/σ_n), the second absent without a fluid — are smoothed by a centred running
    mean over ``smooth`` seconds; candidate intervals are the maximal runs
    of rows with smoothed μ_a ≤ ``friction``; an event is a candidate lasting ≥
    ``duration`` seconds (rows × output interval) and ≥ ``min_rows`` rows whose mean
    smoothed contact share is ≤ ``contact_share``. Candidates that fail are counted by
    reason.

    Returns:
        ``criterion``, ``count``, ``events`` (``start``, ``end``, ``duration`` [s],
        ``n_rows``, ``friction_min``, ``pressure_mean`` [Pa], ``pressure_over_sigma_n``,
        ``contact_share_mean``, ``contact_share_min``), ``total_duration`` [s],
        ``fraction_of_time``, ``friction_min`` (raw μ_a over the run), ``candidates``,
        ``rejected_short``, ``rejected_contacts``.
    """
    crit = dict(EVENT_CRITERION if criterion is None else criterion)
    time = np.asarray(ts["time"], dtype=float)
    nan = np.full(time.shape, math.nan)
    mu = np.asarray(ts.get("friction", nan), dtype=float)
    contact = np.asarray(ts.get("normal_stress", nan), dtype=float)
    p = np.asarray(ts.get("pressure_mean", nan), dtype=float)
    sigma = float(params.get("sigma_n", math.nan))
    share = contact / sigma if math.isfinite(sigma) and sigma > 0 else nan
    if crit.get("version", 2) >= 2:  # the interior: the mean effective stress
        effective = 1.0 - p / sigma if math.isfinite(sigma) and sigma > 0 else nan
        share = np.fmin(share, effective)
    step = _output_step(time)
    samples = int(round(crit["smooth"] / step)) if math.isfinite(step) and step > 0 else 1
    samples = max(1, samples) | 1  # odd, centred
    live = _live(ts) & np.isfinite(mu)
    mu_s = series_ops.moving_average(np.where(live, mu, math.nan), samples)
    share_s = series_ops.moving_average(np.where(live, share, math.nan), samples)
    low = live & (mu_s <= crit["friction"])
    events: list[dict[str, Any]] = []
    candidates = short = weak = 0
    for i, j in series_ops.runs_of(low):
        candidates += 1
        rows = j - i + 1
        duration = rows * step
        sl = slice(i, j + 1)
        share_mean = float(np.nanmean(share_s[sl])) if np.isfinite(share_s[sl]).any() else 1.0
        if duration < crit["duration"] * (1 - 1e-9) or rows < crit["min_rows"]:
            short += 1
        elif not share_mean <= crit["contact_share"]:
            weak += 1
        else:
            pm = float(np.nanmean(p[sl])) if np.isfinite(p[sl]).any() else math.nan
            events.append(
                {
                    "start": float(time[i]),
                    "end": float(time[i]) + duration,
                    "duration": duration,
                    "n_rows": rows,
                    "friction_min": float(np.nanmin(mu[sl])),
                    "pressure_mean": pm,
                    "pressure_over_sigma_n": pm / sigma if sigma else math.nan,
                    "contact_share_mean": share_mean,
                    "contact_share_min": float(np.nanmin(share_s[sl])),
                }
            )
    total = float(sum(e["duration"] for e in events))
    span = float(time[-1] - time[0]) if time.size > 1 else math.nan
    return {
        "criterion": crit,
        "count": len(events),
        "events": events,
        "total_duration": total,
        "fraction_of_time": total / span if span else math.nan,
        "friction_min": float(np.nanmin(mu[live])) if live.any() else math.nan,
        "candidates": candidates,
        "rejected_short": short,
        "rejected_contacts": weak,
    }
