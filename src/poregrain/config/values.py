"""`Config` and `Section`: the validated configuration as a read-only nested mapping."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

from poregrain.config.schema import SCHEMA
from poregrain.parameters import toml_value


class Section(Mapping[str, Any]):
    """A read-only mapping of one section's (or sub-table's) validated values, also readable
    as attributes: ``config.fluid.viscosity``, ``config.fluid.bottom.kind``."""

    __slots__ = ("_name", "_values")

    def __init__(self, name: str, values: Mapping[str, Any]) -> None:
        nested = {
            k: Section(f"{name}.{k}", v) if isinstance(v, Mapping) else v for k, v in values.items()
        }
        object.__setattr__(self, "_name", name)
        object.__setattr__(self, "_values", nested)

    @property
    def name(self) -> str:
        """The section name, e.g. ``"walls"`` or ``"fluid.bottom"``."""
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
        return f"Section({self._name!r}, {self.to_dict()!r})"

    def to_dict(self) -> dict[str, Any]:
        """A fresh plain dict (sub-tables as dicts)."""
        return {k: v.to_dict() if isinstance(v, Section) else v for k, v in self._values.items()}


class Config(Mapping[str, Section]):
    """A validated configuration: a read-only nested mapping ``config[section][key]``.

    Built only by :func:`~poregrain.config.validate` and :func:`~poregrain.config.load_config`,
    so every instance is valid. Values are plain Python ``float``/``int``/``bool``/``str``;
    a boundary condition is a sub-table (``config.fluid.bottom.kind``);
    ``config.walls.normal_stress`` works as well as ``config["walls"]["normal_stress"]``.

    Example:
        >>> from poregrain.config import validate
        >>> config = validate({"run": {"seed": 7}})
        >>> config["run"]["seed"], config.fluid.bottom.kind
        (7, 'drained')
    """

    __slots__ = ("_sections",)

    def __init__(self, values: Mapping[str, Mapping[str, Any]], *, _token: object = None):
        if _token is not BUILD_TOKEN:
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
        return (_unpickle, (self.to_dict(),))

    def __repr__(self) -> str:
        return f"Config({self.to_dict()!r})"

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """A fresh plain ``{section: {key: value}}`` dict (JSON- and TOML-serialisable;
        a sub-table is a nested dict)."""
        return {name: section.to_dict() for name, section in self._sections.items()}

    def to_toml(self) -> str:
        """The full configuration as TOML text; ``validate(tomllib.loads(text)) == self``."""
        lines = ["# poregrain configuration (every key; see docs/config.md)"]
        for name, section in self._sections.items():
            lines.extend(toml_table(name, section))
        return "\n".join(lines) + "\n"


def toml_table(name: str, values: Mapping[str, Any]) -> list[str]:
    """``[name]`` and its ``key = value`` lines, then its sub-tables as ``[name.key]``."""
    lines = ["", f"[{name}]"]
    lines += [f"{k} = {toml_value(v)}" for k, v in values.items() if not isinstance(v, Mapping)]
    for key, value in values.items():
        if isinstance(value, Mapping):
            lines.extend(toml_table(f"{name}.{key}", value))
    return lines


BUILD_TOKEN = object()


def _unpickle(values: Mapping[str, Mapping[str, Any]]) -> Config:
    """A pickled Config (its values were validated when it was built)."""
    return Config(values, _token=BUILD_TOKEN)
