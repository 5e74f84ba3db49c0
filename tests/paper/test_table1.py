"""Table 1 of Goren et al. (2011): De and LP recomputed from the stated parameters."""

from __future__ import annotations

import doctest
import math

import pytest

from poregrain.analysis.dimensionless import deborah, lp_drained
from poregrain.paper import table1 as t1
from poregrain.paper.table1 import (
    D12_ZETA_FOR_PRINTED_DE,
    TABLE1_RUNS,
    delta_porosity_for_lp,
    evaluate_table1,
    matches_printed,
    significant_digits,
)


@pytest.fixture(scope="module")
def rows() -> dict[str, t1.Table1Row]:
    return {r.run: r for r in evaluate_table1()}


def test_doctests() -> None:
    result = doctest.testmod(t1)
    assert result.attempted > 0 and result.failed == 0


def test_fourteen_runs_in_order() -> None:
    assert [r.run for r in TABLE1_RUNS] == [f"D{i}" for i in range(1, 13)] + ["U13", "U14"]
    assert sum(r.drained for r in TABLE1_RUNS) == 12


def test_printed_k0_is_eq24_rounded() -> None:
    for run in TABLE1_RUNS:
        assert f"{run.k_internal:.2e}" == f"{run.k_internal_printed:.2e}"
        assert run.k0_printed == (run.k_internal_printed if run.drained else 0.0)


def test_printed_k0_taken_literally_misses_d1() -> None:
    # why k0 = 4.2875 k_c and not the printed 1.97e-10: 1.2152e-5 would print as 1.22e-5
    assert not matches_printed(deborah(0.035, 0.76, 1.97e-10), "1.21e-5")
    assert matches_printed(deborah(0.035, 0.76, 4.2875 * 4.6e-11), "1.21e-5")


@pytest.mark.parametrize("name", [f"D{i}" for i in range(1, 12)] + ["U13", "U14"])
def test_de_reproduced(rows: dict[str, t1.Table1Row], name: str) -> None:
    assert rows[name].de_match is True


@pytest.mark.parametrize("name", [f"D{i}" for i in range(1, 13)] + ["U13"])
def test_lp_reproduced(rows: dict[str, t1.Table1Row], name: str) -> None:
    assert rows[name].lp_match is True


def test_formulas_follow_footnote_e(rows: dict[str, t1.Table1Row]) -> None:
    for name, row in rows.items():
        expected = {"D10": "Eq. 43"}.get(name, "Eq. 41" if name[0] == "U" else "Eq. 40")
        assert row.lp_formula == expected, name
        # footnote d: l = D/u0 only for D10
        assert row.length_branch == ("diffusion" if name == "D10" else "zeta"), name
    assert rows["D10"].deborah == 1.0 and rows["D10"].regime == "mixed"
    assert all(rows[f"U1{i}"].deborah == math.inf for i in (3, 4))


def test_section_63_pd_over_sigma(rows: dict[str, t1.Table1Row]) -> None:
    # P_d/sigma_n = LP_d/lambda: D1-D5 < 1, D6-D7 ~ 1, D8-D9 > 10, D11-D12 > 100
    ratio = {n: r.lp / 0.01 for n, r in rows.items() if r.lp_formula == "Eq. 40"}
    assert all(ratio[f"D{i}"] < 1 for i in range(1, 6))
    assert all(1 < ratio[f"D{i}"] < 10 for i in (6, 7))
    assert all(10 < ratio[f"D{i}"] < 100 for i in (8, 9))
    assert all(ratio[f"D{i}"] > 100 for i in (11, 12))
    # LP_d = 1 separates the liquefying runs D11, D12 from the rest
    assert {n for n, v in ratio.items() if v * 0.01 > 1} == {"D11", "D12"}


def test_d12_zeta_choice(rows: dict[str, t1.Table1Row]) -> None:
    d12 = rows["D12"]
    assert d12.zeta == 0.018
    assert f"{d12.deborah:.3g}" == "0.0624" and d12.de_match is False
    assert d12.lp_match is True
    alt = {r.run: r for r in evaluate_table1({"D12": D12_ZETA_FOR_PRINTED_DE})}["D12"]
    assert alt.de_match is True and f"{alt.lp:.3g}" == "1.48" and alt.lp_match is False
    # the whole interval of zeta giving 6.41e-2, and that no zeta gives both printed entries
    k0 = TABLE1_RUNS[11].k0
    for z in (0.018469, 0.01848, 0.018496):
        assert matches_printed(deborah(z, 0.76, k0), "6.41e-2")
        assert not matches_printed(lp_drained(1e-3, 0.76, z, k0, 2.4e6), "1.4")
    for z in (0.01846, 0.0185):
        assert not matches_printed(deborah(z, 0.76, k0), "6.41e-2")


def test_u14_needs_its_own_delta_porosity(rows: dict[str, t1.Table1Row]) -> None:
    assert rows["U14"].lp is None and rows["U14"].lp_match is None
    dphi = delta_porosity_for_lp(1.7, 2.4e6)
    assert dphi == pytest.approx(-2.94e-4, rel=1e-3)
    u14 = {r.run: r for r in evaluate_table1(delta_porosity={"U14": dphi})}["U14"]
    assert u14.lp_match is True
    text = {r.run: r for r in evaluate_table1(delta_porosity={"U14": -2e-4})}["U14"]
    assert text.lp == pytest.approx(1.157, rel=1e-3) and text.lp >= 1  # "LP_u >= 1"
    assert delta_porosity_for_lp(1.7, 2.4e6, phi=0.2385) == pytest.approx(-3.33e-4, rel=2e-3)


def test_unknown_run_rejected() -> None:
    with pytest.raises(ValueError, match="D99"):
        evaluate_table1({"D99": 0.02})


def test_matches_printed() -> None:
    assert significant_digits("1.21e-5") == 3
    assert significant_digits("2.8") == 2
    assert significant_digits("1") == 1
    assert matches_printed(math.inf, "INF") and not matches_printed(1e9, "INF")
    assert matches_printed(None, "–") and matches_printed(1.0, "1.7") is False
    assert matches_printed(None, "1.7") is None
    assert matches_printed(0.09728, "9.7e-2") and not matches_printed(0.0975, "9.7e-2")
