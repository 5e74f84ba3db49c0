"""From a validated configuration to a finished run folder.

This is what ``poregrain run`` does, as a library function a Python user (or the campaign
runner) calls: build the exact objects of the style guide — a layer prepared by
:func:`poregrain.grains.preparation.prepare_layer`, a :class:`poregrain.model.Model`, a
:class:`poregrain.simulation.Simulation` with an HDF5 writer, a checkpointer and a progress
bar — run it, and write ``summary.json`` and the figures.

Run folder layout: ``config.toml`` (resolved configuration), ``output.h5`` (time series and
snapshots, see docs/output.md), ``checkpoints/``, ``summary.json``, ``figures/``.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from . import __version__
from .config import Config, load_config
from .errors import ConfigError
from .grains.hertz_mindlin import HertzMindlin
from .grains.preparation import prepare_layer
from .model import Model, time_step
from .walls.shear_walls import ShearWalls

RUN_FILES = ("config.toml", "output.h5", "summary.json")


def pore_fluid(section) -> Any:
    """A :class:`poregrain.fluid.PoreFluid` from the ``[fluid]`` section (None if disabled)."""
    if not section["enabled"]:
        return None
    from .fluid.boundary_conditions import Drained, PartiallyDrained, Undrained
    from .fluid.pore_fluid import PoreFluid

    def wall(side: str):
        kind = section[side]
        if kind == "drained":
            return Drained(pressure=section[f"{side}_pressure"])
        if kind == "undrained":
            return Undrained()
        return PartiallyDrained(
            permeability=section[f"{side}_permeability"],
            thickness=section[f"{side}_thickness"],
            pressure=section[f"{side}_pressure"],
        )

    return PoreFluid(
        compressibility=section["compressibility"],
        viscosity=section["viscosity"],
        density=section["density"],
        permeability_prefactor=section["permeability_prefactor"],
        grid_spacing=section["grid_spacing"],
        bottom=wall("bottom"),
        top=wall("top"),
        permeability_floor=section["permeability_floor"] or None,
        permeability_cap=section["permeability_cap"] or None,
        forcing=section["forcing"],
        mode=section["mode"],
        substeps=section["substeps"],
    )


def build_model(
    config: Config,
    progress: Callable[[str], None] | None = None,
) -> tuple[Model, dict]:
    """Prepare (or load from the cache) the layer and build the model of ``config``.

    Returns (model, info) where info holds the preparation report and the time step.
    """
    say = progress or (lambda text: None)
    g = config["grains"]
    contact = HertzMindlin(
        young_modulus=g["young_modulus"],
        poisson_ratio=g["poisson_ratio"],
        friction=g["friction"],
        damping=g["damping"],
        damping_mode=g["damping_mode"],
        density=g["density"],
    )
    lay = config["layer"]
    w = config["walls"]
    t0 = time.perf_counter()
    say(
        f"preparing a {lay['columns']}x{lay['rows']} layer under {w['normal_stress']:.3g} Pa "
        f"({lay['preparation']}; cached after the first time)"
    )
    state, box, report = prepare_layer(
        lay["columns"],
        lay["rows"],
        lay["diameter"],
        w["normal_stress"],
        contact,
        seed=config["run"]["seed"],
        preparation=lay["preparation"],
        friction=lay["preparation_friction"],
        cache=lay["packing_cache"] or None,
    )
    report["seconds"] = time.perf_counter() - t0
    walls = ShearWalls(
        normal_stress=w["normal_stress"],
        shear_velocity=w["shear_velocity"],
        wall_mass=w["wall_mass"] or None,
    )
    grav = config["gravity"]
    model = Model(
        state,
        box,
        contact,
        walls,
        fluid=pore_fluid(config["fluid"]),
        gravity=(grav["x"], grav["y"]),
        buoyancy=grav["buoyancy"],
        parallel=config["run"]["parallel"],
    )
    if model.fluid is not None:
        # far beyond any physical pressure of the layer: a diagnosis, not a limit
        model.fluid.pressure_bound = 1e3 * max(w["normal_stress"], 1e5)
    run = config["run"]
    step = time_step(contact, state, box, w["normal_stress"], run["dt_safety"])
    dt = run["dt"] or step["dt"]
    info = {"preparation": report, "time_step": step, "dt": dt}
    say(
        f"layer ready: {state.n_free} grains, porosity {report['porosity']:.4f}, "
        f"dt = {dt:.3e} s ({'set' if run['dt'] else 'automatic'}, safety {run['dt_safety']}, "
        f"fastest contact period {step['period']:.3e} s)"
    )
    if model.fluid is not None:
        k = model.fluid.use_time_step(model, dt)
        how = "automatic" if model.fluid.params.substeps == 0 else "set"
        say(
            f"pore fluid: {model.fluid.field.ny}x{model.fluid.field.nx} grid, solved every "
            f"{k} grain step{'s' if k > 1 else ''} ({how}; fluid.substeps = 1 is the paper's "
            "per-step coupling)"
        )
    return model, info


def run_case(
    config: Config,
    out: str | os.PathLike,
    resume: bool = False,
    progress: bool | None = None,
    figures: bool = True,
    log: Callable[[str], None] | None = None,
) -> dict:
    """Run ``config`` into the folder ``out``; returns the summary (also in summary.json).

    Args:
        config: a validated configuration (:func:`poregrain.config.load_config`).
        out: run folder (created).
        resume: continue from the newest valid checkpoint in ``out/checkpoints``; the
            configuration must be the one stored in ``out/config.toml``.
        progress: show a progress bar (default: the config's ``run.progress``).
        figures: draw the figures into ``out/figures`` at the end.
        log: where to print one-line messages (default stderr).
    """
    from .schedules import TimeInterval, WallTimeInterval
    from .simulation import Simulation
    from .write.checkpoint import Checkpointer
    from .write.hdf5 import HDF5Writer, read_timeseries
    from .write.progress import ProgressBar
    from .write.summary import write_summary

    say = log or (lambda text: print(text, file=sys.stderr, flush=True))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    stored = out / "config.toml"
    if resume:
        if not stored.exists():
            raise ConfigError(f"cannot resume: {stored} does not exist", "resume", str(out))
        config = load_config(stored)
    else:
        tmp = stored.with_suffix(".toml.tmp")
        tmp.write_text(config.to_toml())
        os.replace(tmp, stored)
    model, info = build_model(config, say)
    run = config["run"]
    sim = Simulation(
        model, info["dt"], stop_time=run["duration"], wall_time_limit=run["wall_time_limit"] or None
    )
    meta = config.to_dict()
    writer = HDF5Writer(
        out / "output.h5",
        schedule=TimeInterval(run["output_interval"]),
        snapshot_schedule=TimeInterval(run["snapshot_interval"]),
        config=meta,
        seed=run["seed"],
        summary=False,
    )
    sim.add(writer)
    sim.add(
        Checkpointer(out / "checkpoints", schedule=WallTimeInterval(run["checkpoint_interval"]))
    )
    show = run["progress"] if progress is None else progress
    if show:
        sim.add(ProgressBar(total_time=run["duration"]))
    pickup: bool | Path = False
    if resume:
        from .write.checkpoint import list_checkpoints

        if (out / "checkpoints").is_dir() and list_checkpoints(out / "checkpoints"):
            pickup = out / "checkpoints"
        else:
            say(f"no checkpoint in {out / 'checkpoints'}: starting the run from the beginning")
    t0 = time.perf_counter()
    sim.run(pickup=pickup)
    wall = time.perf_counter() - t0
    ts = read_timeseries(out / "output.h5")
    steady = run["steady_from"] * run["duration"]
    path = write_summary(out, meta, __version__, run["seed"], info["dt"], ts, steady_from=steady)
    summary = json.loads(path.read_text())
    steps = sim.clock.iteration
    summary.update(
        {
            "stop_reason": sim.stop_reason,
            "simulated_time": sim.clock.time,
            "steps": steps,
            "wall_time_s": wall,
            "grain_steps_per_s": steps * model.state.n / wall if wall > 0 else math.nan,
            "time_step": info["time_step"],
            "preparation": info["preparation"],
            "model": model.describe(),
        }
    )
    _write_json(path, summary)
    if figures:
        try:
            from .plot.run import plot_run

            summary["figures"] = [str(p) for p in plot_run(out, animation=False)]
            _write_json(path, summary)
        except Exception as err:  # figures must never lose a finished run
            say(f"warning: figures failed: {err}")
    return summary


def _write_json(path: Path, data: dict) -> None:
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(data, indent=2, default=_jsonable))
    os.replace(tmp, path)


def _jsonable(obj: Any) -> Any:
    try:
        import numpy as np

        if isinstance(obj, np.generic):
            return obj.item()
        if isinstance(obj, np.ndarray):
            return obj.tolist()
    except ImportError:  # pragma: no cover
        pass
    return str(obj)
