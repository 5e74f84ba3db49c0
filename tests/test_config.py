"""Tests of poregrain.config: schema, validation, layering, presets, docs, fuzzing."""

from __future__ import annotations

import math
import pickle
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from poregrain.config import (
    SCHEMA,
    Config,
    Section,
    describe_preset,
    list_presets,
    load_config,
    presets_markdown,
    schema_markdown,
    update_docs,
    validate,
)
from poregrain.errors import ConfigError

DOCS = Path(__file__).resolve().parents[1] / "docs" / "config.md"
TABLE1_NAMES = [f"D{i}" for i in range(1, 13)] + ["U13", "U14"]


# ----------------------------------------------------------------------------- defaults


def test_defaults_validate() -> None:
    config = validate({})
    assert isinstance(config, Config)
    assert list(config) == list(SCHEMA)
    for section, fields in SCHEMA.items():
        assert list(config[section]) == list(fields)
        for key, field in fields.items():
            assert config[section][key] == field.default
            expected = Section if field.type is dict else field.type  # a sub-table
            assert type(config[section][key]) is expected
    assert config["walls"]["normal_stress"] == 2.4e6
    assert config["fluid"]["permeability_prefactor"] == 4.6e-11
    assert config["layer"]["columns"] == 24 and config["layer"]["rows"] == 36
    assert load_config() == config


def test_every_field_has_doc_and_allowed_text() -> None:
    for fields in SCHEMA.values():
        for field in fields.values():
            assert field.doc and field.allowed()


def test_config_is_read_only_and_attribute_access() -> None:
    config = validate({"run": {"seed": 7}})
    assert config.run.seed == 7 and config["run"]["seed"] == 7
    with pytest.raises(TypeError):
        config["run"]["seed"] = 3  # type: ignore[index]
    with pytest.raises(AttributeError):
        config.run.seed = 3
    with pytest.raises(AttributeError):
        config.run = None  # type: ignore[misc]
    with pytest.raises(TypeError):
        Config({})
    # to_dict is a fresh copy: mutating it does not touch the Config
    d = config.to_dict()
    d["run"]["seed"] = 99
    assert config["run"]["seed"] == 7


def test_to_toml_round_trips_and_pickles() -> None:
    config = load_config(preset="U14", overrides=['layer.packing_cache="a \\"q\\" \\\\ b"'])
    text = config.to_toml()
    assert validate(tomllib.loads(text)) == config
    assert pickle.loads(pickle.dumps(config)) == config
    assert "8e10" in text and "normal_stress = 2.4e6" in text


def test_toml_file_round_trip(tmp_path: Path) -> None:
    config = load_config(preset="D12", overrides=["run.seed=11"])
    path = tmp_path / "resolved.toml"
    path.write_text(config.to_toml(), encoding="utf-8")
    assert load_config(path) == config


# ----------------------------------------------------------------------------- presets


def test_list_presets() -> None:
    presets = list_presets()
    protocols = ["cyclic-soil", "spring-slider", "stress-ramp", "velocity-steps"]
    assert list(presets) == ["demo", *TABLE1_NAMES, *protocols]
    assert all(text for text in presets.values())


@pytest.mark.parametrize("name", ["demo", *TABLE1_NAMES])
def test_every_preset_loads(name: str) -> None:
    config = load_config(preset=name)
    assert isinstance(config, Config)
    assert name in describe_preset(name) or name == "demo"
    assert validate(tomllib.loads(config.to_toml())) == config


def test_demo_preset() -> None:
    c = load_config(preset="demo")
    assert (c.layer.columns, c.layer.rows) == (24, 16)
    assert c.walls.normal_stress == 2.4e6 and c.walls.shear_velocity == 0.76
    assert c.fluid.bottom.to_dict() == c.fluid.top.to_dict() == {"kind": "drained", "pressure": 0.0}
    assert c.fluid.permeability_prefactor == 4.6e-16 and c.fluid.enabled
    assert c.run.duration == 0.01


# name: sigma_n [Pa], zeta [m], k0 printed [m²] (k_i for U), V_sh [m/s]
TABLE1 = {
    "D1": (24e6, 0.035, 1.97e-10, 0.76),
    "D2": (24e6, 0.035, 1.97e-10, 7.6),
    "D3": (24e6, 0.035, 1.97e-11, 0.76),
    "D4": (24e6, 0.035, 1.97e-11, 7.6),
    "D5": (24e6, 0.035, 1.97e-12, 0.76),
    "D6": (24e6, 0.035, 1.97e-12, 7.6),
    "D7": (24e6, 0.035, 1.97e-13, 0.76),
    "D8": (24e6, 0.035, 1.97e-13, 7.6),
    "D9": (24e6, 0.035, 1.97e-14, 0.76),
    "D10": (24e6, 0.035, 1.97e-14, 7.6),
    "D11": (2.4e6, 0.035, 1.97e-14, 0.76),
    "D12": (2.4e6, 0.018, 1.97e-14, 0.76),
    "U13": (2.4e6, 0.035, 1.97e-9, 0.76),
    "U14": (2.4e6, 0.035, 1.97e-9, 0.76),
}


@pytest.mark.parametrize("name", TABLE1_NAMES)
def test_table1_presets_match_paper(name: str) -> None:
    sigma_n, zeta, k0, v_sh = TABLE1[name]
    c = load_config(preset=name)
    assert c.walls.normal_stress == sigma_n
    assert c.walls.shear_velocity == v_sh
    assert c.layer.columns == 24
    assert c.layer.rows == {0.035: 70, 0.018: 36}[zeta]
    assert c.layer.diameter == 1e-3
    assert c.run.duration == 0.5
    # k0 = 4.2875 k_c, printed to 3 digits (Eq. 24 at porosity 0.2, footnote c)
    assert f"{4.2875 * c.fluid.permeability_prefactor:.3g}" == f"{k0:.3g}"
    expected_bc = "drained" if name.startswith("D") else "undrained"
    assert c.fluid.bottom.kind == c.fluid.top.kind == expected_bc
    assert c.fluid.enabled
    assert c.layer.preparation == ("loose" if name == "U14" else "dense")


def test_unknown_preset_suggests() -> None:
    with pytest.raises(ConfigError, match='did you mean "D3"'):
        load_config(preset="D33")
    assert load_config(preset="d3") == load_config(preset="D3")  # case-insensitive
    with pytest.raises(ConfigError):
        describe_preset("nope")


def test_describe_preset_lists_changes() -> None:
    text = describe_preset("U14")
    assert text.splitlines()[0] == list_presets()["U14"]
    assert 'preparation = "loose"' in text and '[fluid.bottom]\nkind = "undrained"' in text


# ----------------------------------------------------------------------------- layering


def test_layers_compose(tmp_path: Path) -> None:
    path = tmp_path / "case.toml"
    path.write_text(
        'description = "mine"\n[run]\nseed = 5\nduration = 0.2\n[walls]\nshear_velocity = 7.6\n',
        encoding="utf-8",
    )
    c = load_config(path, preset="D11", overrides=["run.duration=0.05"])
    assert c.run.seed == 5  # file
    assert c.walls.shear_velocity == 7.6  # file over preset
    assert c.walls.normal_stress == 2.4e6  # preset
    assert c.run.duration == 0.05  # override over file
    assert c.grains.friction == 0.5  # default


@pytest.mark.parametrize(
    ("override", "section", "key", "expected", "kind"),
    [
        ("walls.normal_stress=5e6", "walls", "normal_stress", 5e6, float),
        ("walls.normal_stress=5000000", "walls", "normal_stress", 5e6, float),
        ("run.seed=42", "run", "seed", 42, int),
        ("run.parallel=true", "run", "parallel", True, bool),
        ("layer.preparation=loose", "layer", "preparation", "loose", str),
        ('layer.preparation="loose"', "layer", "preparation", "loose", str),
        (" fluid.bottom.kind = undrained ", "fluid", "bottom", {"kind": "undrained"}, type(None)),
        ("layer.packing_cache=/tmp/cache dir", "layer", "packing_cache", "/tmp/cache dir", str),
        ("gravity.y=-9.81", "gravity", "y", -9.81, float),
        ("layer.packing_cache=", "layer", "packing_cache", "", str),
    ],
)
def test_overrides_are_typed(override: str, section: str, key: str, expected: Any, kind: type):
    value = load_config(overrides=[override])[section][key]
    if isinstance(expected, dict):  # a sub-table
        value, expected, kind = value.to_dict(), expected, dict
    assert value == expected and type(value) is kind


def test_later_override_wins() -> None:
    c = load_config(overrides=["run.seed=1", "run.seed=2"])
    assert c.run.seed == 2


@pytest.mark.parametrize(
    ("override", "fragment"),
    [
        ("run.seed=3.0", "run.seed = 3.0"),
        ("run.seed=3.5", "expected an integer"),
        ("run.parallel=1", "expected a boolean"),
        ("run.parallel=yes", 'run.parallel = "yes"'),
        ("walls.normal_stress=abc", 'walls.normal_stress = "abc"'),
        ("walls.normal_stress=true", "bool, expected a number"),
        ("fluid.viscosity=nan", "not finite"),
        ("fluid.viscosity=inf", "not finite"),
        ("walls.normal_stres=1", 'did you mean "walls.normal_stress"'),
        ("walls.normal_stress", "section.key=value"),
        ("walls=3", "section.key=value"),
        ("=3", "section.key=value"),
        ("layer.rows=[1, 2]", "expected an integer"),
    ],
)
def test_bad_overrides(override: str, fragment: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_config(overrides=[override])
    assert fragment in str(info.value)


def test_override_cannot_inject_keys() -> None:
    # a newline in a --set value must not smuggle in another TOML key
    with pytest.raises(ConfigError, match="wrong type"):
        load_config(overrides=["walls.normal_stress=1\nrun.seed = 5"])


def test_file_errors(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[run\nseed = 1\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(bad)
    typo = tmp_path / "typo.toml"
    typo.write_text("[walls]\nnormal_stres = 1.0\n", encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_config(typo)
    assert 'did you mean "walls.normal_stress"' in str(info.value)
    assert "typo.toml" in str(info.value)  # names the source


# ----------------------------------------------------------------------------- errors


def test_unknown_key_suggestion() -> None:
    with pytest.raises(ConfigError) as info:
        validate({"walls": {"normal_stres": 1.0}})
    assert (
        str(info.value) == 'unknown key "walls.normal_stres"; did you mean "walls.normal_stress"?'
    )
    assert info.value.key == "walls.normal_stres"


@pytest.mark.parametrize(
    ("data", "suggestion"),
    [
        ({"wals": {}}, '"walls"'),
        ({"normal_stress": 1.0}, '"walls.normal_stress"'),  # key at top level
        ({"run": {"normal_stress": 1.0}}, '"walls.normal_stress"'),  # wrong section
        ({"fluid": {"viscosty": 1.0}}, '"fluid.viscosity"'),
    ],
)
def test_unknown_suggestions(data: dict[str, Any], suggestion: str) -> None:
    with pytest.raises(ConfigError, match=f"did you mean {suggestion}"):
        validate(data)


def test_unknown_without_suggestion_lists_allowed() -> None:
    with pytest.raises(ConfigError) as info:
        validate({"walls": {"zzzz": 1.0}})
    assert "normal_stress, shear_velocity, wall_mass" in str(info.value)


def _bad_values() -> list[tuple[str, str, Any]]:
    """One out-of-range value for every bounded field and one bad choice per choice field."""
    cases = []
    for section, fields in SCHEMA.items():
        for key, f in fields.items():
            if f.choices:
                cases.append((section, key, "nonsense"))
            if f.minimum is not None:
                cases.append((section, key, f.type(f.minimum - 1)))
                if f.exclusive_minimum and f.minimum != f.off:  # the off value is allowed
                    cases.append((section, key, f.type(f.minimum)))
            if f.maximum is not None:
                cases.append((section, key, f.type(f.maximum + 1)))
                if f.exclusive_maximum and f.maximum != f.off:  # the off value is allowed
                    cases.append((section, key, f.type(f.maximum)))
    return cases


@pytest.mark.parametrize(("section", "key", "value"), _bad_values())
def test_range_errors_name_key_value_allowed(section: str, key: str, value: Any) -> None:
    with pytest.raises(ConfigError) as info:
        validate({section: {key: value}})
    err = info.value
    text = str(err)
    full = f"{section}.{key}"
    assert err.key == full and err.value == value
    assert full in text
    shown = f'"{value}"' if isinstance(value, str) else None
    assert (shown or repr(value)) in text or str(value) in text
    assert "allowed" in text and err.allowed == SCHEMA[section][key].allowed()
    assert err.allowed in text


@pytest.mark.parametrize(
    ("section", "key", "value"),
    [
        ("walls", "normal_stress", "2.4e6"),  # string for a float
        ("walls", "normal_stress", True),  # bool for a float
        ("layer", "rows", 36.0),  # float for an int
        ("layer", "rows", True),  # bool for an int
        ("run", "parallel", 0),  # int for a bool
        ("run", "progress", "true"),  # string for a bool
        ("layer", "preparation", 1),  # int for a string
        ("fluid", "viscosity", None),
        ("fluid", "viscosity", [1e-3]),
        ("fluid", "viscosity", {"value": 1e-3}),
        ("fluid", "viscosity", float("nan")),
        ("fluid", "viscosity", float("inf")),
        ("walls", "shear_velocity", float("-inf")),
        ("run", "seed", 2**64),
        ("run", "seed", -1),
        ("layer", "packing_cache", "a\x00b"),
        ("layer", "packing_cache", "\ud800"),
    ],
)
def test_type_errors(section: str, key: str, value: Any) -> None:
    with pytest.raises(ConfigError) as info:
        validate({section: {key: value}})
    assert info.value.key == f"{section}.{key}"
    assert f"{section}.{key}" in str(info.value) and "allowed" in str(info.value)


def test_int_for_float_and_numpy_scalars_are_accepted() -> None:
    c = validate(
        {
            "walls": {"normal_stress": 5_000_000, "shear_velocity": np.float64(7.6)},
            "run": {"seed": np.int64(3), "parallel": np.bool_(True)},
        }
    )
    assert c.walls.normal_stress == 5e6 and type(c.walls.normal_stress) is float
    assert type(c.walls.shear_velocity) is float
    assert c.run.seed == 3 and type(c.run.seed) is int
    assert c.run.parallel is True


def test_choice_error_suggests() -> None:
    with pytest.raises(ConfigError, match='did you mean "loose"'):
        validate({"layer": {"preparation": "Loose"}})
    with pytest.raises(ConfigError, match='did you mean "partially_drained"'):
        validate({"fluid": {"top": {"kind": "partialy_drained"}}})
    with pytest.raises(
        ConfigError, match='fluid.bottom.kind = "undrianed".*did you mean "undrained"'
    ):
        load_config(overrides=["fluid.bottom.kind=undrianed"])


@pytest.mark.parametrize("side", ["bottom", "top"])
def test_partially_drained_needs_permeability_and_thickness(side: str) -> None:
    with pytest.raises(ConfigError) as info:
        validate({"fluid": {side: {"kind": "partially_drained"}}})
    text = str(info.value)
    assert "2 problems" in text
    assert f"fluid.{side}.permeability is required" in text
    assert f"fluid.{side}.thickness is required" in text and "[m]" in text
    table = {"kind": "partially_drained", "permeability": 1e-15, "thickness": 1e-3}
    ok = validate({"fluid": {side: table}})
    assert ok.fluid[side].to_dict() == {**table, "pressure": 0.0}
    with pytest.raises(ConfigError, match=rf"fluid.{side}.thickness = -1.0 is out of range"):
        validate({"fluid": {side: {**table, "thickness": -1.0}}})


def test_subtable_keys_belong_to_their_kind() -> None:
    with pytest.raises(
        ConfigError, match='fluid.top.permeability is not a key of kind = "drained"'
    ):
        validate({"fluid": {"top": {"permeability": 1e-15}}})
    with pytest.raises(ConfigError, match='did you mean "fluid.top.thickness"'):
        validate({"fluid": {"top": {"thicknes": 1e-3}}})
    with pytest.raises(ConfigError, match="must be a table"):
        validate({"fluid": {"top": 3}})
    with pytest.raises(ConfigError, match="fluid.top.kind"):
        load_config(overrides=["fluid.top.knd=drained"])
    with pytest.raises(ConfigError, match="unknown key"):
        load_config(overrides=["fluid.viscosity.kind=drained"])


def test_subtable_layers_merge_and_a_new_kind_starts_afresh(tmp_path: Path) -> None:
    path = tmp_path / "case.toml"
    path.write_text(
        '[fluid.top]\nkind = "partially_drained"\npermeability = 1e-16\nthickness = 1e-3\n',
        encoding="utf-8",
    )
    c = load_config(path, overrides=["fluid.top.pressure=1e5"])  # merges into the file's
    assert c.fluid.top.to_dict() == {
        "kind": "partially_drained",
        "permeability": 1e-16,
        "thickness": 1e-3,
        "pressure": 1e5,
    }
    c = load_config(path, overrides=["fluid.top.kind=undrained"])  # drops the old keys
    assert c.fluid.top.to_dict() == {"kind": "undrained"}
    assert validate(tomllib.loads(c.to_toml())) == c


def test_old_flat_boundary_keys_still_read_with_a_warning(tmp_path: Path) -> None:
    old = {"top": "partial", "top_permeability": 1e-16, "top_thickness": 1e-3}
    with pytest.deprecated_call(match=r'\[fluid.top\] kind = "partially_drained"'):
        c = validate({"fluid": {**old, "bottom": "undrained", "bottom_pressure": 0.0}})
    assert c.fluid.top.to_dict() == {
        "kind": "partially_drained",
        "permeability": 1e-16,
        "thickness": 1e-3,
        "pressure": 0.0,
    }
    assert c.fluid.bottom.to_dict() == {"kind": "undrained"}
    with pytest.deprecated_call(match="--set fluid.bottom.kind=undrained"):
        c = load_config(overrides=["fluid.bottom=undrained"])
    assert c.fluid.bottom.kind == "undrained"
    # an old run folder's config.toml (every flat key) reads back as the new form
    text = '[fluid]\nbottom = "drained"\ntop = "drained"\n' + "".join(
        f"{side}_{what} = 0.0\n"
        for side in ("bottom", "top")
        for what in ("pressure", "permeability", "thickness")
    )
    path = tmp_path / "config.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.deprecated_call():
        assert load_config(path) == validate({})
    with (
        pytest.deprecated_call(),
        pytest.raises(ConfigError, match="fluid.top.permeability is req"),
    ):
        validate({"fluid": {"top": "partial"}})
    with pytest.deprecated_call(), pytest.raises(ConfigError, match='did you mean "drained"'):
        validate({"fluid": {"top": "draned"}})


def test_cross_checks() -> None:
    with pytest.raises(ConfigError, match="fluid.permeability_floor = 1e-12: must be <="):
        validate({"fluid": {"permeability_floor": 1e-12, "permeability_cap": 1e-14}})
    validate({"fluid": {"permeability_floor": 1e-16, "permeability_cap": 1e-10}})
    validate({"fluid": {"permeability_floor": 1e-12}})  # cap off
    with pytest.raises(ConfigError, match="run.dt"):
        validate({"run": {"dt": 1.0, "duration": 0.5}})
    # checks see the merged layers: a later layer can fix an earlier one
    c = load_config(
        overrides=[
            "fluid.top.kind=partially_drained",
            "fluid.top.permeability=1e-16",
            "fluid.top.thickness=1e-3",
        ]
    )
    assert c.fluid.top.kind == "partially_drained"


def test_all_problems_reported_at_once() -> None:
    with pytest.raises(ConfigError) as info:
        validate({"walls": {"normal_stress": -1.0, "shear_velocity": "fast"}, "rnu": {}})
    text = str(info.value)
    assert "3 problems" in text
    assert "walls.normal_stress" in text and "walls.shear_velocity" in text and '"run"' in text


def test_non_mapping_inputs() -> None:
    for data in (None, 3, "run", [1, 2], {"run": 3}, {"run": [1]}, {1: {}}, {"run": {2: 1}}):
        with pytest.raises(ConfigError):
            validate(data)  # type: ignore[arg-type]


def test_errors_pickle() -> None:
    with pytest.raises(ConfigError) as info:
        validate({"walls": {"normal_stress": -1.0}})
    again = pickle.loads(pickle.dumps(info.value))
    assert str(again) == str(info.value) and again.key == "walls.normal_stress"


# ----------------------------------------------------------------------------- docs


def test_docs_are_up_to_date() -> None:
    text = DOCS.read_text(encoding="utf-8")
    hint = "docs/config.md is stale: run `.venv/bin/python -m poregrain.config docs/config.md`"
    assert schema_markdown() in text, hint
    assert presets_markdown() in text, hint


def test_update_docs_is_idempotent(tmp_path: Path) -> None:
    copy = tmp_path / "config.md"
    copy.write_text(DOCS.read_text(encoding="utf-8"), encoding="utf-8")
    update_docs(copy)
    assert update_docs(copy) is False


def test_schema_markdown_lists_every_key() -> None:
    text = schema_markdown()
    for section, fields in SCHEMA.items():
        assert f"`[{section}]`" in text
        for key in fields:
            assert f"| `{key}` |" in text
    assert "| key | type | default | unit | allowed | doc |" in text


# ----------------------------------------------------------------------------- fuzzing

_KEYS = [(s, k) for s, fields in SCHEMA.items() for k in fields]

_scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, 0.0, -0.0, 1e308, -1e308, 5e-324, 2**63, 2**63 - 1, -(2**63)]),
    st.text(max_size=20),
    st.sampled_from(["dense", "loose", "drained", "partial", "natural", "true", "1e-3"]),
    st.binary(max_size=5),
    st.builds(np.float64, st.floats()),
    st.builds(np.int64, st.integers(-(2**63), 2**63 - 1)),
)
_values = st.recursive(
    _scalars,
    lambda children: st.one_of(
        st.lists(children, max_size=3), st.dictionaries(st.text(max_size=8), children, max_size=3)
    ),
    max_leaves=8,
)
_section_names = st.one_of(st.sampled_from(list(SCHEMA)), st.text(max_size=10))
_field_names = st.one_of(st.sampled_from([k for _, k in _KEYS]), st.text(max_size=10))


_SUBTABLES = {
    "drained": {"pressure": st.floats(-1e9, 1e9)},
    "undrained": {},
    "partially_drained": {
        "permeability": st.floats(1e-20, 1e-6),
        "thickness": st.floats(1e-6, 1.0),
        "pressure": st.floats(-1e9, 1e9),
    },
}


@st.composite
def _valid_subtable(draw: st.DrawFn) -> dict[str, Any]:
    kind = draw(st.sampled_from(list(_SUBTABLES)))
    table: dict[str, Any] = {"kind": kind}
    for key, values in _SUBTABLES[kind].items():
        if key != "pressure" or draw(st.booleans()):
            table[key] = draw(values)
    return table


def _valid_value(section: str, key: str) -> st.SearchStrategy[Any]:
    f = SCHEMA[section][key]
    if f.type is dict:
        return _valid_subtable()
    if f.type is bool:
        return st.booleans()
    if f.type is list:  # e.g. loading.segments: [[duration > 0, V], ...]
        pair = st.tuples(st.floats(1e-6, 1.0), st.floats(-10.0, 10.0)).map(list)
        return st.lists(pair, min_size=1, max_size=4)
    if f.type is str:
        # valid text: no NUL and no unpaired surrogates (TOML cannot hold them)
        text = st.text(
            st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=20
        )
        return st.sampled_from(f.choices) if f.choices else text
    if f.type is int:
        return st.integers(min_value=int(f.minimum or 0), max_value=2**63 - 1)
    lo = -1e300 if f.minimum is None else f.minimum
    hi = 1e300 if f.maximum is None else f.maximum
    return st.floats(
        min_value=lo,
        max_value=hi,
        exclude_min=f.exclusive_minimum,
        exclude_max=f.exclusive_maximum,
        allow_nan=False,
    )


@st.composite
def _schema_shaped(draw: st.DrawFn) -> dict[str, Any]:
    """A config shaped like the schema, each value valid, malformed or absent."""
    data: dict[str, Any] = {}
    for section, key in draw(st.lists(st.sampled_from(_KEYS), max_size=12, unique=True)):
        value = draw(st.one_of(_valid_value(section, key), _values))
        data.setdefault(section, {})[key] = value
    if draw(st.booleans()):
        data.setdefault(draw(_section_names), {})
        target = data[next(iter(data))]
        if isinstance(target, dict):
            target[draw(_field_names)] = draw(_values)
    return data


@st.composite
def _valid_config(draw: st.DrawFn) -> dict[str, Any]:
    data: dict[str, Any] = {}
    for section, key in draw(st.lists(st.sampled_from(_KEYS), max_size=20, unique=True)):
        data.setdefault(section, {})[key] = draw(_valid_value(section, key))
    fluid = data.get("fluid", {})
    if fluid.get("permeability_floor", 0) > 0 and fluid.get("permeability_cap", 0) > 0:
        fluid["permeability_cap"] = max(fluid["permeability_cap"], fluid["permeability_floor"])
    if fluid.get("grain_force") == "adjoint":  # the adjoint of the Eq. 15 divergence only
        fluid["forcing"] = "velocity_divergence"
    run = data.get("run", {})
    if run.get("dt", 0.0) > run.get("duration", 0.02):
        run["dt"] = 0.0
    start, end = run.get("snapshot_burst_start", 0.0), run.get("snapshot_burst_end", 0.0)
    if end > start and (end - start) / run.get("snapshot_burst_interval", 1e-4) > 1e4:
        run["snapshot_burst_interval"] = (end - start) / 5e3  # within the 10000 allowed
    loading = data.get("loading", {})
    kind = loading.get("kind", "velocity")
    if kind != "velocity":  # the kind's own requirements (walls/loading.py)
        loading.update(_LOADING_VALID[kind])
    if kind == "stress":  # the imposed stress within what the layer carries (2 σ_n)
        walls = data.setdefault("walls", {})
        walls["normal_stress"] = max(walls.get("normal_stress", 2.4e6), loading["stress"])
    return data


#: a valid table for every loading kind besides "velocity"
_LOADING_VALID = {
    "velocity_steps": {"segments": [[0.01, 0.3], [0.01, 1.0]]},
    "spring_slider": {"stiffness": 1e8, "load_velocity": 0.1},
    "stress": {"stress": 1e5, "stress_rate": 0.0},
    "cyclic": {"amplitude": 1e-3, "frequency": 10.0, "normal_amplitude": 0.0},
}


def _assert_config_or_error(data: Any) -> Config | None:
    try:
        config = validate(data)
    except ConfigError as err:
        assert str(err).strip()
        assert err.key is None or isinstance(err.key, str)
        return None
    assert isinstance(config, Config)
    for section, fields in SCHEMA.items():
        for key, field in fields.items():
            value = config[section][key]
            if field.type is dict:
                assert isinstance(value, Section) and value.kind in _SUBTABLES
                continue
            assert type(value) is field.type
            if field.type is float:
                assert math.isfinite(value)
    return config


_fuzz = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
_old_form = pytest.mark.filterwarnings("ignore::poregrain.config.ConfigDeprecationWarning")


@_old_form
@_fuzz
@given(st.dictionaries(_section_names, _values, max_size=4))
def test_fuzz_random_nested_dicts(data: dict[str, Any]) -> None:
    _assert_config_or_error(data)


@_old_form
@_fuzz
@given(_values)
def test_fuzz_any_value(data: Any) -> None:
    _assert_config_or_error(data)


@_old_form
@_fuzz
@given(_schema_shaped())
def test_fuzz_schema_shaped(data: dict[str, Any]) -> None:
    config = _assert_config_or_error(data)
    if config is not None:
        assert validate(tomllib.loads(config.to_toml())) == config


@_old_form
@_fuzz
@given(_valid_config())
def test_fuzz_valid_configs_validate_and_round_trip(data: dict[str, Any]) -> None:
    config = validate(data)
    assert validate(tomllib.loads(config.to_toml())) == config
    assert validate(config.to_dict()) == config
    for section, entries in data.items():
        for key, value in entries.items():
            if isinstance(value, dict):  # a sub-table: its defaults filled in
                assert config[section][key].items() >= value.items()
            else:
                assert config[section][key] == value


@_old_form
@_fuzz
@given(
    st.lists(
        st.one_of(
            st.text(max_size=40),
            st.builds(
                lambda k, v: f"{k[0]}.{k[1]}={v}", st.sampled_from(_KEYS), st.text(max_size=20)
            ),
        ),
        max_size=4,
    )
)
def test_fuzz_overrides(overrides: list[str]) -> None:
    try:
        config = load_config(overrides=overrides)
    except ConfigError as err:
        assert str(err).strip()
    else:
        assert validate(tomllib.loads(config.to_toml())) == config
