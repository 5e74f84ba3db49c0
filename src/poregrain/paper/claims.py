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

**Every other statement the paper makes about its Table 1 runs** is a claim of
its own, :data:`PAPER_CLAIMS`, with the measure and threshold below, fixed before any of
them was evaluated on the committed runs and not to be moved afterwards. Conventions:

* *P̄ peak*: the largest value of P̄ after block means of ⌈rows/4000⌉ output rows (the
  blocks of the published Fig. 8 curves, ``series/*.npz``; 13 rows = 1.3e-4 s for a 0.5 s
  run written every 1e-5 s), over the shear (the block holding t0 left out) [Pa].
  *Halves*: the first and second half of the shear time, t0 … (t0 + t_end)/2 … t_end, and
  in each z = mean(P̄)/std(P̄) of the block means. *Node maximum*: the largest
  ``pressure_max`` (largest node pressure of the grid) of any output row [Pa]. These are
  stored by :func:`poregrain.analysis.peaks.pressure_peaks` and
  :func:`poregrain.analysis.peaks.overpressure` (``analysis.json`` → ``pressure_peaks``,
  ``overpressure``); for runs analysed before they existed, the P̄ measures are computed
  from the published block-mean series where one exists (the first packing of each
  preset), and a measure that neither holds is *not measurable from these runs*, with
  what is missing named.
* *Magnitudes* the paper prints as one number (80 MPa, 0.79 σ_n, ≈ σ_n, ΔΦ = −2e-4) hold
  when the ensemble mean is within ±:data:`MAGNITUDE_TOLERANCE` (relative) of it; a
  printed range (the factor 2–3) holds when the ratio of the ensemble means lies in it as
  printed (the range is the paper's own tolerance; not widened). *Orders of magnitude*
  hold within ±:data:`ORDER_TOLERANCE` in log10 (a factor 10 means 10^(1 ± 0.5)).
* *Orderings* (A above B) hold when mean(A) − mean(B) > :data:`ORDER_SE` × √(se_A² + se_B²);
  with a single realisation the s.e. counts as 0 and the combined report marks the
  verdict partial (fewer than 3 realisations).
* *Events* are the sustained events of the existing claims (EVENT_CRITERION), pooled over
  the realisations; each event's P̄/σ_n, the contacts' share of σ_n and its start time
  are listed beside the paper's numbers.

The claims:

* ``fig10_both_d8_d9_d11`` (Fig. 10; D8, D9, D11, De ≲ 1): P̄ "seems affected both by"
  dΦ/dt and Φ: in each preset mean r(P̄, dΦ̄/dt) ≤ −:data:`R_SOME` and mean r(P̄, Φ̄) ≤
  −:data:`R_SOME` ("some correlation"; the sign of Eqs. 36 and 34, P̄ rises as Φ falls).
* ``fig10_both_d10`` (D10, De = 1, "depends on both"): the same rule at D10.
* ``d12_rate_minor_porosity`` (D12, section 5.1): "fairly good correlation between P̄ and
  dΦ/dt (slightly less distinct than for D1–D7), and also a minor effect of Φ": mean
  r(P̄, dΦ̄/dt) ≤ −:data:`R_GOOD`, |that| below the smallest |mean r(P̄, dΦ̄/dt)| of D1–D7,
  mean r(P̄, Φ̄) < 0 by more than ORDER_SE s.e. and |r(P̄, Φ̄)| < |r(P̄, dΦ̄/dt)|.
  (Not in the issue's table.)
* ``fig8_peaks_d3_d9`` (Fig. 8c, d): D3's P̄ peaks an order of magnitude below D9's:
  mean P̄ peak of D9 over that of D3 within 10^(1 ± ORDER_TOLERANCE) = 3.16…31.6, and D9
  above D3 by the ordering rule.
* ``fig8_sign_d3_d9`` (Fig. 8c, d): D9's P̄ is negative in the first half and, as we read
  "during the first half", not in the second; D3's oscillates around 0 from the onset:
  mean z ≤ −:data:`Z_ZERO` in D9's first half, |mean z| ≤ Z_ZERO in D9's second half and
  in both halves of D3.
* ``fig8_friction_d3_d9`` (Fig. 8e, f): "the apparent friction starts with a larger value
  and has larger peaks in" D9: D9 above D3 by the ordering rule both in μ_a over the
  first 10 % of the shear (``steady.friction_initial``) and in the μ_a peak (largest
  block mean, as the P̄ peak). (Not in the issue's table.)
* ``peaks_below_sigma_d1_d10`` (section 5.1): in D1–D10 P̄ peaks are "one or two orders
  of magnitude smaller than σ_n": mean P̄ peak / σ_n ≤ 10^(−1 + ORDER_TOLERANCE) = 0.316
  in every preset. Only this upper bound is judged: Eq. 36 scales the peaks with 1/k0
  over four decades of k0, which cannot all lie within two orders; log10(σ_n/peak) is
  reported.
* ``overpressure_d8_d10`` (section 5.1): in D8–D10 "short events in which P > σ_n",
  "very localized in space", that "did not seem to affect the system's strength". In
  each preset (ensemble means): (a) P > σ_n occurs — the node maximum exceeds σ_n;
  (b) short — the share of the shear time with a node above σ_n ≤ :data:`SHORT_FRACTION`
  and the median such interval ≤ :data:`SHORT_T0` deformation times d/V_sh (Eq. 26);
  (c) localised — over the snapshots with a node above σ_n, the mean share of nodes
  above σ_n ≤ :data:`LOCAL_SHARE` (not measurable without such a snapshot); (d) strength
  kept — no sustained event in any realisation, and mean μ_a over the rows with a node
  above σ_n ≥ :data:`STRENGTH_SHARE` × the run's mean μ_a.
* ``maxima_below_sigma_d6_d7`` (section 6.3): in D6 and D7 "P_d/σ_n ≈ 1 but the pore
  pressure maxima are still observed to be smaller than σ_n": the node maximum < σ_n in
  every realisation. (Not in the issue's table.)
* ``d10_max_pressure`` (section 6.3): "the maximum pore pressure that was generated is
  80 MPa" in D10: mean node maximum within ±MAGNITUDE_TOLERANCE of 80 MPa (Eq. 42's
  233 MPa shown beside).
* ``sigma_peak_ratio_d9_d11`` (section 5.1): a tenfold lower σ_n lowers the pore pressure
  peaks "only by a factor of 2–3": mean P̄ peak of D9 (24 MPa) over that of D11
  (2.4 MPa, otherwise D9's parameters) in [2, 3]; the node maxima's ratio is shown beside.
* ``d11_event_pressure`` (Fig. 11): D11's event has μ_a < 0 "at time 0.32 s" with
  P̄ ≈ 1.9 MPa = 0.79 σ_n: at least one sustained event in D11 and the mean P̄/σ_n of its
  events within ±MAGNITUDE_TOLERANCE of 0.79. The time is one packing's and is not
  judged (the events' start times are listed).
* ``d12_event_pressure`` (Fig. 13): during D12's event P̄ ≈ 2.4 MPa, "very close to" σ_n:
  at least one sustained event in D12 and the mean P̄/σ_n of its events within
  ±MAGNITUDE_TOLERANCE of 1.
* ``lp_order_d11_d12`` (section 6.3, Table 1): larger LP, larger chance of liquefaction —
  D11 (LP 2.8) above D12 (LP 1.4) in sustained events per second of shear, by the
  ordering rule.
* ``friction_pressure_d11_d12`` (Figs. 11, 13, section 6.1): μ_a and P̄ "show good
  correlation" (μ_a falls as P̄ rises): mean r(μ_a, P̄) ≤ −R_GOOD in D11 and in D12.
* ``several_events_d11_d12`` (section 5.1): "several such liquefaction events occurred
  during simulations D11 and D12": mean sustained-event count ≥ :data:`SEVERAL` in each.
  (Not in the issue's table.)
* ``lp_separates`` (section 6.3): LP = 1 with λ = 0.01 "exactly distinguishes" runs
  without liquefaction (D1–D10, LP < 1) from runs with it (D11, D12, LP > 1): no
  sustained event in any realisation of D1–D10 and a mean count ≥ 1 in D11 and D12.
  (Not in the issue's table.)
* ``fig19_profiles`` (Fig. 19): D2's horizontally averaged P(z) is parabolic, D8's is not
  (along the centre): median r² of the parabola fit a(ζ² − z²) over D2's snapshots
  (``profiles[].fit_r2``) ≥ :data:`R2_PARABOLIC`, and D2 above D8 in it by the ordering
  rule. (Not in the issue's table.)
* ``undrained_porosity_not_rate`` (Figs. 15a, b, 16a): U13's P̄ follows Φ, not dΦ/dt:
  mean r(P̄, Φ̄) ≤ −R_GOOD and |r(P̄, Φ̄)| > |r(P̄, dΦ̄/dt)|; U14's P̄ follows Φ: mean
  r(P̄, Φ̄) ≤ −R_GOOD. (Not in the issue's table.)
* ``u14_compaction`` (section 6.2.1, Fig. 16a): U14 liquefies after a porosity reduction
  ΔΦ = −2e-4: the largest −ΔΦ of the run (``undrained.delta_phi_range``) within
  ±MAGNITUDE_TOLERANCE of 2e-4. (Not in the issue's table.)
* ``zones_d11_d12`` (section 6.1.1): in D11 and D12 "the pore pressure is shown to exceed
  σ_n in relatively large zones" during the events: over the snapshots taken during a
  sustained event, the mean share of nodes above σ_n ≥ :data:`LARGE_SHARE`, in each
  preset; not measurable without a snapshot inside an event. (Not in the issue's table.)

Statements not judged, and why: D11's event time 0.32 s (one packing's); D11's high
pressure "localized close to the top and bottom boundaries" against D12's "throughout the
whole layer" and the force chains of Figs. 12, 14, 17 (pictures of single events: no
stored measure); U13's pore pressure "uniform throughout the system" (the grid's spread is
not stored).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from poregrain.paper.claim_thresholds import (  # re-exported
    EQ34_TOLERANCE,
    LARGE_SHARE,
    LOCAL_SHARE,
    MAGNITUDE_TOLERANCE,
    ORDER_SE,
    ORDER_TOLERANCE,
    R2_PARABOLIC,
    R_GOOD,
    R_SOME,
    SEVERAL,
    SHORT_FRACTION,
    SHORT_T0,
    SLOPE_FACTOR,
    STRENGTH_SHARE,
    U14_FRICTION,
    U14_PRESSURE_SHARE,
    Z_ZERO,
    _f,  # noqa: F401  (imported from here by the report and the figures)
    _g,
    _num,  # noqa: F401
    _pm,
    mean_se,
)

__all__ = [
    "CLAIMS",
    "EQ34_TOLERANCE",
    "LARGE_SHARE",
    "LOCAL_SHARE",
    "MAGNITUDE_TOLERANCE",
    "ORDER_SE",
    "ORDER_TOLERANCE",
    "PAPER_CLAIMS",
    "R2_PARABOLIC",
    "R_GOOD",
    "R_SOME",
    "SEVERAL",
    "SHORT_FRACTION",
    "SHORT_T0",
    "STRENGTH_SHARE",
    "SLOPE_FACTOR",
    "U14_FRICTION",
    "U14_PRESSURE_SHARE",
    "Z_ZERO",
    "evaluate_claims",
    "mean_se",
]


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

_D1_D10 = tuple(f"D{i}" for i in range(1, 11))

#: The paper's other statements about its runs: (key, claim, runs, paper's
#: statement/number), judged by :func:`poregrain.paper.paper_claims.judge_paper_claim`.
PAPER_CLAIMS: tuple[tuple[str, str, tuple[str, ...], str], ...] = (
    (
        "fig10_both_d8_d9_d11",
        "Fig. 10: at De ≲ 1 P̄ follows both dΦ/dt and Φ",
        ("D8", "D9", "D11"),
        "'affected both by dΦ/dt and by Φ' (Fig. 10, D9; no r printed)",
    ),
    (
        "fig10_both_d10",
        "D10 (De = 1): P̄ depends on both dΦ/dt and Φ",
        ("D10",),
        "'less clear which of the two correlations is more dominant' (no r printed)",
    ),
    (
        "d12_rate_minor_porosity",
        "D12: P̄ follows dΦ/dt, less distinctly than D1–D7, with a minor effect of Φ",
        (*(f"D{i}" for i in range(1, 8)), "D12"),
        "'fairly good correlation … slightly less distinct …, and also a minor effect of Φ'",
    ),
    (
        "fig8_peaks_d3_d9",
        "Fig. 8: D3's P̄ peaks an order of magnitude below D9's",
        ("D3", "D9"),
        "peaks 'smaller by an order of magnitude' in D3 (Fig. 8c, d)",
    ),
    (
        "fig8_sign_d3_d9",
        "Fig. 8: D9's P̄ negative in the first half; D3's oscillates around 0",
        ("D3", "D9"),
        "D9 'negative during the first half'; D3 'oscillates around zero from the onset'",
    ),
    (
        "fig8_friction_d3_d9",
        "Fig. 8: D9's μ_a starts higher and has larger peaks than D3's",
        ("D3", "D9"),
        "'starts with a larger value and has larger peaks' in D9 (Fig. 8e, f)",
    ),
    (
        "peaks_below_sigma_d1_d10",
        "D1–D10: P̄ peaks one to two orders of magnitude below σ_n",
        _D1_D10,
        "'peaks that are one or two orders of magnitude smaller than σ_n' (24 MPa)",
    ),
    (
        "overpressure_d8_d10",
        "D8–D10: short, localised events with P > σ_n that do not weaken the layer",
        ("D8", "D9", "D10"),
        "'short events in which P > σ_n … very localized … did not seem to affect strength'",
    ),
    (
        "maxima_below_sigma_d6_d7",
        "D6, D7: pore pressure maxima below σ_n",
        ("D6", "D7"),
        "'P_d/σ_n ≈ 1 but the pore pressure maxima are still … smaller than σ_n'",
    ),
    (
        "d10_max_pressure",
        "D10: maximum pore pressure 80 MPa",
        ("D10",),
        "'the maximum pore pressure that was generated is 80 MPa' (Eq. 42: 233 MPa)",
    ),
    (
        "sigma_peak_ratio_d9_d11",
        "σ_n tenfold lower (D9 → D11) lowers the P̄ peaks only 2–3×",
        ("D9", "D11"),
        "'not … by an order of magnitude, but only by a factor of 2–3'",
    ),
    (
        "d11_event_pressure",
        "D11: μ_a < 0 with P̄ ≈ 1.9 MPa (0.79 σ_n)",
        ("D11",),
        "μ_a < 0 at t = 0.32 s, P̄ ≈ 1.9 MPa = 0.79 σ_n; stress chains gone (Figs. 11, 12)",
    ),
    (
        "d12_event_pressure",
        "D12: P̄ ≈ 2.4 MPa ≈ σ_n during liquefaction",
        ("D12",),
        "P̄ ≈ 2.4 MPa, 'very close to' σ_n; chains gone in the interior (Figs. 13, 14)",
    ),
    (
        "lp_order_d11_d12",
        "Larger LP, more liquefaction: D11 (LP 2.8) above D12 (LP 1.4)",
        ("D11", "D12"),
        "'larger ratios will lead to larger chances of liquefaction' (LP 2.8 > 1.4)",
    ),
    (
        "friction_pressure_d11_d12",
        "Figs. 11, 13: μ_a falls as P̄ rises",
        ("D11", "D12"),
        "'show good correlation' (no r printed)",
    ),
    (
        "several_events_d11_d12",
        "Several liquefaction events in D11 and in D12",
        ("D11", "D12"),
        "'several such liquefaction events occurred during simulations D11 and D12'",
    ),
    (
        "lp_separates",
        "LP = 1 (λ = 0.01) separates the runs without liquefaction from those with it",
        (*_D1_D10, "D11", "D12"),
        "'exactly distinguishes' LP < 1 (D1–D10, none) from LP > 1 (D11, D12)",
    ),
    (
        "fig19_profiles",
        "Fig. 19: D2's P(z) parabolic (Eq. 36), D8's not along the centre",
        ("D2", "D8"),
        "D2 'parabolic profile'; D8 'non-regular … along the center'",
    ),
    (
        "undrained_porosity_not_rate",
        "Figs. 15a, b, 16a: undrained P̄ follows Φ, not dΦ/dt",
        ("U13", "U14"),
        "U13: good correlation with Φ, none with dΦ/dt; U14: good correlation with Φ",
    ),
    (
        "u14_compaction",
        "U14 liquefies after ΔΦ = −2e-4",
        ("U14",),
        "'a porosity reduction of ΔΦ = −2 × 10⁻⁴ has led to liquefaction' (Fig. 16a)",
    ),
    (
        "zones_d11_d12",
        "D11, D12: during events P > σ_n in relatively large zones",
        ("D11", "D12"),
        "'the pore pressure is shown to exceed σ_n in relatively large zones'",
    ),
)


#: where each number a run contributes to a claim is in its analysis: claim → {name: path}
METRIC_PATHS: dict[str, dict[str, tuple[str, ...]]] = {
    "rate_not_porosity": {
        "r_rate": ("correlations", "r_rate"),
        "r_porosity": ("correlations", "r_porosity"),
        "r_model": ("correlations", "r_rate_model"),
        "coherence": ("transfer_function", "low_band", "coherence_mean"),
    },
    "fig18_slope": {
        "ratio": ("extremum_slope", "ratio_eq36"),
        "upper": ("extremum_slope", "ratio_eq36_upper"),
        "mean_ratio": ("extremum_slope", "mean_ratio_eq36"),
        "gain": ("transfer_function", "low_band", "gain_ratio_median"),
    },
    "eq34_undrained": {"ratio": ("undrained", "ratio"), "phi0": ("undrained", "phi_initial")},
    "liquefaction": {
        "count": ("liquefaction", "count"),
        "raw": ("liquefaction", "raw", "count"),
        "mu_min": ("liquefaction", "friction_min"),
        "rejected_contacts": ("liquefaction", "rejected_contacts"),
    },
    "u13_hardening": {
        "p_run": ("steady", "pressure_mean_run"),
        "r": ("steady", "r_friction_pressure"),
        "mu0": ("steady", "friction_initial"),
        "mu_late": ("steady", "friction"),
    },
    "u14_steady_liquefaction": {
        "share": ("steady", "pressure_over_sigma_n"),
        "mu": ("steady", "friction"),
        "contacts": ("steady", "contact_share"),
        "phi0": ("parameters", "phi_initial"),
    },
}
METRIC_PATHS["liquefaction_d11_d12"] = METRIC_PATHS["no_liquefaction_d1_d5"] = METRIC_PATHS.pop(
    "liquefaction"
)


def _metric(key: str, a: Mapping[str, Any]) -> dict[str, float]:
    """The numbers one run contributes to a claim (`METRIC_PATHS`)."""
    return {name: _g(a, *path) for name, path in METRIC_PATHS[key].items()}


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


def evaluate_claims(
    analyses: Mapping[str, Any], series: Mapping[str, Mapping[str, Any]] | None = None
) -> list[dict[str, Any]]:
    """Each claim of :data:`CLAIMS` and :data:`PAPER_CLAIMS` against the runs' analyses.

    Args:
        analyses: ``{run: analysis}`` (``analysis.json`` data); realisations of one preset
            are keyed ``"<preset>/r<i>"`` (or given as a list under the preset).
        series: ``{run: published block-mean series}`` (``series/<run>.npz``, P̄ in MPa),
            read by the P̄ peak claims where an analysis lacks ``pressure_peaks``.

    Returns:
        ``[{"key", "claim", "runs", "paper", "ours", "holds", "missing", "realisations"}]``
        where ``holds`` is ``"yes"``, ``"no"``, ``"not measurable"`` (a measure no run
        stores, named in ``ours``) or ``"not evaluated"`` (none of its runs analysed; for a
        claim of :data:`PAPER_CLAIMS`, any of its runs missing); a claim of :data:`CLAIMS`
        with some runs missing is judged on the others and ``missing`` lists the rest;
        ``realisations`` maps each run to the count its verdict rests on.
    """
    out = _evaluate_claims(analyses)
    out += _evaluate_paper_claims(analyses, series or {})
    return out


def _evaluate_paper_claims(
    analyses: Mapping[str, Any], series: Mapping[str, Mapping[str, Any]]
) -> list[dict[str, Any]]:
    from poregrain.paper.paper_claims import judge_paper_claim, run_values

    values: dict[str, list[dict[str, Any]]] = {}
    for name, value in analyses.items():
        preset = str(name).split("/", 1)[0]
        items = value if isinstance(value, list) else [value]
        for k, a in enumerate(items):
            if a:
                run = name if len(items) == 1 else f"{preset}/r{k + 1}"
                values.setdefault(preset, []).append(run_values(a, series.get(run)))
    out = []
    for key, claim, runs, paper in PAPER_CLAIMS:
        missing = [r for r in runs if not values.get(r)]
        if missing:
            ours, holds, counts = "—", "not evaluated", {}
        else:
            holds, ours, counts = judge_paper_claim(key, {r: values[r] for r in runs})
        out.append(_record(key, claim, runs, paper, ours, holds, missing, counts))
    return out


def _record(key, claim, runs, paper, ours, holds, missing, counts) -> dict[str, Any]:
    """One judged claim as the reports store it."""
    return {"key": key, "claim": claim, "runs": list(runs), "paper": paper, "ours": ours,
            "holds": holds, "missing": missing, "realisations": counts}  # fmt: skip


def _evaluate_claims(analyses: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The claims of :data:`CLAIMS` (see :func:`evaluate_claims`)."""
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
        counts = {r: len(v) for r, v in present.items()}
        out.append(_record(key, claim, runs, paper, ours, holds, missing, counts))
    return out
