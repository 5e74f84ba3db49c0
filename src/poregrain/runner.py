"""From a validated configuration to a finished run folder.

This is what ``poregrain run`` does, as a library function a Python user (or the campaign
runner) calls: build the exact objects of the style guide — a layer prepared by
:func:`poregrain.preparation.prepare_layer`, a :class:`poregrain.model.Model`, a
:class:`poregrain.simulation.Simulation` with an HDF5 writer, a checkpointer and a progress
bar — run it, and write ``summary.json`` and the figures.

Building the objects (:func:`build_model`, :func:`pore_fluid`), the memory check and the run
itself (:func:`run_case`) are here; the run folder — its layout and safety checks
(:func:`prepare_run_folder`), the configuration fingerprint that guards a resume, recording
the summary — is :mod:`poregrain.run_folder` (its names are importable from here too).

* Resuming a finished run (``summary.json``: ``stop_reason == "stop_time"`` at the
  configured ``run.duration``, or ``"criterion"``: a configured stop criterion ended it)
  does nothing and returns its summary with ``already_complete = True``.
* :func:`check_memory` (:mod:`poregrain.memory`) refuses, before anything is allocated, a
  layer whose estimated memory (:func:`estimate_memory`) exceeds the machine's available
  memory.
"""

from __future__ import annotations

import io
import json
import math
import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from .config import CONSTRUCTORS, Config, build, load_config
from .errors import ConfigError, StorageError
from .grains.stepsize import SAFETY_GROWTH_WARN, effective_safety, time_step
from .json_data import write_json
from .memory import (
    available_memory,
    check_memory,
    estimate_memory,
)
from .model import Model
from .preparation import prepare_layer
from .run_folder import (
    RESUMABLE_KEYS,
    RUN_FILES,
    config_fingerprint,
    fingerprint_differences,
    fingerprinted,
    finished_summary,
    hold_run_folder,
    prepare_run_folder,
    record_provenance,
    refuse_differences,
    resume_point,
)
from .state import W_V_X

__all__ = [
    "MAX_STEPS",
    "RESUMABLE_KEYS",
    "RUN_FILES",
    "available_memory",
    "build_model",
    "check_memory",
    "config_fingerprint",
    "estimate_memory",
    "fingerprint_differences",
    "fingerprinted",
    "hold_run_folder",
    "pore_fluid",
    "prepare_run_folder",
    "run_case",
    "use_wait_policy",
]

#: A run of more time steps than this is refused as bad input (a denormal dt_safety, say):
#: 1e12 steps are years of computing at today's speeds.
MAX_STEPS = 1e12


def use_wait_policy(parallel: bool) -> None:
    """For a ``run.parallel`` run, set ``OMP_WAIT_POLICY=ACTIVE`` unless the user set it.

    The multi-threaded kernels open one parallel region per chunk of steps; OpenMP threads
    that spin between regions are measured ≈ 10 % faster there (6× for the two-region
    fallback kernels), at the price of threads that keep spinning after the run. The
    OpenMP runtime reads the variable once, when Numba starts its threads (the first
    :class:`~poregrain.model.Model` or parallel kernel of the process), so this has an
    effect only before that; it does nothing for serial runs.
    """
    if parallel and "OMP_WAIT_POLICY" not in os.environ:
        os.environ["OMP_WAIT_POLICY"] = "ACTIVE"


def pore_fluid(section: Mapping[str, Any]) -> Any:
    """A :class:`poregrain.fluid.PoreFluid` from the ``[fluid]`` table (None if disabled):
    every keyword of ``PoreFluid`` comes from the key of the same name, the
    ``[fluid.bottom]``/``[fluid.top]`` sub-tables become boundary-condition objects
    (:func:`poregrain.config.build`)."""
    if not section["enabled"]:
        return None
    return build(CONSTRUCTORS["fluid"], section)


def snapshot_schedule(run: Mapping[str, Any]) -> Any:
    """When a run writes field snapshots: every ``run.snapshot_interval``, and inside the
    window ``run.snapshot_burst_start`` … ``snapshot_burst_end`` [s] (when it is not empty)
    also every ``run.snapshot_burst_interval``. Snapshots are output only: a window does not
    change the trajectory (``tests/test_snapshot_burst.py``)."""
    from .schedules import SpecifiedTimes, TimeInterval

    every = TimeInterval(run["snapshot_interval"])
    start, end = float(run["snapshot_burst_start"]), float(run["snapshot_burst_end"])
    step = float(run["snapshot_burst_interval"])
    if end <= start:
        return every
    n = math.floor((end - start) / step * (1 + 1e-12))  # (end itself despite round-off)
    return every | SpecifiedTimes(start + k * step for k in range(n + 1))


def _time_step_watch(ts: dict, info: dict, say: Callable[[str], None]) -> dict[str, float]:
    """How the time step fared against the stress the contacts carried (the top wall's
    ``normal_stress``): its 99th percentile and the step's effective safety there and at the
    maximum (`effective_safety`); a warning when the first exceeds
    :data:`SAFETY_GROWTH_WARN` x the safety asked for."""
    sigma = np.asarray(ts.get("normal_stress", ()), dtype=float)
    sigma = sigma[np.isfinite(sigma)]
    if sigma.size == 0:
        return {}
    step, dt = info["time_step"], info["dt"]
    q99 = float(np.quantile(sigma, 0.99))
    out = {
        "contact_stress_q99": q99,
        "effective_safety_q99": effective_safety(dt, step, q99),
        "effective_safety_max": effective_safety(dt, step, float(sigma.max())),
    }
    asked = dt / step["period"]
    if out["effective_safety_q99"] > SAFETY_GROWTH_WARN * asked:
        say(
            f"warning: the contacts carried {q99 / 1e6:.3g} MPa (the 99th percentile of the "
            f"top wall's normal stress), {q99 / step['stress']:.3g}x the {step['stress'] / 1e6:.3g}"
            f" MPa the time step was set for, so dt was {out['effective_safety_q99']:.3g} of "
            f"the fastest contact period there (asked: {asked:.3g}); at U13 such a step moved "
            f"mu_a by 13 % (docs/physics.md, 'Time step'): for converged numbers rerun with "
            f"run.dt_safety = {asked * asked / out['effective_safety_q99']:.2g}"
        )
    return out


def build_model(
    config: Config,
    progress: Callable[[str], None] | None = None,
) -> tuple[Model, dict]:
    """Prepare (or load from the cache) the layer and build the model of ``config``.

    The parameter objects are built generically from their tables (``HertzMindlin`` from
    ``[grains]``, ``ShearWalls`` from ``[walls]``, ``PoreFluid`` from ``[fluid]``: every
    keyword from the key of the same name, :func:`poregrain.config.build`), so a keyword
    added to one of those classes with its metadata reaches the object with no edit here.

    Returns (model, info) where info holds the preparation report and the time step.
    """
    say = progress or (lambda text: None)
    check_memory(config)
    use_wait_policy(bool(config["run"]["parallel"]))
    contact = build(CONSTRUCTORS["grains"], config["grains"])
    walls = build(CONSTRUCTORS["walls"], config["walls"])  # σ_n: walls.normal_stress, once
    lay = config["layer"]
    t0 = time.perf_counter()
    say(
        f"preparing a {lay['columns']}x{lay['rows']} layer under {walls.normal_stress:.3g} Pa "
        f"({lay['preparation']}; cached after the first time)"
    )
    state, box, report = prepare_layer(
        lay["columns"],
        lay["rows"],
        lay["diameter"],
        walls,
        contact,
        seed=config["run"]["seed"],
        preparation=lay["preparation"],
        friction=lay["preparation_friction"],
        rattler_contacts=lay["rattler_contacts"],
        loose_rule=lay["loose_rule"],
        loose_porosity=lay["loose_porosity"],
        compaction=lay["compaction"],
        cache=lay["packing_cache"] or None,
    )
    report["seconds"] = time.perf_counter() - t0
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
        loading=build(CONSTRUCTORS["loading"], config["loading"]),
        contact_history=lay["contact_history"],
        energy_audit=config["run"]["energy_audit"],
    )
    if model.fluid is not None:
        # far beyond any physical pressure of the layer: a diagnosis, not a limit
        model.fluid.pressure_bound = 1e3 * max(walls.normal_stress, 1e5)
    run = config["run"]
    step = time_step(contact, state, box, walls.normal_stress, run["dt_safety"])
    dt = run["dt"] or step["dt"]
    n_steps = run["duration"] / dt if dt > 0 else math.inf
    if not (math.isfinite(n_steps) and n_steps <= MAX_STEPS):
        key = "run.dt" if run["dt"] else "run.dt_safety"
        value = run["dt"] or run["dt_safety"]
        raise ConfigError(
            f"{key} = {value!r} gives a time step of {dt:.3g} s: run.duration = "
            f"{run['duration']:g} s would take {n_steps:.3g} steps (at most {MAX_STEPS:.0e}); "
            "use a larger time step (dt_safety 0.05–0.1 is usual) or a shorter run",
            key,
            value,
        )
    info = {"preparation": report, "time_step": step, "dt": dt}
    if "removed_rattlers" in report:
        rule = (
            f"the least-loaded, carrying {100 * report['removed_load_share']:.2g} % of the load, "
            f"to reach {report['loose_porosity']:g}"
            if report["loose_rule"] == "least_loaded"
            else f"those with fewer than {report['rattler_contacts']} contacts, repeatedly"
        )
        say(
            f"loose: {report['removed_rattlers']} free grains removed from the compacted layer "
            f"(porosity {report['dense_porosity']:.4f}): {rule}"
        )
    say(
        f"layer ready: {state.n_free} grains, porosity {report['porosity']:.4f}, "
        f"dt = {dt:.3e} s ({'set' if run['dt'] else 'automatic'}, safety {run['dt_safety']}, "
        f"fastest contact period {step['period']:.3e} s)"
    )
    if model.fluid is not None:
        k = model.fluid.use_time_step(model, dt)
        chosen = model.fluid.params.substeps
        how = (
            "automatic, fluid.substeps = 0"
            if chosen == 0
            else "the paper's per-step coupling, the default"
            if chosen == 1
            else f"fluid.substeps = {chosen}"
        )
        say(
            f"pore fluid: {model.fluid.field.ny}x{model.fluid.field.nx} grid, solved every "
            f"{k} grain step{'s' if k > 1 else ''} ({how})"
            + (
                "; grain force: adjoint (energy-consistent, fluid.grain_force)"
                if model.fluid.params.grain_force == "adjoint"
                else ""
            )
        )
    if model.energy_audit:
        note = "; run.parallel is ignored: the audit runs on one core" if model.parallel else ""
        say(f"energy audit on (time-series columns work_*, dissipation_*, energy_*){note}")
    return model, info


def run_case(
    config: Config | None,
    out: str | os.PathLike,
    resume: bool = False,
    progress: bool | None = None,
    figures: bool = True,
    log: Callable[[str], None] | None = None,
    overwrite: bool = False,
    keep: Sequence[str] = (),
) -> dict:
    """Run ``config`` into the folder ``out``; returns the summary (also in summary.json).

    The run holds its folder from before anything is written to its end
    (:func:`poregrain.run_folder.hold_run_folder`: an exclusive lock on ``out/run.lock``
    naming this process); a folder held by another run is refused. A fresh run needs a
    missing or empty folder, as ``poregrain run`` does (:func:`prepare_run_folder`):
    ``overwrite`` clears a folder holding an earlier run first, ``resume`` continues it.

    Args:
        config: a validated configuration (:func:`poregrain.config.load_config`); with
            ``resume`` it may be None (the folder's ``config.toml``).
        out: run folder (created).
        resume: continue from the newest valid checkpoint in ``out/checkpoints``. The
            configuration (``config``, or ``out/config.toml``) must match the stored one and
            the checkpoint's fingerprint in every key but :data:`RESUMABLE_KEYS`. A run that
            already reached ``run.duration`` is not run again: its summary is returned with
            ``already_complete = True``.
        progress: show a progress bar (default: the config's ``run.progress``).
        figures: draw the figures into ``out/figures`` at the end.
        log: where to print one-line messages (default stderr).
        overwrite: clear a folder that holds an earlier run before running (excludes
            ``resume``).
        keep: names in ``out`` that do not count as content and are not cleared (the
            campaign keeps its ``run.log`` and ``campaign_legs.json``).

    Raises:
        ConfigError: a bad or non-empty folder, a configuration mismatch on resume, or too
            little memory.
        RunFolderBusyError: another run holds the folder (the message names it).
        StorageError: a file of the run could not be written (a full disk, a read-only
            folder, ``output.h5`` deleted under the run); the run stops, its newest
            checkpoint is kept and ``resume`` continues once the cause is gone.
        InstabilityError: the run went unstable (the last good state is checkpointed).
    """
    say = log or (lambda text: print(text, file=sys.stderr, flush=True))
    out = Path(out)
    if resume and overwrite:
        raise ConfigError("--resume and --overwrite exclude each other", "overwrite", True)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out} is a file, not a folder", "out", str(out))
    if resume:
        prepare_run_folder(out, resume=True)
    else:
        if config is None:
            raise ConfigError("run_case needs a configuration (or resume=True)", "config", None)
        check_memory(config)  # before the folder is touched
        prepare_run_folder(out, overwrite=overwrite, keep=keep, clear=False)
    with hold_run_folder(out, say):
        if not resume:  # again under the lock: another run may have started meanwhile
            prepare_run_folder(out, overwrite=overwrite, keep=keep)
        return _run_held(config, out, resume, progress, figures, say)


def _run_held(
    config: Config | None,
    out: Path,
    resume: bool,
    progress: bool | None,
    figures: bool,
    say: Callable[[str], None],
) -> dict:
    """:func:`run_case` in a folder this process holds."""
    from .schedules import TimeInterval, WallTimeInterval
    from .simulation import Simulation
    from .write.checkpoint import Checkpointer
    from .write.hdf5 import HDF5Writer, read_timeseries
    from .write.progress import ProgressBar

    stored = out / "config.toml"
    pickup: bool | Path = False
    checkpoint_meta: dict[str, Any] = {}
    if resume:
        if not stored.exists():
            raise ConfigError(f"cannot resume: {stored} does not exist", "resume", str(out))
        previous = load_config(stored)
        config = previous if config is None else config
        refuse_differences(fingerprint_differences(previous, config), stored.name, out)
        done = finished_summary(out, config)
        if done is not None:
            say(
                f"{out}: the run is already complete (stopped at t = "
                f"{done.get('simulated_time', math.nan):.6g} s of run.duration = "
                f"{config['run']['duration']:.6g} s); nothing to do"
            )
            done["already_complete"] = True
            return done
        pickup, checkpoint_meta = resume_point(out, config, say)
        if pickup and not (out / "output.h5").exists():
            say(
                f"warning: {out / 'output.h5'} is missing: the resumed run writes its time "
                "series and snapshots from the checkpoint on; what came before is lost"
            )
    elif config is None:
        raise ConfigError("run_case needs a configuration (or resume=True)", "config", None)
    check_memory(config)
    out.mkdir(parents=True, exist_ok=True)
    if not resume or config.to_toml() != stored.read_text():
        tmp = stored.with_suffix(".toml.tmp")
        try:
            tmp.write_text(config.to_toml())
            os.replace(tmp, stored)
        except OSError as err:
            tmp.unlink(missing_ok=True)
            raise StorageError(f"cannot write {stored}: {_reason(err)}", stored) from err
    model, info = build_model(config, say)
    run = config["run"]
    provenance = _provenance(bool(run["parallel"]))
    _warn_thread_change(checkpoint_meta, provenance, say)
    sim = Simulation(
        model, info["dt"], stop_time=run["duration"], wall_time_limit=run["wall_time_limit"] or None
    )
    meta = config.to_dict()
    writer = HDF5Writer(
        out / "output.h5",
        schedule=TimeInterval(run["output_interval"]),
        snapshot_schedule=snapshot_schedule(run),
        config=meta,
        seed=run["seed"],
        summary=False,
    )
    sim.add(writer)
    sim.add(
        Checkpointer(
            out / "checkpoints",
            schedule=WallTimeInterval(run["checkpoint_interval"]),
            metadata={
                "config_fingerprint": config_fingerprint(config),
                "config": fingerprinted(config),
                "numba_threads": provenance.get("numba_threads"),
                "parallel": bool(run["parallel"]),
                "poregrain_version": __version__,
            },
        )
    )
    stop_v = model.loading.stop_velocity
    if stop_v > 0:  # a runaway ends the run (walls/loading.py)
        sim.add_stop_criterion(
            lambda s: abs(float(s.model.wall[W_V_X])) > stop_v,
            f"runaway: the top wall's x speed exceeded loading.stop_velocity = {stop_v:g} m/s",
        )
    show = run["progress"] if progress is None else progress
    saved_ops = checkpoint_meta.get("operations")
    if saved_ops is None or any(str(t).endswith(".ProgressBar") for t in saved_ops):
        # always one ProgressBar operation (silent when progress is off), so that legs with
        # and without a bar (a terminal, then a batch job) resume from each other's checkpoints
        bar = ProgressBar(total_time=run["duration"])
        if not show:
            bar = ProgressBar(
                total_time=run["duration"], file=io.StringIO(), final_line=False, status_every=None
            )
        sim.add(bar)
    elif show:
        say("no progress bar: the checkpoint was written by a run without one")
    t0 = time.perf_counter()
    lost: StorageError | None = None
    try:
        sim.run(pickup=pickup)
    except StorageError as err:
        lost = err
        raise StorageError(
            f"{err.message}; the run stopped at t = {sim.clock.time:.6g} s; "
            f"{_kept_checkpoint(out)}",
            err.path,
        ) from err
    finally:
        if lost is None:  # the storage that failed is left alone
            record_provenance(out / "output.h5", provenance, say)
    wall = time.perf_counter() - t0
    try:
        ts = read_timeseries(out / "output.h5")
    except OSError as err:
        raise StorageError(
            f"cannot read {out / 'output.h5'} after the run: {_reason(err)}; "
            f"{_kept_checkpoint(out)}",
            out / "output.h5",
        ) from err
    steady = run["steady_from"] * run["duration"]
    try:
        return _write_results(out, sim, model, info, config, ts, steady, wall, provenance, say,
                              figures)  # fmt: skip
    except OSError as err:
        raise StorageError(
            f"cannot write {out / 'summary.json'}: {_reason(err)}; output.h5 holds the run "
            f"to t = {sim.clock.time:.6g} s and {_kept_checkpoint(out)}",
            out / "summary.json",
        ) from err


def _reason(err: OSError) -> str:
    """``No space left on device`` for an OSError with an errno, else its text."""
    if isinstance(err, StorageError):
        return err.message
    return os.strerror(err.errno) if err.errno else str(err).splitlines()[0]


def _kept_checkpoint(out: Path) -> str:
    """What a stopped run leaves to resume from, and how (the end of a one-line error)."""
    from .write.checkpoint import list_checkpoints

    try:
        found = list_checkpoints(out / "checkpoints")
    except OSError:
        found = []
    if not found:
        return (
            f"no checkpoint was written yet: `poregrain run --resume {out}` starts the run "
            "again once the cause is gone"
        )
    return (
        f"its newest checkpoint ({found[-1].name}) is kept: continue with "
        f"`poregrain run --resume {out}` once the cause is gone"
    )


def _write_results(
    out: Path,
    sim: Any,
    model: Model,
    info: dict,
    config: Config,
    ts: dict,
    steady: float,
    wall: float,
    provenance: dict[str, Any],
    say: Callable[[str], None],
    figures: bool,
) -> dict:
    """``summary.json`` (and the figures) of a run that ended; returns the summary."""
    from .write.summary import write_summary

    run = config["run"]
    meta = config.to_dict()
    path = write_summary(out, meta, __version__, run["seed"], info["dt"], ts, steady_from=steady)
    summary = json.loads(path.read_text())
    steps = sim.clock.iteration
    summary.update(
        {
            "stop_reason": sim.stop_reason,
            "stop_detail": sim.stop_detail,
            "simulated_time": sim.clock.time,
            "duration": run["duration"],
            "complete": sim.stop_reason == "stop_time",
            "config_fingerprint": config_fingerprint(config),
            "steps": steps,
            "wall_time_s": wall,
            "grain_steps_per_s": steps * model.state.n / wall if wall > 0 else math.nan,
            "time_step": {**info["time_step"], **_time_step_watch(ts, info, say)},
            "preparation": info["preparation"],
            # the layer porosity (grains' area between the wall lines) at t0: the number of
            # the run header, of the time series' first row and of the analysis' phi_initial
            "initial_porosity": info["preparation"]["porosity"],
            "model": model.describe(),
            "provenance": provenance,
        }
    )
    if model.energy_audit:  # the audit's sums at the end [J] and the residual's share
        audit = model.energy_terms()
        work = abs(audit["work_walls"]) + abs(audit["work_fluid"]) + abs(audit["work_gravity"])
        audit["residual_over_work"] = audit["energy_residual"] / work if work > 0 else math.nan
        summary["energy_audit"] = audit
    write_json(path, summary, indent=2)
    if figures:
        try:
            from .plot.run import plot_run

            summary["figures"] = [str(p) for p in plot_run(out, animation=False)]
            write_json(path, summary, indent=2)
        except Exception as err:  # figures must never lose a finished run
            say(f"warning: figures failed: {err}")
    return summary


def _provenance(parallel: bool) -> dict[str, Any]:
    from .provenance import collect

    try:
        return collect(parallel=parallel)
    except Exception as err:  # provenance must never stop a run  # pragma: no cover
        return {"error": f"{type(err).__name__}: {err}"}


def _warn_thread_change(
    checkpoint_meta: dict[str, Any], provenance: dict[str, Any], say: Callable[[str], None]
) -> None:
    before, now = checkpoint_meta.get("numba_threads"), provenance.get("numba_threads")
    if checkpoint_meta.get("parallel") and before is not None and before != now:
        say(
            f"warning: the checkpoint was written with {before} Numba threads, this leg runs "
            f"{now}: the parallel kernels sum forces per thread block, so the continued run "
            "differs at round-off from an uninterrupted one"
        )
