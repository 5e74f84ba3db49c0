"""Parameter sweeps: every combination of a few configuration values, run and tabulated.

A sweep file (TOML)::

    base = "demo"               # a preset name or a config file (relative to this file)
    realisations = 1            # packings per combination (run.seed = seed, seed + 1, ...)
    [set]                       # fixed overrides of every run
    "run.duration" = 0.002
    [vary]                      # the grid: every combination of these lists
    "walls.normal_stress" = [1e6, 2e6]
    "fluid.permeability_prefactor" = [4.6e-11, 4.6e-15]

:func:`run_sweep` validates the whole file first (unknown top-level keys, empty or non-list
``[vary]`` entries, keys the configuration does not know — with the configuration's
did-you-mean messages —, and every value of every combination through
:func:`poregrain.config.load_config`), then runs each combination and realisation into
``DIR/<name>/`` (e.g. ``normal_stress=1e6_r0``) on a local process pool or a Dask cluster,
exactly as the campaign does (:func:`poregrain.ensemble.plan.plan_run`; finished runs are
skipped, interrupted ones resume from their newest checkpoint), and writes ``DIR/sweep.nc``.

``sweep.nc`` (netCDF4 through h5netcdf; ``xarray.open_dataset("DIR/sweep.nc")``) is a
Dataset on the dimensions named by the varied keys (coordinates: their values) and
``realisation`` (with a ``seed`` coordinate), holding per run: ``friction_mean`` and
``friction_std`` (steady μ_a, the run's ``summary.json`` headline), ``pressure_mean``
(steady P̄ [Pa]), ``porosity_mean`` (steady Φ̄), ``events`` (sustained liquefaction
events, :func:`poregrain.analysis.drained.sustained_events`), ``wall_time`` (simulation wall
time over all legs [s]), ``steps``, ``stop_reason``, ``error`` and ``run`` (the folder name).
A run that failed holds NaN (and its error); the sweep still writes the table.

The realisation index only changes ``run.seed``, the packing's random seed (the only
random input of a run): realisation ``r`` uses ``run.seed + r`` (``run.seed`` from the base
or ``[set]``; it cannot also be in ``[vary]`` when realisations > 1).

CLI: ``poregrain sweep SWEEP.toml --out DIR [--workers N] [--scheduler ADDRESS]
[--dry-run]``.
"""

from __future__ import annotations

import argparse
import difflib
import itertools
import json
import math
import os
import re
import sys
import time
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["SWEEP_FILE", "Sweep", "SweepRun", "load_sweep", "register", "run_sweep"]

#: Name of the results table in the sweep folder.
SWEEP_FILE = "sweep.nc"

_TOP_KEYS = ("base", "realisations", "set", "vary", "description")
_SCALARS = (bool, int, float, str)


@dataclass(frozen=True)
class SweepRun:
    """One run of a sweep: its grid index, realisation, overrides and folder name."""

    index: tuple[int, ...]
    realisation: int
    overrides: tuple[str, ...]
    name: str


@dataclass
class Sweep:
    """A validated sweep file (:func:`load_sweep`).

    Attributes:
        base: the preset name or the config file path.
        base_is_file: whether ``base`` is a config file.
        realisations: packings per combination (≥ 1).
        fixed: ``{"section.key": value}`` of ``[set]``.
        vary: ``{"section.key": [values]}`` of ``[vary]``, in file order.
        seed: ``run.seed`` of realisation 0.
        source: the sweep file (or None).
    """

    base: str
    base_is_file: bool
    realisations: int
    fixed: dict[str, Any]
    vary: dict[str, list[Any]]
    seed: int
    source: str | None = None
    runs: list[SweepRun] = field(default_factory=list)

    def config(self, run: SweepRun) -> Any:
        """The validated :class:`~poregrain.config.Config` of one run."""
        from poregrain.config import load_config

        if self.base_is_file:
            return load_config(self.base, overrides=run.overrides)
        return load_config(preset=self.base, overrides=run.overrides)


def _error(text: str, key: str | None = None, value: Any = None) -> Exception:
    from poregrain.errors import ConfigError

    return ConfigError(text, key, value)


def _flatten(table: Any, name: str, where: str) -> dict[str, Any]:
    """``{"run.duration": 1}`` or ``{"run": {"duration": 1}}`` → ``{"run.duration": 1}``."""
    if not isinstance(table, Mapping):
        raise _error(f"[{name}] must be a table of section.key = value{where}", name, table)
    out: dict[str, Any] = {}
    for key, value in table.items():
        if isinstance(value, Mapping):
            for sub, inner in value.items():
                out[f"{key}.{sub}"] = inner
        else:
            out[str(key)] = value
    return out


def _override(key: str, value: Any, where: str) -> str:
    """``key=value`` in the CLI's ``--set`` syntax (a TOML value)."""
    from poregrain.config import _toml_value

    if not isinstance(value, _SCALARS):
        raise _error(
            f"{key} = {value!r}{where} must be a number, a string or a boolean", key, value
        )
    return f"{key}={_toml_value(value)}"


def _value_text(value: Any) -> str:
    from poregrain.config import _float_text

    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return _float_text(value)
    return re.sub(r"[^A-Za-z0-9.+-]+", "-", str(value)).strip("-") or "x"


def _short_names(keys: Sequence[str]) -> dict[str, str]:
    """The key's leaf (``normal_stress``) unless two varied keys share it."""
    leaves = [k.rsplit(".", 1)[-1] for k in keys]
    return {k: (leaf if leaves.count(leaf) == 1 else k) for k, leaf in zip(keys, leaves)}


def load_sweep(
    source: str | os.PathLike | Mapping[str, Any], relative_to: str | os.PathLike | None = None
) -> Sweep:
    """Read and validate a sweep file (or its parsed table) before anything runs.

    Args:
        source: the sweep TOML file, or its content as a mapping.
        relative_to: folder a relative ``base`` config file is looked up in (default the
            sweep file's folder, or the working directory for a mapping).

    Returns:
        The :class:`Sweep`, with every run's overrides and folder name in ``runs``.

    Raises:
        ConfigError: unreadable file, unknown top-level key, bad ``base``/``realisations``,
            an empty or non-list ``[vary]`` entry, an unknown configuration key (with a
            suggestion) or an invalid value in any combination.
    """
    from poregrain.config import load_config

    where = ""
    if isinstance(source, Mapping):
        data = dict(source)
        folder = Path(relative_to) if relative_to is not None else Path.cwd()
        name = None
    else:
        path = Path(source)
        where = f" (in {path})"
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError) as err:
            raise _error(f"cannot read sweep file {path}: {err}", "sweep", str(path)) from None
        except tomllib.TOMLDecodeError as err:
            raise _error(f"{path} is not valid TOML: {err}", "sweep", str(path)) from None
        folder = Path(relative_to) if relative_to is not None else path.parent
        name = str(path)
    for key in data:
        if key not in _TOP_KEYS:
            close = difflib.get_close_matches(str(key), _TOP_KEYS, n=1, cutoff=0.5)
            hint = f'; did you mean "{close[0]}"?' if close else ""
            raise _error(
                f'unknown sweep key "{key}"{hint}{where}; allowed: {", ".join(_TOP_KEYS[:4])}',
                str(key),
            )
    base = data.get("base", "demo")
    if not isinstance(base, str) or not base:
        raise _error(f"base = {base!r}{where} must be a preset name or a config file", "base")
    base_file = folder / base
    is_file = base.endswith(".toml") or "/" in base or base_file.is_file()
    if is_file:
        if not base_file.is_file():
            raise _error(f"base config file {base_file} does not exist{where}", "base", base)
        base = str(base_file)
    else:
        from poregrain.config import _resolve_preset

        base = _resolve_preset(base)  # unknown preset: did-you-mean and the list
    realisations = data.get("realisations", 1)
    if isinstance(realisations, bool) or not isinstance(realisations, int) or realisations < 1:
        raise _error(
            f"realisations = {realisations!r}{where} must be a whole number >= 1",
            "realisations",
            realisations,
        )
    fixed = _flatten(data.get("set", {}), "set", where)
    vary = _flatten(data.get("vary", {}), "vary", where)
    for key, values in vary.items():
        if not isinstance(values, list):
            raise _error(
                f"[vary] {key} = {values!r}{where} must be a list of values, e.g. [1e6, 2e6]",
                key,
                values,
            )
        if not values:
            raise _error(f"[vary] {key} is an empty list{where}", key, values)
        if len(set(map(repr, values))) != len(values):
            raise _error(f"[vary] {key} repeats a value{where}", key, values)
        if key in fixed:
            raise _error(f"{key} is both in [set] and in [vary]{where}", key)
    if realisations > 1 and "run.seed" in vary:
        raise _error(
            f"run.seed cannot be varied when realisations > 1 (realisation r uses "
            f"run.seed + r){where}",
            "run.seed",
        )
    fixed_overrides = [_override(k, v, where) for k, v in fixed.items()]

    def config(overrides: Sequence[str], table: str) -> Any:
        from poregrain.errors import ConfigError

        try:
            if is_file:
                return load_config(base, overrides=overrides)
            return load_config(preset=base, overrides=overrides)
        except ConfigError as err:  # name the sweep file's table, not a --set option
            text = re.sub(r" \(in --set [^)]*\)", "", str(err))
            loc = f"[{table}] of {name}" if name else f"[{table}]"
            raise ConfigError(f"{text} (in {loc})", err.key, err.value, err.allowed) from None

    seed = int(config(fixed_overrides, "set")["run"]["seed"])
    for key, values in vary.items():  # each value once: names the key and value at fault
        for value in values:
            config([*fixed_overrides, _override(key, value, where)], "vary")
    sweep = Sweep(base, is_file, realisations, fixed, vary, seed, name)
    keys = list(vary)
    short = _short_names(keys)
    names: set[str] = set()
    for index in itertools.product(*(range(len(vary[k])) for k in keys)):
        chosen = [_override(k, vary[k][i], where) for k, i in zip(keys, index)]
        for r in range(realisations):
            overrides = [*fixed_overrides, *chosen]
            if realisations > 1 or "run.seed" not in vary:
                overrides.append(f"run.seed={seed + r}")
            parts = [f"{short[k]}={_value_text(vary[k][i])}" for k, i in zip(keys, index)]
            run_name = "_".join([*parts, f"r{r}"])
            if run_name in names or len(run_name) > 200:
                run_name = "run_" + "-".join(map(str, index)) + f"_r{r}"
            names.add(run_name)
            sweep.runs.append(SweepRun(tuple(index), r, tuple(overrides), run_name))
    for run in sweep.runs:  # cross-field checks of every combination
        sweep.config(run)
    return sweep


# ----------------------------------------------------------------------------- running
def run_sweep(
    sweep: str | os.PathLike | Sweep,
    out: str | os.PathLike,
    workers: int = 1,
    scheduler: Any = None,
    log: Callable[[str], None] | None = None,
    only: Sequence[int] | None = None,
) -> Any:
    """Run every combination of a sweep into ``out/<run>/`` and write ``out/sweep.nc``.

    Args:
        sweep: a sweep file or a :class:`Sweep` (:func:`load_sweep`).
        out: sweep folder.
        workers: processes of the local pool (ignored with ``scheduler``).
        scheduler: a Dask scheduler address (``"tcp://host:8786"``) or a
            ``distributed.Client``; None runs on a local process pool.
        log: one-line progress messages (default stderr).
        only: run only these runs (indices into ``sweep.runs``, as listed by ``--dry-run``;
            e.g. one per SLURM array task); the table still covers every run, NaN for
            those not finished.

    Returns:
        The results as an ``xarray.Dataset`` (also written to ``out/sweep.nc``).

    Raises:
        ConfigError: an invalid sweep, or a run folder holding another configuration;
            raised before any run starts.
    """
    from poregrain.ensemble.execute import run_dask, run_pool
    from poregrain.ensemble.plan import SKIP, plan_run

    say = log or (lambda text: print(text, file=sys.stderr, flush=True))
    if not isinstance(sweep, Sweep):
        sweep = load_sweep(sweep)
    if scheduler is None and int(workers) < 1:
        raise _error(f"workers must be at least 1, not {workers}", "workers", workers)
    chosen = sweep.runs
    if only is not None:
        bad = [i for i in only if not 0 <= int(i) < len(sweep.runs)]
        if bad:
            raise _error(
                f"run index {bad[0]} out of range: the sweep has {len(sweep.runs)} runs "
                f"(0..{len(sweep.runs) - 1})",
                "only",
                bad[0],
            )
        chosen = [sweep.runs[int(i)] for i in only]
    root = Path(out)
    configs = {run.name: sweep.config(run) for run in sweep.runs}
    plans = {run.name: plan_run(root / run.name, configs[run.name]) for run in chosen}
    root.mkdir(parents=True, exist_ok=True)
    _replace_text(root / "sweep.toml", _sweep_text(sweep))
    todo = [run.name for run in chosen if plans[run.name] != SKIP]
    say(f"sweep: {len(chosen)} runs, {len(chosen) - len(todo)} finished, {len(todo)} to run")
    errors: dict[str, str | None] = {}
    if todo:
        jobs = [(n, configs[n], str(root / n), plans[n], False) for n in todo]
        runner = run_dask if scheduler is not None else run_pool
        for i, rec in enumerate(runner(jobs, scheduler if scheduler is not None else int(workers))):
            errors[rec["preset"]] = rec["error"]
            state = rec.get("held") or rec["error"] or rec.get("stop_reason")
            say(f"sweep: [{i + 1}/{len(todo)}] {rec['preset']} {rec['action']}: {state}")
    data = _collect(sweep, root, configs, errors)
    _write(data, root / SWEEP_FILE)
    say(f"sweep: wrote {root / SWEEP_FILE}")
    return data


def _replace_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{time.time_ns():x}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _sweep_text(sweep: Sweep) -> str:
    """The resolved sweep as TOML, kept next to the runs."""
    from poregrain.config import _toml_string, _toml_value

    lines = [
        "# the sweep that made this folder (resolved)",
        f"base = {_toml_string(sweep.base)}",
        f"realisations = {sweep.realisations}",
        "[set]",
    ]
    lines += [f"{_toml_string(k)} = {_toml_value(v)}" for k, v in sweep.fixed.items()]
    lines.append("[vary]")
    for k, values in sweep.vary.items():
        lines.append(f"{_toml_string(k)} = [{', '.join(_toml_value(v) for v in values)}]")
    return "\n".join(lines) + "\n"


def _events(root: Path, config: Any) -> float:
    """Sustained liquefaction events (:func:`poregrain.analysis.drained.sustained_events`)."""
    from poregrain.analysis.drained import sustained_events
    from poregrain.analysis.run_analysis import run_parameters
    from poregrain.write.readers import read_timeseries

    ts = read_timeseries(root / "output.h5")
    return float(sustained_events(ts, run_parameters(config.to_dict(), ts))["count"])


def _record(root: Path, config: Any) -> dict[str, Any]:
    """Headline numbers of one run folder (NaN where missing)."""
    from poregrain.ensemble.legs import LEGS_FILE

    nan = math.nan
    rec: dict[str, Any] = {
        "friction_mean": nan,
        "friction_std": nan,
        "pressure_mean": nan,
        "porosity_mean": nan,
        "events": nan,
        "wall_time": nan,
        "steps": -1,
        "stop_reason": "",
        "error": "",
    }
    try:
        summary = json.loads((root / "summary.json").read_text())
    except (OSError, ValueError):
        rec["error"] = _MISSING
        return rec
    head = summary.get("headline") or {}

    def num(name: str, stat: str) -> float:
        value = (head.get(name) or {}).get(stat)
        return float(value) if isinstance(value, int | float) else nan

    rec["friction_mean"] = num("friction", "mean")
    rec["friction_std"] = num("friction", "std")
    rec["pressure_mean"] = num("pressure_mean", "mean")
    rec["porosity_mean"] = num("porosity", "mean")
    rec["steps"] = int(summary.get("steps") or -1)
    rec["stop_reason"] = str(summary.get("stop_reason") or "")
    try:
        legs = json.loads((root / LEGS_FILE).read_text())
        walls = [leg.get("wall_time_s") for leg in legs]
        rec["wall_time"] = float(sum(w for w in walls if isinstance(w, int | float)))
    except (OSError, ValueError, TypeError):
        wall = summary.get("wall_time_s")
        rec["wall_time"] = float(wall) if isinstance(wall, int | float) else nan
    try:
        rec["events"] = _events(root, config)
    except (OSError, KeyError, ValueError) as err:
        rec["error"] = f"events: {err}".splitlines()[0]
    return rec


_MISSING = "not run yet (no summary.json)"

_VARIABLES: dict[str, tuple[str, str]] = {
    "friction_mean": ("1", "apparent friction mu_a, mean over the steady part"),
    "friction_std": ("1", "apparent friction mu_a, standard deviation over the steady part"),
    "pressure_mean": ("Pa", "mean excess pore pressure P, mean over the steady part"),
    "porosity_mean": ("1", "porosity Phi, mean over the steady part"),
    "events": (
        "1",
        "number of sustained liquefaction events (mu_a <= 0 for >= 1e-4 s, load on the fluid)",
    ),
    "wall_time": ("s", "wall time of the simulation, all legs"),
    "steps": ("1", "time steps done"),
    "stop_reason": ("", "why the run stopped (stop_time = finished)"),
    "error": ("", "error of the run's last leg, empty if none"),
    "run": ("", "run folder, relative to the sweep folder"),
}


def _collect(
    sweep: Sweep, root: Path, configs: Mapping[str, Any], errors: Mapping[str, str | None]
) -> Any:
    import numpy as np
    import xarray as xr

    from poregrain.version import __version__

    keys = list(sweep.vary)
    shape = (*(len(sweep.vary[k]) for k in keys), sweep.realisations)
    dims = (*keys, "realisation")
    arrays: dict[str, np.ndarray] = {}
    for name in _VARIABLES:
        if name in ("stop_reason", "error", "run"):
            arrays[name] = np.full(shape, "", dtype=object)
        elif name == "steps":
            arrays[name] = np.full(shape, -1, dtype=np.int64)
        else:
            arrays[name] = np.full(shape, math.nan)
    for run in sweep.runs:
        rec = _record(root / run.name, configs[run.name])
        if errors.get(run.name):
            rec["error"] = str(errors[run.name])
        rec["run"] = run.name
        at = (*run.index, run.realisation)
        for name in _VARIABLES:
            arrays[name][at] = rec[name]
    coords: dict[str, Any] = {k: (k, _coordinate(sweep.vary[k])) for k in keys}
    coords["realisation"] = ("realisation", np.arange(sweep.realisations))
    if "run.seed" not in sweep.vary:
        coords["seed"] = ("realisation", sweep.seed + np.arange(sweep.realisations))
    ds = xr.Dataset(
        {
            name: (
                dims,
                arrays[name],
                {"units": unit, "long_name": text} if unit else {"long_name": text},
            )
            for name, (unit, text) in _VARIABLES.items()
        },
        coords=coords,
    )
    for k in keys:
        ds[k].attrs["long_name"] = f"configuration key {k}"
    ds["realisation"].attrs["long_name"] = "realisation (packing seed run.seed + realisation)"
    ds.attrs.update(
        {
            "title": "poregrain sweep",
            "base": sweep.base,
            "fixed": json.dumps(sweep.fixed),
            "varied": json.dumps(keys),
            "poregrain_version": __version__,
            "steady_part": "t >= run.steady_from * run.duration (summary.json headline)",
        }
    )
    return ds


def _coordinate(values: Sequence[Any]) -> Any:
    import numpy as np

    if all(isinstance(v, str) for v in values):
        return np.array(values, dtype=object)
    if all(isinstance(v, bool) for v in values):
        return np.array(values, dtype=bool)
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return np.array(values, dtype=np.int64)
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
        return np.array(values, dtype=float)
    return np.array([str(v) for v in values], dtype=object)


def _write(ds: Any, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{time.time_ns():x}.tmp")
    try:
        ds.to_netcdf(tmp, engine="h5netcdf")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


# ----------------------------------------------------------------------------- CLI
def _sweep_command(args: argparse.Namespace) -> int:
    from poregrain.errors import PoregrainError

    try:
        try:
            workers = int(args.workers)
        except ValueError:
            raise ValueError(f"--workers must be a whole number, not {args.workers!r}") from None
        only = None
        if args.only:
            try:
                only = [int(i) for i in args.only.split(",") if i.strip()]
            except ValueError:
                raise ValueError(f"--only must list run indices, not {args.only!r}") from None
        sweep = load_sweep(args.file)
        if args.dry_run:
            from poregrain.ensemble.plan import plan_run

            for i, run in enumerate(sweep.runs):
                action = plan_run(Path(args.out) / run.name, sweep.config(run))
                print(f"{i:4d}  {action:>6}  {run.name}  {' '.join(run.overrides)}")
            return 0
        ds = run_sweep(sweep, args.out, workers=workers, scheduler=args.scheduler, only=only)
    except (PoregrainError, ValueError) as err:
        print(f"poregrain sweep: error: {str(err).splitlines()[0]}", file=sys.stderr)
        return 2
    from poregrain.run_folder import ENDED

    # with --only, what this command ran (another task's runs are that task's business)
    mine = {sweep.runs[i].name for i in only} if only is not None else None
    rows = zip(
        ds["run"].values.ravel(), ds["error"].values.ravel(), ds["stop_reason"].values.ravel()
    )
    rows = [(str(r), e, s) for r, e, s in rows if mine is None or str(r) in mine]
    failed = [r for r, e, _ in rows if e]
    waiting = [r for r, e, s in rows if not e and s not in ENDED]
    print(f"results: {Path(args.out) / SWEEP_FILE}")
    if waiting:
        print(f"unfinished runs (run the same command again to continue): {', '.join(waiting)}")
    from poregrain.ensemble.cli import exit_status

    return exit_status(failed)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``sweep`` to the main parser's subcommands."""
    from poregrain.ensemble.cli import add_pool_arguments

    p = subparsers.add_parser(
        "sweep",
        help="run every combination of a sweep file (resumable), write sweep.nc",
        description=__doc__.splitlines()[0],
    )
    p.add_argument("file", help="sweep TOML file (base, realisations, [set], [vary])")
    p.add_argument("--out", required=True, help="sweep folder (one run folder per combination)")
    add_pool_arguments(p)
    p.add_argument(
        "--only", metavar="I[,J...]", help="run only these runs (indices from --dry-run)"
    )
    p.add_argument("--dry-run", action="store_true", help="list the runs and what each needs")
    p.set_defaults(func=_sweep_command)
