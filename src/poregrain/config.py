"""Run configuration: a typed, validated TOML schema, presets and ``--set`` overrides.

A configuration has six sections (``run``, ``layer``, ``grains``, ``walls``, ``fluid``,
``gravity``); every field has a type, a default, an SI unit, an allowed range or set of
choices, and a one-line doc (:data:`SCHEMA`, rendered by :func:`schema_markdown` into
``docs/config.md``). The configuration is the CLI's input only: ``poregrain run`` turns a
validated :class:`Config` into the same constructor keywords a Python user passes to
``HertzMindlin``, ``ShearWalls``, ``PoreFluid``, ... (style rule 7), and records
``config.to_dict()`` next to the outputs.

Layers, later ones winning (:func:`load_config`)::

    schema defaults  <-  preset file  <-  user TOML file  <-  --set section.key=value

Every layer is checked before any work starts; a problem raises
:class:`~poregrain.errors.ConfigError` naming the key, the value and what is allowed, and an
unknown key gets a suggestion. Types are strict: a string or a bool is never a number, a
float is never an integer (an integer is accepted for a float field), and NaN/inf are
rejected everywhere.

Example:
    >>> config = load_config(preset="demo", overrides=["walls.normal_stress=5e6"])
    >>> config["walls"]["normal_stress"], config["layer"]["rows"]
    (5000000.0, 16)
    >>> validate(tomllib.loads(config.to_toml())) == config
    True
    >>> try:
    ...     validate({"walls": {"normal_stres": 1.0}})
    ... except ConfigError as err:
    ...     print(err)
    unknown key "walls.normal_stres"; did you mean "walls.normal_stress"?
"""

from __future__ import annotations

import difflib
import math
import re
import tomllib
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from poregrain.errors import ConfigError

__all__ = [
    "SCHEMA",
    "Config",
    "Field",
    "Section",
    "describe_preset",
    "list_presets",
    "load_config",
    "presets_markdown",
    "schema_markdown",
    "validate",
]

#: Largest integer a TOML file can hold (64-bit signed), so every Config round-trips.
_INT_MAX = 2**63 - 1


# ----------------------------------------------------------------------------- schema types


@dataclass(frozen=True)
class Field:
    """One configuration field.

    Args:
        name: key inside its section, e.g. ``"normal_stress"``.
        type: ``float``, ``int``, ``bool`` or ``str``.
        default: value when no layer sets it (must itself be valid).
        doc: one-line description.
        unit: SI unit, e.g. ``"Pa"`` (``""`` for dimensionless).
        minimum: lower bound, or None.
        maximum: upper bound, or None.
        exclusive_minimum: the lower bound itself is not allowed.
        exclusive_maximum: the upper bound itself is not allowed.
        choices: the allowed strings of a ``str`` field, or None for free text.
        note: what a special value means, e.g. ``"0 = automatic"`` (shown with the range).
    """

    name: str
    type: type
    default: Any
    doc: str
    unit: str = ""
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: bool = False
    exclusive_maximum: bool = False
    choices: tuple[str, ...] | None = None
    note: str = ""

    def allowed(self) -> str:
        """What this field accepts, in words, e.g. ``'a number > 0 [Pa]'``."""
        if self.type is bool:
            return "true or false"
        if self.type is str:
            if self.choices is not None:
                return "one of " + ", ".join(f'"{c}"' for c in self.choices)
            text = "a string"
        else:
            text = "an integer" if self.type is int else "a finite number"
            bounds = self._bounds()
            if bounds:
                text += " " + bounds
        if self.unit:
            text += f" [{self.unit}]"
        if self.note:
            text += f" ({self.note})"
        return text

    def _bounds(self) -> str:
        low = high = ""
        if self.minimum is not None:
            low = _number(self.minimum)
        if self.maximum is not None:
            high = _number(self.maximum)
        if low and high:
            lop = "<" if self.exclusive_minimum else "<="
            hop = "<" if self.exclusive_maximum else "<="
            return f"{low} {lop} x {hop} {high}"
        if low:
            return (">" if self.exclusive_minimum else ">=") + f" {low}"
        if high:
            return ("<" if self.exclusive_maximum else "<=") + f" {high}"
        return ""

    def check(self, value: Any) -> Any:
        """Return ``value`` converted to this field's Python type, or raise ``_Problem``."""
        if self.type is bool:
            if isinstance(value, bool | np.bool_):
                return bool(value)
            raise _Problem("has the wrong type", f"{_type_name(value)}, expected a boolean")
        if self.type is str:
            return self._check_str(value)
        if isinstance(value, bool | np.bool_):
            raise _Problem("has the wrong type", "bool, expected a number")
        if self.type is int:
            if not isinstance(value, int | np.integer):
                hint = ", expected an integer"
                if isinstance(value, float | np.floating) and math.isfinite(value):
                    if float(value).is_integer():
                        hint += f" (write {int(value)} without a decimal point)"
                raise _Problem("has the wrong type", _type_name(value) + hint)
            number: float | int = int(value)
            if not -_INT_MAX - 1 <= number <= _INT_MAX:
                raise _Problem("is too large", "does not fit a 64-bit integer")
        else:
            if isinstance(value, int | np.integer):
                try:
                    number = float(int(value))
                except OverflowError:
                    raise _Problem("is too large", "does not fit a float") from None
            elif isinstance(value, float | np.floating):
                number = float(value)
            else:
                raise _Problem("has the wrong type", f"{_type_name(value)}, expected a number")
            if not math.isfinite(number):
                raise _Problem("is not finite")
        if not self._in_range(number):
            raise _Problem("is out of range")
        return number

    def _check_str(self, value: Any) -> str:
        if not isinstance(value, str):
            raise _Problem("has the wrong type", f"{_type_name(value)}, expected a string")
        if "\x00" in value or any("\ud800" <= c <= "\udfff" for c in value):
            raise _Problem("is not valid text", "contains NUL or an unpaired surrogate")
        if self.choices is not None and value not in self.choices:
            close = difflib.get_close_matches(value, self.choices, n=1, cutoff=0.5)
            folded = [c for c in self.choices if c.lower() == value.strip().lower()]
            hint = folded or close
            raise _Problem("is not a valid choice", f'did you mean "{hint[0]}"?' if hint else "")
        return value

    def _in_range(self, x: float) -> bool:
        if self.minimum is not None:
            if x < self.minimum or (self.exclusive_minimum and x == self.minimum):
                return False
        if self.maximum is not None:
            if x > self.maximum or (self.exclusive_maximum and x == self.maximum):
                return False
        return True


@dataclass(frozen=True)
class _SectionSchema:
    name: str
    doc: str
    fields: tuple[Field, ...]

    def field(self, key: str) -> Field | None:
        for f in self.fields:
            if f.name == key:
                return f
        return None


class _Problem(Exception):
    """Internal: a field-level failure, turned into a ConfigError with key and value."""

    def __init__(self, what: str, detail: str = "") -> None:
        super().__init__(what)
        self.what = what
        self.detail = detail


def _f(name: str, default: float, doc: str, unit: str = "", **kw: Any) -> Field:
    return Field(name, float, float(default), doc, unit, **kw)


def _positive(name: str, default: float, doc: str, unit: str = "", **kw: Any) -> Field:
    return _f(name, default, doc, unit, minimum=0.0, exclusive_minimum=True, **kw)


def _nonneg(name: str, default: float, doc: str, unit: str = "", **kw: Any) -> Field:
    return _f(name, default, doc, unit, minimum=0.0, **kw)


_BOUNDARY = ("drained", "undrained", "partial")

_SECTIONS: tuple[_SectionSchema, ...] = (
    _SectionSchema(
        "run",
        "Clock, stop criteria, scheduling of outputs and checkpoints.",
        (
            _positive("duration", 0.02, "simulated shear time (stop time)", "s"),
            Field("seed", int, 1, "random seed of the packing", minimum=0),
            _nonneg("dt", 0.0, "time step", "s", note="0 = automatic from the contact stiffness"),
            _f(
                "dt_safety",
                0.1,
                "fraction of the critical contact time step used when dt = 0",
                minimum=0.0,
                exclusive_minimum=True,
                maximum=0.3,
            ),
            Field(
                "parallel",
                bool,
                False,
                "use all cores (one parallel region per chunk of steps; results depend on "
                "the thread count, not on timing)",
            ),
            _nonneg(
                "wall_time_limit",
                0.0,
                "stop (with a checkpoint) after this much wall time",
                "s",
                note="0 = none",
            ),
            _positive("checkpoint_interval", 300.0, "wall time between checkpoints", "s"),
            _positive(
                "output_interval",
                1e-5,
                "simulated time between scalar outputs (Φ̄, P̄, P extrema, μ_a; fine enough "
                "for the rate windows of the drained analysis, docs/physics.md)",
                "s",
            ),
            _positive("snapshot_interval", 5e-3, "simulated time between field snapshots", "s"),
            _f(
                "steady_from",
                0.5,
                "start of the steady-state window for averages, as a fraction of duration",
                minimum=0.0,
                maximum=1.0,
                exclusive_maximum=True,
            ),
            Field("progress", bool, True, "show a progress bar"),
        ),
    ),
    _SectionSchema(
        "layer",
        "Size and preparation of the granular layer.",
        (
            Field("columns", int, 24, "layer width in mean grain diameters", minimum=3),
            Field("rows", int, 36, "layer height in mean grain diameters (about 2ζ/d)", minimum=1),
            _positive("diameter", 1e-3, "mean grain diameter d", "m"),
            Field(
                "preparation",
                str,
                "dense",
                "initial packing: compacted (dense) or with "
                "grains without contacts removed (loose, U14)",
                choices=("dense", "loose"),
            ),
            _nonneg(
                "preparation_friction",
                0.1,
                "grain friction during compaction (0.1 gives 2D porosity 0.174 for the "
                "24x70 layer at 2.4 MPa; the paper reports 0.1719)",
            ),
            Field(
                "rattler_contacts",
                int,
                3,
                "loose preparation: free grains with fewer contacts are removed, repeatedly "
                "(3: the 2D stability count of a nearly frictionless disc, gives 0.238 for the "
                "24x70 layer at 2.4 MPa, the paper 0.2385; 1: only grains without contacts, "
                "the paper's literal rule, gives 0.184)",
                minimum=1,
            ),
            Field(
                "packing_cache",
                str,
                "",
                "directory of cached packings",
                note='"" = default cache directory',
            ),
        ),
    ),
    _SectionSchema(
        "grains",
        "Hertz–Mindlin contact law and grain material (Eqs. 4–7).",
        (
            _positive("young_modulus", 8e10, "Young's modulus E", "Pa"),
            _f(
                "poisson_ratio",
                0.25,
                "Poisson ratio ν",
                minimum=-1.0,
                maximum=0.5,
                exclusive_minimum=True,
                exclusive_maximum=True,
            ),
            _nonneg("friction", 0.5, "Coulomb friction coefficient μ"),
            _nonneg("damping", 0.8, "normal damping γ of Eq. 4 (units set by damping_mode)"),
            Field(
                "damping_mode",
                str,
                "natural",
                'γ in units of √(k_n/m) ("natural") or in 1/s ("literal")',
                choices=("natural", "literal"),
            ),
            _positive("density", 2640.0, "grain density ρ_s", "kg/m³"),
            Field(
                "tangential_stiffness",
                str,
                "paper",
                'Eq. 7 as printed, k_s/k_n = 2.57 ("paper"), or Mindlin\'s 8G*a, 1.29 ("mindlin")',
                choices=("paper", "mindlin"),
            ),
        ),
    ),
    _SectionSchema(
        "walls",
        "Rough shear walls: bottom fixed, top under σ_n moving at V_sh.",
        (
            _nonneg("normal_stress", 2.4e6, "normal stress σ_n on the top wall", "Pa"),
            _f("shear_velocity", 0.76, "shear velocity V_sh of the top wall along +x", "m/s"),
            _nonneg("wall_mass", 0.0, "top wall mass", "kg", note="0 = mass of its grains"),
        ),
    ),
    _SectionSchema(
        "fluid",
        "Pore fluid: Eq. 15 on a grid, Carman–Kozeny permeability (Eq. 24), boundaries.",
        (
            Field("enabled", bool, True, "couple a pore fluid (false = dry grains)"),
            _positive("compressibility", 4.5e-10, "fluid compressibility β", "1/Pa"),
            _positive("viscosity", 1e-3, "dynamic viscosity η", "Pa s"),
            _positive("density", 1000.0, "fluid density ρ_f", "kg/m³"),
            _positive(
                "permeability_prefactor",
                4.6e-11,
                "Carman–Kozeny prefactor k_c (k = 4.2875 k_c at Φ = 0.2)",
                "m²",
            ),
            _f("grid_spacing", 2.0, "fluid grid spacing", "mean diameters", minimum=1.0),
            Field(
                "forcing",
                str,
                "velocity_divergence",
                "source term: ∇·u_s (Eq. 15, conserves fluid mass) or ∂Φ/∂t/(1−Φ) (Eq. 18)",
                choices=("porosity_rate", "velocity_divergence"),
            ),
            Field(
                "mode",
                str,
                "coupled",
                "two-way coupling, or pressure from the grains only",
                choices=("coupled", "prescribed"),
            ),
            Field(
                "substeps",
                int,
                1,
                "solve the fluid every k grain steps (1 = every step, the paper's scheme and "
                "the default the convergence study supports; k > 1 extrapolates the forces "
                "between solves and shifted mean mu_a by +0.014 +- 0.005 at k = 5 on D12: "
                "docs/physics.md)",
                minimum=0,
                note="0 = automatic from the fluid's stiffness and dt, at most 8",
            ),
            Field("bottom", str, "drained", "bottom boundary condition", choices=_BOUNDARY),
            Field("top", str, "drained", "top boundary condition", choices=_BOUNDARY),
            _f("bottom_pressure", 0.0, "reservoir pressure below the bottom wall", "Pa"),
            _f("top_pressure", 0.0, "reservoir pressure above the top wall", "Pa"),
            _nonneg(
                "bottom_permeability",
                0.0,
                "boundary permeability k_b of a partial bottom",
                "m²",
                note='> 0 required when bottom = "partial"',
            ),
            _nonneg(
                "top_permeability",
                0.0,
                "boundary permeability k_b of a partial top",
                "m²",
                note='> 0 required when top = "partial"',
            ),
            _nonneg(
                "bottom_thickness",
                0.0,
                "boundary layer thickness δ of a partial bottom",
                "m",
                note='> 0 required when bottom = "partial"',
            ),
            _nonneg(
                "top_thickness",
                0.0,
                "boundary layer thickness δ of a partial top",
                "m",
                note='> 0 required when top = "partial"',
            ),
            _nonneg(
                "permeability_floor", 0.0, "lower clip of the permeability", "m²", note="0 = off"
            ),
            _nonneg(
                "permeability_cap", 0.0, "upper clip of the permeability", "m²", note="0 = off"
            ),
        ),
    ),
    _SectionSchema(
        "gravity",
        "Body force on grains (and fluid).",
        (
            _f("x", 0.0, "gravity along x", "m/s²"),
            _f("y", 0.0, "gravity along y", "m/s²"),
            Field("buoyancy", bool, True, "subtract the fluid's hydrostatic weight"),
        ),
    ),
)

#: The schema: section name → field name → :class:`Field`, in documentation order.
SCHEMA: Mapping[str, Mapping[str, Field]] = {
    s.name: {f.name: f for f in s.fields} for s in _SECTIONS
}
_SECTION_DOC = {s.name: s.doc for s in _SECTIONS}
_ALL_KEYS = [f"{s}.{k}" for s, fields in SCHEMA.items() for k in fields]


def _check_defaults() -> None:
    """The defaults must satisfy their own schema (checked at import)."""
    for fields in SCHEMA.values():
        for f in fields.values():
            assert f.check(f.default) == f.default, f.name


_check_defaults()


# ----------------------------------------------------------------------------- Config


class Section(Mapping[str, Any]):
    """A read-only mapping of one section's validated values (also readable as attributes)."""

    __slots__ = ("_name", "_values")

    def __init__(self, name: str, values: Mapping[str, Any]) -> None:
        object.__setattr__(self, "_name", name)
        object.__setattr__(self, "_values", dict(values))

    @property
    def name(self) -> str:
        """The section name, e.g. ``"walls"``."""
        return self._name

    def __getitem__(self, key: str) -> Any:
        return self._values[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __getattr__(self, key: str) -> Any:
        if key.startswith("_"):
            raise AttributeError(key)
        try:
            return self._values[key]
        except KeyError:
            raise AttributeError(f"section [{self._name}] has no key {key!r}") from None

    def __setattr__(self, key: str, value: Any) -> None:
        raise AttributeError("Config sections are read-only")

    def __repr__(self) -> str:
        return f"Section({self._name!r}, {self._values!r})"


class Config(Mapping[str, Section]):
    """A validated configuration: a read-only nested mapping ``config[section][key]``.

    Built only by :func:`validate` and :func:`load_config`, so every instance is valid.
    Values are plain Python ``float``/``int``/``bool``/``str``; ``config.walls.normal_stress``
    works as well as ``config["walls"]["normal_stress"]``.

    Example:
        >>> config = validate({"run": {"seed": 7}})
        >>> config["run"]["seed"], config.fluid.bottom
        (7, 'drained')
    """

    __slots__ = ("_sections",)

    def __init__(self, values: Mapping[str, Mapping[str, Any]], *, _token: object = None):
        if _token is not _BUILD_TOKEN:
            raise TypeError("build a Config with poregrain.config.validate() or load_config()")
        sections = {name: Section(name, values[name]) for name in SCHEMA}
        object.__setattr__(self, "_sections", sections)

    def __getitem__(self, key: str) -> Section:
        return self._sections[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._sections)

    def __len__(self) -> int:
        return len(self._sections)

    def __getattr__(self, key: str) -> Section:
        if key.startswith("_"):
            raise AttributeError(key)
        try:
            return self._sections[key]
        except KeyError:
            raise AttributeError(f"Config has no section {key!r}") from None

    def __setattr__(self, key: str, value: Any) -> None:
        raise AttributeError("Config is read-only")

    def __reduce__(self) -> tuple[Any, ...]:
        return (validate, (self.to_dict(),))

    def __repr__(self) -> str:
        return f"Config({self.to_dict()!r})"

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """A fresh plain ``{section: {key: value}}`` dict (JSON- and TOML-serialisable)."""
        return {name: dict(section) for name, section in self._sections.items()}

    def to_toml(self) -> str:
        """The full configuration as TOML text; ``validate(tomllib.loads(text)) == self``."""
        lines = ["# poregrain configuration (every key; see docs/config.md)"]
        for name, section in self._sections.items():
            lines.append("")
            lines.append(f"[{name}]")
            for key, value in section.items():
                lines.append(f"{key} = {_toml_value(value)}")
        return "\n".join(lines) + "\n"


_BUILD_TOKEN = object()


# ----------------------------------------------------------------------------- validation


def validate(data: Mapping[str, Any]) -> Config:
    """Validate a nested ``{section: {key: value}}`` mapping over the defaults.

    Missing keys take their defaults; unknown sections/keys, wrong types, non-finite or
    out-of-range numbers and inconsistent combinations (cross-field checks) are errors.

    Args:
        data: e.g. ``tomllib.load(f)``; may be partial or empty.

    Returns:
        The validated :class:`Config`.

    Raises:
        ConfigError: naming the key, the value and what is allowed (all problems at once).
    """
    values = _defaults()
    problems: list[ConfigError] = []
    _merge(values, _check_layer(data, None, problems))
    _raise(problems)
    return _finish(values)


def load_config(
    path: str | Path | None = None,
    preset: str | None = None,
    overrides: Sequence[str] = (),
) -> Config:
    """Compose a configuration: defaults ← preset ← TOML file ← ``--set`` overrides.

    Args:
        path: a user TOML file, or None. A top-level ``description = "..."`` is ignored.
        preset: a preset name (:func:`list_presets`), or None.
        overrides: ``"section.key=value"`` strings; ``value`` is read as a TOML value
            (``5e6``, ``true``, ``"loose"``, ``3``) and, if that fails, as a bare string
            (``loose``).

    Returns:
        The validated :class:`Config`.

    Raises:
        ConfigError: for an unknown preset, an unreadable file, bad override syntax or any
            invalid value, before any work starts; the message names where it came from.

    Example:
        >>> load_config(preset="D11", overrides=["run.duration=0.01"])["run"]["duration"]
        0.01
    """
    values = _defaults()
    problems: list[ConfigError] = []
    if preset is not None:
        name = _resolve_preset(preset)
        _merge(values, _check_layer(_read_preset(name), f"preset {name}", problems))
    if path is not None:
        _merge(values, _check_layer(_read_user_file(path), str(path), problems))
    if isinstance(overrides, str):
        overrides = [overrides]
    for text in overrides:
        try:
            layer = _parse_override(text)
        except ConfigError as err:
            problems.append(err)
            continue
        _merge(values, _check_layer(layer, f"--set {text}", problems))
    _raise(problems)
    return _finish(values)


def _defaults() -> dict[str, dict[str, Any]]:
    return {s: {k: f.default for k, f in fields.items()} for s, fields in SCHEMA.items()}


def _merge(values: dict[str, dict[str, Any]], layer: Mapping[str, Mapping[str, Any]]) -> None:
    for section, entries in layer.items():
        values[section].update(entries)


def _finish(values: dict[str, dict[str, Any]]) -> Config:
    problems = _cross_checks(values)
    _raise(problems)
    return Config(values, _token=_BUILD_TOKEN)


def _raise(problems: list[ConfigError]) -> None:
    if len(problems) == 1:
        raise problems[0]
    if problems:
        first = problems[0]
        lines = "\n  - ".join(str(p) for p in problems)
        raise ConfigError(
            f"{len(problems)} problems in the configuration:\n  - {lines}",
            first.key,
            first.value,
            first.allowed,
        )


def _check_layer(
    data: Any, source: str | None, problems: list[ConfigError]
) -> dict[str, dict[str, Any]]:
    """Check the keys and values of one layer; return its converted values."""
    where = f" (in {source})" if source else ""
    out: dict[str, dict[str, Any]] = {}
    if not isinstance(data, Mapping):
        problems.append(
            ConfigError(
                f"the configuration must be a table of sections, got {_type_name(data)}{where}",
                None,
                data,
                "a mapping {section: {key: value}}",
            )
        )
        return out
    for section, entries in data.items():
        if not isinstance(section, str) or section not in SCHEMA:
            problems.append(_unknown(section, where))
            continue
        if not isinstance(entries, Mapping):
            problems.append(
                ConfigError(
                    f"[{section}] must be a table of keys, got {section} = {_show(entries)}{where}",
                    section,
                    entries,
                    "a table, e.g. [" + section + "]",
                )
            )
            continue
        converted = out.setdefault(section, {})
        for key, value in entries.items():
            field = SCHEMA[section].get(key) if isinstance(key, str) else None
            if field is None:
                problems.append(_unknown(f"{section}.{key}", where))
                continue
            full = f"{section}.{key}"
            try:
                converted[key] = field.check(value)
            except _Problem as p:
                detail = f" ({p.detail})" if p.detail else ""
                problems.append(
                    ConfigError(
                        f"{full} = {_show(value)} {p.what}{detail}{where}; "
                        f"allowed: {field.allowed()}",
                        full,
                        value,
                        field.allowed(),
                    )
                )
    return out


def _unknown(key: Any, where: str) -> ConfigError:
    """An unknown section or key, with a difflib suggestion where one is close."""
    text = key if isinstance(key, str) else repr(key)
    candidates: list[str] = []
    if isinstance(key, str):
        leaf = key.rsplit(".", 1)[-1]
        candidates = [k for k in _ALL_KEYS if k.rsplit(".", 1)[-1] == leaf and k != key]
        if not candidates:
            pool = _ALL_KEYS if "." in key else list(SCHEMA) + _ALL_KEYS
            candidates = difflib.get_close_matches(key, pool, n=1, cutoff=0.6)
    kind = "key" if "." in text else "section"
    if candidates:
        return ConfigError(
            f'unknown {kind} "{text}"; did you mean "{candidates[0]}"?{where}', text, None, None
        )
    section = text.split(".", 1)[0]
    if section in SCHEMA:
        allowed = f"keys of [{section}]: " + ", ".join(SCHEMA[section])
    else:
        allowed = "sections " + ", ".join(SCHEMA)
    return ConfigError(f'unknown {kind} "{text}"{where}; allowed: {allowed}', text, None, allowed)


def _cross_checks(values: Mapping[str, Mapping[str, Any]]) -> list[ConfigError]:
    """Checks that involve more than one field (run on the merged configuration)."""
    problems: list[ConfigError] = []
    fluid = values["fluid"]
    for side in ("bottom", "top"):
        if fluid[side] != "partial":
            continue
        for what, unit in (("permeability", "m²"), ("thickness", "m")):
            key = f"{side}_{what}"
            if not fluid[key] > 0:
                problems.append(
                    ConfigError(
                        f"fluid.{key} = {_show(fluid[key])} must be > 0 because fluid.{side} = "
                        f'"partial"; allowed: a finite number > 0 [{unit}]',
                        f"fluid.{key}",
                        fluid[key],
                        f"> 0 [{unit}]",
                    )
                )
    floor, cap = fluid["permeability_floor"], fluid["permeability_cap"]
    if floor > 0 and cap > 0 and floor > cap:
        problems.append(
            ConfigError(
                f"fluid.permeability_floor = {_show(floor)} exceeds fluid.permeability_cap = "
                f"{_show(cap)}; allowed: floor <= cap (or either 0 = off)",
                "fluid.permeability_floor",
                floor,
                f"<= {_show(cap)} [m²]",
            )
        )
    run = values["run"]
    if run["dt"] > run["duration"]:
        problems.append(
            ConfigError(
                f"run.dt = {_show(run['dt'])} exceeds run.duration = {_show(run['duration'])}; "
                f"allowed: 0 (automatic) or 0 < dt <= duration [s]",
                "run.dt",
                run["dt"],
                f"0 or <= {_show(run['duration'])} [s]",
            )
        )
    return problems


def _parse_override(text: Any) -> dict[str, dict[str, Any]]:
    """``"walls.normal_stress=5e6"`` → ``{"walls": {"normal_stress": 5e6}}``."""
    syntax = "section.key=value, e.g. walls.normal_stress=5e6"
    if not isinstance(text, str) or "=" not in text:
        raise ConfigError(
            f"--set {_show(text)} is not of the form section.key=value", None, text, syntax
        )
    key, raw = (part.strip() for part in text.split("=", 1))
    if key.count(".") != 1 or not all(key.split(".")):
        if key in SCHEMA or not key:
            raise ConfigError(
                f"--set {_show(text)} is not of the form section.key=value", key, raw, syntax
            )
        raise _unknown(key, f" (in --set {text})")
    section, name = key.split(".")
    return {section: {name: _parse_value(raw)}}


def _parse_value(raw: str) -> Any:
    """A TOML value (``1e-3``, ``true``, ``"x"``, ``[1, 2]``), else the bare string."""
    try:
        parsed = tomllib.loads(f"value = {raw}")
    except tomllib.TOMLDecodeError:
        return raw
    if list(parsed) != ["value"]:
        return raw
    return parsed["value"]


# ----------------------------------------------------------------------------- presets


def _preset_files() -> dict[str, Any]:
    folder = resources.files("poregrain").joinpath("presets")
    files = [p for p in folder.iterdir() if p.name.endswith(".toml")]
    return {p.name[: -len(".toml")]: p for p in sorted(files, key=lambda p: _natural(p.name))}


def _natural(name: str) -> tuple[Any, ...]:
    """Sort key: ``demo`` first, then ``D1, D2, …, D12, U13, U14``."""
    parts = re.split(r"(\d+)", name)
    return (name[:1].isupper(), *(int(p) if p.isdigit() else p for p in parts))


def _resolve_preset(name: Any) -> str:
    files = _preset_files()
    if isinstance(name, str):
        if name in files:
            return name
        folded = [n for n in files if n.lower() == name.lower()]
        if len(folded) == 1:
            return folded[0]
    close = difflib.get_close_matches(str(name), list(files), n=1, cutoff=0.5)
    hint = f'; did you mean "{close[0]}"?' if close else ""
    allowed = ", ".join(files)
    raise ConfigError(
        f'unknown preset "{name}"{hint} (allowed: {allowed})', "preset", name, allowed
    )


def _read_preset(name: str) -> dict[str, Any]:
    data = tomllib.loads(_preset_files()[name].read_text(encoding="utf-8"))
    data.pop("description", None)
    return data


def _read_user_file(path: str | Path) -> dict[str, Any]:
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(
            f"cannot read configuration file {path}: {err}",
            "path",
            str(path),
            "a readable UTF-8 TOML file",
        ) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(
            f"{path} is not valid TOML: {err}", "path", str(path), "TOML syntax"
        ) from None
    if isinstance(data.get("description"), str):
        del data["description"]
    return data


def list_presets() -> dict[str, str]:
    """``{name: description}`` of the bundled presets: ``demo``, ``D1`` … ``D12``, ``U13``, ``U14``.

    Example:
        >>> presets = list_presets()
        >>> list(presets)[:3], list(presets)[-2:]
        (['demo', 'D1', 'D2'], ['U13', 'U14'])
    """
    out = {}
    for name, file in _preset_files().items():
        data = tomllib.loads(file.read_text(encoding="utf-8"))
        out[name] = str(data.get("description", ""))
    return out


def describe_preset(name: str) -> str:
    """The preset's description followed by the settings it changes, as TOML.

    Raises:
        ConfigError: for an unknown name (with a suggestion).
    """
    resolved = _resolve_preset(name)
    description = list_presets()[resolved]
    values = load_config(preset=resolved).to_dict()
    defaults = _defaults()
    lines = [description]
    for section, entries in values.items():
        changed = {k: v for k, v in entries.items() if v != defaults[section][k]}
        if changed:
            lines.append(f"[{section}]")
            lines.extend(f"{k} = {_toml_value(v)}" for k, v in changed.items())
    return "\n".join(lines)


# ----------------------------------------------------------------------------- documentation


def schema_markdown() -> str:
    """The configuration reference: one Markdown table per section.

    Columns: key, type, default, unit, allowed, doc. ``docs/config.md`` embeds this text
    (``python -m poregrain.config docs/config.md`` refreshes it; a test checks it).
    """
    out: list[str] = []
    for section, fields in SCHEMA.items():
        out.append(f"### `[{section}]`")
        out.append("")
        out.append(_SECTION_DOC[section])
        out.append("")
        out.append("| key | type | default | unit | allowed | doc |")
        out.append("|---|---|---|---|---|---|")
        for key, f in fields.items():
            allowed = _markdown_allowed(f)
            row = [
                f"`{key}`",
                f.type.__name__,
                f"`{_toml_value(f.default)}`",
                f.unit,
                allowed,
                f.doc,
            ]
            out.append("| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |")
        out.append("")
    return "\n".join(out).rstrip() + "\n"


def _markdown_allowed(f: Field) -> str:
    if f.type is bool:
        text = "`true`, `false`"
    elif f.choices is not None:
        text = ", ".join(f'`"{c}"`' for c in f.choices)
    elif f.type is str:
        text = "any string"
    else:
        text = f._bounds() or "any finite"
        if f.type is int and not f._bounds():
            text = "any integer"
    if f.note:
        text += f"; {f.note}"
    return text


def presets_markdown() -> str:
    """A Markdown table of the bundled presets (name, description)."""
    rows = ["| preset | description |", "|---|---|"]
    rows += [f"| `{name}` | {text} |" for name, text in list_presets().items()]
    return "\n".join(rows) + "\n"


_BEGIN = "<!-- BEGIN GENERATED: {} -->"
_END = "<!-- END GENERATED: {} -->"


def _generated_blocks() -> dict[str, str]:
    return {"presets": presets_markdown(), "schema": schema_markdown()}


def update_docs(path: str | Path) -> bool:
    """Rewrite the generated blocks of ``docs/config.md``; return True if the file changed."""
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    new = text
    for name, body in _generated_blocks().items():
        begin, end = _BEGIN.format(name), _END.format(name)
        pattern = re.compile(re.escape(begin) + r".*?" + re.escape(end), re.DOTALL)
        if not pattern.search(new):
            raise ValueError(f"{path} lacks the markers {begin} … {end}")
        new = pattern.sub(lambda _m, b=begin, e=end, body=body: f"{b}\n{body}{e}", new)
    if new != text:
        path.write_text(new, encoding="utf-8")
    return new != text


# ----------------------------------------------------------------------------- formatting


def _number(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else repr(float(x))


def _type_name(value: Any) -> str:
    if isinstance(value, bool | np.bool_):
        return "bool"
    if isinstance(value, int | np.integer):
        return "int"
    if isinstance(value, float | np.floating):
        return "float"
    if isinstance(value, str):
        return "str"
    if isinstance(value, Mapping):
        return "table"
    if isinstance(value, list | tuple):
        return "array"
    return type(value).__name__


def _show(value: Any) -> str:
    """A value as a user would have written it in TOML (truncated)."""
    if isinstance(value, bool | np.bool_):
        text = "true" if value else "false"
    elif isinstance(value, str):
        text = _toml_string(value) if len(value) <= 60 else _toml_string(value[:57]) + "…"
    elif isinstance(value, float | np.floating):
        text = _float_text(float(value))
    elif isinstance(value, int | np.integer):
        text = str(int(value)) if abs(int(value)) < 10**30 else "(a huge integer)"
    else:
        try:
            text = repr(value)
        except Exception:  # noqa: BLE001 - any object's repr may fail
            text = f"<{type(value).__name__}>"
        if len(text) > 60:
            text = text[:57] + "…"
    return text


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, int):
        return str(value)
    return _float_text(float(value))


def _float_text(x: float) -> str:
    """The shortest TOML float text that reads back as exactly ``x``: ``8e10``, ``2.4e6``."""
    if not math.isfinite(x):
        return repr(x)
    for digits in range(1, 18):
        text = f"{x:.{digits}g}"
        if float(text) == x:
            break
    else:
        text = repr(x)
    mantissa, _, exponent = text.partition("e")
    if exponent:
        exponent = str(int(exponent))
        if int(exponent) in range(-4, 5):  # small exponents read better written out
            plain = repr(x)
            if "e" not in plain:
                return plain
        return f"{mantissa}e{exponent}"
    return mantissa if "." in mantissa else mantissa + ".0"


def _toml_string(text: str) -> str:
    """A TOML basic string, escaping quote, backslash and control characters."""
    out = ['"']
    for c in text:
        if c == '"':
            out.append('\\"')
        elif c == "\\":
            out.append("\\\\")
        elif c in "\b\t\n\f\r":
            out.append({"\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}[c])
        elif ord(c) < 0x20 or ord(c) == 0x7F:
            out.append(f"\\u{ord(c):04X}")
        else:
            out.append(c)
    out.append('"')
    return "".join(out)


def _main(argv: Iterable[str] | None = None) -> int:
    """``python -m poregrain.config [docs/config.md]``: refresh the generated docs blocks."""
    import sys

    args = list(sys.argv[1:] if argv is None else argv)
    path = args[0] if args else "docs/config.md"
    changed = update_docs(path)
    print(f"{path}: {'updated' if changed else 'up to date'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(_main())
