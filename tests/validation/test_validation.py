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


def _synthetic_series(alpha_walls: float, alpha_forces: float, n: int = 6):
    """Dry and wet points of a linear skeleton: gauge strain with α = 1, wall-to-wall strain
    with ``alpha_walls``, the force balance predicting ``alpha_forces``."""
    import numpy as np

    compliance = 5e-10  # [1/Pa]
    totals, pressures = effective_stress.loading_pairs(n, 0.25 * 2.4e6)
    dry = [
        {"step": s, "pressure": 0.0, "strain_gauge": compliance * s,
         "strain_walls": compliance * s, "steps": 1}
        for s in np.arange(1, n + 1) / n * 0.25 * 2.4e6
    ]  # fmt: skip
    wet = [
        {"step": s, "pressure": p, "strain_gauge": compliance * (s - p),
         "strain_walls": compliance * (s - alpha_walls * p), "steps": 1,
         "alpha_forces": alpha_forces}
        for s, p in zip(totals, pressures)
    ]  # fmt: skip
    return dry, wet


@pytest.mark.parametrize(
    ("alpha_walls", "alpha_forces", "measure", "passes"),
    [
        (0.943, 0.945, "walls", True),  # the wall deficit the forces predict: passes
        (0.943, 1.0, "walls", False),  # a deficit the forces do not explain: fails
        (0.90, 0.93, "walls", False),  # 3 % off the force balance: outside its 2 %
        (0.943, 0.945, "gauge", True),  # the gauge strain has α = 1
    ],
)
def test_effective_stress_verdict_against_the_force_balance(
    alpha_walls, alpha_forces, measure, passes
) -> None:
    """The wall-to-wall α is judged against the force balance's α_F, the gauge's against 1."""
    dry, wet = _synthetic_series(alpha_walls, alpha_forces)
    setup = effective_stress.EffectiveStressSetup(measure=measure)
    res = effective_stress.evaluate(dry, wet, setup)
    assert res["fits"]["strain_walls"]["alpha"] == pytest.approx(alpha_walls, abs=1e-9)
    assert res["fits"]["strain_gauge"]["alpha"] == pytest.approx(1.0, abs=1e-9)
    assert res["checks"]["alpha"] is passes
    assert res["passed"] is passes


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


def test_sedimentation_readings_bias_and_se(monkeypatch) -> None:
    seen = []

    def fake(setup, c):  # error known per (reading, seed)
        seen.append((setup.buoyancy, setup.seed, c))
        return {"error": (0.1 if setup.buoyancy else -0.2) + 0.01 * setup.seed}

    monkeypatch.setattr(sedimentation, "run_sedimentation", fake)
    out = sedimentation.run_readings(seeds=(1, 2, 3), solid_fractions=(0.3,))
    model = out["readings"]["model"]["fractions"][0]
    printed = out["readings"]["printed"]["fractions"][0]
    assert model["bias"] == pytest.approx(0.12) and printed["bias"] == pytest.approx(-0.18)
    assert model["bias_se"] == pytest.approx(0.01 / 3**0.5)
    assert out["readings"]["model"]["rho_eff"] == pytest.approx(2640.0 - 1000.0)
    assert out["readings"]["printed"]["rho_eff"] == pytest.approx(2640.0)
    assert sorted(seen) == sorted((b, s, 0.3) for b in (True, False) for s in (1, 2, 3))
    with pytest.raises(ValueError, match="reading"):
        sedimentation.run_readings(readings=("literal",))
