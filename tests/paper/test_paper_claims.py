"""The rules of PAPER_CLAIMS (poregrain.paper.paper_claims) on synthetic run values:
each claim holds on a case built to meet its threshold and fails (or is not measurable)
on one built to miss it."""

from __future__ import annotations

import doctest
import math
from typing import Any

import numpy as np
import pytest

from poregrain.paper import claims as C
from poregrain.paper import paper_claims as P
from poregrain.paper.publish import verdict


def test_doctests() -> None:
    assert doctest.testmod(P).failed == 0


def rv(**kw: Any) -> dict[str, Any]:
    """A run's values with nothing stored, then ``kw``."""
    out = P.run_values({})
    out.update(kw)
    return out


def judge(key: str, groups: dict[str, list[dict[str, Any]]]) -> str:
    return P.judge_paper_claim(key, groups)[0]


def three(**kw: Any) -> list[dict[str, Any]]:
    """Three realisations; a list value gives each its own."""
    return [
        rv(**{k: (v[i] if isinstance(v, list) else v) for k, v in kw.items()}) for i in range(3)
    ]


def test_every_paper_claim_has_a_rule_and_a_docstring_entry() -> None:
    keys = [c[0] for c in C.PAPER_CLAIMS]
    assert len(keys) == len(set(keys)) == len(P._RULES)
    assert set(keys) == set(P._RULES)
    for key in keys:
        assert f"``{key}``" in C.__doc__


@pytest.mark.parametrize("key,presets", [
    ("fig10_both_d8_d9_d11", ("D8", "D9", "D11")),
    ("fig10_both_d10", ("D10",)),
])  # fmt: skip
def test_fig10_both(key: str, presets: tuple[str, ...]) -> None:
    good = {p: three(r_rate=-0.5, r_porosity=-0.35) for p in presets}
    assert judge(key, good) == "yes"
    bad = dict(good, **{presets[-1]: three(r_rate=-0.5, r_porosity=-0.25)})  # |r| < R_SOME
    assert judge(key, bad) == "no"
    wrong_sign = dict(good, **{presets[0]: three(r_rate=-0.5, r_porosity=0.35)})
    assert judge(key, wrong_sign) == "no"


def _d12(**kw: Any) -> dict[str, list[dict[str, Any]]]:
    g = {f"D{i}": three(r_rate=-0.8, r_porosity=0.0) for i in range(1, 8)}
    g["D12"] = three(**{"r_rate": -0.6, "r_porosity": [-0.20, -0.22, -0.21], **kw})
    return g


def test_d12_rate_minor_porosity() -> None:
    assert judge("d12_rate_minor_porosity", _d12()) == "yes"
    assert judge("d12_rate_minor_porosity", _d12(r_rate=-0.9)) == "no"  # as distinct as D1–D7
    assert judge("d12_rate_minor_porosity", _d12(r_rate=-0.45)) == "no"  # not 'fairly good'
    assert judge("d12_rate_minor_porosity", _d12(r_porosity=[0.2, 0.22, 0.21])) == "no"
    assert judge("d12_rate_minor_porosity", _d12(r_porosity=[-0.5, 0.5, 0.0])) == "no"  # ≈ 0


def test_fig8_peaks() -> None:
    d3 = three(peak=[0.6e6, 0.61e6, 0.59e6])
    assert judge("fig8_peaks_d3_d9", {"D3": d3, "D9": three(peak=[6e6, 6.1e6, 5.9e6])}) == "yes"
    assert judge("fig8_peaks_d3_d9", {"D3": d3, "D9": three(peak=40e6)}) == "no"  # > 10^1.5
    assert judge("fig8_peaks_d3_d9", {"D3": d3, "D9": three(peak=1.5e6)}) == "no"  # < 10^0.5
    noisy = three(peak=[0.1e6, 6e6, 12e6])  # ratio 10 but not ordered beyond 2 s.e.
    assert judge("fig8_peaks_d3_d9", {"D3": three(peak=[0.1e6, 0.5e6, 1.2e6]), "D9": noisy}) == "no"
    holds = judge("fig8_peaks_d3_d9", {"D3": three(), "D9": three()})
    assert holds == "not measurable"


def test_fig8_peaks_from_a_published_series() -> None:
    analysis = {"parameters": {"sigma_n": 24e6}}
    t = np.linspace(0, 0.5, 101)
    s3 = {"time": t, "pressure_mean": 0.5 * np.sin(50 * t), "friction": 0.3 + 0 * t}
    s9 = {"time": t, "pressure_mean": 5.0 * np.sin(50 * t), "friction": 0.4 + 0 * t}
    g = {"D3": [P.run_values(analysis, s3)], "D9": [P.run_values(analysis, s9)]}
    holds, text, counts = P.judge_paper_claim("fig8_peaks_d3_d9", g)
    assert holds == "yes" and counts == {"D3": 1, "D9": 1}
    assert "from the series" in text and "10×" in text


def test_fig8_sign() -> None:
    d3 = three(z1=0.1, z2=-0.1)
    assert judge("fig8_sign_d3_d9", {"D3": d3, "D9": three(z1=-1.0, z2=0.1)}) == "yes"
    assert judge("fig8_sign_d3_d9", {"D3": d3, "D9": three(z1=-1.0, z2=-0.8)}) == "no"
    assert judge("fig8_sign_d3_d9", {"D3": d3, "D9": three(z1=-0.4, z2=0.0)}) == "no"
    assert (
        judge("fig8_sign_d3_d9", {"D3": three(z1=-0.6, z2=0.0), "D9": three(z1=-1.0, z2=0.0)})
        == "no"
    )
    assert judge("fig8_sign_d3_d9", {"D3": three(), "D9": three()}) == "not measurable"


def test_fig8_friction() -> None:
    d3 = three(friction_initial=[0.30, 0.31, 0.29], friction_peak=[0.6, 0.61, 0.59])
    d9 = three(friction_initial=[0.50, 0.51, 0.49], friction_peak=[0.9, 0.91, 0.89])
    assert judge("fig8_friction_d3_d9", {"D3": d3, "D9": d9}) == "yes"
    assert judge("fig8_friction_d3_d9", {"D3": d9, "D9": d3}) == "no"
    nopeak = three(friction_initial=[0.50, 0.51, 0.49])
    assert judge("fig8_friction_d3_d9", {"D3": three(friction_initial=0.3), "D9": nopeak}) == (
        "not measurable"
    )


def test_peaks_below_sigma() -> None:
    g = {f"D{i}": three(peak_over_sigma_n=0.1) for i in range(1, 11)}
    assert judge("peaks_below_sigma_d1_d10", g) == "yes"
    assert judge("peaks_below_sigma_d1_d10", {**g, "D10": three(peak_over_sigma_n=0.35)}) == "no"
    assert judge("peaks_below_sigma_d1_d10", {**g, "D10": three()}) == "not measurable"
    assert judge("peaks_below_sigma_d1_d10", {"D1": three()}) == "not measurable"


def _over(**kw: Any) -> list[dict[str, Any]]:
    base = {
        "sigma_n": 24e6,
        "node_max": 40e6,
        "over_fraction": 0.01,
        "over_median": 1e-4,
        "deformation_time": 1.3e-4,
        "share_over_mean": 0.01,
        "friction_over": 0.3,
        "friction_run": 0.35,
        "count": 0.0,
    }
    return three(**{**base, **kw})


def test_overpressure() -> None:
    key = "overpressure_d8_d10"
    g = {p: _over() for p in ("D8", "D9", "D10")}
    assert judge(key, g) == "yes"
    for bad in (
        {"node_max": 20e6},  # never above σ_n
        {"over_fraction": 0.06},  # not short: > 5 % of the time
        {"over_median": 2e-3},  # not short: > 10 d/V_sh
        {"share_over_mean": 0.06},  # not localised
        {"count": 1.0},  # a sustained event
        {"friction_over": 0.1},  # weakened
    ):
        assert judge(key, {**g, "D10": _over(**bad)}) == "no", bad
    assert judge(key, {**g, "D10": _over(share_over_mean=math.nan)}) == "not measurable"
    stored_nothing = {p: three(count=0.0) for p in g}
    assert judge(key, stored_nothing) == "not measurable"
    assert judge(key, {**stored_nothing, "D8": three(count=1.0)}) == "no"


def test_maxima_below_sigma_d6_d7() -> None:
    g = {p: three(sigma_n=24e6, node_max=[20e6, 21e6, 23e6]) for p in ("D6", "D7")}
    assert judge("maxima_below_sigma_d6_d7", g) == "yes"
    g["D7"] = three(sigma_n=24e6, node_max=[20e6, 21e6, 25e6])  # one realisation above
    assert judge("maxima_below_sigma_d6_d7", g) == "no"
    assert judge("maxima_below_sigma_d6_d7", {"D6": three(), "D7": three()}) == "not measurable"


def test_d10_max_pressure() -> None:
    assert judge("d10_max_pressure", {"D10": three(node_max=[90e6, 94e6, 98e6])}) == "yes"
    assert judge("d10_max_pressure", {"D10": three(node_max=[97e6, 98e6, 99e6])}) == "no"
    assert judge("d10_max_pressure", {"D10": three(node_max=60e6)}) == "no"
    assert judge("d10_max_pressure", {"D10": three()}) == "not measurable"


def test_sigma_peak_ratio() -> None:
    d9 = three(peak=6e6)
    assert judge("sigma_peak_ratio_d9_d11", {"D9": d9, "D11": three(peak=2.4e6)}) == "yes"
    assert judge("sigma_peak_ratio_d9_d11", {"D9": d9, "D11": three(peak=1.7e6)}) == "no"
    assert judge("sigma_peak_ratio_d9_d11", {"D9": d9, "D11": three(peak=3.3e6)}) == "no"


def _events(*shares: float) -> list[dict[str, float]]:
    return [
        {"start": 0.1 * (i + 1), "end": 0.1 * (i + 1) + 2e-4, "pressure_over_sigma_n": s,
         "contact_share_mean": 0.3}
        for i, s in enumerate(shares)
    ]  # fmt: skip


@pytest.mark.parametrize("key,preset,good,bad", [
    ("d11_event_pressure", "D11", (0.75, 0.85), (0.60, 0.62)),
    ("d12_event_pressure", "D12", (0.95, 1.05), (0.70, 0.75)),
])  # fmt: skip
def test_event_pressure(key: str, preset: str, good: tuple, bad: tuple) -> None:
    runs = [rv(events=_events(*good)), rv(events=[]), rv(events=[])]
    holds, text, _ = P.judge_paper_claim(key, {preset: runs})
    assert holds == "yes" and "t 0.1000 s" in text and "contacts 0.30" in text
    assert judge(key, {preset: [rv(events=_events(*bad))]}) == "no"
    assert judge(key, {preset: [rv(events=[]) for _ in range(3)]}) == "no"


def test_lp_order() -> None:
    d11, d12 = three(rate=[6.0, 6.2, 5.8]), three(rate=[2.0, 2.2, 1.8])
    assert judge("lp_order_d11_d12", {"D11": d11, "D12": d12}) == "yes"
    holds, text, _ = P.judge_paper_claim("lp_order_d11_d12", {"D11": d12, "D12": d11})
    assert holds == "no" and "opposite order" in text
    assert judge("lp_order_d11_d12", {"D11": three(rate=[0, 4, 8.0]), "D12": d12}) == "no"


def test_friction_pressure_and_several_events() -> None:
    g = {p: three(r_friction_pressure=-0.8, count=2.0) for p in ("D11", "D12")}
    assert judge("friction_pressure_d11_d12", g) == "yes"
    assert judge("several_events_d11_d12", g) == "yes"
    g["D12"] = three(r_friction_pressure=-0.45, count=[1.0, 2.0, 2.0])
    assert judge("friction_pressure_d11_d12", g) == "no"
    assert judge("several_events_d11_d12", g) == "no"


def test_lp_separates() -> None:
    g = {f"D{i}": three(count=0.0) for i in range(1, 11)}
    g.update(D11=three(count=[1.0, 0.0, 2.0]), D12=three(count=1.0))
    assert judge("lp_separates", g) == "yes"
    assert judge("lp_separates", {**g, "D6": three(count=[0.0, 1.0, 0.0])}) == "no"
    assert judge("lp_separates", {**g, "D11": three(count=[1.0, 0.0, 0.0])}) == "no"


def test_fig19_profiles() -> None:
    d8 = three(fit_r2_median=[0.5, 0.55, 0.45])
    assert judge("fig19_profiles", {"D2": three(fit_r2_median=0.95), "D8": d8}) == "yes"
    assert judge("fig19_profiles", {"D2": three(fit_r2_median=0.85), "D8": d8}) == "no"
    assert judge("fig19_profiles", {"D2": three(), "D8": d8}) == "not measurable"


def test_fig19_median_from_the_profiles() -> None:
    values = P.run_values({"profiles": [{"fit_r2": v} for v in (0.1, 0.9, 0.95, None)]})
    assert values["fit_r2_median"] == 0.9


def test_undrained_porosity_not_rate() -> None:
    g = {"U13": three(r_porosity=-0.9, r_rate=0.1), "U14": three(r_porosity=-0.6, r_rate=-0.7)}
    assert judge("undrained_porosity_not_rate", g) == "yes"
    assert (
        judge("undrained_porosity_not_rate", {**g, "U13": three(r_porosity=-0.6, r_rate=-0.7)})
        == "no"
    )
    assert judge("undrained_porosity_not_rate", {**g, "U14": three(r_porosity=-0.4)}) == "no"


def test_u14_compaction() -> None:
    analysis = {"undrained": {"delta_phi_range": [-1e-5, 2.1e-4]}}
    assert P.run_values(analysis)["dphi_max"] == pytest.approx(2.1e-4)
    assert judge("u14_compaction", {"U14": three(dphi_max=2.1e-4)}) == "yes"
    assert judge("u14_compaction", {"U14": three(dphi_max=2.5e-4)}) == "no"
    assert judge("u14_compaction", {"U14": three()}) == "not measurable"


def test_zones() -> None:
    def run(share: float) -> dict[str, Any]:
        return rv(events=_events(0.8), snapshot_times=[0.05, 0.1001], snapshot_shares=[0.5, share])

    assert judge("zones_d11_d12", {"D11": [run(0.2)], "D12": [run(0.3)]}) == "yes"
    assert judge("zones_d11_d12", {"D11": [run(0.2)], "D12": [run(0.05)]}) == "no"
    outside = rv(events=_events(0.8), snapshot_times=[0.05], snapshot_shares=[0.5])
    holds, text, _ = P.judge_paper_claim("zones_d11_d12", {"D11": [run(0.2)], "D12": [outside]})
    assert holds == "not measurable" and "D12" in text


def test_evaluate_claims_judges_paper_claims_on_analyses_and_series() -> None:
    a3 = {"parameters": {"sigma_n": 24e6, "duration": 0.5}, "liquefaction": {"count": 0}}
    t = np.linspace(0, 0.5, 101)
    s = {"time": t, "pressure_mean": np.sin(40 * t), "friction": 0.3 + 0 * t}
    out = {c["key"]: c for c in C.evaluate_claims({"D3/r1": a3, "D9/r1": a3}, {"D3/r1": s})}
    assert set(c[0] for c in C.PAPER_CLAIMS) <= set(out)
    fig8 = out["fig8_peaks_d3_d9"]
    assert fig8["holds"] == "not measurable" and fig8["realisations"] == {"D3": 1, "D9": 0}
    assert verdict(fig8) == "**not measurable from these runs**"
    assert out["lp_order_d11_d12"]["holds"] == "not evaluated"
    assert out["lp_order_d11_d12"]["missing"] == ["D11", "D12"]
    assert {c[0] for c in C.CLAIMS} <= set(out)  # the seven are still judged


def test_series_judged_claims_are_partial_with_one_realisation() -> None:
    claim = {
        "holds": "yes",
        "runs": ["D3", "D9"],
        "missing": [],
        "realisations": {"D3": 1, "D9": 1},
    }
    assert verdict(claim).startswith("partial: yes so far")
