"""The ``--quick`` validation tests through the library API (Goren et al. 2011, section 3)."""

from __future__ import annotations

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
def test_effective_stress_quick() -> None:
    """About 30 s on one core: six dry and six wet experiments on 12 × 36 grains."""
    res = effective_stress.EffectiveStressTest(effective_stress.quick_setup()).run()
    assert res["passed"], report.verdict({**res, "wall_time_s": 0.0})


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
