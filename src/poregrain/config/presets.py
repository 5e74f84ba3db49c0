"""The bundled presets (``src/poregrain/presets/*.toml``): demo, D1 … D12, U13, U14 (Table 1),
then the loading protocols (cyclic-soil, spring-slider, stress-ramp, velocity-steps)."""

from __future__ import annotations

import difflib
import re
import tomllib
from importlib import resources
from typing import Any

from poregrain.errors import ConfigError


def preset_files() -> dict[str, Any]:
    """``{name: resource}`` of the preset files, in natural order."""
    folder = resources.files("poregrain").joinpath("presets")
    files = [p for p in folder.iterdir() if p.name.endswith(".toml")]
    return {p.name[: -len(".toml")]: p for p in sorted(files, key=lambda p: _natural(p.name))}


def _natural(name: str) -> tuple[Any, ...]:
    """Sort key: ``demo`` first, then ``D1, D2, …, D12, U13, U14``, then the others."""
    parts = re.split(r"(\d+)", name)
    group = 0 if name.split(".")[0] == "demo" else 1 if name[:1].isupper() else 2
    return (group, *(int(p) if p.isdigit() else p for p in parts))


def resolve_preset(name: Any) -> str:
    """The preset's exact name (case-insensitive match), or a ConfigError with a suggestion."""
    files = preset_files()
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


def read_preset(name: str) -> dict[str, Any]:
    """The preset's tables (without its ``description``)."""
    data = tomllib.loads(preset_files()[name].read_text(encoding="utf-8"))
    data.pop("description", None)
    return data


def list_presets() -> dict[str, str]:
    """``{name: description}`` of the bundled presets: ``demo``, ``D1`` … ``D12``, ``U13``,
    ``U14``, then the loading protocols.

    Example:
        >>> presets = list_presets()
        >>> list(presets)[:3], list(presets)[14:16]
        (['demo', 'D1', 'D2'], ['U14', 'cyclic-soil'])
    """
    out = {}
    for name, file in preset_files().items():
        data = tomllib.loads(file.read_text(encoding="utf-8"))
        out[name] = str(data.get("description", ""))
    return out
