"""Executing a campaign: each run in a worker process (a local pool or Dask), then the report.

:func:`run_campaign` plans every run (:mod:`poregrain.campaign.plan`), runs the ones not
finished on a :class:`concurrent.futures.ProcessPoolExecutor` or the workers of a Dask
cluster, each through :func:`poregrain.runner.run_case` and the run analysis, records each
leg in ``<run>/campaign_legs.json`` and writes the report (:mod:`poregrain.campaign.report`).
The sweep runs its runs on the same pools (:func:`run_pool`, :func:`run_dask`).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

from poregrain.campaign.legs import LEGS_FILE, append_leg, now, summary_fields
from poregrain.campaign.plan import CAMPAIGNS, FRESH, RESUME, SKIP, plan_configs, plan_run
from poregrain.campaign.report import write_report
from poregrain.errors import ConfigError

__all__ = ["HELD", "LEGS_FILE", "run_campaign", "run_dask", "run_one", "run_pool"]


#: The action of a run whose folder another process holds: not run, said so (``held``).
HELD = "held"

#: Files of the campaign in a run folder, kept when a fresh run clears an earlier leg.
CAMPAIGN_FILES = (LEGS_FILE, "run.log")


def run_one(preset: str, config: Any, directory: str, action: str, analyze: bool) -> dict:
    """Run (or resume) one preset into ``directory`` and analyse it; never raises.

    Runs in a worker process (ProcessPoolExecutor or Dask): returns a plain record with
    ``preset``, ``action``, ``stop_reason``, ``simulated_time`` [s], ``steps``,
    ``wall_time_s`` (this leg's simulation, from summary.json), ``leg_wall_s`` (this leg,
    with preparation and analysis) [s], ``error`` (None or one line).

    The worker holds the run folder (:func:`poregrain.run_folder.hold_run_folder`) for the
    whole leg, and plans the run again under the lock (:func:`plan_run`), so a run that
    another worker finished meanwhile is skipped and one that another process is writing is
    not touched: then ``action`` is ``"held"`` and ``held`` names the holder.
    """
    from poregrain.errors import RunFolderBusyError, StorageError
    from poregrain.run_folder import hold_run_folder
    from poregrain.runner import run_case

    root = Path(directory)
    log_path = root / "run.log"

    def log(text: str) -> None:
        with log_path.open("a") as fh:
            fh.write(f"{now()} {text}\n")

    t0 = time.perf_counter()
    record: dict[str, Any] = {
        "preset": preset,
        "directory": str(root),
        "action": action,
        "started": now(),
        "error": None,
        "host": os.uname().nodename,
        "pid": os.getpid(),
    }
    hold = contextlib.ExitStack()
    try:
        hold.enter_context(hold_run_folder(root, log))
    except RunFolderBusyError as err:  # another process writes it: leave it alone
        record["action"] = HELD
        record["held"] = f"in use by {_holder(err)}; not run here"
        record["leg_wall_s"] = time.perf_counter() - t0
        summary_fields(record, root)
        return record
    except StorageError as err:
        record["error"] = f"{type(err).__name__}: {err}".splitlines()[0]
        record["leg_wall_s"] = time.perf_counter() - t0
        return record
    with hold:
        try:
            log(f"campaign: {action} {preset}")
            now_planned = plan_run(root, config)  # under the lock: the folder as it is now
            if now_planned != action:
                log(f"campaign: planned {action}, now {now_planned} (the folder changed)")
                action = record["action"] = now_planned
            if action != SKIP:
                (root / "summary.json").unlink(missing_ok=True)
                run_case(
                    config,
                    root,
                    resume=action == RESUME,
                    overwrite=action == FRESH,
                    keep=CAMPAIGN_FILES,
                    progress=False,
                    log=log,
                )
            summary_fields(record, root)
            if analyze:
                from poregrain.analysis.run_analysis import write_analysis

                write_analysis(root)
        except Exception as err:  # a failed run must not stop the campaign
            record["error"] = f"{type(err).__name__}: {err}".splitlines()[0]
            with contextlib.suppress(OSError):
                log("campaign: failed\n" + traceback.format_exc())
            summary_fields(record, root)
        record["leg_wall_s"] = time.perf_counter() - t0
        if action != SKIP:
            with contextlib.suppress(OSError):
                append_leg(root, record)
    return record


def _holder(err: Any) -> str:
    from poregrain.run_folder import describe_holder

    return describe_holder(getattr(err, "holder", {}) or {})


def run_campaign(
    name: str = "table1",
    out: str | os.PathLike = "campaign",
    workers: int = 1,
    duration: float | None = None,
    presets: Sequence[str] | None = None,
    scheduler: Any = None,
    overrides: Sequence[str] = (),
    analyze: bool = True,
    log: Callable[[str], None] | None = None,
    doc: str | os.PathLike | None = None,
    realisations: int = 1,
    report_only: bool = False,
    publish: str | os.PathLike | None = None,
    only: Sequence[str] | None = None,
) -> dict[str, Any]:
    """Run a campaign's presets into ``out/<preset>/`` and write ``out/report.md``.

    With ``realisations`` = N > 1 each preset runs N times, with packing seeds
    ``run.seed`` = s, s+1, …, s+N−1 (s the preset's seed, 1 by default), into
    ``out/<preset>/r<i>/``; the claims are then judged on mean ± standard error over the
    realisations (:mod:`poregrain.paper.claims`).

    Args:
        name: campaign (:data:`CAMPAIGNS`; ``"table1"``: D1…D12, U13, U14).
        out: campaign folder.
        workers: processes of the local pool (ignored with ``scheduler``).
        duration: simulated shear time [s] of every run (default: each preset's, 0.5 s).
        presets: a subset of the campaign's presets (default all).
        scheduler: a Dask scheduler address (``"tcp://host:8786"``) or a
            ``distributed.Client``; None runs on a local process pool.
        overrides: ``--set`` strings applied to every run (e.g. ``"layer.rows=6"``).
        analyze: analyse each run (``analysis.json``) and evaluate the claims.
        log: one-line progress messages (default stderr).
        doc: also write the report to this markdown file (e.g. ``docs/reproduction.md``).
        realisations: runs per preset (different packing seeds).
        report_only: run nothing; judge the runs already finished (the others are listed
            as ``"not finished"``) and write the report.
        publish: also copy the small results into this folder for committing
            (:func:`poregrain.campaign.publish.publish_campaign`).
        only: run (and report) just these of the planned runs, e.g. ``["D2/r3"]``: one
            realisation that an earlier part left unfinished, or a share of the campaign for
            another machine; the seeds stay those of the full plan.

    Returns:
        ``{"name", "out", "runs": {run: record}, "claims": [...], "report": path}``; a run
        is the preset's name, or ``"<preset>/r<i>"`` with several realisations.

    Raises:
        ConfigError: unknown campaign or preset, bad override, a name in ``only`` that is
            not a planned run, or a folder holding another configuration; raised before any
            run starts.
    """
    say = log or (lambda text: print(text, file=sys.stderr, flush=True))
    if name not in CAMPAIGNS:
        raise ConfigError(
            f"unknown campaign {name!r}; known: {', '.join(CAMPAIGNS)}", "campaign", name
        )
    names = list(CAMPAIGNS[name] if not presets else presets)
    if not names:
        raise ConfigError("no presets to run", "presets", "")
    if int(workers) < 1:
        raise ConfigError(f"workers must be at least 1, not {workers}", "workers", workers)
    given = realisations
    try:
        realisations = int(str(given))
    except (TypeError, ValueError):
        realisations = 0
    if realisations < 1:
        raise ConfigError(
            f"realisations must be a whole number >= 1, not {given!r}", "realisations", given
        )
    root = Path(out)
    presets_of = names
    configs = plan_configs(names, duration, overrides, realisations)
    if only is not None:
        configs = _only(configs, only)
    names = list(configs)
    plans = {p: plan_run(root / p, configs[p]) for p in names}
    root.mkdir(parents=True, exist_ok=True)
    for p in names:
        plan = "not finished" if report_only and plans[p] != SKIP else plans[p]
        say(f"campaign {name}: {p}: {plan}")

    records: dict[str, dict[str, Any]] = {}
    todo = [p for p in names if plans[p] != SKIP]
    for p in names:
        if plans[p] == SKIP:
            records[p] = _skipped(p, root / p, analyze)
    if report_only:
        for p in todo:
            records[p] = {"preset": p, "directory": str(root / p), "action": "not finished",
                          "error": None, "leg_wall_s": 0.0}  # fmt: skip
        todo = []
    if todo:
        jobs = [(p, configs[p], str(root / p), plans[p], analyze) for p in todo]
        runner = run_dask if scheduler is not None else run_pool
        for rec in runner(jobs, scheduler if scheduler is not None else int(workers)):
            records[rec["preset"]] = rec
            if rec.get("held"):
                say(f"campaign {name}: {rec['preset']} skipped: {rec['held']}")
                continue
            state = rec["error"] or rec.get("stop_reason")
            say(f"campaign {name}: {rec['preset']} done ({state}, {rec['leg_wall_s']:.1f} s)")
    ordered = {p: records[p] for p in names if p in records}
    settings = {
        "duration": duration,
        "overrides": list(overrides),
        "presets": list(presets_of),
        "realisations": realisations,
    }
    report = write_report(root, ordered, name=name, analyze=analyze, settings=settings, doc=doc)
    data = json.loads((root / "campaign.json").read_text())
    data["report"] = str(report)
    if publish is not None:
        from poregrain.campaign.publish import publish_campaign

        data["published"] = str(publish_campaign(root, publish))
    return data


def _only(configs: dict[str, Any], only: Sequence[str]) -> dict[str, Any]:
    """The planned runs named in ``only``, in the plan's order; a ConfigError for a name
    that is not planned (it lists the planned ones)."""
    wanted = [str(r).strip() for r in only if str(r).strip()]
    unknown = [r for r in wanted if r not in configs]
    if unknown or not wanted:
        raise ConfigError(
            f"--only names {', '.join(unknown) or 'no run'}, which this campaign does not "
            f"plan; planned: {', '.join(configs)}",
            "only",
            ",".join(map(str, only)),
        )
    return {r: c for r, c in configs.items() if r in wanted}


def _skipped(preset: str, root: Path, analyze: bool) -> dict[str, Any]:
    record: dict[str, Any] = {
        "preset": preset,
        "directory": str(root),
        "action": SKIP,
        "error": None,
        "leg_wall_s": 0.0,
    }
    summary_fields(record, root)
    if analyze:
        analysis, output = root / "analysis.json", root / "output.h5"
        if not analysis.exists() or analysis.stat().st_mtime < output.stat().st_mtime:
            try:
                from poregrain.analysis.run_analysis import write_analysis

                write_analysis(root)
            except Exception as err:  # report, do not stop
                record["error"] = f"analysis: {type(err).__name__}: {err}".splitlines()[0]
    return record


def run_pool(jobs: list[tuple], workers: int) -> Iterable[dict[str, Any]]:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    context = multiprocessing.get_context("spawn")  # no fork of a threaded parent
    pool = ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=context)
    try:
        futures = {pool.submit(run_one, *job): job for job in jobs}
        for fut in as_completed(futures):
            yield _result(fut, futures[fut])
    except BaseException:
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def run_dask(jobs: list[tuple], scheduler: Any) -> Iterable[dict[str, Any]]:
    from distributed import Client, as_completed

    own = not isinstance(scheduler, Client)
    client = Client(scheduler) if own else scheduler
    try:
        stamp = f"{time.time_ns():x}"
        futures = {
            client.submit(run_one, *job, key=f"poregrain-{job[0]}-{stamp}", pure=False): job
            for job in jobs
        }
        for fut in as_completed(list(futures)):
            yield _result(fut, futures[fut])
    finally:
        if own:
            client.close()


def _result(future: Any, job: tuple) -> dict[str, Any]:
    """The record of a finished future; a crashed worker becomes an error record."""
    try:
        return future.result()
    except Exception as err:
        preset, _, directory, action, _ = job
        rec = {
            "preset": preset,
            "directory": directory,
            "action": action,
            "error": f"worker failed: {type(err).__name__}: {err}".splitlines()[0],
            "leg_wall_s": math.nan,
        }
        summary_fields(rec, Path(directory))
        return rec
