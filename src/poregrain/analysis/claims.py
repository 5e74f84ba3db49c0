"""The paper's claims (Goren et al. 2011, sections 5–6) judged on ensembles of runs.

Each claim names the Table 1 runs it is about and a rule on per-run measurements
(``analysis.json`` data, :func:`poregrain.analysis.run_analysis.analyze_run`). With several
realisations of a run (different packing seeds) every measurement is reported as
mean ± standard error over them, and the rule is applied to the ensemble means, except
where stated. The rules and thresholds were fixed before the ensemble campaign ran and are
not to be adjusted after seeing it:

* ``rate_not_porosity`` (Fig. 9, D1–D7): mean r(P̄, dΦ̄/dt) ≤ −:data:`R_GOOD` and
  |mean r(P̄, dΦ̄/dt)| > |mean r(P̄, Φ̄)|, in every run; dΦ̄/dt over the layer's window.
* ``fig18_slope`` (D1–D10): mean slope of the P extremum on −dΦ̄/dt within a factor
  :data:`SLOPE_FACTOR` of ηζ²/(2k0), in every run.
* ``eq34_undrained`` (U13, U14): mean ΔP̄/(−ΔΦ) within ±:data:`EQ34_TOLERANCE` of Eq. 34.
* ``liquefaction_d11_d12``: mean count of sustained events
  (:data:`poregrain.analysis.drained.EVENT_CRITERION`) ≥ 1 in both D11 and D12.
* ``no_liquefaction_d1_d5``: no sustained event in any realisation of D1–D5.
* ``u13_hardening``: mean P̄ over the run < 0 and mean r(μ_a, P̄) < 0.
* ``u14_steady_liquefaction``: mean late P̄/σ_n ≥ :data:`U14_PRESSURE_SHARE` and
  |mean late μ_a| ≤ :data:`U14_FRICTION`.

Beside each claim's numbers the measurement that explains a failure is shown: the
regression-dilution bracket and the transfer-function gain for the slopes, the transfer
coherence for the correlations, the raw μ_a ≤ 0 dips and the contacts' share for events.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = [
    "CLAIMS",
    "EQ34_TOLERANCE",
    "R_GOOD",
    "SLOPE_FACTOR",
    "U14_FRICTION",
    "U14_PRESSURE_SHARE",
    "evaluate_claims",
    "mean_se",
]

#: Claim thresholds (our reading of "good correlation", "good fit").
R_GOOD = 0.5  # |r(P̄, dΦ/dt)| at least this, and above |r(P̄, Φ)|
SLOPE_FACTOR = 2.0  # Fig. 18: fitted / ηζ²/(2k0) within [1/2, 2]
EQ34_TOLERANCE = 0.10  # Figs. 15d/16c: fitted / Eq. 34 within ±10 %
U14_PRESSURE_SHARE = 0.9  # late P̄/σ_n at least this
U14_FRICTION = 0.05  # late |μ_a| at most this

#: (key, claim, runs, paper's statement/number). Evaluated by :func:`evaluate_claims`.
CLAIMS: tuple[tuple[str, str, tuple[str, ...], str], ...] = (
    (
        "rate_not_porosity",
        "Drained, De ≪ 1: P̄ follows dΦ/dt, not Φ (Fig. 9)",
        tuple(f"D{i}" for i in range(1, 8)),
        "good correlation of P̄ with dΦ/dt, none with Φ (Fig. 9, D7; no r printed)",
    ),
    (
        "fig18_slope",
        "Fig. 18: slope of P extremum vs −dΦ/dt = ηζ²/(2k0), within a factor 2 across k0",
        tuple(f"D{i}" for i in range(1, 11)),
        "'good fit' to ηζ²/(2k0) over k0 = 1.97e-14…1.97e-10 m² (log-log)",
    ),
    (
        "eq34_undrained",
        "Figs. 15d/16c: undrained ΔP̄/(−ΔΦ) within 10 % of Eq. 34, 1/(βΦ0(1−Φ0))",
        ("U13", "U14"),
        "'good fit' with Φ0 = 0.1719 (U13: 1.56e10 Pa) and 0.2385 (U14: 1.22e10 Pa)",
    ),
    (
        "liquefaction_d11_d12",
        "Transient liquefaction (sustained μ_a ≤ 0, load on the fluid) in D11 and D12",
        ("D11", "D12"),
        "D11: μ_a < 0 at t = 0.32 s, P̄ ≈ 1.9 MPa; D12: P̄ ≈ 2.4 MPa ≈ σ_n (LP 2.8, 1.4)",
    ),
    (
        "no_liquefaction_d1_d5",
        "No liquefaction in D1–D5",
        tuple(f"D{i}" for i in range(1, 6)),
        "μ_a > 0 throughout; P̄ peaks 1–2 orders below σ_n (LP ≤ 2.8e-3)",
    ),
    (
        "u13_hardening",
        "U13 dilatancy hardening: P̄ < 0 and μ_a rises as P̄ falls",
        ("U13",),
        "P̄ decreases with dilation (Fig. 15b), μ_a increases (Fig. 15c)",
    ),
    (
        "u14_steady_liquefaction",
        "U14 steady liquefaction: P̄ → σ_n, μ_a → 0",
        ("U14",),
        "P = σ_n = 2.4 MPa and μ_a = 0 until the end (Fig. 16)",
    ),
)


def _num(value: Any) -> float:
    return (
        float(value)
        if isinstance(value, int | float) and not isinstance(value, bool)
        else (math.nan)
    )


def _g(analysis: Mapping[str, Any] | None, *path: str) -> float:
    cur: Any = analysis
    for key in path:
        if not isinstance(cur, Mapping):
            return math.nan
        cur = cur.get(key)
    return _num(cur)


def _f(x: float, spec: str = ".3g") -> str:
    return format(x, spec) if math.isfinite(x) else "n/a"


def mean_se(values: Sequence[float]) -> tuple[float, float, int]:
    """(mean, standard error of the mean, n) of the finite values (s.e. NaN for n < 2).

    Example:
        >>> mean_se([1.0, 2.0, 3.0])
        (2.0, 0.5773502691896258, 3)
    """
    vals = [float(v) for v in values if isinstance(v, int | float) and math.isfinite(v)]
    n = len(vals)
    if n == 0:
        return math.nan, math.nan, 0
    mean = sum(vals) / n
    if n < 2:
        return mean, math.nan, n
    var = sum((v - mean) ** 2 for v in vals) / (n - 1)
    return mean, math.sqrt(var / n), n


def _pm(values: Sequence[float], spec: str = ".3g", scale: float = 1.0) -> str:
    mean, se, n = mean_se([v * scale for v in values])
    if n == 0:
        return "n/a"
    if n == 1:
        return _f(mean, spec)
    return f"{_f(mean, spec)} ± {_f(se, spec)}"


def _metric(key: str, a: Mapping[str, Any]) -> dict[str, float]:
    """The numbers one run contributes to a claim."""
    if key == "rate_not_porosity":
        return {
            "r_rate": _g(a, "correlations", "r_rate"),
            "r_porosity": _g(a, "correlations", "r_porosity"),
            "r_model": _g(a, "correlations", "r_rate_model"),
            "coherence": _g(a, "transfer_function", "low_band", "coherence_mean"),
        }
    if key == "fig18_slope":
        return {
            "ratio": _g(a, "extremum_slope", "ratio_eq36"),
            "upper": _g(a, "extremum_slope", "ratio_eq36_upper"),
            "mean_ratio": _g(a, "extremum_slope", "mean_ratio_eq36"),
            "gain": _g(a, "transfer_function", "low_band", "gain_ratio_median"),
        }
    if key == "eq34_undrained":
        return {
            "ratio": _g(a, "undrained", "ratio"),
            "phi0": _g(a, "undrained", "phi_initial"),
        }
    if key in ("liquefaction_d11_d12", "no_liquefaction_d1_d5"):
        return {
            "count": _g(a, "liquefaction", "count"),
            "raw": _g(a, "liquefaction", "raw", "count"),
            "mu_min": _g(a, "liquefaction", "friction_min"),
            "rejected_contacts": _g(a, "liquefaction", "rejected_contacts"),
        }
    if key == "u13_hardening":
        return {
            "p_run": _g(a, "steady", "pressure_mean_run"),
            "r": _g(a, "steady", "r_friction_pressure"),
            "mu0": _g(a, "steady", "friction_initial"),
            "mu_late": _g(a, "steady", "friction"),
        }
    if key == "u14_steady_liquefaction":
        return {
            "share": _g(a, "steady", "pressure_over_sigma_n"),
            "mu": _g(a, "steady", "friction"),
            "contacts": _g(a, "steady", "contact_share"),
            "phi0": _g(a, "parameters", "phi_initial"),
        }
    raise KeyError(key)


def _judge_run(key: str, run: str, m: Mapping[str, list[float]]) -> tuple[bool, str]:
    mean = {k: mean_se(v)[0] for k, v in m.items()}
    n = max((mean_se(v)[2] for v in m.values()), default=0)
    tag = f"{run} (n={n})" if n > 1 else run
    if key == "rate_not_porosity":
        good = mean["r_rate"] <= -R_GOOD and abs(mean["r_rate"]) > abs(mean["r_porosity"])
        text = (
            f"{tag}: r(P̄,dΦ/dt) {_pm(m['r_rate'], '.2f')}, r(P̄,Φ) {_pm(m['r_porosity'], '.2f')}"
            f"; one-solve rate {_pm(m['r_model'], '.2f')}; transfer coherence "
            f"{_pm(m['coherence'], '.2f')}"
        )
    elif key == "fig18_slope":
        ratio = mean["ratio"]
        good = 1.0 / SLOPE_FACTOR <= ratio <= SLOPE_FACTOR
        text = (
            f"{tag}: {_pm(m['ratio'], '.2f')}× ηζ²/2k0 (bracket to {_pm(m['upper'], '.2f')}×); "
            f"P̄ {_pm(m['mean_ratio'], '.2f')}× ηζ²/3k0; transfer gain {_pm(m['gain'], '.2f')}×"
        )
    elif key == "eq34_undrained":
        good = abs(mean["ratio"] - 1.0) <= EQ34_TOLERANCE
        text = f"{tag}: {_pm(m['ratio'], '.3f')}× Eq. 34 (Φ0 {_pm(m['phi0'], '.4f')})"
    elif key in ("liquefaction_d11_d12", "no_liquefaction_d1_d5"):
        if key == "liquefaction_d11_d12":
            good = mean["count"] >= 1.0
        else:
            counts = [c for c in m["count"] if math.isfinite(c)]
            good = bool(counts) and all(c == 0 for c in counts)
        text = (
            f"{tag}: {_pm(m['count'], '.2g')} event(s) (raw μ_a ≤ 0 dips "
            f"{_pm(m['raw'], '.2g')}; dips with the contacts still loaded "
            f"{_pm(m['rejected_contacts'], '.2g')}), min μ_a {_pm(m['mu_min'], '.2f')}"
        )
    elif key == "u13_hardening":
        good = mean["p_run"] < 0.0 and mean["r"] < 0.0
        text = (
            f"{tag}: mean P̄ {_pm(m['p_run'], '.3g', 1e-6)} MPa, r(μ_a, P̄) {_pm(m['r'], '.2f')}, "
            f"μ_a {_pm(m['mu0'], '.2f')} → {_pm(m['mu_late'], '.2f')}"
        )
    elif key == "u14_steady_liquefaction":
        good = mean["share"] >= U14_PRESSURE_SHARE and abs(mean["mu"]) <= U14_FRICTION
        text = (
            f"{tag}: late P̄/σ_n {_pm(m['share'], '.2f')}, μ_a {_pm(m['mu'], '.3f')}, contacts "
            f"carry {_pm(m['contacts'], '.2f')} of σ_n (Φ0 {_pm(m['phi0'], '.4f')})"
        )
    else:  # pragma: no cover
        raise KeyError(key)
    return bool(good), text


def _group(analyses: Mapping[str, Any]) -> dict[str, list[Mapping[str, Any]]]:
    """``{"D7": a}`` or ``{"D7/r1": a, "D7/r2": b}`` (or ``{"D7": [a, b]}``) → per preset."""
    out: dict[str, list[Mapping[str, Any]]] = {}
    for name, value in analyses.items():
        preset = str(name).split("/", 1)[0]
        items = value if isinstance(value, list) else [value]
        out.setdefault(preset, []).extend(a for a in items if a)
    return out


def evaluate_claims(analyses: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Each claim of :data:`CLAIMS` against the runs' analyses (``analysis.json`` data).

    Args:
        analyses: ``{run: analysis}``; realisations of one preset are keyed
            ``"<preset>/r<i>"`` (or given as a list under the preset).

    Returns:
        ``[{"key", "claim", "runs", "paper", "ours", "holds", "missing", "realisations"}]``
        where ``holds`` is ``"yes"``, ``"no"``, or ``"not evaluated"`` (none of its runs
        analysed); with some runs missing it is judged on the others and ``missing`` lists
        the rest; ``realisations`` maps each run to its count.
    """
    grouped = _group(analyses)
    out = []
    for key, claim, runs, paper in CLAIMS:
        present = {r: grouped[r] for r in runs if grouped.get(r)}
        missing = [r for r in runs if r not in present]
        parts, ok = [], True
        for run, items in present.items():
            metrics: dict[str, list[float]] = {}
            for a in items:
                for name, value in _metric(key, a).items():
                    metrics.setdefault(name, []).append(value)
            good, text = _judge_run(key, run, metrics)
            ok = ok and good
            parts.append(text)
        if present:
            ours, holds = "; ".join(parts), "yes" if ok else "no"
        else:
            ours, holds = "—", "not evaluated"
        out.append(
            {
                "key": key,
                "claim": claim,
                "runs": list(runs),
                "paper": paper,
                "ours": ours,
                "holds": holds,
                "missing": missing,
                "realisations": {r: len(v) for r, v in present.items()},
            }
        )
    return out
