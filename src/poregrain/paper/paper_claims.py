"""The rules of :data:`poregrain.paper.claims.PAPER_CLAIMS` (measures and thresholds are
stated in :mod:`poregrain.paper.claims`, fixed before any was evaluated).

:func:`run_values` gathers the scalars one run contributes (its ``analysis.json`` data and,
for runs analysed before :mod:`poregrain.analysis.peaks` existed, its published block-mean
series); :func:`judge_paper_claim` applies one claim's rule to the runs of its presets and
returns the verdict — ``"yes"``, ``"no"`` or ``"not measurable"`` (a measure no run holds,
named in the text) — with the numbers (mean ± standard error over realisations) beside the
paper's. Units: Pa, s; P̄ is printed in MPa.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from poregrain.analysis.peaks import series_peaks
from poregrain.paper import claim_thresholds as C

__all__ = ["judge_paper_claim", "order_holds", "run_values"]

NAN = math.nan

#: ΔΦ of U14's liquefaction (section 6.2.1), D10's maximum (section 6.3) [Pa], D11's
#: event P̄/σ_n (1.9/2.4, Fig. 11), D12's (≈ 1, Fig. 13), the σ_n ratio's range (2–3)
U14_DELTA_PHI = 2e-4
D10_MAX = 80e6
D11_SHARE = 1.9 / 2.4
D12_SHARE = 1.0
PEAK_RATIO = (2.0, 3.0)


def _g(a: Any, *path: str) -> Any:
    for key in path:
        if not isinstance(a, Mapping):
            return None
        a = a.get(key)
    return a


def _n(value: Any) -> float:
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    return float(value) if ok else NAN


def run_values(
    analysis: Mapping[str, Any], series: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """Every scalar of one run that the paper claims read (NaN where not stored).

    The P̄ peak measures come from ``analysis["pressure_peaks"]`` when the analysis has
    them, else from the published ``series`` (``peaks_from`` says which, or None).
    """
    a = analysis
    sigma = _n(_g(a, "parameters", "sigma_n"))
    peaks = _g(a, "pressure_peaks") or {}
    source = "analysis" if "peak" in peaks else None
    if source is None and series is not None and math.isfinite(sigma):
        peaks, source = series_peaks(series, sigma), "series"
    over = _g(a, "overpressure") or {}
    profiles = [p for p in (_g(a, "profiles") or []) if isinstance(p, Mapping)]
    r2 = sorted(v for v in (_n(p.get("fit_r2")) for p in profiles) if math.isfinite(v))
    dphi = _g(a, "undrained", "delta_phi_range")
    events = [e for e in (_g(a, "liquefaction", "events") or []) if isinstance(e, Mapping)]
    duration = _n(_g(a, "parameters", "duration"))
    count = _n(_g(a, "liquefaction", "count"))
    return {
        "sigma_n": sigma,
        "r_rate": _n(_g(a, "correlations", "r_rate")),
        "r_porosity": _n(_g(a, "correlations", "r_porosity")),
        "r_friction_pressure": _n(_g(a, "steady", "r_friction_pressure")),
        "friction_initial": _n(_g(a, "steady", "friction_initial")),
        "count": count,
        "rate": count / duration if duration > 0 else NAN,
        "events": events,
        "peaks_from": source,
        "peak": _n(peaks.get("peak")),
        "peak_over_sigma_n": _n(peaks.get("peak_over_sigma_n")),
        "friction_peak": _n(peaks.get("friction_peak")),
        "z1": _n(_g(peaks, "first_half", "z")),
        "z2": _n(_g(peaks, "second_half", "z")),
        "mean1": _n(_g(peaks, "first_half", "mean")),
        "mean2": _n(_g(peaks, "second_half", "mean")),
        "node_max": _n(over.get("node_max")),
        "node_max_time": _n(over.get("node_max_time")),
        "over_fraction": _n(over.get("over_fraction")),
        "over_median": _n(over.get("median")),
        "deformation_time": _n(over.get("deformation_time")),
        "friction_over": _n(over.get("friction_over")),
        "friction_run": _n(over.get("friction_run")),
        "share_over_mean": _n(over.get("share_over_mean")),
        "snapshot_times": list(over.get("snapshot_times") or []),
        "snapshot_shares": list(over.get("snapshot_shares") or []),
        "fit_r2_median": r2[len(r2) // 2] if r2 else NAN,
        "dphi_max": _n(dphi[1]) if isinstance(dphi, list) and len(dphi) == 2 else NAN,
    }


# ------------------------------------------------------------------ helpers


def _vals(runs: Sequence[Mapping[str, Any]], key: str) -> list[float]:
    return [v for v in (r.get(key, NAN) for r in runs) if math.isfinite(v)]


def _m(runs: Sequence[Mapping[str, Any]], key: str) -> float:
    return C.mean_se(_vals(runs, key))[0]


def _pm(runs: Sequence[Mapping[str, Any]], key: str, spec: str = ".2f", scale: float = 1) -> str:
    return C._pm([v * scale for v in _vals(runs, key)], spec)


def _se0(values: Sequence[float]) -> tuple[float, float]:
    mean, se, _ = C.mean_se(values)
    return mean, se if math.isfinite(se) else 0.0


def order_holds(above: Sequence[float], below: Sequence[float]) -> bool:
    """The ordering rule: mean(above) − mean(below) > ORDER_SE × √(se_a² + se_b²), a
    standard error counting as 0 where it is undefined (one value).

    Example:
        >>> order_holds([3.0, 3.2, 3.1], [1.0, 1.1, 0.9]), order_holds([1.0, 3.0], [2.0])
        (True, False)
    """
    (ma, sa), (mb, sb) = _se0(above), _se0(below)
    if not (math.isfinite(ma) and math.isfinite(mb)):
        return False
    return ma - mb > C.ORDER_SE * math.hypot(sa, sb)


def _within(value: float, target: float, tolerance: float = C.MAGNITUDE_TOLERANCE) -> bool:
    return math.isfinite(value) and abs(value - target) <= tolerance * abs(target)


def _tag(preset: str, runs: Sequence[Mapping[str, Any]], key: str | None = None) -> str:
    n = len(runs) if key is None else len(_vals(runs, key))
    return f"{preset} (n={n})" if n > 1 else preset


def _missing(what: str) -> tuple[str, str]:
    return "not measurable", f"not measurable from these runs: {what}"


def _yes(ok: bool) -> str:
    return "yes" if ok else "no"


Groups = Mapping[str, Sequence[Mapping[str, Any]]]


# ------------------------------------------------------------------ the rules


def _both(g: Groups, presets: Sequence[str]) -> tuple[str, str]:
    ok, parts = True, []
    for p in presets:
        runs = g[p]
        rr, rp = _m(runs, "r_rate"), _m(runs, "r_porosity")
        ok = ok and rr <= -C.R_SOME and rp <= -C.R_SOME
        parts.append(
            f"{_tag(p, runs)}: r(P̄,dΦ/dt) {_pm(runs, 'r_rate')}, r(P̄,Φ) {_pm(runs, 'r_porosity')}"
        )
    return _yes(ok), "; ".join(parts)


def _d12_minor(g: Groups) -> tuple[str, str]:
    runs = g["D12"]
    rr, rp = _m(runs, "r_rate"), _m(runs, "r_porosity")
    se_p = C.mean_se(_vals(runs, "r_porosity"))[1]
    others = {p: abs(_m(g[p], "r_rate")) for p in g if p != "D12"}
    weakest = min(others.values()) if others else NAN
    ok = (
        rr <= -C.R_GOOD
        and abs(rr) < weakest
        and rp + C.ORDER_SE * (se_p if math.isfinite(se_p) else 0.0) < 0
        and abs(rp) < abs(rr)
    )
    name = min(others, key=others.get) if others else "—"
    text = (
        f"{_tag('D12', runs)}: r(P̄,dΦ/dt) {_pm(runs, 'r_rate')}, r(P̄,Φ) "
        f"{_pm(runs, 'r_porosity')}; weakest of D1–D7: {name} |r| {weakest:.2f}"
    )
    return _yes(ok), text


def _peak_text(p: str, runs: Sequence[Mapping[str, Any]]) -> str:
    src = {r.get("peaks_from") for r in runs if r.get("peaks_from")}
    where = f", from the {'/'.join(sorted(src))}" if src else ""
    return f"{_tag(p, runs, 'peak')}: P̄ peak {_pm(runs, 'peak', '.3g', 1e-6)} MPa{where}"


def _fig8_peaks(g: Groups) -> tuple[str, str]:
    d3, d9 = _vals(g["D3"], "peak"), _vals(g["D9"], "peak")
    if not d3 or not d9:
        return _missing("no P̄ peak stored (analysis: pressure_peaks) nor a published series")
    ratio = C.mean_se(d9)[0] / C.mean_se(d3)[0]
    lo, hi = 10 ** (1 - C.ORDER_TOLERANCE), 10 ** (1 + C.ORDER_TOLERANCE)
    ok = lo <= ratio <= hi and order_holds(d9, d3)
    text = f"{_peak_text('D3', g['D3'])}; {_peak_text('D9', g['D9'])}; D9/D3 = {ratio:.3g}×"
    return _yes(ok), text


def _fig8_sign(g: Groups) -> tuple[str, str]:
    d3, d9 = g["D3"], g["D9"]
    if not (_vals(d3, "z1") and _vals(d9, "z1")):
        return _missing("no P̄ halves stored (analysis: pressure_peaks) nor a published series")
    z = C.Z_ZERO
    ok = (
        _m(d9, "z1") <= -z
        and abs(_m(d9, "z2")) <= z
        and abs(_m(d3, "z1")) <= z
        and abs(_m(d3, "z2")) <= z
    )
    parts = [
        f"{_tag(p, runs, 'z1')}: mean P̄ {_pm(runs, 'mean1', '.3g', 1e-6)} / "
        f"{_pm(runs, 'mean2', '.3g', 1e-6)} MPa (z = mean/std {_pm(runs, 'z1')} / "
        f"{_pm(runs, 'z2')}) in the first / second half"
        for p, runs in (("D3", d3), ("D9", d9))
    ]
    return _yes(ok), "; ".join(parts)


def _fig8_friction(g: Groups) -> tuple[str, str]:
    d3, d9 = g["D3"], g["D9"]
    start = order_holds(_vals(d9, "friction_initial"), _vals(d3, "friction_initial"))
    p3, p9 = _vals(d3, "friction_peak"), _vals(d9, "friction_peak")
    parts = [
        f"{_tag(p, runs)}: μ_a over the first 10 % {_pm(runs, 'friction_initial')}, "
        f"μ_a peak {_pm(runs, 'friction_peak')}"
        for p, runs in (("D3", d3), ("D9", d9))
    ]
    if not p3 or not p9:
        holds, note = _missing("no μ_a peak stored (analysis: pressure_peaks) nor a series")
        return holds, f"{note}; " + "; ".join(parts) + f"; start ordered: {_yes(start)}"
    return _yes(start and order_holds(p9, p3)), "; ".join(parts)


def _below_sigma(g: Groups) -> tuple[str, str]:
    bound = 10 ** (-1 + C.ORDER_TOLERANCE)
    ok, parts, missing = True, [], []
    for p, runs in g.items():
        share = _m(runs, "peak_over_sigma_n")
        if not math.isfinite(share):
            missing.append(p)
            continue
        ok = ok and share <= bound
        parts.append(
            f"{_tag(p, runs, 'peak')}: P̄ peak/σ_n {_pm(runs, 'peak_over_sigma_n', '.3g')} "
            f"({math.log10(1 / share):.2f} orders below)"
            if share > 0
            else f"{p}: P̄ peak ≤ 0"
        )
    if missing and not parts:
        return _missing("no P̄ peak stored nor a published series")
    holds = _yes(ok)
    if missing:
        holds = "not measurable" if ok else "no"
        parts.append(f"not measurable: {', '.join(missing)} (no P̄ peak stored nor a series)")
    return holds, "; ".join(parts)


def _overpressure(g: Groups) -> tuple[str, str]:
    ok, parts, gaps = True, [], []
    for p, runs in g.items():
        events = sum(_vals(runs, "count"))
        strength = events == 0
        text = f"{_tag(p, runs)}: {events:g} sustained event(s)"
        if not _vals(runs, "node_max"):
            gaps.append(p)
            parts.append(text)
            ok = ok and strength
            continue
        sigma = _m(runs, "sigma_n")
        exceeded = _m(runs, "node_max") > sigma
        short = _m(runs, "over_fraction") <= C.SHORT_FRACTION and _m(
            runs, "over_median"
        ) <= C.SHORT_T0 * _m(runs, "deformation_time")
        share = _m(runs, "share_over_mean")
        local = share <= C.LOCAL_SHARE if math.isfinite(share) else None
        kept = _m(runs, "friction_over") >= C.STRENGTH_SHARE * _m(runs, "friction_run")
        ok = ok and exceeded and short and (local is not False) and strength and kept
        text += (
            f"; node max {_pm(runs, 'node_max', '.3g', 1e-6)} MPa; a node above σ_n "
            f"{_pm(runs, 'over_fraction', '.3g')} of the time, median interval "
            f"{_pm(runs, 'over_median', '.3g')} s (d/V_sh {_m(runs, 'deformation_time'):.2g} s); "
            f"share of nodes above σ_n {_pm(runs, 'share_over_mean', '.3g')}; μ_a then "
            f"{_pm(runs, 'friction_over')} vs {_pm(runs, 'friction_run')}"
        )
        if local is None:
            gaps.append(f"{p} (no snapshot with a node above σ_n)")
        parts.append(text)
    if gaps:
        what = "node pressures not stored (analysis: overpressure) for " + ", ".join(gaps)
        holds = "no" if not ok else "not measurable"
        return holds, f"{what}; " + "; ".join(parts)
    return _yes(ok), "; ".join(parts)


def _below_d6_d7(g: Groups) -> tuple[str, str]:
    if not all(_vals(runs, "node_max") for runs in g.values()):
        return _missing("node maxima not stored (analysis: overpressure → node_max)")
    ok = all(max(_vals(runs, "node_max")) < _m(runs, "sigma_n") for runs in g.values())
    parts = [
        f"{_tag(p, runs)}: node max {_pm(runs, 'node_max', '.3g', 1e-6)} MPa, largest "
        f"{max(_vals(runs, 'node_max')) * 1e-6:.3g} (σ_n {_m(runs, 'sigma_n') * 1e-6:.3g})"
        for p, runs in g.items()
    ]
    return _yes(ok), "; ".join(parts)


def _d10_max(g: Groups) -> tuple[str, str]:
    runs = g["D10"]
    if not _vals(runs, "node_max"):
        return _missing("the node maximum is not stored (analysis: overpressure → node_max)")
    ok = _within(_m(runs, "node_max"), D10_MAX)
    text = (
        f"{_tag('D10', runs, 'node_max')}: node max {_pm(runs, 'node_max', '.3g', 1e-6)} MPa "
        f"at t = {_pm(runs, 'node_max_time', '.3g')} s (paper 80; Eq. 42: 233)"
    )
    return _yes(ok), text


def _sigma_ratio(g: Groups) -> tuple[str, str]:
    d9, d11 = _vals(g["D9"], "peak"), _vals(g["D11"], "peak")
    if not d9 or not d11:
        return _missing("no P̄ peak stored (analysis: pressure_peaks) nor a published series")
    (m9, s9), (m11, s11) = _se0(d9), _se0(d11)
    ratio = m9 / m11
    se = ratio * math.hypot(s9 / m9, s11 / m11)
    ok = PEAK_RATIO[0] <= ratio <= PEAK_RATIO[1]
    text = f"{_peak_text('D9', g['D9'])}; {_peak_text('D11', g['D11'])}; D9/D11 = {ratio:.2f}"
    text += f" ± {se:.2f}×" if se > 0 else "×"
    n9, n11 = _vals(g["D9"], "node_max"), _vals(g["D11"], "node_max")
    if n9 and n11:
        text += f"; node maxima D9/D11 = {C.mean_se(n9)[0] / C.mean_se(n11)[0]:.2f}×"
    return _yes(ok), text


def _events(runs: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    return [e for r in runs for e in r.get("events", [])]


def _event_list(events: Sequence[Mapping[str, Any]]) -> str:
    return ", ".join(
        f"t {_n(e.get('start')):.4f} s: P̄/σ_n {_n(e.get('pressure_over_sigma_n')):.2f}, "
        f"contacts {_n(e.get('contact_share_mean')):.2f}"
        for e in events
    )


def _event_pressure(g: Groups, preset: str, target: float) -> tuple[str, str]:
    runs = g[preset]
    events = _events(runs)
    shares = [_n(e.get("pressure_over_sigma_n")) for e in events]
    shares = [s for s in shares if math.isfinite(s)]
    if not shares:
        return "no", f"{_tag(preset, runs)}: no sustained event"
    ok = _within(C.mean_se(shares)[0], target)
    contacts = C._pm([_n(e.get("contact_share_mean")) for e in events], ".2f")
    text = (
        f"{_tag(preset, runs)}: {len(events)} event(s), P̄/σ_n {C._pm(shares, '.2f')} "
        f"(paper {target:.2f}); contacts carry {contacts} of σ_n (paper: chains gone); "
        f"{_event_list(events)}"
    )
    return _yes(ok), text


def _lp_order(g: Groups) -> tuple[str, str]:
    d11, d12 = _vals(g["D11"], "rate"), _vals(g["D12"], "rate")
    ok = order_holds(d11, d12)
    text = (
        f"{_tag('D11', g['D11'])}: {_pm(g['D11'], 'rate', '.3g')} events/s; "
        f"{_tag('D12', g['D12'])}: {_pm(g['D12'], 'rate', '.3g')} events/s"
    )
    if order_holds(d12, d11):
        text += " (the opposite order, beyond 2 s.e.)"
    return _yes(ok), text


def _friction_pressure(g: Groups) -> tuple[str, str]:
    ok = all(_m(runs, "r_friction_pressure") <= -C.R_GOOD for runs in g.values())
    return _yes(ok), "; ".join(
        f"{_tag(p, runs)}: r(μ_a, P̄) {_pm(runs, 'r_friction_pressure')}" for p, runs in g.items()
    )


def _several(g: Groups) -> tuple[str, str]:
    ok = all(_m(runs, "count") >= C.SEVERAL for runs in g.values())
    return _yes(ok), "; ".join(
        f"{_tag(p, runs)}: {_pm(runs, 'count', '.2g')} event(s) per run" for p, runs in g.items()
    )


def _separates(g: Groups) -> tuple[str, str]:
    low = [p for p in g if p not in ("D11", "D12")]
    with_events = [p for p in low if any(v > 0 for v in _vals(g[p], "count"))]
    high = [p for p in g if p in ("D11", "D12")]
    ok = not with_events and all(_m(g[p], "count") >= 1 for p in high)
    text = (
        "LP < 1: "
        + (f"events in {', '.join(with_events)}" if with_events else "no event in any run")
        + f" ({len(low)} presets); "
        + "; ".join(f"{_tag(p, g[p])}: {_pm(g[p], 'count', '.2g')} event(s)" for p in high)
    )
    return _yes(ok), text


def _fig19(g: Groups) -> tuple[str, str]:
    d2, d8 = _vals(g["D2"], "fit_r2_median"), _vals(g["D8"], "fit_r2_median")
    if not d2 or not d8:
        return _missing("no profile fits (analysis: profiles[].fit_r2)")
    ok = C.mean_se(d2)[0] >= C.R2_PARABOLIC and order_holds(d2, d8)
    return _yes(ok), "; ".join(
        f"{_tag(p, g[p])}: median r² of the parabola {_pm(g[p], 'fit_r2_median')}"
        for p in ("D2", "D8")
    )


def _undrained(g: Groups) -> tuple[str, str]:
    ok, parts = True, []
    for p, runs in g.items():
        rr, rp = _m(runs, "r_rate"), _m(runs, "r_porosity")
        ok = ok and rp <= -C.R_GOOD and (p != "U13" or abs(rp) > abs(rr))
        parts.append(
            f"{_tag(p, runs)}: r(P̄,Φ) {_pm(runs, 'r_porosity')}, r(P̄,dΦ/dt) {_pm(runs, 'r_rate')}"
        )
    return _yes(ok), "; ".join(parts)


def _u14(g: Groups) -> tuple[str, str]:
    runs = g["U14"]
    if not _vals(runs, "dphi_max"):
        return _missing("no ΔΦ range (analysis: undrained.delta_phi_range)")
    ok = _within(_m(runs, "dphi_max"), U14_DELTA_PHI)
    return _yes(ok), f"{_tag('U14', runs)}: largest −ΔΦ {_pm(runs, 'dphi_max', '.3g')} (paper 2e-4)"


def _zones(g: Groups) -> tuple[str, str]:
    ok, parts, gaps = True, [], []
    for p, runs in g.items():
        inside = []
        for r in runs:
            spans = [(_n(e.get("start")), _n(e.get("end"))) for e in r.get("events", [])]
            for t, s in zip(r["snapshot_times"], r["snapshot_shares"], strict=False):
                if any(a <= t <= b for a, b in spans):
                    inside.append(float(s))
        if not inside:
            gaps.append(p)
            continue
        ok = ok and C.mean_se(inside)[0] >= C.LARGE_SHARE
        parts.append(f"{p}: {len(inside)} snapshot(s) in events, share {C._pm(inside, '.2f')}")
    if gaps:
        return _missing(
            f"no snapshot inside a sustained event in {', '.join(gaps)} (snapshots every "
            "5 ms, events ≈ 1e-4 s: rerun with a snapshot burst; node shares are stored as "
            "overpressure.snapshot_shares)"
        )
    return _yes(ok), "; ".join(parts)


_RULES: dict[str, Callable[[Groups], tuple[str, str]]] = {
    "fig10_both_d8_d9_d11": lambda g: _both(g, ("D8", "D9", "D11")),
    "fig10_both_d10": lambda g: _both(g, ("D10",)),
    "d12_rate_minor_porosity": _d12_minor,
    "fig8_peaks_d3_d9": _fig8_peaks,
    "fig8_sign_d3_d9": _fig8_sign,
    "fig8_friction_d3_d9": _fig8_friction,
    "peaks_below_sigma_d1_d10": _below_sigma,
    "overpressure_d8_d10": _overpressure,
    "maxima_below_sigma_d6_d7": _below_d6_d7,
    "d10_max_pressure": _d10_max,
    "sigma_peak_ratio_d9_d11": _sigma_ratio,
    "d11_event_pressure": lambda g: _event_pressure(g, "D11", D11_SHARE),
    "d12_event_pressure": lambda g: _event_pressure(g, "D12", D12_SHARE),
    "lp_order_d11_d12": _lp_order,
    "friction_pressure_d11_d12": _friction_pressure,
    "several_events_d11_d12": _several,
    "lp_separates": _separates,
    "fig19_profiles": _fig19,
    "undrained_porosity_not_rate": _undrained,
    "u14_compaction": _u14,
    "zones_d11_d12": _zones,
}

#: the measure a claim's realisation count is taken from (default: every analysed run)
_COUNTED = {
    "fig8_peaks_d3_d9": "peak",
    "fig8_sign_d3_d9": "z1",
    "fig8_friction_d3_d9": "friction_peak",
    "peaks_below_sigma_d1_d10": "peak",
    "sigma_peak_ratio_d9_d11": "peak",
    "overpressure_d8_d10": "node_max",
    "maxima_below_sigma_d6_d7": "node_max",
    "d10_max_pressure": "node_max",
}


def judge_paper_claim(key: str, groups: Groups) -> tuple[str, str, dict[str, int]]:
    """(verdict, our numbers, realisations per preset) of one of ``PAPER_CLAIMS``.

    Args:
        key: the claim's key.
        groups: ``{preset: [run_values(...), ...]}`` for every preset of the claim that has
            runs (all of them: the caller judges a claim only when none is missing).

    Raises:
        KeyError: an unknown key.
    """
    holds, text = _RULES[key](groups)
    measure = _COUNTED.get(key)
    counts = {
        p: len(runs) if measure is None else len(_vals(runs, measure)) for p, runs in groups.items()
    }
    return holds, text, counts
