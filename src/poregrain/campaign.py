"""Campaign runner: the Table 1 shear experiments of Goren et al. (2011), analysed and
compared with the paper's claims (sections 5–6, model.md §8).

:func:`run_campaign` runs each preset (default all of Table 1: D1…D12, U13, U14) as a
separate process — a :class:`concurrent.futures.ProcessPoolExecutor` with ``workers``
processes, or the workers of a Dask cluster when ``scheduler`` is an address (or a
``distributed.Client``) — each into ``out/<preset>/`` through
:func:`poregrain.runner.run_case` (``progress=False``), then analyses it
(:func:`poregrain.analysis.run_analysis.write_analysis`).

**Resuming.** Run the same command again after an interruption: a finished run
(``summary.json`` with ``stop_reason == "stop_time"``) is not redone; an interrupted one
continues from its newest checkpoint (``run_case(..., resume=True)``; checkpoints are written
every ``run.checkpoint_interval`` seconds of wall time and on SIGINT/SIGTERM); one without a
checkpoint starts again. A folder whose stored configuration differs from the requested
one is refused before anything runs.

Finally ``out/report.md`` (figures in ``out/figures/``, data in ``out/campaign.json``) holds
the wall time per run, the figures (each run's time series, a Fig. 18-style slope plot, a
Fig. 15d/16c-style plot) and the claims table: each claim with the paper's number, ours and
whether it holds. A claim whose runs are missing is marked "not evaluated".

CLI: ``poregrain campaign table1 --out DIR [--workers N] [--realisations N] [--duration S]
[--presets D1,D2] [--scheduler ADDRESS] [--set KEY=VALUE] [--doc PATH]``.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import sys
import time
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

__all__ = [
    "CAMPAIGNS",
    "CLAIMS",
    "evaluate_claims",
    "plan_run",
    "register",
    "run_campaign",
    "write_report",
]

#: Campaign name → presets, in the paper's order.
CAMPAIGNS: dict[str, tuple[str, ...]] = {
    "table1": tuple([f"D{i}" for i in range(1, 13)] + ["U13", "U14"]),
}

LEGS_FILE = "campaign_legs.json"
SKIP, RESUME, FRESH = "skip", "resume", "fresh"

from poregrain.analysis.claims import (  # noqa: E402  (re-exported: the campaign's claims)
    CLAIMS,
    EQ34_TOLERANCE,
    R_GOOD,
    SLOPE_FACTOR,
    U14_FRICTION,
    U14_PRESSURE_SHARE,
    evaluate_claims,
)


# ----------------------------------------------------------------------------- planning
def _config_for(preset: str, duration: float | None, overrides: Sequence[str]) -> Any:
    from poregrain.config import load_config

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


def plan_run(directory: str | os.PathLike, config: Any) -> str:
    """What to do with ``directory`` for ``config``: ``"skip"`` (finished: summary.json with
    stop_reason "stop_time"), ``"resume"`` (a checkpoint exists) or ``"fresh"``.

    Raises:
        ConfigError: the folder holds a run of another configuration.
    """
    from poregrain.config import load_config
    from poregrain.errors import ConfigError
    from poregrain.write.checkpoint import list_checkpoints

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
            if json.loads(summary.read_text()).get("stop_reason") == "stop_time":
                return SKIP
        except (OSError, ValueError):
            pass
    checkpoints = directory / "checkpoints"
    if checkpoints.is_dir() and list_checkpoints(checkpoints):
        return RESUME
    return FRESH


# ----------------------------------------------------------------------------- one run
def _run_one(preset: str, config: Any, directory: str, action: str, analyze: bool) -> dict:
    """Run (or resume) one preset into ``directory`` and analyse it; never raises.

    Runs in a worker process (ProcessPoolExecutor or Dask): returns a plain record with
    ``preset``, ``action``, ``stop_reason``, ``simulated_time`` [s], ``steps``,
    ``wall_time_s`` (this leg's simulation, from summary.json), ``leg_wall_s`` (this leg,
    with preparation and analysis) [s], ``error`` (None or one line).
    """
    from poregrain.runner import run_case

    root = Path(directory)
    root.mkdir(parents=True, exist_ok=True)
    log_path = root / "run.log"

    def log(text: str) -> None:
        with log_path.open("a") as fh:
            fh.write(f"{_now()} {text}\n")

    t0 = time.perf_counter()
    record: dict[str, Any] = {
        "preset": preset,
        "directory": str(root),
        "action": action,
        "started": _now(),
        "error": None,
        "host": os.uname().nodename,
        "pid": os.getpid(),
    }
    try:
        log(f"campaign: {action} {preset}")
        if action != SKIP:
            (root / "summary.json").unlink(missing_ok=True)
            run_case(config, root, resume=action == RESUME, progress=False, log=log)
        _summary_fields(record, root)
        if analyze:
            from poregrain.analysis.run_analysis import write_analysis

            write_analysis(root)
    except Exception as err:  # a failed run must not stop the campaign
        record["error"] = f"{type(err).__name__}: {err}".splitlines()[0]
        log("campaign: failed\n" + traceback.format_exc())
        _summary_fields(record, root)
    record["leg_wall_s"] = time.perf_counter() - t0
    if action != SKIP:
        _append_leg(root, record)
    return record


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def _summary_fields(record: dict[str, Any], root: Path) -> None:
    try:
        summary = json.loads((root / "summary.json").read_text())
    except (OSError, ValueError):
        return
    for key in ("stop_reason", "simulated_time", "steps", "wall_time_s", "grain_steps_per_s"):
        record[key] = summary.get(key)


def _append_leg(root: Path, record: Mapping[str, Any]) -> None:
    path = root / LEGS_FILE
    try:
        legs = json.loads(path.read_text())
    except (OSError, ValueError):
        legs = []
    keys = ("action", "started", "leg_wall_s", "wall_time_s", "stop_reason", "error", "host")
    legs.append({k: record.get(k) for k in keys})
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(legs, indent=1))
    os.replace(tmp, path)


def _legs(root: Path) -> list[dict[str, Any]]:
    try:
        return list(json.loads((root / LEGS_FILE).read_text()))
    except (OSError, ValueError):
        return []


# ----------------------------------------------------------------------------- campaign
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
) -> dict[str, Any]:
    """Run a campaign's presets into ``out/<preset>/`` and write ``out/report.md``.

    With ``realisations`` = N > 1 each preset runs N times, with packing seeds
    ``run.seed`` = s, s+1, …, s+N−1 (s the preset's seed, 1 by default), into
    ``out/<preset>/r<i>/``; the claims are then judged on mean ± standard error over the
    realisations (:mod:`poregrain.analysis.claims`).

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

    Returns:
        ``{"name", "out", "runs": {run: record}, "claims": [...], "report": path}``; a run
        is the preset's name, or ``"<preset>/r<i>"`` with several realisations.

    Raises:
        ConfigError: unknown campaign or preset, bad override, or a folder holding another
            configuration; raised before any run starts.
    """
    from poregrain.errors import ConfigError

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
    configs: dict[str, Any] = {}
    for p in presets_of:
        base = _config_for(p, duration, overrides)
        if realisations == 1:
            configs[p] = base
            continue
        seed = int(base["run"]["seed"])
        for i in range(1, realisations + 1):
            extra = [*overrides, f"run.seed={seed + i - 1}"]
            configs[f"{p}/r{i}"] = _config_for(p, duration, extra)
    names = list(configs)
    plans = {p: plan_run(root / p, configs[p]) for p in names}
    root.mkdir(parents=True, exist_ok=True)
    for p in names:
        say(f"campaign {name}: {p}: {plans[p]}")

    records: dict[str, dict[str, Any]] = {}
    todo = [p for p in names if plans[p] != SKIP]
    for p in names:
        if plans[p] == SKIP:
            records[p] = _skipped(p, root / p, analyze)
    if todo:
        jobs = [(p, configs[p], str(root / p), plans[p], analyze) for p in todo]
        runner = _run_dask if scheduler is not None else _run_pool
        for rec in runner(jobs, scheduler if scheduler is not None else int(workers)):
            records[rec["preset"]] = rec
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
    return data


def _skipped(preset: str, root: Path, analyze: bool) -> dict[str, Any]:
    record: dict[str, Any] = {
        "preset": preset,
        "directory": str(root),
        "action": SKIP,
        "error": None,
        "leg_wall_s": 0.0,
    }
    _summary_fields(record, root)
    if analyze:
        analysis, output = root / "analysis.json", root / "output.h5"
        if not analysis.exists() or analysis.stat().st_mtime < output.stat().st_mtime:
            try:
                from poregrain.analysis.run_analysis import write_analysis

                write_analysis(root)
            except Exception as err:  # report, do not stop
                record["error"] = f"analysis: {type(err).__name__}: {err}".splitlines()[0]
    return record


def _run_pool(jobs: list[tuple], workers: int) -> Iterable[dict[str, Any]]:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    context = multiprocessing.get_context("spawn")  # no fork of a threaded parent
    pool = ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=context)
    try:
        futures = {pool.submit(_run_one, *job): job for job in jobs}
        for fut in as_completed(futures):
            yield _result(fut, futures[fut])
    except BaseException:
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _run_dask(jobs: list[tuple], scheduler: Any) -> Iterable[dict[str, Any]]:
    from distributed import Client, as_completed

    own = not isinstance(scheduler, Client)
    client = Client(scheduler) if own else scheduler
    try:
        stamp = f"{time.time_ns():x}"
        futures = {
            client.submit(_run_one, *job, key=f"poregrain-{job[0]}-{stamp}", pure=False): job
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
        _summary_fields(rec, Path(directory))
        return rec


# ----------------------------------------------------------------------------- claims
from poregrain.analysis.claims import _f, _g, _num  # noqa: E402


# ----------------------------------------------------------------------------- report
def _load_analysis(root: Path) -> dict[str, Any] | None:
    try:
        return json.loads((root / "analysis.json").read_text())
    except (OSError, ValueError):
        return None


def write_report(
    out: str | os.PathLike,
    records: Mapping[str, Mapping[str, Any]],
    name: str = "table1",
    analyze: bool = True,
    settings: Mapping[str, Any] | None = None,
    doc: str | os.PathLike | None = None,
) -> Path:
    """Write ``out/report.md``, ``out/campaign.json`` and ``out/figures/campaign_*.png``.

    Args:
        out: campaign folder.
        records: ``{preset: record}`` from the runs (:func:`_run_one`).
        name: campaign name (title).
        analyze: read each run's ``analysis.json`` and evaluate the claims.
        settings: how the campaign was run (``duration``, ``overrides``), shown at the top.
        doc: also write the report there (e.g. ``docs/reproduction.md``), links relative to
            it.

    Returns:
        The path of ``report.md``.
    """
    root = Path(out)
    analyses = (
        {p: _load_analysis(Path(r["directory"])) for p, r in records.items()} if analyze else {}
    )
    claims = evaluate_claims(analyses) if analyze else []
    figures = _campaign_figures(root, records, analyses) if analyze else []
    rows = []
    for p, r in records.items():
        legs = _legs(Path(r["directory"]))
        total = sum(_num(leg.get("leg_wall_s")) for leg in legs if leg.get("leg_wall_s"))
        a = analyses.get(p) or {}
        rows.append(
            {
                "preset": p,
                "action": r.get("action"),
                "stop_reason": r.get("stop_reason"),
                "simulated_time": r.get("simulated_time"),
                "steps": r.get("steps"),
                "wall_time_s": r.get("wall_time_s"),
                "total_wall_s": total,
                "legs": len(legs),
                "de": (a.get("parameters") or {}).get("de"),
                "error": r.get("error"),
            }
        )
    data = {
        "name": name,
        "out": str(root),
        "written": _now(),
        "settings": dict(settings or {}),
        "runs": {p: dict(r) for p, r in records.items()},
        "table": rows,
        "claims": claims,
        "figures": [str(f) for f in figures],
    }
    from poregrain.analysis.run_analysis import jsonable

    tmp = root / "campaign.json.tmp"
    tmp.write_text(json.dumps(jsonable(data), indent=1))
    os.replace(tmp, root / "campaign.json")

    lines = [
        f"# Campaign `{name}`: Goren et al. (2011), Table 1",
        "",
        f"Written {data['written']} by `poregrain campaign {name}` into `{root}`. "
        "Each run's folder holds `output.h5`, `summary.json`, `analysis.json` and "
        "`figures/`; `campaign.json` holds the numbers below.",
        "",
        f"Settings: duration {_settings_text(settings)}. A run shorter, thinner or "
        "coarser than the paper's (0.5 s, Table 1 sizes) tests the code path, not the claims.",
        "",
        "## Claims (sections 5–6)",
        "",
        "| claim | runs | paper | ours | holds |",
        "|---|---|---|---|---|",
    ]
    for c in claims:
        runs = ", ".join(c["runs"])
        if c["missing"] and c["holds"] != "not evaluated":
            runs += f" (missing: {', '.join(c['missing'])})"
        holds = f"**{c['holds']}**"
        if c["missing"] and c["holds"] != "not evaluated":
            n_all = len(c["runs"])
            holds += f" (on {n_all - len(c['missing'])} of {n_all} runs)"
        lines.append(f"| {c['claim']} | {runs} | {c['paper']} | {_md(c['ours'])} | {holds} |")
    lines += [
        "",
        f"Thresholds: 'follows' = r(P̄, dΦ/dt) ≤ −{R_GOOD} and |r(P̄, dΦ/dt)| > |r(P̄, Φ)|; "
        f"Fig. 18 within a factor {SLOPE_FACTOR:g} of ηζ²/(2k0) (printed Eq. 36/51 at z = 0; "
        "our model's steady drained solution P = (η/2k)(−(dΦ/dt)/(1−Φ))(ζ² − z²) keeps the "
        "1/(1−Φ) that Eq. 51 drops from Eq. 47 — both ratios are given); Eq. 34 within "
        f"±{EQ34_TOLERANCE:.0%}; U14 late (last 20 %) P̄/σ_n ≥ {U14_PRESSURE_SHARE} and "
        f"|μ_a| ≤ {U14_FRICTION}. k0 = Eq. 24 at Φ = 0.2 (Table 1, footnote c); "
        "ζ = max wall height / 2 (footnote b). dΦ̄/dt is the change of the layer porosity "
        "over each run's window (2.78 τ1, τ1 its slowest drainage time; docs/physics.md); "
        "events are sustained μ_a ≤ 0 with the load on the fluid (EVENT_CRITERION, "
        "docs/physics.md). With several realisations every number is mean ± standard error "
        "and the rule applies to the means (`poregrain.analysis.claims`).",
        "",
        "## Runs and wall time",
        "",
        "| run | this time | stop | simulated [s] | steps | wall, last leg [s] | "
        "wall, all legs [s] | De | error |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append(
            f"| {row['preset']} | {row['action']} | {row['stop_reason'] or '—'} | "
            f"{_f(_num(row['simulated_time']), '.4g')} | {row['steps'] or '—'} | "
            f"{_f(_num(row['wall_time_s']), '.1f')} | {_f(row['total_wall_s'], '.1f')} "
            f"({row['legs']}) | {_f(_num(row['de']), '.3g')} | {_md(row['error'] or '')} |"
        )
    images: list[tuple[str, Path, str | None]] = [(f.stem, f, None) for f in figures]
    for p, r in records.items():
        fig_dir = Path(r["directory"]) / "figures"
        first = p == p.split("/")[0] or p.endswith("/r1")  # one realisation's figures
        for name, title in (
            ("timeseries.png", "time series"),
            ("analysis_window_scan.png", "window scan"),
            ("analysis_transfer.png", "transfer function P̄ ← −dΦ̄/dt"),
            ("analysis_profiles.png", "profiles vs Eq. 36 (Fig. 19)"),
            ("analysis_snapshots.png", "before / during / after an event (Figs. 12, 14, 17)"),
        ):
            path = fig_dir / name
            if path.exists() and (first or name == "timeseries.png"):
                heading = p if name == "timeseries.png" else None
                images.append((f"{p} {title}", path, heading))
    path = root / "report.md"
    _write_text(path, lines + _image_lines(images, root))
    if doc is not None:
        doc = Path(doc)
        doc.parent.mkdir(parents=True, exist_ok=True)
        _write_text(doc, lines + _image_lines(images, doc.parent))
    return path


def _image_lines(images: Sequence[tuple[str, Path, str | None]], base: Path) -> list[str]:
    """The figures section with links relative to ``base`` (the markdown file's folder)."""
    lines = ["", "## Figures", ""]
    for title, image, heading in images:
        rel = Path(os.path.relpath(Path(image).resolve(), Path(base).resolve())).as_posix()
        if heading:
            lines += [f"### {heading}", ""]
        lines += [f"![{title}]({rel})", ""]
    return lines


def _write_text(path: Path, lines: Sequence[str]) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    os.replace(tmp, path)


def _settings_text(settings: Mapping[str, Any] | None) -> str:
    settings = settings or {}
    duration = settings.get("duration")
    text = "each preset's own (0.5 s)" if duration is None else f"{duration:g} s"
    overrides = list(settings.get("overrides") or [])
    text += "; overrides: " + (", ".join(f"`{o}`" for o in overrides) if overrides else "none")
    return text


def _md(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _campaign_figures(
    root: Path,
    records: Mapping[str, Mapping[str, Any]],
    analyses: Mapping[str, Mapping[str, Any] | None],
) -> list[Path]:
    """Fig. 18-style slope vs k0 and Fig. 15d/16c-style ΔP̄ vs −ΔΦ for the campaign."""
    import numpy as np

    from poregrain.plot._common import new_figure, save
    from poregrain.write.readers import read_timeseries

    fig_dir = root / "figures"
    paths: list[Path] = []
    drained = {
        p: a
        for p, a in analyses.items()
        if a
        and (a.get("parameters") or {}).get("drained")
        and math.isfinite(_g(a, "extremum_slope", "slope"))
    }
    if drained:
        fig = new_figure(5.5, 4.2)
        ax = fig.add_subplot(1, 1, 1)
        k0 = np.array([_g(a, "parameters", "k0") for a in drained.values()])
        slope = np.array([_g(a, "extremum_slope", "slope") for a in drained.values()])
        pred = np.array([_g(a, "extremum_slope", "predicted_eq36") for a in drained.values()])
        pred_m = np.array([_g(a, "extremum_slope", "predicted_model") for a in drained.values()])
        pos = slope > 0
        ax.loglog(k0[pos], slope[pos], "o", mfc="none", color="k", label="runs (slope > 0)")
        if (~pos).any():
            ax.loglog(k0[~pos], -slope[~pos], "x", color="tab:red", label="runs (slope < 0, |·|)")
        order = np.argsort(k0)
        ax.loglog(k0[order], pred[order], "-", color="tab:red", label=r"$\eta\zeta^2/2k_0$")
        ax.loglog(
            k0[order], pred_m[order], ":", color="tab:purple", label=r"$\eta\zeta^2/2k_0(1-\Phi)$"
        )
        for p, x, y in zip(drained, k0, np.abs(slope), strict=True):
            ax.annotate(p, (x, y), fontsize=6, xytext=(3, 3), textcoords="offset points")
        ax.set_xlabel(r"$k_0$ [m$^2$]")
        ax.set_ylabel(r"slope of $P$ vs $-d\Phi/dt$ [Pa s]")
        ax.legend(fontsize=7)
        paths.append(save(fig, fig_dir / "campaign_slope.png", dpi=110))
    undrained = {
        p: a for p, a in analyses.items() if a and (a.get("parameters") or {}).get("undrained")
    }
    if undrained:
        fig = new_figure(5.5 * len(undrained), 4.2)
        axes = fig.subplots(1, len(undrained), squeeze=False)[0]
        for ax, (p, a) in zip(axes, undrained.items(), strict=True):
            try:
                ts = read_timeseries(records[p]["directory"])
            except (OSError, KeyError):
                continue
            phi = np.asarray(ts["porosity"], dtype=float)
            pm = np.asarray(ts["pressure_mean"], dtype=float)
            x, y = -(phi - phi[0]), (pm - pm[0]) * 1e-6
            ax.plot(x, y, "o", mfc="none", ms=3, label=p)
            xs = np.array([np.nanmin(x), np.nanmax(x)])
            ax.plot(xs, _g(a, "undrained", "predicted") * xs * 1e-6, "r-", label="Eq. 34")
            ax.set_xlabel(r"$-\Delta\Phi$")
            ax.set_ylabel(r"$\Delta\bar P$ [MPa]")
            ax.set_title(
                f"{p}: slope / Eq. 34 = {_f(_g(a, 'undrained', 'ratio'), '.3f')}", fontsize=9
            )
            ax.legend(fontsize=7)
        paths.append(save(fig, fig_dir / "campaign_undrained.png", dpi=110))
    pair = [next((p for p in records if p.split("/")[0] == name), None) for name in ("D3", "D9")]
    if all(p is not None and (root / p / "output.h5").exists() for p in pair):
        paths.append(_fig8(root, pair, analyses))
    series = [p for p in records if (root / p / "output.h5").exists()]
    if series:
        fig = new_figure(7.0, 1.3 * len(series) + 0.6)
        axes = fig.subplots(len(series), 1, squeeze=False)[:, 0]
        for ax, p in zip(axes, series, strict=True):
            try:
                ts = read_timeseries(root / p)
            except OSError:
                continue
            t = np.asarray(ts["time"], dtype=float)[1:]
            ax.plot(t, np.asarray(ts["friction"], dtype=float)[1:], color="tab:blue", lw=0.7)
            ax.axhline(0.0, color="k", lw=0.5, ls="--")
            ax.set_ylabel(f"{p}\n" + r"$\mu_a$", fontsize=7, color="tab:blue")
            if "pressure_mean" in ts:
                tw = ax.twinx()
                tw.plot(
                    t,
                    np.asarray(ts["pressure_mean"], dtype=float)[1:] * 1e-6,
                    color="tab:green",
                    lw=0.7,
                )
                tw.set_ylabel(r"$\bar P$ [MPa]", fontsize=7, color="tab:green")
                tw.invert_yaxis()
                tw.tick_params(labelsize=6)
            ax.tick_params(labelsize=6)
        axes[-1].set_xlabel("t [s]")
        paths.append(save(fig, fig_dir / "campaign_timeseries.png", dpi=100))
    return paths


def _fig8(root: Path, pair: Sequence[str], analyses: Mapping[str, Any]) -> Path:
    """Fig. 8 analogue: Φ̄, dΦ̄/dt (the analysis' window), P̄ and μ_a of D3 and D9."""
    import numpy as np

    from poregrain.analysis.run_analysis import porosity_rate
    from poregrain.plot._common import new_figure, save
    from poregrain.write.readers import read_timeseries

    fig = new_figure(9.0, 7.0)
    axes = fig.subplots(4, 2, sharex="col", squeeze=False)
    for col, run in enumerate(pair):
        ts = read_timeseries(root / run)
        params = (analyses.get(run) or {}).get("parameters") or {}
        t = np.asarray(ts["time"], dtype=float)
        rate, used = porosity_rate(ts, "window", params=params)
        rows = (
            (np.asarray(ts["porosity"], dtype=float), r"$\bar\Phi$"),
            (rate, r"$d\bar\Phi/dt$ [1/s]"),
            (np.asarray(ts["pressure_mean"], dtype=float) * 1e-6, r"$\bar P$ [MPa]"),
            (np.asarray(ts["friction"], dtype=float), r"$\mu_a$"),
        )
        for ax, (y, label) in zip(axes[:, col], rows, strict=True):
            ax.plot(t[1:], y[1:], lw=0.6)
            ax.set_ylabel(label, fontsize=8)
            ax.tick_params(labelsize=7)
        axes[0, col].set_title(f"{run} (rate: {used})", fontsize=8)
        axes[-1, col].set_xlabel("t [s]")
    return save(fig, root / "figures" / "campaign_fig8.png", dpi=100)


# ----------------------------------------------------------------------------- CLI
def _campaign_command(args: argparse.Namespace) -> int:
    from poregrain.errors import PoregrainError

    presets = [p.strip() for p in args.presets.split(",") if p.strip()] if args.presets else None
    try:
        duration = float(args.duration) if args.duration is not None else None
        if duration is not None and not (duration > 0 and math.isfinite(duration)):
            raise ValueError(
                f"--duration must be a positive number of seconds, not {args.duration}"
            )
        try:
            workers = int(args.workers)
        except ValueError:
            raise ValueError(f"--workers must be a whole number, not {args.workers!r}") from None
        result = run_campaign(
            args.name,
            args.out,
            workers=workers,
            duration=duration,
            presets=presets,
            scheduler=args.scheduler,
            overrides=args.set or [],
            doc=args.doc,
            realisations=args.realisations,
        )
    except (PoregrainError, ValueError) as err:
        print(f"poregrain campaign: error: {str(err).splitlines()[0]}", file=sys.stderr)
        return 2
    failed = [r["preset"] for r in result["table"] if r.get("error")]
    for claim in result["claims"]:
        print(f"{claim['holds']:>13}  {claim['claim']}")
    print(f"report: {result['report']}")
    if failed:
        print(f"failed runs: {', '.join(failed)} (see <run>/run.log)", file=sys.stderr)
        return 1
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``campaign`` to the main parser's subcommands."""
    p = subparsers.add_parser(
        "campaign",
        help="run and analyse the Table 1 experiments (resumable), write report.md",
        description=__doc__.splitlines()[0],
    )
    p.add_argument("name", choices=sorted(CAMPAIGNS), help="campaign (table1)")
    p.add_argument("--out", required=True, help="campaign folder (one run folder per preset)")
    p.add_argument("--workers", default="1", help="local processes (default 1)")
    p.add_argument("--duration", help="simulated shear time of every run [s] (default 0.5)")
    p.add_argument("--presets", help="comma-separated subset, e.g. D1,D2")
    p.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786")
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override for every run, e.g. --set layer.rows=6 (repeatable)",
    )
    p.add_argument("--doc", help="also write the report there, e.g. docs/reproduction.md")
    p.add_argument(
        "--realisations",
        default="1",
        help="runs per preset with packing seeds s, s+1, ... into <preset>/r<i>/ (default 1)",
    )
    p.set_defaults(func=_campaign_command)
