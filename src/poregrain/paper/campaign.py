"""The Table 1 campaign: the shear experiments of Goren et al. (2011), analysed and
compared with the paper's claims (sections 5–6, model.md §8).

:func:`run_campaign` runs each preset (default all of Table 1: D1…D12, U13, U14) as a
separate process — a :class:`concurrent.futures.ProcessPoolExecutor` with ``workers``
processes, or the workers of a Dask cluster when ``scheduler`` is an address (or a
``distributed.Client``) — each into ``out/<preset>/`` through
:func:`poregrain.runner.run_case` (``progress=False``), then analyses it
(:func:`poregrain.analysis.run_analysis.write_analysis`).

**Resuming.** Run the same command again after an interruption: a finished run
(``summary.json`` with ``stop_reason`` "stop_time", or "criterion" for a configured stop
criterion) is not redone; an interrupted one continues from its newest checkpoint
(``run_case(..., resume=True)``; checkpoints are written every ``run.checkpoint_interval``
seconds of wall time and on SIGINT/SIGTERM); one without a checkpoint starts again. A
folder whose stored configuration differs from the requested one is refused before anything
runs. The planning, the worker processes and the record of
each leg are the generic ensemble machinery (:mod:`poregrain.ensemble`); what is the
paper's here is the campaign's presets (:data:`CAMPAIGNS`) and its report
(:mod:`poregrain.paper.report`: the claims of :mod:`poregrain.paper.claims`).

Finally ``out/report.md`` (figures in ``out/figures/``, data in ``out/campaign.json``) holds
the wall time per run, the figures (each run's time series, a Fig. 18-style slope plot, a
Fig. 15d/16c-style plot) and the claims table: each claim with the paper's number, ours and
whether it holds. A claim whose runs are missing is marked "not evaluated".

CLI: ``poregrain campaign table1 --out DIR [--workers N] [--realisations N] [--duration S]
[--presets D1,D2] [--scheduler ADDRESS] [--set KEY=VALUE] [--doc PATH]``.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from poregrain.ensemble.execute import run_dask, run_pool
from poregrain.ensemble.legs import summary_fields
from poregrain.ensemble.plan import SKIP, plan_configs, plan_run
from poregrain.errors import ConfigError
from poregrain.paper.report import write_report

__all__ = ["CAMPAIGNS", "run_campaign"]

#: Campaign name → presets, in the paper's order.
CAMPAIGNS: dict[str, tuple[str, ...]] = {
    "table1": tuple([f"D{i}" for i in range(1, 13)] + ["U13", "U14"]),
}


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
            (:func:`poregrain.paper.publish.publish_campaign`).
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
        from poregrain.paper.publish import publish_campaign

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
