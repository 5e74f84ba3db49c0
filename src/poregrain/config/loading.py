"""Validation and layering: defaults ← preset ← TOML file ← ``--set`` overrides.

Each layer is checked key by key against the schema (every problem of every layer is
collected and reported at once); the merged tables are then checked by the constructors
themselves (:func:`poregrain.config.build.build`), so that a range or a cross-field rule
lives in one place, the parameter class.
"""

from __future__ import annotations

import difflib
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from poregrain.config import legacy
from poregrain.config.build import build
from poregrain.config.presets import read_preset, resolve_preset
from poregrain.config.schema import (
    ALL_KEYS,
    CONSTRUCTORS,
    SCHEMA,
    SUBTABLE_KINDS,
    defaults,
    kind_defaults,
    kind_keys,
    subtable_fields,
)
from poregrain.config.values import BUILD_TOKEN, Config
from poregrain.errors import ConfigError
from poregrain.parameters import Field, Problem, show_value, type_name


def validate(data: Mapping[str, Any]) -> Config:
    """Validate a nested ``{section: {key: value}}`` mapping over the defaults.

    Missing keys take their defaults; unknown sections/keys, wrong types, non-finite or
    out-of-range numbers and inconsistent combinations (the constructors' own checks) are
    errors. A boundary condition is a sub-table, ``{"fluid": {"bottom": {"kind":
    "undrained"}}}``; the old flat keys (``"bottom": "partial"``, ``"bottom_pressure"``, …)
    are still read, with a :class:`~poregrain.config.legacy.ConfigDeprecationWarning`.

    Args:
        data: e.g. ``tomllib.load(f)``; may be partial or empty.

    Returns:
        The validated :class:`Config`.

    Raises:
        ConfigError: naming the key, the value and what is allowed (all problems at once).
    """
    values = defaults()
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
        preset: a preset name (:func:`~poregrain.config.list_presets`), or None.
        overrides: ``"section.key=value"`` (or ``"section.subtable.key=value"``, e.g.
            ``"fluid.bottom.kind=undrained"``) strings; ``value`` is read as a TOML value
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
    values = defaults()
    problems: list[ConfigError] = []
    if preset is not None:
        name = resolve_preset(preset)
        _merge(values, _check_layer(read_preset(name), f"preset {name}", problems))
    if path is not None:
        _merge(values, _check_layer(read_user_file(path), str(path), problems))
    if isinstance(overrides, str):
        overrides = [overrides]
    for text in overrides:
        try:
            layer = parse_override(text)
        except ConfigError as err:
            problems.append(err)
            continue
        _merge(values, _check_layer(layer, f"--set {text}", problems))
    _raise(problems)
    return _finish(values)


def _merge(values: dict[str, dict[str, Any]], layer: Mapping[str, Mapping[str, Any]]) -> None:
    """Later layers win key by key; a sub-table whose ``kind`` changes starts afresh from
    that kind's defaults (the keys of the old kind are dropped)."""
    for section, entries in layer.items():
        for key, value in entries.items():
            if isinstance(value, Mapping):
                current = values[section][key]
                kind = value.get("kind")
                if kind is not None and kind != current.get("kind"):
                    current = kind_defaults(kind)
                values[section][key] = {**current, **value}
            else:
                values[section][key] = value


def _finish(values: dict[str, dict[str, Any]]) -> Config:
    problems = _check_subtables(values)
    if not problems:
        problems = _constructor_checks(values) + _cross_checks(values)
    _raise(problems)
    return Config(values, _token=BUILD_TOKEN)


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


def _check_subtables(values: dict[str, dict[str, Any]]) -> list[ConfigError]:
    """Each merged sub-table holds exactly the keys of its kind (required ones given),
    in the kind's order."""
    problems = []
    for section, fields in SCHEMA.items():
        for key, field in fields.items():
            if field.type is not dict:
                continue
            table = values[section][key]
            kind = table["kind"]
            keys = kind_keys(kind)
            for extra in [k for k in table if k not in keys]:
                full = f"{section}.{key}.{extra}"
                problems.append(
                    ConfigError(
                        f'{full} is not a key of kind = "{kind}"; allowed: ' + ", ".join(keys),
                        full,
                        table[extra],
                        ", ".join(keys),
                    )
                )
            for required, (f, _) in subtable_fields().items():
                if required in keys and f.default is None and required not in table:
                    full = f"{section}.{key}.{required}"
                    problems.append(
                        ConfigError(
                            f'{full} is required for kind = "{kind}"; allowed: {f.allowed()}',
                            full,
                            None,
                            f.allowed(),
                        )
                    )
            values[section][key] = {k: table[k] for k in keys if k in table}
    return problems


def _constructor_checks(values: Mapping[str, Mapping[str, Any]]) -> list[ConfigError]:
    """Build every parameter class from its table: its own checks (cross-field rules such as
    ``permeability_floor <= permeability_cap``) decide."""
    problems = []
    for section, cls in CONSTRUCTORS.items():
        try:
            build(cls, values[section])
        except ValueError as err:
            key = getattr(err, "key", None)
            if not (isinstance(key, str) and key.startswith(f"{section}.")):
                key = section
            problems.append(ConfigError(str(err), key, getattr(err, "value", None)))
    return problems


def _cross_checks(values: Mapping[str, Mapping[str, Any]]) -> list[ConfigError]:
    """Checks across tables without a parameter class."""
    problems: list[ConfigError] = []
    run = values["run"]
    try:
        loading = build(CONSTRUCTORS["loading"], values["loading"])
    except ValueError:
        loading = None  # (reported by the constructor checks)
    if loading is not None:  # an imposed stress beyond any layer, σ_n(t) through zero
        try:
            loading.check_against(values["walls"]["normal_stress"], run["duration"])
        except ConfigError as err:
            problems.append(err)
    if run["dt"] > run["duration"]:
        problems.append(
            ConfigError(
                f"run.dt = {show_value(run['dt'])} exceeds run.duration = "
                f"{show_value(run['duration'])}; allowed: 0 (automatic) or 0 < dt <= duration [s]",
                "run.dt",
                run["dt"],
                f"0 or <= {show_value(run['duration'])} [s]",
            )
        )
    start, end = run["snapshot_burst_start"], run["snapshot_burst_end"]
    frames = (end - start) / run["snapshot_burst_interval"]
    if end > start and frames > MAX_BURST_SNAPSHOTS:
        problems.append(
            ConfigError(
                f"the snapshot window {show_value(start)}…{show_value(end)} s at "
                f"run.snapshot_burst_interval = {show_value(run['snapshot_burst_interval'])} s "
                f"holds {frames:.0f} snapshots; allowed: at most {MAX_BURST_SNAPSHOTS} "
                "(narrow the window or widen the interval)",
                "run.snapshot_burst_interval",
                run["snapshot_burst_interval"],
                f">= {show_value((end - start) / MAX_BURST_SNAPSHOTS)} [s]",
            )
        )
    return problems


#: most snapshots a dense-snapshot window may add (``run.snapshot_burst_*``)
MAX_BURST_SNAPSHOTS = 10000


def _check_layer(
    data: Any, source: str | None, problems: list[ConfigError]
) -> dict[str, dict[str, Any]]:
    """Check the keys and values of one layer; return its converted values."""
    where = f" (in {source})" if source else ""
    out: dict[str, dict[str, Any]] = {}
    if not isinstance(data, Mapping):
        problems.append(
            ConfigError(
                f"the configuration must be a table of sections, got {type_name(data)}{where}",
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
                    f"[{section}] must be a table of keys, got {section} = "
                    f"{show_value(entries)}{where}",
                    section,
                    entries,
                    "a table, e.g. [" + section + "]",
                )
            )
            continue
        if any(legacy.is_old_key(section, k) for k in entries) or (
            section == "fluid" and any(isinstance(entries.get(s), str) for s in legacy.SIDES)
        ):
            entries = legacy.translate(entries, where)
        converted = out.setdefault(section, {})
        for key, value in entries.items():
            field = SCHEMA[section].get(key) if isinstance(key, str) else None
            if field is None:
                problems.append(_unknown(f"{section}.{key}", where))
            elif field.type is dict:
                sub = _check_subtable(f"{section}.{key}", value, where, problems)
                if sub is not None:
                    converted[key] = sub
            else:
                _check_value(field, f"{section}.{key}", value, where, converted, problems)
    return out


def _check_value(
    field: Field,
    full: str,
    value: Any,
    where: str,
    converted: dict[str, Any],
    problems: list[ConfigError],
) -> None:
    try:
        converted[full.rsplit(".", 1)[-1]] = field.check(value)
    except Problem as p:
        detail = f" ({p.detail})" if p.detail else ""
        problems.append(
            ConfigError(
                f"{full} = {show_value(value)} {p.what}{detail}{where}; allowed: {field.allowed()}",
                full,
                value,
                field.allowed(),
            )
        )


def _check_subtable(
    full: str, value: Any, where: str, problems: list[ConfigError]
) -> dict[str, Any] | None:
    """One layer's sub-table (e.g. ``[fluid.bottom]``): known keys, checked values; which
    keys its kind takes is checked on the merged configuration."""
    if not isinstance(value, Mapping):
        kinds = ", ".join(f'"{k}"' for k in SUBTABLE_KINDS)
        problems.append(
            ConfigError(
                f"{full} = {show_value(value)} must be a table{where}; allowed: "
                f"[{full}] kind = one of {kinds}, with that kind's keys",
                full,
                value,
                f"a table [{full}]",
            )
        )
        return None
    known = subtable_fields()
    out: dict[str, Any] = {}
    for key, item in value.items():
        if not isinstance(key, str) or key not in known:
            problems.append(_unknown(f"{full}.{key}", where))
            continue
        _check_value(known[key][0], f"{full}.{key}", item, where, out, problems)
    return out


def _unknown(key: Any, where: str) -> ConfigError:
    """An unknown section or key, with a difflib suggestion where one is close."""
    text = key if isinstance(key, str) else repr(key)
    candidates: list[str] = []
    if isinstance(key, str):
        leaf = key.rsplit(".", 1)[-1]
        candidates = [k for k in ALL_KEYS if k.rsplit(".", 1)[-1] == leaf and k != key]
        if not candidates:
            pool = ALL_KEYS if "." in key else list(SCHEMA) + ALL_KEYS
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


def parse_override(text: Any) -> dict[str, dict[str, Any]]:
    """``"walls.normal_stress=5e6"`` → ``{"walls": {"normal_stress": 5e6}}``;
    ``"fluid.bottom.kind=undrained"`` → ``{"fluid": {"bottom": {"kind": "undrained"}}}``."""
    syntax = "section.key=value, e.g. walls.normal_stress=5e6"
    if not isinstance(text, str) or "=" not in text:
        raise ConfigError(
            f"--set {show_value(text)} is not of the form section.key=value", None, text, syntax
        )
    key, raw = (part.strip() for part in text.split("=", 1))
    parts = key.split(".")
    if len(parts) not in (2, 3) or not all(parts):
        if key in SCHEMA or not key:
            raise ConfigError(
                f"--set {show_value(text)} is not of the form section.key=value", key, raw, syntax
            )
        raise _unknown(key, f" (in --set {text})")
    value = parse_value(raw)
    if len(parts) == 3:
        section, table, name = parts
        field = SCHEMA.get(section, {}).get(table)
        if field is None or field.type is not dict:
            raise _unknown(key, f" (in --set {text})")
        return {section: {table: {name: value}}}
    section, name = parts
    return {section: {name: value}}


def parse_value(raw: str) -> Any:
    """A TOML value (``1e-3``, ``true``, ``"x"``, ``[1, 2]``), else the bare string."""
    try:
        parsed = tomllib.loads(f"value = {raw}")
    except tomllib.TOMLDecodeError:
        return raw
    if list(parsed) != ["value"]:
        return raw
    return parsed["value"]


def read_user_file(path: str | Path) -> dict[str, Any]:
    """The tables of a user TOML file (without its ``description``)."""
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
