"""Run post-processing: exact answers on synthetic output files, and a tiny real run."""

from __future__ import annotations

import argparse
import doctest
import json
import math
from pathlib import Path

import numpy as np
import pytest

from poregrain.analysis import run_analysis as ra
from poregrain.analysis.dimensionless import carman_kozeny
from poregrain.analysis.run_commands import register

ETA, BETA, KC, SIGMA = 1e-3, 4.5e-10, 4.6e-11, 2.4e6
ZETA = 0.01


def _config(boundary: str = "drained") -> dict:
    return {
        "run": {"duration": 1.0},
        "walls": {"normal_stress": SIGMA, "shear_velocity": 0.76},
        "fluid": {
            "enabled": True,
            "bottom": boundary,
            "top": boundary,
            "viscosity": ETA,
            "compressibility": BETA,
            "permeability_prefactor": KC,
        },
    }


def write_synthetic(
    path: Path,
    series: dict[str, np.ndarray],
    config: dict,
    snapshots: list[dict] | None = None,
) -> Path:
    """An output.h5 in the documented layout (docs/output.md) from given arrays."""
    import h5py

    path.mkdir(parents=True, exist_ok=True)
    with h5py.File(path / "output.h5", "w") as f:
        f.attrs["format"] = "poregrain-output-1"
        f.attrs["config"] = json.dumps(config)
        f.attrs["units"] = "{}"
        ts = f.create_group("timeseries")
        for name, values in series.items():
            ts[name] = np.asarray(values)
        snaps = f.create_group("snapshots")
        for i, snap in enumerate(snapshots or []):
            g = snaps.create_group(f"{i:06d}")
            for key, value in snap.items():
                if key in ("time", "y_bottom", "y_top", "box_length", "iteration"):
                    g.attrs[key] = value
                else:
                    g[key] = np.asarray(value)
    return path


def _time(n: int = 401) -> np.ndarray:
    return np.linspace(0.0, 1.0, n)


def _drained_series(c_mean: float, c_ext: float) -> dict[str, np.ndarray]:
    t = _time()
    w = 2 * np.pi * 3
    phi = 0.2 + 0.01 * np.sin(w * t)
    rate = 0.01 * w * np.cos(w * t)
    ext = -c_ext * rate
    return {
        "time": t,
        "iteration": np.arange(t.size),
        "porosity": phi,
        "porosity_rate": rate,
        "pressure_mean": -c_mean * rate,
        "pressure_max": np.maximum(ext, 0.0),
        "pressure_min": np.minimum(ext, 0.0),
        "friction": np.full(t.size, 0.5),
        "normal_stress": np.full(t.size, SIGMA),
        "wall_height": np.full(t.size, 2 * ZETA),
    }


@pytest.fixture(scope="module")
def drained_run(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("synthetic") / "drained"
    series = _drained_series(c_mean=3.0e4, c_ext=5.0e4)
    k0 = carman_kozeny(0.2, KC)
    y = np.linspace(0.0, 2 * ZETA, 9)
    z = y - ZETA
    snaps = []
    for t in (0.1, 0.3, 0.55):
        rate = float(np.interp(t, series["time"], series["porosity_rate"]))
        row = -(ETA / (2 * k0)) * rate * (ZETA**2 - z**2)
        snaps.append(
            {
                "time": t,
                "y_bottom": 0.0,
                "y_top": 2 * ZETA,
                "grid_y": y,
                "grid_x": np.linspace(0, 0.02, 4),
                "pressure": np.repeat(row[:, None], 4, axis=1),
                "position": np.array([[0.005, 0.01], [0.015, 0.01]]),
                "radius": np.array([5e-4, 5e-4]),
                "group": np.array([0, 0], dtype=np.int8),
                "contact_stress": np.array([1.0, 2.0]),
                "contact_pairs": np.zeros((0, 2), dtype=np.int64),
                "contact_normal_force": np.zeros(0),
                "box_length": 0.02,
            }
        )
    return write_synthetic(path, series, _config(), snaps)


def test_doctests() -> None:
    assert doctest.testmod(ra).failed == 0


def test_pearson_and_fit_exact() -> None:
    x = np.linspace(-1, 1, 50)
    assert ra.pearson(x, 3 * x + 1) == pytest.approx(1.0)
    assert ra.pearson(x, -x) == pytest.approx(-1.0)
    assert math.isnan(ra.pearson(x, np.ones_like(x)))
    fit = ra.linear_fit(x, 3 * x + 1)
    assert fit["slope"] == pytest.approx(3.0) and fit["intercept"] == pytest.approx(1.0)
    assert ra.linear_fit(x, 2 * x, through_origin=True)["slope"] == pytest.approx(2.0)
    assert math.isnan(ra.linear_fit([1.0, 2.0], [1.0, 2.0])["slope"])  # too few points


def test_rate_follows_pressure_exactly(drained_run: Path) -> None:
    result = ra.analyze_run(drained_run, rate_source="model")
    corr = result["correlations"]
    assert corr["rate_source"] == "model"
    assert corr["r_rate"] == pytest.approx(-1.0, abs=1e-12)  # P̄ = −c dΦ/dt
    assert abs(corr["r_porosity"]) < 0.1  # Φ is a quarter period away
    assert corr["dominant"] == "rate"
    # the smoothed derivative of Φ̄ recovers nearly the same correlation
    assert corr["r_rate_derivative"] < -0.99


def test_extremum_slope_exact(drained_run: Path) -> None:
    s = ra.analyze_run(drained_run, rate_source="model")["extremum_slope"]
    assert s["source"] == "timeseries"
    assert s["slope"] == pytest.approx(5.0e4, rel=1e-10)
    assert s["intercept"] == pytest.approx(0.0, abs=1e-6)
    assert s["r"] == pytest.approx(1.0)
    assert s["mean_slope"] == pytest.approx(3.0e4, rel=1e-10)
    k0 = carman_kozeny(0.2, KC)
    pred = ETA * ZETA**2 / (2 * k0)
    assert s["predicted_eq36"] == pytest.approx(pred)
    phi_mean = float(np.mean(0.2 + 0.01 * np.sin(2 * np.pi * 3 * _time())))
    assert s["predicted_model"] == pytest.approx(pred / (1 - phi_mean))
    assert s["ratio_eq36"] == pytest.approx(5.0e4 / pred)
    assert s["mean_predicted_eq36"] == pytest.approx(2 / 3 * pred)


def test_profiles_match_eq36(drained_run: Path) -> None:
    profiles = ra.analyze_run(drained_run, rate_source="model")["profiles"]
    assert len(profiles) == 3
    for prof in profiles:
        assert prof["zeta"] == pytest.approx(ZETA)
        assert prof["ratio_eq36"] == pytest.approx(1.0, rel=1e-9)
        assert prof["fit_r2"] == pytest.approx(1.0)
        np.testing.assert_allclose(prof["pressure"], prof["predicted_eq36"], rtol=1e-9, atol=1e-9)
        assert prof["ratio_model"] < 1.0  # the corrected form predicts 1/(1−Φ) more


def test_undrained_matches_eq34(tmp_path: Path) -> None:
    t = _time()
    phi = 0.1719 + 0.004 * np.sin(2 * np.pi * t) + 0.002 * t
    phi0 = phi[0]
    p = 1e5 - (phi - phi0) / (BETA * phi0 * (1 - phi0))
    series = {
        "time": t,
        "porosity": phi,
        "pressure_mean": p,
        "pressure_max": p + 10,
        "pressure_min": p - 10,
        "porosity_rate": np.gradient(phi, t),
        "friction": np.full(t.size, 0.6),
        "wall_height": np.full(t.size, 2 * ZETA),
    }
    run = write_synthetic(tmp_path / "u", series, _config("undrained"))
    result = ra.analyze_run(run)
    assert result["parameters"]["undrained"] and result["parameters"]["k0"] == 0.0
    u = result["undrained"]
    assert u["ratio"] == pytest.approx(1.0, rel=1e-9)
    assert u["predicted"] == pytest.approx(1 / (BETA * 0.1719 * (1 - 0.1719)))
    assert result["correlations"]["r_porosity"] == pytest.approx(-1.0)
    assert math.isnan(result["extremum_slope"]["predicted_eq36"])  # k0 = 0: no Eq. 36


def test_liquefaction_events(tmp_path: Path) -> None:
    t = np.round(np.arange(0, 101) * 0.01, 10)
    mu = np.full(t.size, 0.5)
    mu[0] = 0.0  # initial state: never an event
    mu[20:25] = -0.1  # t = 0.20 … 0.24
    mu[70:72] = 0.0  # t = 0.70, 0.71 (μ_a = 0 counts)
    contact = np.full(t.size, SIGMA)
    contact[20:25] = 0.25 * SIGMA
    p = np.zeros(t.size)
    p[20:25] = 0.8 * SIGMA
    series = {
        "time": t,
        "friction": mu,
        "normal_stress": contact,
        "pressure_mean": p,
        "porosity": np.full(t.size, 0.2),
        "wall_height": np.full(t.size, 2 * ZETA),
    }
    liq = ra.liquefaction_events(series, {"sigma_n": SIGMA})
    assert liq["count"] == 2
    first, second = liq["events"]
    assert first["start"] == pytest.approx(0.20) and first["end"] == pytest.approx(0.25)
    assert first["duration"] == pytest.approx(0.05) and first["n_rows"] == 5
    assert first["contact_share_mean"] == pytest.approx(0.25)
    assert first["pressure_over_sigma_n"] == pytest.approx(0.8)
    assert first["friction_min"] == pytest.approx(-0.1)
    assert second["start"] == pytest.approx(0.70) and second["duration"] == pytest.approx(0.02)
    assert liq["total_duration"] == pytest.approx(0.07)
    assert liq["fraction_of_time"] == pytest.approx(0.07)


def test_steady_state_u14_like() -> None:
    t = np.linspace(0, 1, 101)
    p = np.minimum(t / 0.3, 1.0) * SIGMA
    mu = np.maximum(0.6 * (1 - t / 0.3), 0.0)
    series = {
        "time": t,
        "pressure_mean": p,
        "friction": mu,
        "porosity": 0.2 - 0.001 * t,
        "normal_stress": SIGMA - p,
    }
    st = ra.steady_state(series, {"sigma_n": SIGMA})
    assert st["pressure_over_sigma_n"] == pytest.approx(1.0)
    assert st["friction"] == pytest.approx(0.0)
    assert st["contact_share"] == pytest.approx(0.0)
    assert st["r_friction_pressure"] < -0.9
    assert st["porosity_change"] == pytest.approx(-0.001)


def test_write_analysis_is_strict_json(drained_run: Path) -> None:
    path = ra.write_analysis(drained_run, figures=True)
    text = path.read_text()
    assert "NaN" not in text and "Infinity" not in text
    data = json.loads(text)
    assert data["run"] == "drained"
    names = {Path(p).name for p in data["figures"]}
    assert {
        "analysis_correlation.png",
        "analysis_slope.png",
        "analysis_profiles.png",
        "analysis_friction.png",
        "analysis_snapshots.png",
    } <= names
    for p in data["figures"]:
        assert Path(p).stat().st_size > 0


# ------------------------------------------------------------------------- a real run
@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> Path:
    from poregrain.config import load_config
    from poregrain.runner import run_case

    out = tmp_path_factory.mktemp("real") / "demo"
    config = load_config(
        preset="demo",
        overrides=[
            "layer.rows=6",
            "run.duration=0.002",
            "run.output_interval=2e-5",
            "run.snapshot_interval=5e-4",
        ],
    )
    run_case(config, out, progress=False, figures=False, log=lambda text: None)
    return out


def test_real_run(tiny_run: Path) -> None:
    path = ra.write_analysis(tiny_run, figures=True)
    data = json.loads(path.read_text())
    p = data["parameters"]
    assert p["drained"] and p["sigma_n"] == 2.4e6
    assert p["k0"] == pytest.approx(carman_kozeny(0.2, 4.6e-16))  # the demo preset's k_c
    assert 0.002 < p["zeta"] < 0.005  # 6 rows of 1 mm grains, half of it
    assert data["correlations"]["n"] > 50
    assert -1.0 <= data["correlations"]["r_rate"] <= 1.0
    assert data["extremum_slope"]["predicted_eq36"] > 0
    assert len(data["profiles"]) >= 3
    assert data["liquefaction"]["count"] >= 0
    assert (tiny_run / "figures" / "analysis_snapshots.png").exists()


def test_cli(tiny_run: Path, tmp_path: Path, capsys) -> None:
    parser = argparse.ArgumentParser(prog="poregrain")
    register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["analyze", str(tiny_run), "--json", "--no-figures"])
    assert args.func(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["run"] == tiny_run.name
    args = parser.parse_args(["analyze", str(tiny_run), "--no-figures"])
    assert args.func(args) == 0
    assert "r(P, dPhi/dt)" in capsys.readouterr().out
    args = parser.parse_args(["analyze", str(tmp_path / "missing")])
    assert args.func(args) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("poregrain analyze: error:") and "\n" not in err


def test_main_cli_knows_analyze(tiny_run: Path, capsys) -> None:
    from poregrain.cli import main

    assert main(["analyze", str(tiny_run), "--no-figures", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["parameters"]["fluid"] is True
