"""The old flat boundary-condition keys, read for one release with a warning.

Before the sub-tables, a boundary was written ``fluid.bottom = "partial"`` with
``fluid.bottom_pressure``, ``fluid.bottom_permeability`` and ``fluid.bottom_thickness`` (the
same for ``top``; ``"drained"``, ``"undrained"``, ``"partial"``). :func:`translate` turns such
a layer into ``[fluid.bottom] kind = "partially_drained" …`` and warns
(:class:`ConfigDeprecationWarning`, shown by default, also on the command line).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

from poregrain.config.schema import SUBTABLE_KINDS, kind_keys
from poregrain.parameters import show_value

#: Old ``fluid.bottom`` / ``fluid.top`` strings → the new ``kind``.
OLD_KINDS = {"drained": "drained", "undrained": "undrained", "partial": "partially_drained"}
OLD_SUFFIXES = ("pressure", "permeability", "thickness")
SIDES = ("bottom", "top")


class ConfigDeprecationWarning(FutureWarning):
    """A configuration written in a form that a later release will no longer read.

    A ``FutureWarning`` (shown by default: it is meant for the user of the program, not for
    a developer), caught by ``pytest.deprecated_call``.
    """


def is_old_key(section: Any, key: Any) -> bool:
    """True for ``fluid.bottom_pressure`` and the like."""
    if section != "fluid" or not isinstance(key, str):
        return False
    side, _, what = key.partition("_")
    return side in SIDES and what in OLD_SUFFIXES


def translate(entries: Mapping[str, Any], where: str) -> dict[str, Any]:
    """``entries`` of one ``[fluid]`` layer with the old flat keys turned into sub-tables.

    The old schema kept ``permeability = 0``/``thickness = 0`` as "unset" and ignored the
    keys a boundary did not use: both are dropped here. Warns once per layer that uses the
    old form, naming the new one.
    """
    out = dict(entries)
    written: list[str] = []
    sets: list[str] = []
    for side in SIDES:
        old_kind = out.get(side) if isinstance(out.get(side), str) else None
        flat = {w: out.pop(f"{side}_{w}") for w in OLD_SUFFIXES if f"{side}_{w}" in out}
        if old_kind is None and not flat:
            continue
        current = out.get(side)
        sub: dict[str, Any] = dict(current) if isinstance(current, Mapping) else {}
        if old_kind is not None:
            sub["kind"] = OLD_KINDS.get(old_kind, old_kind)
        kind = sub.get("kind")
        used = kind_keys(kind) if kind in SUBTABLE_KINDS else None
        for what, value in flat.items():
            unset = what != "pressure" and _is_zero(value)
            if unset or (used is not None and what not in used):
                continue
            sub[what] = value
        out[side] = sub
        new = ", ".join(f"{k} = {show_value(v)}" for k, v in sub.items())
        written.append(f"[fluid.{side}] {new}" if new else f"[fluid.{side}]")
        sets += [f"--set fluid.{side}.{k}={_bare(v)}" for k, v in sub.items()]
    if written:
        old = ", ".join(f"fluid.{k}" for k in entries if k in SIDES and isinstance(entries[k], str))
        old_keys = [f"fluid.{k}" for k in entries if is_old_key("fluid", k)]
        named = ", ".join(x for x in (old, *old_keys) if x)
        warnings.warn(
            f"{named}{where}: the flat boundary keys are the old form, read for one more "
            f"release; write {'; '.join(written)} (on the command line: {' '.join(sets)})",
            ConfigDeprecationWarning,
            stacklevel=4,
        )
    return out


def boundary_table(fluid: Mapping[str, Any], side: str) -> dict[str, Any]:
    """The ``[fluid.<side>]`` sub-table of a *recorded* ``[fluid]`` table, new form or old.

    For readers of finished runs (``summary.json``, ``output.h5``'s ``config``), whose
    configuration may predate the sub-tables; no warning. Unknown: ``{"kind": None}``.

    >>> boundary_table({"bottom": "partial", "bottom_permeability": 1e-16}, "bottom")
    {'kind': 'partially_drained', 'permeability': 1e-16}
    >>> boundary_table({"top": {"kind": "undrained"}}, "top")
    {'kind': 'undrained'}
    """
    value = fluid.get(side)
    if isinstance(value, Mapping):
        return dict(value)
    if not isinstance(value, str):
        return {"kind": None}
    kind = OLD_KINDS.get(value, value)
    out: dict[str, Any] = {"kind": kind}
    for what in kind_keys(kind)[1:] if kind in SUBTABLE_KINDS else ():
        if f"{side}_{what}" in fluid:
            out[what] = fluid[f"{side}_{what}"]
    return out


def _is_zero(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and value == 0


def _bare(value: Any) -> str:
    return value if isinstance(value, str) else show_value(value)
