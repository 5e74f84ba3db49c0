"""Where the paper's printed numbers disagree with its equations (paper_numbers), and the
``table1`` / ``assess`` output that says so."""

from __future__ import annotations

import argparse
import doctest

import pytest

from poregrain.paper import paper_numbers as pn
from poregrain.paper.commands import register
from poregrain.paper.table1 import matches_printed

BETA, ETA = 4.5e-10, 1e-3


def test_doctests() -> None:
    result = doctest.testmod(pn)
    assert result.attempted > 0 and result.failed == 0


@pytest.fixture(scope="module")
def found() -> dict[str, pn.Disagreement]:
    return {d.where: d for d in pn.disagreements()}


def test_u14_lp_against_eq41_with_the_texts_delta_phi(found) -> None:
    entry = found["Table 1, U14's LP (Eq. 41)"]
    lp = 2e-4 / (BETA * 0.2385 * (1 - 0.2385) * 2.4e6)  # Eq. 41 by hand
    assert not matches_printed(lp, "1.7")
    assert f"LP_u = {lp:.3g}" in entry.text() and entry.printed == "1.7"
    need = -1.7 * BETA * 0.2 * 0.8 * 2.4e6
    assert f"{need:.3g}" in entry.computed


def test_d12_de_and_lp_cannot_both_match(found) -> None:
    entry = found["Table 1, D12's De (Eq. 32)"]
    k0 = 4.6e-15 * 1.4**3 / 0.8**2  # Eq. 24 at Φ = 0.2
    de = 0.018 * 0.76 * BETA * ETA * 0.2 / k0
    assert not matches_printed(de, "6.41e-2") and f"{de:.3g}" in entry.computed
    lp = 0.01 * ETA * 0.76 * 0.01848 / (2 * k0 * 2.4e6)
    assert matches_printed(0.01848 * 0.76 * BETA * ETA * 0.2 / k0, "6.41e-2")
    assert not matches_printed(lp, "1.4")


def test_literal_k0_misses_d1_not_d10(found) -> None:
    entry = found["Table 1, the k0 column against De (Eq. 32)"]
    assert "D1" in entry.runs and "D10" not in entry.runs and "D12" not in entry.runs
    assert not matches_printed(0.035 * 0.76 * BETA * ETA * 0.2 / 1.97e-10, "1.21e-5")


def test_d6_d7_pressure_ratio_is_not_about_one(found) -> None:
    entry = found["section 6.3, P_d/σ_n of D6 and D7 (Eq. 39)"]
    k0 = 4.6e-13 * 1.4**3 / 0.8**2
    ratio = ETA * 7.6 * 0.035 / (2 * k0 * 24e6)  # Eq. 39, D6
    assert ratio > 2 and f"D6: {ratio:.3g}" in entry.computed


def test_strain_and_footnote(found) -> None:
    strain = found["section 6.2.1, U14's volumetric strain for ΔΦ = −2e-4"]
    assert f"{2e-4 / (1 - 0.2385):.4%}" in strain.computed
    assert "D14" in found["Table 1, footnote e"].printed


def test_table1_matches() -> None:
    assert pn.table1_matches(24e6, 0.035, 7.6, 1.97e-14) == ["D10"]
    assert pn.table1_matches(2.4e6, 0.018, 0.76, 1.97e-14) == ["D12"]
    assert pn.table1_matches(2.4e6, 0.05, 0.76, 1.97e-14) == []


def _run(argv: list[str], capsys) -> str:
    p = argparse.ArgumentParser(prog="poregrain")
    register(p.add_subparsers(dest="command"))
    args = p.parse_args(argv)
    assert args.func(args) == 0
    return capsys.readouterr().out


def test_table1_command_lists_every_disagreement(capsys) -> None:
    out = _run(["table1"], capsys)
    tail = out.split("Where the paper's own numbers disagree with its equations:")[1]
    assert [line for line in tail.splitlines() if line.startswith("- ")] == [
        f"- {d.text()}" for d in pn.disagreements()
    ]


def test_assess_names_the_table1_run_and_its_disagreements(capsys) -> None:
    argv = "assess --sigma-n 2.4e6 --zeta 0.035 --v-sh 0.76 --k0 0 --k-internal 1.97e-9"
    argv = [*argv.split(), "--delta-porosity=-2e-4", "--porosity", "0.2385"]
    out = _run(argv, capsys)
    assert "U14 (printed De INF, LP 1.7)" in out
    assert "U14's LP (Eq. 41): printed 1.7" in out and "D12" not in out
    other = _run(
        ["assess", "--sigma-n", "1e6", "--zeta", "0.1", "--v-sh", "1", "--k0", "1e-12"], capsys
    )
    assert "Table 1" not in other
