"""The ``--quick`` validation tests through the library API (Goren et al. 2011, section 3)."""

from __future__ import annotations

import re

import pytest

from poregrain.validation import effective_stress, fluidization, report, sedimentation


def test_eq25_and_u_sed() -> None:
    """Eq. 25 at a few solid fractions; u_sed = r² ρ g/(20 η)."""
    assert sedimentation.eq25(0.5) == pytest.approx((2.0 / 3.0) ** 3 / 0.5)
    assert sedimentation.sedimentation_velocity(5e-4, 1640.0, 1e-2) == pytest.approx(
        2.5e-7 * 1640.0 * 9.81 / 0.2
    )


def test_loading_pairs_spread() -> None:
    """P >= 0 and Δσ_n poorly correlated with the effective step."""
    import numpy as np

    total, pressure = effective_stress.loading_pairs(8, 1.0)
    assert (pressure >= 0).all()
    eff = total - pressure
    assert abs(np.corrcoef(eff, total)[0, 1]) < 0.2


@pytest.mark.slow  # twelve experiments on 12x36 grains (about 30 s)
def test_effective_stress_quick(tmp_path) -> None:
    """About 30 s on one core: six dry and six wet experiments on 12 × 36 grains; then the
    page and its figure as ``poregrain validate --docs`` writes them (the page in docs/, the
    figure under studies/validation/figures/, linked relative to the page)."""
    res = effective_stress.EffectiveStressTest(effective_stress.quick_setup()).run()
    res = {**res, "quick": True, "wall_time_s": 0.0}
    assert res["passed"], report.verdict(res)
    path = report.write_results({"effective-stress": res}, tmp_path / "out")
    (tmp_path / "docs").mkdir()
    page = report.write_docs(path, tmp_path / "docs")
    links = re.findall(r"!\[effective-stress\]\(([^)]+)\)", page.read_text())
    assert links == ["../studies/validation/figures/effective-stress.png"]
    assert (page.parent / links[0]).resolve().stat().st_size > 10_000


@pytest.mark.slow  # a validation run (CI also runs `poregrain validate all --quick`)
def test_fluidization_quick() -> None:
    res = fluidization.run(fluidization.quick_setup())
    assert res["passed"], report.verdict({**res, "wall_time_s": 0.0})


@pytest.mark.slow  # a validation run (CI also runs `poregrain validate all --quick`)
def test_sedimentation_quick() -> None:
    res = sedimentation.run(sedimentation.quick_setup())
    assert res["passed"], report.verdict({**res, "wall_time_s": 0.0})


def test_validate_subcommand_parses() -> None:
    """The CLI picks up ``register`` and sets the handler."""
    from poregrain.cli import build_parser

    args = build_parser().parse_args(["validate", "fluidization", "--quick", "--out", "x"])
    assert args.quick and args.out == "x" and args.test == "fluidization"
    assert callable(args.func)
