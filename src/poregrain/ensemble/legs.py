"""The record of each leg of a run (a start or a continuation): ``<run>/campaign_legs.json``.

A run that is interrupted and continued has several legs; each appends its action, start,
wall times, stop reason, error and host, and the report sums the wall time over all legs.

Example:
    >>> import tempfile
    >>> root = Path(tempfile.mkdtemp())
    >>> append_leg(root, {"action": "fresh", "leg_wall_s": 1.5})
    >>> [leg["leg_wall_s"] for leg in read_legs(root)]
    [1.5]
"""

from __future__ import annotations

import datetime as _dt
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from poregrain.json_data import write_json

__all__ = ["LEGS_FILE", "append_leg", "now", "read_legs", "summary_fields"]

LEGS_FILE = "campaign_legs.json"


def now() -> str:
    """The current UTC time, ISO 8601 to the second."""
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def summary_fields(record: dict[str, Any], root: Path) -> None:
    """Copy stop reason, simulated time, steps and wall times from ``root/summary.json``."""
    try:
        summary = json.loads((root / "summary.json").read_text())
    except (OSError, ValueError):
        return
    for key in ("stop_reason", "simulated_time", "steps", "wall_time_s", "grain_steps_per_s"):
        record[key] = summary.get(key)


def append_leg(root: Path, record: Mapping[str, Any]) -> None:
    """Append one leg's record to ``root/campaign_legs.json`` (atomically)."""
    path = root / LEGS_FILE
    try:
        legs = json.loads(path.read_text())
    except (OSError, ValueError):
        legs = []
    keys = ("action", "started", "leg_wall_s", "wall_time_s", "stop_reason", "error", "host")
    legs.append({k: record.get(k) for k in keys})
    write_json(path, legs)


def read_legs(root: Path) -> list[dict[str, Any]]:
    """The legs recorded in ``root/campaign_legs.json`` (none if it is missing or broken)."""
    try:
        return list(json.loads((root / LEGS_FILE).read_text()))
    except (OSError, ValueError):
        return []
