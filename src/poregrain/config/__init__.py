"""Run configuration: a typed, validated TOML schema, presets and ``--set`` overrides.

A configuration has six sections (``run``, ``layer``, ``grains``, ``walls``, ``fluid``,
``gravity``); every field has a type, a default, an SI unit, an allowed range or set of
choices, and a one-line doc (:data:`SCHEMA`, rendered by :func:`schema_markdown` into
``docs/config.md``). ``[grains]``, ``[walls]`` and ``[fluid]`` are built from the parameter
classes themselves (``HertzMindlin``, ``ShearWalls``, ``PoreFluid`` and the boundary
conditions declare each keyword once, with unit, doc and range:
:mod:`poregrain.parameters`); ``[run]``, ``[layer]`` and ``[gravity]`` have no parameter
class and keep their fields in :mod:`poregrain.config.schema`. The configuration is the CLI's
input only: ``poregrain run`` turns a validated :class:`Config` into those same objects
(:func:`build`, style rule 7), and records ``config.to_dict()`` next to the outputs.

A boundary condition is a sub-table, ``[fluid.bottom] kind = "partially_drained"`` with
``permeability``, ``thickness``, ``pressure`` (``kind = "drained"`` with ``pressure``,
``kind = "undrained"``). The old flat keys (``fluid.bottom = "partial"``,
``fluid.bottom_pressure``, …) are read for one more release, with a
:class:`ConfigDeprecationWarning` naming the new form.

Layers, later ones winning (:func:`load_config`)::

    schema defaults  <-  preset file  <-  user TOML file  <-  --set section.key=value

Every layer is checked before any work starts; a problem raises
:class:`~poregrain.errors.ConfigError` naming the key, the value and what is allowed, and an
unknown key gets a suggestion. Types are strict: a string or a bool is never a number, a
float is never an integer (an integer is accepted for a float field), and NaN/inf are
rejected everywhere. The merged tables are then checked by the constructors themselves.

Modules: :mod:`~poregrain.config.schema` (the tables), :mod:`~poregrain.config.loading`
(validation, layers, ``--set``), :mod:`~poregrain.config.legacy` (the old flat keys),
:mod:`~poregrain.config.build` (tables → objects), :mod:`~poregrain.config.values`
(:class:`Config`), :mod:`~poregrain.config.presets`, :mod:`~poregrain.config.docs`.

Example:
    >>> import tomllib
    >>> config = load_config(preset="demo", overrides=["walls.normal_stress=5e6"])
    >>> config["walls"]["normal_stress"], config["layer"]["rows"]
    (5000000.0, 16)
    >>> validate(tomllib.loads(config.to_toml())) == config
    True
    >>> load_config(overrides=["fluid.top.kind=undrained"]).fluid.top.to_dict()
    {'kind': 'undrained'}
    >>> try:
    ...     validate({"walls": {"normal_stres": 1.0}})
    ... except ConfigError as err:
    ...     print(err)
    unknown key "walls.normal_stres"; did you mean "walls.normal_stress"?
"""

from poregrain.config.build import build, constructor_keywords, subtable_object
from poregrain.config.docs import (
    describe_preset,
    presets_markdown,
    schema_markdown,
    update_docs,
)
from poregrain.config.docs import main as _main
from poregrain.config.legacy import ConfigDeprecationWarning, boundary_table
from poregrain.config.loading import load_config, validate
from poregrain.config.presets import list_presets
from poregrain.config.presets import resolve_preset as _resolve_preset
from poregrain.config.schema import CONSTRUCTORS, SCHEMA, build_schema
from poregrain.config.values import Config, Section
from poregrain.errors import ConfigError
from poregrain.parameters import Field
from poregrain.parameters import float_text as _float_text
from poregrain.parameters import toml_string as _toml_string
from poregrain.parameters import toml_value as _toml_value

__all__ = [
    "CONSTRUCTORS",
    "SCHEMA",
    "Config",
    "ConfigDeprecationWarning",
    "ConfigError",
    "Field",
    "Section",
    "boundary_table",
    "build",
    "build_schema",
    "constructor_keywords",
    "describe_preset",
    "list_presets",
    "load_config",
    "presets_markdown",
    "schema_markdown",
    "subtable_object",
    "update_docs",
    "validate",
    "_float_text",
    "_main",
    "_resolve_preset",
    "_toml_string",
    "_toml_value",
]
