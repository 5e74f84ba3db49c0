"""Small validation helpers shared by the parameter classes (clear errors before any work)."""

from __future__ import annotations

import math
from typing import Any

from .errors import ConfigError


def require(key: str, value: Any, ok: bool, allowed: str) -> None:
    """Raise :class:`ConfigError` naming ``key``, ``value`` and what is allowed unless ``ok``."""
    bad_number = isinstance(value, float) and not math.isfinite(value)
    if not ok or bad_number:
        raise ConfigError(
            f"{key} = {value!r} is not allowed: must be {allowed}", key, value, allowed
        )


def require_choice(key: str, value: Any, choices) -> None:
    """Raise :class:`ConfigError` unless ``value`` is one of ``choices``."""
    if value not in choices:
        raise ConfigError(
            f"{key} = {value!r} is not allowed: must be one of {', '.join(map(repr, choices))}",
            key,
            value,
            list(choices),
        )
