"""Tests of poregrain.parameters: fields declared once, and the configuration built from them.

The central test (`test_one_new_fluid_keyword_reaches_everything`) adds a keyword to
``PoreFluid`` — only there, with its metadata — and checks that the schema, the docs, the
TOML round-trip, ``--set``, the error messages and ``runner.pore_fluid`` all know it, with no
edit in ``poregrain.config`` or ``poregrain.runner``.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import textwrap

import pytest

from poregrain.config import CONSTRUCTORS, SCHEMA, build, build_schema, load_config
from poregrain.errors import ConfigError
from poregrain.fluid import Drained, PartiallyDrained, PoreFluid, Undrained
from poregrain.grains.hertz_mindlin import HertzMindlin
from poregrain.parameters import Field, fields_of, parameter, validate_parameters
from poregrain.run_folder import fingerprint_differences, upgrade_flat
from poregrain.walls.shear_walls import ShearWalls


def test_schema_tables_are_the_constructors_fields() -> None:
    for table, cls in CONSTRUCTORS.items():
        keys = [f.name for f in fields_of(cls, config_only=True)]
        assert [k for k in SCHEMA[table] if k != "enabled"] == keys
        for f in fields_of(cls, config_only=True):
            assert SCHEMA[table][f.name].unit == f.unit and SCHEMA[table][f.name].doc == f.doc
    # walls.top and walls.max_compaction_speed are constructor keywords only
    assert "top" not in SCHEMA["walls"] and "max_compaction_speed" not in SCHEMA["walls"]
    # defaults agree with the constructors' defaults (None written as its off value)
    assert SCHEMA["walls"]["wall_mass"].default == 0.0 and ShearWalls().wall_mass is None
    assert SCHEMA["fluid"]["grid_spacing"].default == PoreFluid().grid_spacing


def test_constructors_built_from_the_default_tables_are_the_default_objects() -> None:
    config = load_config()
    assert build(HertzMindlin, config.grains) == HertzMindlin()
    assert build(ShearWalls, config.walls) == ShearWalls()
    assert build(PoreFluid, config.fluid) == PoreFluid()
    bottom = {"kind": "partially_drained", "permeability": 1e-16, "thickness": 1e-3}
    fluid = load_config(
        overrides=[f"fluid.bottom.{k}={v}" for k, v in bottom.items()]
        + ["fluid.top.kind=undrained", "fluid.permeability_cap=1e-9"]
    ).fluid
    made = build(PoreFluid, fluid)
    assert made.bottom == PartiallyDrained(1e-16, 1e-3) and made.top == Undrained()
    assert made.permeability_cap == 1e-9 and made.permeability_floor is None


def test_one_range_per_keyword() -> None:
    """grid_spacing: >= 1 mean diameters, in the constructor and the configuration alike."""
    assert PoreFluid(grid_spacing=1.0).grid_spacing == 1.0
    with pytest.raises(ValueError, match=r"fluid.grid_spacing = 0.5: must be >= 1"):
        PoreFluid(grid_spacing=0.5)
    with pytest.raises(ConfigError, match=r"fluid.grid_spacing = 0.5 is out of range"):
        load_config(overrides=["fluid.grid_spacing=0.5"])
    with pytest.raises(ValueError, match=r"walls.wall_mass = 0: must be > 0 \[kg\], or None"):
        ShearWalls(wall_mass=0)  # Python says None; TOML says 0
    with pytest.raises(ValueError, match=r"grains.poisson_ratio = 0.5: must be -1 < x < 0.5"):
        HertzMindlin(poisson_ratio=0.5)
    with pytest.raises(ValueError, match=r"Drained.pressure = nan: must be a finite number"):
        Drained(pressure=float("nan"))
    assert type(HertzMindlin(young_modulus=80_000_000_000).young_modulus) is float


def test_validate_parameters_on_a_small_class() -> None:
    @dataclasses.dataclass(frozen=True)
    class Spring:
        stiffness: float = parameter(1.0, unit="N/m", doc="k", minimum=0.0, exclusive_minimum=True)
        kind: str = parameter("linear", doc="law", choices=("linear", "cubic"))
        count: int = parameter(1, doc="n", minimum=1)

        def __post_init__(self) -> None:
            validate_parameters(self, "spring")

    assert Spring(count=2.0).count == 2  # an integral float for an int
    with pytest.raises(ConfigError, match="spring.kind = 'cubc': must be one of 'linear', 'cubic'"):
        Spring(kind="cubc")
    with pytest.raises(ConfigError, match="spring.count = 1.5: must be an integer >= 1"):
        Spring(count=1.5)
    with pytest.raises(ConfigError, match="spring.stiffness = true"):
        Spring(stiffness=True)
    assert [f.type for f in fields_of(Spring)] == [float, str, int]


def test_schema_of_a_variant_class() -> None:
    """The schema of a table is derived from whatever class builds it."""
    Cavitating = dataclasses.make_dataclass(
        "Cavitating",
        [
            (
                "cavitation_floor",
                float,
                parameter(-1e5, unit="Pa", doc="lowest pore pressure", maximum=0.0),
            )
        ],
        bases=(PoreFluid,),
        frozen=True,
    )
    schema = build_schema({**CONSTRUCTORS, "fluid": Cavitating})
    field = schema["fluid"]["cavitation_floor"]
    assert isinstance(field, Field) and (field.unit, field.default) == ("Pa", -1e5)
    assert field.allowed() == "a finite number <= 0 [Pa]"
    with pytest.raises(ValueError, match=r"fluid.cavitation_floor = 1.0: must be <= 0 \[Pa\]"):
        Cavitating(cavitation_floor=1.0)


_NEW_KEYWORD = textwrap.dedent(
    """
    import dataclasses, warnings
    warnings.simplefilter("error")
    from poregrain.fluid import pore_fluid
    from poregrain.parameters import parameter

    # the one edit: a keyword with its metadata, in the fluid's parameter class
    Base = pore_fluid.PoreFluid
    pore_fluid.PoreFluid = dataclasses.make_dataclass(
        "PoreFluid",
        [("cavitation_floor", float,
          parameter(-1e5, unit="Pa", doc="lowest pore pressure (cavitation)", maximum=0.0))],
        bases=(Base,), frozen=True,
    )

    import tomllib
    from poregrain.config import load_config, schema_markdown, validate
    from poregrain.errors import ConfigError
    from poregrain.runner import pore_fluid as build_fluid

    assert "| `cavitation_floor` | float | `-1e5` | Pa | <= 0 |" in schema_markdown()
    config = load_config(overrides=["fluid.cavitation_floor=-2e5"])
    assert config.fluid.cavitation_floor == -2e5
    assert "cavitation_floor = -2e5" in config.to_toml()
    assert validate(tomllib.loads(config.to_toml())) == config
    assert config.to_dict()["fluid"]["cavitation_floor"] == -2e5  # recorded with a run
    assert build_fluid(config.fluid).cavitation_floor == -2e5  # reaches the object
    try:
        load_config(overrides=["fluid.cavitation_floor=1", "fluid.viscosity=-1"])
    except ConfigError as err:
        text = str(err)
    assert "2 problems" in text, text
    assert "fluid.cavitation_floor = 1 is out of range" in text and "<= 0 [Pa]" in text
    try:
        load_config(overrides=["fluid.cavitation_flor=-1"])
    except ConfigError as err:
        assert 'did you mean "fluid.cavitation_floor"' in str(err), err
    print("ok")
    """
)


def test_one_new_fluid_keyword_reaches_everything() -> None:
    """A keyword added to PoreFluid alone appears in the schema, docs, TOML, --set, errors
    and the built object (a fresh interpreter, so the schema is derived from the patched
    class at import, as it would be from an edited pore_fluid.py)."""
    done = subprocess.run(
        [sys.executable, "-c", _NEW_KEYWORD], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr


def test_old_form_checkpoint_configuration_matches_key_by_key() -> None:
    new = load_config(overrides=["fluid.top.kind=undrained"])
    old = {f"{s}.{k}": v for s, t in new.to_dict().items() for k, v in t.items() if k != "bottom"}
    del old["fluid.top"]
    old |= {"fluid.bottom": "drained", "fluid.top": "undrained"}
    old |= {f"fluid.{side}_{w}": 0.0 for side in ("bottom", "top") for w in
            ("pressure", "permeability", "thickness")}  # fmt: skip
    assert upgrade_flat(old)["fluid.top.kind"] == "undrained"
    assert "fluid.bottom_permeability" not in upgrade_flat(old)
    assert fingerprint_differences(old, new) == []
    changed = {**old, "fluid.top": "drained"}
    assert fingerprint_differences(changed, new) == [
        "fluid.top.kind: stored 'drained', requested 'undrained'",
        "fluid.top.pressure: stored 0.0, requested None",
    ]
