"""Executing the runs of an ensemble: each in a worker process (a local pool or Dask).

A job is ``(run, config, directory, action, analyze)``: a run's name, its configuration, its
folder and what :func:`poregrain.ensemble.plan.plan_run` planned for it. :func:`run_pool`
runs jobs on a :class:`concurrent.futures.ProcessPoolExecutor`, :func:`run_dask` on the
workers of a Dask cluster; each job is :func:`run_one`: the run through
:func:`poregrain.runner.run_case` and its analysis
(:func:`poregrain.analysis.run_analysis.write_analysis`), each leg recorded in
``<run>/campaign_legs.json`` (:mod:`poregrain.ensemble.legs`). The Table 1 campaign
(:func:`poregrain.paper.campaign.run_campaign`) and the sweep
(:func:`poregrain.ensemble.sweep.run_sweep`) run their runs through these.
"""

from __future__ import annotations

import contextlib
import math
import os
import time
import traceback
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from poregrain.ensemble.legs import LEGS_FILE, append_leg, now, summary_fields
from poregrain.ensemble.plan import FRESH, RESUME, SKIP, plan_run

__all__ = ["HELD", "LEGS_FILE", "run_dask", "run_one", "run_pool"]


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


def run_pool(jobs: list[tuple], workers: int) -> Iterable[dict[str, Any]]:
    """Run ``jobs`` (:func:`run_one`'s arguments) on ``workers`` local processes; yields
    each record as its run ends."""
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
    """Run ``jobs`` on the workers of a Dask cluster (a scheduler address or a
    ``distributed.Client``); yields each record as its run ends."""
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
