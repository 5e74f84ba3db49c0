"""Tables → constructor keywords → objects, generically from the parameter classes' fields.

``build(PoreFluid, config["fluid"])`` is ``PoreFluid(**keywords)`` where every configuration
field of ``PoreFluid`` is taken from the table: an ``off`` value becomes ``None``
(``permeability_floor = 0`` → ``None``), a sub-table becomes its object
(``{kind = "undrained"}`` → ``Undrained()``). Keys of the table that are not keywords
(``fluid.enabled``) are left to the caller.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from poregrain.config.schema import SUBTABLE_KINDS
from poregrain.parameters import fields_of


def subtable_object(table: Mapping[str, Any]) -> Any:
    """The object of a sub-table: ``{"kind": "drained", "pressure": 0.0}`` → ``Drained(0.0)``."""
    cls = SUBTABLE_KINDS[table["kind"]]
    return build(cls, {k: v for k, v in table.items() if k != "kind"})


def constructor_keywords(cls: type, table: Mapping[str, Any]) -> dict[str, Any]:
    """The keywords of ``cls`` found in ``table`` (missing ones keep the class default)."""
    out: dict[str, Any] = {}
    for f in fields_of(cls, config_only=True):
        if f.name not in table:
            continue
        value = table[f.name]
        if f.type is dict:
            value = subtable_object(value)
        elif f.off is not None and value == f.off:
            value = None
        out[f.name] = value
    return out


def build(cls: type, table: Mapping[str, Any]) -> Any:
    """``cls(**constructor_keywords(cls, table))``; raises what the constructor raises."""
    return cls(**constructor_keywords(cls, table))
