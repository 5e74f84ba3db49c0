"""Parameter fields declared once: unit, doc and range next to the constructor keyword.

The parameter classes (:class:`~poregrain.fluid.PoreFluid`, the boundary conditions,
:class:`~poregrain.walls.ShearWalls`, :class:`~poregrain.grains.hertz_mindlin.HertzMindlin`)
declare each keyword with :func:`parameter`, a ``dataclasses.field`` whose metadata holds the
unit, the one-line doc and the allowed range or choices. From that one declaration

* the constructor validates itself (:func:`validate_parameters` in ``__post_init__``), and
* :mod:`poregrain.config` builds its schema (:func:`fields_of`), ``docs/config.md``, the
  TOML round-trip and ``--set section.key=value``, so that a new keyword with its metadata
  needs no edit in ``config`` or ``runner``.

A keyword whose default is ``None`` ("off", "automatic") is written in TOML as its ``off``
value (TOML has no null), e.g. ``permeability_floor = 0`` for ``None``.

Example:
    >>> from dataclasses import dataclass
    >>> @dataclass(frozen=True)
    ... class Spring:
    ...     stiffness: float = parameter(1.0, unit="N/m", doc="spring constant", minimum=0.0,
    ...                                  exclusive_minimum=True)
    ...     def __post_init__(self):
    ...         validate_parameters(self, "spring")
    >>> [(f.name, f.unit, f.allowed()) for f in fields_of(Spring)]
    [('stiffness', 'N/m', 'a finite number > 0 [N/m]')]
    >>> Spring(stiffness=-1)
    Traceback (most recent call last):
    ...
    poregrain.errors.ConfigError: spring.stiffness = -1: must be > 0 [N/m]
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from poregrain.errors import ConfigError

__all__ = [
    "Field",
    "fields_of",
    "parameter",
    "show_value",
    "toml_value",
    "validate_parameters",
]

#: Key of the :func:`parameter` metadata in ``dataclasses.Field.metadata``.
METADATA_KEY = "poregrain"

#: Largest integer a TOML file can hold (64-bit signed), so every Config round-trips.
INT_MAX = 2**63 - 1


@dataclass(frozen=True)
class Field:
    """One parameter: a constructor keyword and, when ``config``, a configuration key.

    Args:
        name: keyword / key inside its table, e.g. ``"normal_stress"``.
        type: ``float``, ``int``, ``bool`` or ``str`` (a sub-table: ``dict``).
        default: value when nothing sets it, as written in TOML (must itself be valid).
        doc: one-line description.
        unit: SI unit, e.g. ``"Pa"`` (``""`` for dimensionless).
        minimum: lower bound, or None.
        maximum: upper bound, or None.
        exclusive_minimum: the lower bound itself is not allowed.
        exclusive_maximum: the upper bound itself is not allowed.
        choices: the allowed strings of a ``str`` field, or None for free text.
        note: what a special value means, e.g. ``"0 = automatic"`` (shown with the range).
        off: the TOML value that stands for the keyword's ``None`` (e.g. ``0.0``), or None
            when the keyword takes no ``None``; it is allowed whatever the range says.
        config: the field is a key of the run configuration (False: constructor only).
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
    off: Any = None
    config: bool = True

    def allowed(self) -> str:
        """What this field accepts, in words, e.g. ``'a finite number > 0 [Pa]'``."""
        if self.type is bool:
            return "true or false"
        if self.type is dict:
            return "a table"
        if self.type is list:
            return "an array of [number, …] arrays" + (f" [{self.unit}]" if self.unit else "")
        if self.type is str:
            if self.choices is not None:
                return "one of " + ", ".join(f'"{c}"' for c in self.choices)
            text = "a string"
        else:
            text = "an integer" if self.type is int else "a finite number"
            bounds = self.bounds()
            if bounds:
                text += " " + bounds
        if self.unit:
            text += f" [{self.unit}]"
        if self.note:
            text += f" ({self.note})"
        return text

    def requirement(self) -> str:
        """What a constructor keyword must be, e.g. ``'> 0 [Pa]'`` or ``'> 0 [m²], or None'``."""
        if self.type is str and self.choices is not None:
            text = "one of " + ", ".join(repr(c) for c in self.choices)
        elif self.type in (int, float) and self.bounds():
            text = ("an integer " if self.type is int else "") + self.bounds()
            if self.unit:
                text += f" [{self.unit}]"
        else:
            text = self.allowed()
        if self.off is not None:
            text += ", or None"
        return text

    def bounds(self) -> str:
        """The range in symbols, e.g. ``'> 0'`` or ``'-1 < x < 0.5'`` (``''``: none)."""
        low = "" if self.minimum is None else number_text(self.minimum)
        high = "" if self.maximum is None else number_text(self.maximum)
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
        """Return ``value`` converted to this field's Python type, or raise ``Problem``.

        Types are strict: a bool is never a number, a float never an integer (an integer is
        accepted for a float), NaN and infinities are rejected.
        """
        if self.type is bool:
            if isinstance(value, bool | np.bool_):
                return bool(value)
            raise Problem("has the wrong type", f"{type_name(value)}, expected a boolean")
        if self.type is str:
            return self._check_str(value)
        if self.type is list:
            return self._check_list(value)
        if isinstance(value, bool | np.bool_):
            raise Problem("has the wrong type", "bool, expected a number")
        if self.type is int:
            if not isinstance(value, int | np.integer):
                hint = ", expected an integer"
                if isinstance(value, float | np.floating) and math.isfinite(value):
                    if float(value).is_integer():
                        hint += f" (write {int(value)} without a decimal point)"
                raise Problem("has the wrong type", type_name(value) + hint)
            number: float | int = int(value)
            if not -INT_MAX - 1 <= number <= INT_MAX:
                raise Problem("is too large", "does not fit a 64-bit integer")
        else:
            if isinstance(value, int | np.integer):
                try:
                    number = float(int(value))
                except OverflowError:
                    raise Problem("is too large", "does not fit a float") from None
            elif isinstance(value, float | np.floating):
                number = float(value)
            else:
                raise Problem("has the wrong type", f"{type_name(value)}, expected a number")
            if not math.isfinite(number):
                raise Problem("is not finite")
        if not (self.off is not None and number == self.off) and not self._in_range(number):
            raise Problem("is out of range")
        return number

    def _check_list(self, value: Any) -> list:
        """An array of arrays of finite numbers (e.g. ``[[duration, V], …]``), as lists."""
        if not isinstance(value, list | tuple):
            raise Problem("has the wrong type", f"{type_name(value)}, expected an array")
        out = []
        for row in value:
            if not isinstance(row, list | tuple):
                raise Problem(
                    "has the wrong type", f"an element is {type_name(row)}, expected an array"
                )
            items = []
            for x in row:
                if isinstance(x, bool | np.bool_) or not isinstance(x, int | float | np.number):
                    raise Problem(
                        "has the wrong type", f"{type_name(x)} in an array, expected a number"
                    )
                if not math.isfinite(float(x)):
                    raise Problem("is not finite")
                items.append(float(x))
            out.append(items)
        return out

    def _check_str(self, value: Any) -> str:
        if not isinstance(value, str):
            raise Problem("has the wrong type", f"{type_name(value)}, expected a string")
        if "\x00" in value or any("\ud800" <= c <= "\udfff" for c in value):
            raise Problem("is not valid text", "contains NUL or an unpaired surrogate")
        if self.choices is not None and value not in self.choices:
            close = difflib.get_close_matches(value, self.choices, n=1, cutoff=0.5)
            folded = [c for c in self.choices if c.lower() == value.strip().lower()]
            hint = folded or close
            raise Problem("is not a valid choice", f'did you mean "{hint[0]}"?' if hint else "")
        return value

    def _in_range(self, x: float) -> bool:
        if self.minimum is not None:
            if x < self.minimum or (self.exclusive_minimum and x == self.minimum):
                return False
        if self.maximum is not None:
            if x > self.maximum or (self.exclusive_maximum and x == self.maximum):
                return False
        return True


class Problem(Exception):
    """A field-level failure (what is wrong, and a detail), turned into a ConfigError."""

    def __init__(self, what: str, detail: str = "") -> None:
        super().__init__(what)
        self.what = what
        self.detail = detail


def parameter(
    default: Any = dataclasses.MISSING,
    *,
    doc: str,
    unit: str = "",
    minimum: float | None = None,
    maximum: float | None = None,
    exclusive_minimum: bool = False,
    exclusive_maximum: bool = False,
    choices: tuple[str, ...] | None = None,
    note: str = "",
    off: Any = None,
    type: type | None = None,  # noqa: A002 - the Field attribute's name
    config: bool = True,
    default_factory: Any = dataclasses.MISSING,
) -> Any:
    """A dataclass field with its unit, doc and range (see :class:`Field` for the arguments).

    ``type`` defaults to the type of ``default`` (of ``off`` when the default is None);
    ``default_factory`` (a sub-table, e.g. a boundary condition) gives ``type = dict``.
    """
    spec = {
        "doc": doc,
        "unit": unit,
        "minimum": minimum,
        "maximum": maximum,
        "exclusive_minimum": exclusive_minimum,
        "exclusive_maximum": exclusive_maximum,
        "choices": choices,
        "note": note,
        "off": off,
        "type": type,
        "config": config,
    }
    kw: dict[str, Any] = {"metadata": {METADATA_KEY: spec}}
    if default_factory is not dataclasses.MISSING:
        kw["default_factory"] = default_factory
    else:
        kw["default"] = default
    return dataclasses.field(**kw)


def fields_of(cls: type, config_only: bool = False) -> tuple[Field, ...]:
    """The :class:`Field` of every :func:`parameter` keyword of the dataclass ``cls``.

    Args:
        cls: a dataclass (or an instance of one).
        config_only: only the fields that are configuration keys.

    The ``default`` is the TOML value: the ``off`` value for a ``None`` default, and for a
    keyword made by ``default_factory`` (``type`` is ``dict``: a sub-table, e.g. a boundary
    condition) the default object itself. Cached per class.
    """
    every = _fields(cls if isinstance(cls, type) else type(cls))
    return tuple(f for f in every if f.config) if config_only else every


@functools.cache
def _fields(cls: type) -> tuple[Field, ...]:
    out = []
    for f in dataclasses.fields(cls):
        spec = f.metadata.get(METADATA_KEY)
        if spec is None:
            continue
        spec = dict(spec)
        kind = spec.pop("type")
        if f.default_factory is not dataclasses.MISSING:
            default: Any = f.default_factory()
            kind = kind or dict
        elif f.default is not dataclasses.MISSING:
            default = f.default
        else:
            default = None
        if default is None:
            default = spec["off"]
        if kind is None:
            kind = type(default)
        if kind is float and isinstance(default, int) and not isinstance(default, bool):
            default = float(default)
        out.append(Field(f.name, kind, default, **spec))
    return tuple(out)


def validate_parameters(obj: Any, prefix: str) -> None:
    """Check every :func:`parameter` keyword of the frozen dataclass ``obj`` (in
    ``__post_init__``); numbers are stored converted (an int for a float keyword becomes a
    float, an integral float for an int keyword an int).

    Raises:
        ConfigError (a ``ValueError``): ``"{prefix}.{name} = {value}: must be {allowed}"``.
    """
    for field in fields_of(type(obj)):
        if field.type is dict:
            continue
        value = getattr(obj, field.name)
        if value is None and field.off is not None:
            continue
        given = value
        if field.type is int and isinstance(value, float | np.floating):
            if math.isfinite(value) and float(value).is_integer():
                value = int(value)
        try:
            converted = dataclasses.replace(field, off=None).check(value)
        except Problem:
            key = f"{prefix}.{field.name}"
            shown = repr(given) if isinstance(given, str) else show_value(given)
            raise ConfigError(
                f"{key} = {shown}: must be {field.requirement()}", key, given
            ) from None
        object.__setattr__(obj, field.name, converted)


# ----------------------------------------------------------------------------- value text


def number_text(x: float) -> str:
    """``2`` for 2.0, ``1e-10`` for 1e-10: a bound as a user reads it."""
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else repr(float(x))


def type_name(value: Any) -> str:
    """The TOML-ish name of a value's type: ``bool``, ``int``, ``float``, ``str``, ``table``."""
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


def show_value(value: Any) -> str:
    """A value as a user would have written it in TOML (truncated)."""
    if isinstance(value, bool | np.bool_):
        text = "true" if value else "false"
    elif isinstance(value, str):
        text = toml_string(value) if len(value) <= 60 else toml_string(value[:57]) + "…"
    elif isinstance(value, float | np.floating):
        text = float_text(float(value))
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


def toml_value(value: Any) -> str:
    """A bool, string, int, float or an array of them as TOML text."""
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return toml_string(value)
    if isinstance(value, int):
        return str(value)
    return float_text(float(value))


def float_text(x: float) -> str:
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


def toml_string(text: str) -> str:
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
