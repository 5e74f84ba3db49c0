"""The ``table1`` and ``assess`` subcommands driven through a local ArgumentParser."""

from __future__ import annotations

import argparse
import doctest
import json
import math

import pytest

from poregrain.analysis.dimensionless import assess
from poregrain.paper import commands
from poregrain.paper.commands import register


@pytest.fixture()
def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="poregrain")
    register(p.add_subparsers(dest="command"))
    return p


def run(parser: argparse.ArgumentParser, argv: list[str], capsys) -> tuple[int, str, str]:
    args = parser.parse_args(argv)
    code = args.func(args)
    out, err = capsys.readouterr()
    return code, out, err


def test_doctests() -> None:
    result = doctest.testmod(commands)
    assert result.attempted > 0 and result.failed == 0


def test_handlers_are_set(parser: argparse.ArgumentParser) -> None:
    assert parser.parse_args(["table1"]).func is commands.table1_command
    assert parser.parse_args(["assess"]).func is commands.assess_command


def test_table1_text(parser, capsys) -> None:
    code, out, err = run(parser, ["table1"], capsys)
    assert code == 0 and err == ""
    for name in [f"D{i}" for i in range(1, 13)] + ["U13", "U14"]:
        assert f"\n{name} " in out
    assert "match" in out and "(Eq. 43)" in out and "INF" in out
    d12 = next(line for line in out.splitlines() if line.startswith("D12 "))
    assert "NO/yes" in d12


def test_table1_json(parser, capsys) -> None:
    code, out, _ = run(parser, ["table1", "--json"], capsys)
    assert code == 0
    rows = json.loads(out)
    assert len(rows) == 14
    by = {r["run"]: r for r in rows}
    assert by["D10"]["De"] == 1.0 and by["D10"]["regime"] == "mixed"
    assert by["U13"]["De"] == "inf" and by["U13"]["LP"] is None
    assert by["D11"]["LP"] == pytest.approx(2.8098, rel=1e-4)
    assert all(r["de_match"] for n, r in by.items() if n != "D12")
    assert all(r["lp_match"] for n, r in by.items() if n != "U14")
    for key in ("sigma_n", "zeta", "k0", "v_sh", "diffusion_length", "length", "lp_formula"):
        assert key in by["D1"]


def test_table1_overrides(parser, capsys) -> None:
    argv = ["table1", "--json", "--zeta", "D12=0.01848", "--delta-porosity", "U14=-2.9376e-4"]
    code, out, _ = run(parser, argv, capsys)
    by = {r["run"]: r for r in json.loads(out)}
    assert code == 0
    assert by["D12"]["zeta"] == 0.01848 and by["D12"]["de_match"] is True
    assert by["U14"]["lp_match"] is True


@pytest.mark.parametrize("bad", [["--zeta", "D12"], ["--zeta", "D99=0.02"], ["--zeta", "D1=x"]])
def test_table1_bad_override(parser, capsys, bad: list[str]) -> None:
    code, out, err = run(parser, ["table1", *bad], capsys)
    assert code == 2 and out == ""
    assert err.startswith("poregrain table1: error:") and err.count("\n") == 1


def test_assess_json_matches_library(parser, capsys) -> None:
    argv = ["assess", "--sigma-n", "2.4e6", "--zeta", "0.035", "--k0", "1.97225e-14"]
    code, out, err = run(parser, [*argv, "--v-sh", "0.76", "--json"], capsys)
    assert code == 0 and err == ""
    data = json.loads(out)
    ref = assess(2.4e6, 0.035, 0.76, 1.97225e-14)
    for key in ("k0", "De", "regime", "LP", "pressure_estimate", "critical_v_sh"):
        assert key in data
    assert data["regime"] == "drained" == ref.regime
    assert data["De"] == pytest.approx(ref.deborah)
    assert data["LP"] == pytest.approx(2.8098, rel=1e-4)
    assert data["pressure_estimate"] == pytest.approx(ref.p_drained)
    assert data["critical_v_sh"] == pytest.approx(0.76 / 2.8098, rel=1e-4)


def test_assess_field_soil_example(parser, capsys) -> None:
    argv = ["assess", "--sigma-n", "0.15e6", "--zeta", "10", "--k0", "1e-10", "--v-sh", "0.1"]
    code, out, _ = run(parser, [*argv, "--json"], capsys)
    data = json.loads(out)
    assert code == 0 and data["regime"] == "drained"
    assert data["critical_v_sh"] == pytest.approx(0.3)


def test_assess_mixed_d10(parser, capsys) -> None:
    argv = ["assess", "--sigma-n", "24e6", "--zeta", "0.035", "--k-internal", "1.97225e-14"]
    code, out, _ = run(parser, [*argv, "--v-sh", "7.6", "--json"], capsys)
    data = json.loads(out)
    assert data["De"] == 1.0 and data["regime"] == "mixed"
    assert data["pressure_estimate"] / 1e6 == pytest.approx(233, abs=0.5)
    assert data["LP"] == pytest.approx(0.0973, abs=5e-4)


def test_assess_undrained_with_negative_delta_porosity(parser, capsys) -> None:
    argv = ["assess", "--sigma-n", "2.4e6", "--zeta", "0.035", "--v-sh", "0.76"]
    argv += ["--k-internal", "1.97e-9", "--k-boundary", "0", "--porosity", "0.2385"]
    code, out, _ = run(parser, [*argv, "--delta-porosity", "-2e-4", "--json"], capsys)
    data = json.loads(out)
    assert code == 0
    assert data["k0"] == 0.0 and data["De"] == "inf" and data["regime"] == "undrained"
    assert data["pressure_estimate"] == pytest.approx(2.447e6, rel=1e-3)  # ~ sigma_n
    assert data["LP"] == pytest.approx(1.02, abs=0.005)
    assert data["critical_v_sh"] is None
    assert data["critical_delta_porosity"] == pytest.approx(-1.9615e-4, rel=1e-3)
    # the = form works too, and the gouge example gives dPhi = -6e-4
    argv = ["assess", "--sigma-n", "15e6", "--zeta", "0.01", "--v-sh", "1", "--k0=0"]
    code, out, _ = run(parser, [*argv, "--k-internal", "1e-12", "--porosity", "0.1"], capsys)
    assert code == 0 and "-0.0006075" in out


def test_assess_text(parser, capsys) -> None:
    argv = ["assess", "--sigma-n", "2.4e6", "--zeta", "0.035", "--k0", "1.97225e-14"]
    code, out, _ = run(parser, [*argv, "--v-sh", "0.76"], capsys)
    assert code == 0
    assert "De (Eq. 32)" in out and "drained" in out and "LP (Eq. 40)" in out
    assert "critical V_sh" in out


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--sigma-n", "-1"], "--sigma-n"),
        (["--sigma-n", "abc"], "--sigma-n"),
        (["--porosity", "1.5"], "--porosity"),
        (["--lambda", "0"], "--lambda"),
        (["--k-boundary", "1e-14"], "not both"),
        (["--delta-porosity", "-0.9"], "--delta-porosity"),
    ],
)
def test_assess_bad_input(parser, capsys, extra: list[str], needle: str) -> None:
    argv = ["assess", "--sigma-n", "2.4e6", "--zeta", "0.035", "--k0", "1e-14", "--v-sh", "1"]
    code, out, err = run(parser, [*argv, *extra], capsys)
    assert code == 2 and out == ""
    assert err.startswith("poregrain assess: error:") and err.count("\n") == 1
    assert needle in err and "Traceback" not in err


@pytest.mark.parametrize(
    "argv",
    [
        ["assess", "--zeta", "0.035", "--k0", "1e-14", "--v-sh", "1"],
        ["assess", "--sigma-n", "1e6", "--zeta", "0.035", "--v-sh", "1"],
        ["assess", "--sigma-n", "1e6", "--zeta", "0.035", "--k0", "0", "--v-sh", "1"],
    ],
)
def test_assess_missing_input(parser, capsys, argv: list[str]) -> None:
    code, out, err = run(parser, argv, capsys)
    assert code == 2 and out == "" and err.count("\n") == 1


def test_json_is_strict(parser, capsys) -> None:
    argv = ["assess", "--sigma-n", "2.4e6", "--zeta", "0.035", "--k0", "0"]
    code, out, _ = run(parser, [*argv, "--k-internal", "1e-9", "--v-sh", "1", "--json"], capsys)
    assert code == 0
    data = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-strict JSON {c}"))
    assert data["p_drained"] == "inf" and not math.isnan(data["critical_delta_porosity"])
