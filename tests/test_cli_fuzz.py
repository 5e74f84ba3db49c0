"""Property test: random (valid or malformed) run configurations end in either a finished
run or a clear one-line error — never a traceback."""

from __future__ import annotations

import os

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from poregrain.cli import main

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1e3, max_value=1e7),
    st.integers(min_value=-5, max_value=50),
)
values = st.one_of(
    numbers,
    st.sampled_from(
        [
            "true",
            "drained",
            "undrained",
            "partial",
            "partially_drained",
            "loose",
            "dense",
            '"x"',
            "[1, 2]",
            "",
            "nan",
        ]
    ),
)
keys = st.sampled_from(
    [
        "walls.normal_stress",
        "walls.shear_velocity",
        "walls.wall_mass",
        "grains.friction",
        "grains.damping",
        "grains.poisson_ratio",
        "grains.damping_mode",
        "fluid.enabled",
        "fluid.bottom",
        "fluid.top",
        "fluid.bottom.kind",
        "fluid.top.kind",
        "fluid.top.permeability",
        "fluid.top.thickness",
        "fluid.top.pressure",
        "fluid.viscosity",
        "fluid.permeability_prefactor",
        "fluid.grid_spacing",
        "fluid.substeps",
        "fluid.forcing",
        "layer.preparation",
        "layer.columns",
        "layer.rows",
        "run.dt_safety",
        "gravity.y",
        "walls.normal_stres",
        "fluid.top_permeability",
        "fluid.top_thickness",
        "nosection.key",
    ]
)


def _fmt(v) -> str:
    if isinstance(v, float):
        return repr(v).replace("inf", "inf").replace("nan", "nan")
    return str(v)


@settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(st.lists(st.tuples(keys, values), max_size=4))
def test_random_overrides_never_traceback(tmp_path_factory, capsys, pairs):
    out = tmp_path_factory.mktemp("fuzz")
    os.environ.setdefault("POREGRAIN_CACHE", str(out / "cache"))
    args = [
        "run",
        "--preset",
        "demo",
        "--set",
        "layer.rows=2",
        "--set",
        "layer.columns=4",
        "--set",
        "run.duration=1e-5",
        "--out",
        str(out / "run"),
        "--no-progress",
        "--no-figures",
    ]
    for key, value in pairs:
        if key in ("layer.rows", "layer.columns") and isinstance(value, int) and value > 3:
            value = 3  # keep it small
        args += ["--set", f"{key}={_fmt(value)}"]
    code = main(args)
    captured = capsys.readouterr()
    assert code in (0, 2, 3)  # done, bad input, numerically unstable
    assert "Traceback" not in captured.err
    if code == 2:
        assert "error:" in captured.err
    if code == 3:
        assert "numerically unstable" in captured.err


def test_denormal_time_step_is_bad_input(tmp_path, capsys) -> None:
    # found by the fuzz test: dt_safety = 2.2e-313 overflowed the sub-step rule
    code = main(
        [
            "run", "--preset", "demo", "--set", "layer.rows=2", "--set", "layer.columns=4",
            "--set", "run.dt_safety=2.2250738585e-313", "--out", str(tmp_path / "run"),
            "--no-progress", "--no-figures",
        ]
    )  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    assert "run.dt_safety" in err and "steps" in err
