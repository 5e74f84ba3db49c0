"""Planning an ensemble of runs: their configurations, and what each run folder needs.

:func:`plan_configs` builds every run's configuration from presets (realisations
included) and :func:`plan_run` decides for one folder whether its run is finished
(``"skip"``), continues from a checkpoint (``"resume"``) or starts (``"fresh"``), refusing a
folder that holds another configuration. The Table 1 campaign
(:mod:`poregrain.paper.campaign`) and the sweep (:mod:`poregrain.ensemble.sweep`) plan their
runs with these.

Example:
    >>> SKIP, RESUME, FRESH
    ('skip', 'resume', 'fresh')
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from poregrain.config import load_config
from poregrain.errors import ConfigError
from poregrain.run_folder import ENDED
from poregrain.write.checkpoint import list_checkpoints

__all__ = ["FRESH", "RESUME", "SKIP", "plan_configs", "plan_run"]

SKIP, RESUME, FRESH = "skip", "resume", "fresh"


def _config_for(preset: str, duration: float | None, overrides: Sequence[str]) -> Any:
    extra = list(overrides)
    if duration is not None:
        extra.append(f"run.duration={float(duration)!r}")
    return load_config(preset=preset, overrides=extra)


def _differences(a: Mapping[str, Any], b: Mapping[str, Any]) -> list[str]:
    out = []
    for section in sorted(set(a) | set(b)):
        sa, sb = a.get(section, {}), b.get(section, {})
        for key in sorted(set(sa) | set(sb)):
            if sa.get(key) != sb.get(key):
                out.append(f"{section}.{key}: stored {sa.get(key)!r}, requested {sb.get(key)!r}")
    return out


def plan_configs(
    presets: Sequence[str],
    duration: float | None,
    overrides: Sequence[str],
    realisations: int = 1,
) -> dict[str, Any]:
    """The configuration of every run: ``{run: config}`` in the presets' order.

    A run is the preset's name, or with ``realisations`` = N > 1 ``"<preset>/r<i>"``
    (i = 1…N) with packing seed ``run.seed`` = s + i − 1 (s the preset's seed).
    """
    configs: dict[str, Any] = {}
    for p in presets:
        base = _config_for(p, duration, overrides)
        if realisations == 1:
            configs[p] = base
            continue
        seed = int(base["run"]["seed"])
        for i in range(1, realisations + 1):
            extra = [*overrides, f"run.seed={seed + i - 1}"]
            configs[f"{p}/r{i}"] = _config_for(p, duration, extra)
    return configs


def plan_run(directory: str | os.PathLike, config: Any) -> str:
    """What to do with ``directory`` for ``config``: ``"skip"`` (finished: summary.json with
    stop_reason "stop_time", or "criterion" when a configured stop criterion such as
    ``loading.stop_velocity`` ended it; :data:`poregrain.run_folder.ENDED`), ``"resume"`` (a
    checkpoint exists) or ``"fresh"``.

    Raises:
        ConfigError: the folder holds a run of another configuration.
    """
    directory = Path(directory)
    stored = directory / "config.toml"
    if not stored.exists():
        return FRESH
    try:
        previous = load_config(stored).to_dict()
    except ConfigError as err:
        raise ConfigError(
            f"{directory} holds an unreadable config.toml ({err}); delete the folder or use "
            "another --out",
            "out",
            str(directory),
        ) from err
    diff = _differences(previous, config.to_dict())
    if diff:
        raise ConfigError(
            f"{directory} holds a run with another configuration ({'; '.join(diff[:3])}); "
            "use another --out or delete that folder",
            "out",
            str(directory),
        )
    summary = directory / "summary.json"
    if summary.exists():
        try:
            if json.loads(summary.read_text()).get("stop_reason") in ENDED:
                return SKIP
        except (OSError, ValueError):
            pass
    checkpoints = directory / "checkpoints"
    if checkpoints.is_dir() and list_checkpoints(checkpoints):
        return RESUME
    return FRESH
