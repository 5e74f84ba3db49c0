"""A campaign's small results for committing, and one report over several of them.

An ensemble of Table 1 (14 presets × 3 realisations × 0.5 s) takes longer than one working
session on a small machine, and the run folders (``output.h5``, checkpoints) are too large
to keep. So a campaign is run in parts, and each part is *published*:
:func:`publish_campaign` copies from a campaign folder what is small and enough to judge the
claims again — ``report.md``, ``campaign.json``, every finished run's analysis with the
summary fields the report uses (``analyses/<preset>_r<i>.json``) and the figures the report
links, flattened into ``figures/``, and for the first realisation of each preset the curves
of a Fig. 8 panel (``series/<preset>_r<i>.npz``: Φ̄, the windowed dΦ̄/dt, P̄, μ_a, as means
of blocks of rows, at most `SERIES_POINTS`, :func:`poregrain.paper.figures.fig8_series`) —
into a folder meant for the repository (the Table 1 ensemble's parts are under
``studies/table1/parts/``, e.g. ``studies/table1/parts/d9``).

:func:`combine_published` then judges the claims once over all runs of several published
folders (:func:`poregrain.paper.claims.evaluate_claims`, the same rule as one campaign)
and writes one ``report.md`` and ``claims.json``, with the Fig. 18 slopes of every drained
run and, once the parts hold D3 and D9 series, Fig. 8. A published folder written before
analyses were published (it has ``campaign.json`` but no ``analyses/``) contributes its
judged claim rows as they were: a claim none of whose runs has an analysis is carried over
from the folder that judged it, and the report says so. The published series of every run
are handed to the claims too: the P̄ peak claims read them where an analysis predates
``pressure_peaks`` (:mod:`poregrain.paper.claims`). Beside each verdict the report
shows its cause, from ``causes.toml`` in the report's folder (:data:`CAUSES`).

CLI: ``poregrain campaign table1 --out RUNS --report-only --publish DEST`` (judge the
finished runs, run nothing, publish) and ``poregrain campaign table1 --combine DIR
--combine DIR --out DEST``.
"""

from __future__ import annotations

import json
import os
import re
import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from poregrain.ensemble.legs import now
from poregrain.errors import ConfigError
from poregrain.json_data import write_json
from poregrain.paper.claims import evaluate_claims

__all__ = [
    "ANALYSES",
    "CAUSES",
    "CLAIMS_BEGIN",
    "CLAIMS_END",
    "SERIES",
    "check_claims_doc",
    "combine_published",
    "fill_claims",
    "publish_campaign",
    "read_causes",
    "read_series",
    "trim_analysis",
    "verdict",
]

#: folder of a published campaign holding one JSON per run
ANALYSES = "analyses"

#: folder of a published campaign holding the Fig. 8 curves of each preset's first run
SERIES = "series"

#: rows kept of a published run's curves (means of blocks of output rows)
SERIES_POINTS = 4000

#: per-run figures a published folder keeps (the first realisation's analysis figures and
#: every run's time series, as the report links them)
RUN_FIGURES = (
    "timeseries.png",
    "analysis_correlation.png",
    "analysis_slope.png",
    "analysis_window_scan.png",
    "analysis_transfer.png",
    "analysis_profiles.png",
    "analysis_snapshots.png",
)

#: summary.json fields kept beside each published analysis
SUMMARY_KEYS = (
    "stop_reason",
    "simulated_time",
    "steps",
    "wall_time_s",
    "grain_steps_per_s",
    "initial_porosity",
    "seed",
)


def _run_file(run: str, suffix: str = ".json") -> str:
    return run.replace("/", "_") + suffix


def _run_of(path: Path) -> str:
    """The run name of a published file (`_run_file` inverted: ``D9_r1.npz`` → ``D9/r1``)."""
    preset, sep, tail = path.stem.rpartition("_")
    if sep and tail[:1] == "r" and tail[1:].isdigit():
        return f"{preset}/{tail}"
    return path.stem  # (one realisation: the run is the preset)


def trim_analysis(analysis: Mapping[str, Any]) -> dict[str, Any]:
    """``analysis.json`` without the profile arrays (Fig. 19's P(z) at every snapshot, ~95 %
    of the file): each profile keeps its scalars (time, ζ, rate, fit amplitude, r², ratios),
    which is all the claims and the campaign figures read."""
    out = dict(analysis)
    profiles = out.get("profiles")
    if isinstance(profiles, list):
        out["profiles"] = [
            {k: v for k, v in p.items() if not isinstance(v, list)} if isinstance(p, dict) else p
            for p in profiles
        ]
        out["trimmed"] = ["profiles: arrays (y, z, pressure, predictions) left out"]
    # a steadily liquefied layer (U14) crosses μ_a = 0 thousands of times: keep the counts
    # (what the claims read) and the first events of each list
    liq = out.get("liquefaction")
    if isinstance(liq, dict):
        out["liquefaction"] = liq = _trim_events(liq, "liquefaction", out)
        if isinstance(liq.get("raw"), dict):
            liq["raw"] = _trim_events(liq["raw"], "liquefaction.raw", out)
    return out


def _trim_events(part: Mapping[str, Any], path: str, out: dict[str, Any]) -> dict[str, Any]:
    """A copy of ``part`` with its ``events`` list cut to :data:`MAX_EVENTS`, noted in
    ``out["trimmed"]``."""
    part = dict(part)
    events = part.get("events")
    if isinstance(events, list) and len(events) > MAX_EVENTS:
        part["events"] = events[:MAX_EVENTS]
        out.setdefault("trimmed", []).append(
            f"{path}.events: the first {MAX_EVENTS} of {len(events)} kept"
        )
    return part


#: events per list a published analysis keeps (the counts stay whole)
MAX_EVENTS = 20


def publish_campaign(out: str | os.PathLike, dest: str | os.PathLike) -> Path:
    """Copy the small results of the campaign folder ``out`` into ``dest``.

    Writes ``dest/report.md`` (image links rewritten to the copies), ``dest/campaign.json``,
    ``dest/analyses/<run>.json`` (``{"run", "analysis", "summary"}`` per finished, analysed
    run) and ``dest/figures/``. Existing files of the same names are replaced.

    Returns:
        ``dest``.

    Raises:
        ConfigError: ``out`` holds no ``campaign.json`` (no report written yet).
    """
    root, dest = Path(out), Path(dest)
    data = _campaign_json(
        root, "out", "holds no readable campaign.json: run the campaign (or --report-only) first"
    )
    (dest / ANALYSES).mkdir(parents=True, exist_ok=True)
    (dest / "figures").mkdir(parents=True, exist_ok=True)
    candidates: dict[Path, str] = {}  # figure → its name in dest
    first: dict[str, str] = {}  # preset → its first published run (the series kept)
    for run, record in sorted(data.get("runs", {}).items(), key=lambda kv: _run_order(kv[0])):
        folder = Path(record.get("directory") or root / run)
        try:
            analysis = json.loads((folder / "analysis.json").read_text())
        except (OSError, ValueError):
            continue  # not finished or not analysed: nothing to judge
        try:
            summary = json.loads((folder / "summary.json").read_text())
        except (OSError, ValueError):
            summary = {}
        analysis.pop("directory", None)
        entry = {
            "run": run,
            "analysis": trim_analysis(analysis),
            "summary": {k: summary.get(k) for k in SUMMARY_KEYS if k in summary},
        }
        write_json(dest / ANALYSES / _run_file(run), entry)
        if first.setdefault(run.split("/")[0], run) == run:
            _write_series(folder, analysis, dest / SERIES / _run_file(run, ".npz"))
        for name in RUN_FIGURES:
            src = folder / "figures" / name
            if src.exists():
                candidates[src] = f"figures/{run.replace('/', '_')}_figures_{name}"
    for figure in data.get("figures", []):
        candidates[Path(figure)] = f"figures/figures_{Path(figure).name}"
    report = (root / "report.md").read_text() if (root / "report.md").exists() else ""
    for src, new in sorted(candidates.items(), key=lambda kv: -len(str(kv[0]))):
        old = f"]({_rel(src, root)})"
        if src.exists() and old in report:  # only the figures the report shows
            shutil.copy2(src, dest / new)
            report = report.replace(old, f"]({new})")
    (dest / "report.md").write_text(report)
    data["published"] = {"from": str(root), "written": now()}
    write_json(dest / "campaign.json", data)
    return dest


def _run_order(run: str) -> tuple[str, int]:
    """Sort key of a run name ``PRESET/r<i>``: by preset, then realisation number."""
    preset, _, tail = run.partition("/")
    return preset, int(tail[1:]) if tail[1:].isdigit() else 0


def _write_series(folder: Path, analysis: Mapping[str, Any], path: Path) -> None:
    """The run's Fig. 8 curves (:func:`poregrain.paper.figures.fig8_series`) as ``.npz``;
    nothing if the run has no readable time series."""
    from poregrain.paper.figures import fig8_series
    from poregrain.write.readers import read_timeseries

    try:
        ts = read_timeseries(folder)
    except (OSError, KeyError):
        return
    series = fig8_series(ts, analysis.get("parameters") or {}, points=SERIES_POINTS)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **{k: np.asarray(v) for k, v in series.items()})


def read_series(path: str | os.PathLike) -> dict[str, Any]:
    """A published run's Fig. 8 curves (``series/<run>.npz``) as a dict of arrays, with
    ``rate_source`` as a string."""
    with np.load(path) as data:
        out: dict[str, Any] = {k: data[k] for k in data.files}
    out["rate_source"] = str(out.get("rate_source", ""))
    return out


def _campaign_json(folder: Path, field: str, problem: str) -> dict[str, Any]:
    """``folder/campaign.json``, or a ConfigError naming ``field`` and the ``problem``."""
    try:
        return json.loads((folder / "campaign.json").read_text())
    except (OSError, ValueError):
        raise ConfigError(f"{folder} {problem}", field, str(folder)) from None


def _published(source: Path) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """(campaign.json data, {run: analysis}, {run: summary}) of one published folder."""
    data = _campaign_json(source, "combine", "is not a published campaign (no campaign.json)")
    analyses: dict[str, Any] = {}
    summaries: dict[str, Any] = {}
    for path in sorted((source / ANALYSES).glob("*.json")):
        entry = json.loads(path.read_text())
        analyses[entry["run"]] = entry["analysis"]
        summaries[entry["run"]] = entry.get("summary", {})
    return data, analyses, summaries


def combine_published(
    sources: Sequence[str | os.PathLike], dest: str | os.PathLike, name: str = "table1"
) -> Path:
    """Judge the claims over the runs of several published campaign folders; write
    ``dest/report.md`` and ``dest/claims.json``.

    A run published in two sources is refused (say which copy counts by leaving the other
    out). A claim without any published analysis among its runs is carried over from the
    source that judged it (the one with the most realisations), marked as such.

    Each claim's *why* (the measurement that shows its verdict) is read from
    ``dest/causes.toml`` (:data:`CAUSES`, :func:`read_causes`) where that file has an entry
    for the claim's key; an entry written for another verdict than the claim has now is not
    shown, and the row says so, so that a verdict changed by a new part does not keep an old
    explanation.

    Returns:
        The path of ``dest/report.md``.

    Raises:
        ConfigError: a source is not a published campaign, two hold the same run, or
            ``dest/causes.toml`` cannot be read.
    """
    dest = Path(dest)
    if not sources:
        raise ConfigError(
            "nothing to combine: name published folders with --combine", "combine", ""
        )
    analyses: dict[str, Any] = {}
    summaries: dict[str, Any] = {}
    origin: dict[str, str] = {}
    judged: list[tuple[Path, dict[str, Any]]] = []
    rows: list[dict[str, Any]] = []
    series: dict[str, tuple[str, Path]] = {}  # preset → (run, its Fig. 8 curves)
    curves: dict[str, dict[str, Any]] = {}  # run → its published curves (the P̄ peak claims)
    for source in map(Path, sources):
        data, found, summary = _published(source)
        judged.append((source, data))
        for run, analysis in found.items():
            if run in analyses:
                raise ConfigError(
                    f"{run} is published in both {origin[run]} and {source}; combine one of them",
                    "combine",
                    str(source),
                )
            analyses[run], summaries[run], origin[run] = analysis, summary[run], str(source)
        for row in data.get("table", []):
            rows.append({**row, "source": str(source)})
        for path in sorted((source / SERIES).glob("*.npz"), key=lambda q: _run_order(_run_of(q))):
            run = _run_of(path)
            if run in analyses and origin[run] == str(source):  # the copy that counts
                series.setdefault(run.split("/")[0], (run, path))
                curves[run] = read_series(path)
    claims = evaluate_claims(analyses, curves)
    causes = read_causes(dest)
    from poregrain.paper.figures import campaign_figures  # (matplotlib only when combining)

    dest.mkdir(parents=True, exist_ok=True)
    drained = {r: a for r, a in analyses.items() if (a.get("parameters") or {}).get("drained")}
    figures = campaign_figures(dest, {}, drained)  # Fig. 18 over every published drained run
    # (the undrained figure needs the full time series, which a published part does not keep)
    pair = [series.get(name) for name in ("D3", "D9")]
    if all(pair):
        from poregrain.paper.figures import draw_fig8

        columns = [(run, read_series(path)) for run, path in pair]
        figures.append(draw_fig8(dest / "figures" / "campaign_fig8.png", columns))
    for claim in claims:
        claim["source"] = "combined"
        if claim["holds"] != "not evaluated":
            continue
        best = None
        for source, data in judged:
            for old in data.get("claims", []):
                if old.get("key") == claim["key"] and old.get("holds") != "not evaluated":
                    n = sum((old.get("realisations") or {}).values())
                    if best is None or n > best[0]:
                        best = (n, source, data, old)
        if best is not None:
            _, source, data, old = best
            claim.update({k: old[k] for k in ("ours", "holds", "missing", "realisations")})
            claim["source"] = f"carried over from {source}"
            claim["source_written"] = data.get("written")
    for claim in claims:
        claim["why"] = _why(claim, causes.get(claim["key"]))
    combined = {
        "name": name,
        "written": now(),
        "sources": [str(s) for s in sources],
        "runs": {r: {"source": origin[r], "summary": summaries[r]} for r in sorted(analyses)},
        "table": rows,
        "claims": claims,
        "figures": [f"figures/{f.name}" for f in figures],
    }
    write_json(dest / "claims.json", combined)
    path = dest / "report.md"
    path.write_text("\n".join(_combined_lines(combined, dest)) + "\n")
    return path


#: realisations per preset a claim needs before its verdict counts
MIN_REALISATIONS = 3


def verdict(claim: Mapping[str, Any]) -> str:
    """The claim's verdict as the combined report states it: **yes**/**no** only when every
    preset of the claim has at least :data:`MIN_REALISATIONS` runs; otherwise what the runs
    so far say, marked as partial."""
    holds = str(claim["holds"])
    if holds == "not evaluated":
        return "**not evaluated**"
    if holds == "not measurable":
        return "**not measurable from these runs**"
    counts = claim.get("realisations") or {}
    n_all = len(claim["runs"])
    done = [r for r in claim["runs"] if counts.get(r, 0) >= MIN_REALISATIONS]
    if not claim.get("missing") and len(done) == n_all:
        return f"**{holds}**"
    return (
        f"partial: {holds} so far ({len(counts)} of {n_all} presets run, "
        f"{len(done)} with ≥ {MIN_REALISATIONS} realisations)"
    )


def _rel(path: str | os.PathLike, base: Path) -> str:
    return Path(os.path.relpath(Path(path).resolve(), base.resolve())).as_posix()


def _combined_lines(combined: Mapping[str, Any], dest: Path) -> list[str]:

    lines = [
        f"# Campaign `{combined['name']}` combined from {len(combined['sources'])} published parts",
        "",
        f"Written {combined['written']} by `poregrain campaign {combined['name']} --combine` "
        "from: "
        + ", ".join(f"[`{s}`]({_rel(s, dest)}/report.md)" for s in combined["sources"])
        + ". Each claim is judged by the same rule as in one campaign "
        "(`poregrain.paper.claims`) over every published run of its presets; with several "
        "realisations the numbers are mean ± standard error. A verdict counts only when "
        f"every preset of the claim has at least {MIN_REALISATIONS} realisations; until then "
        "it is marked partial. The *why* column is the measurement that shows each verdict "
        f"(`{CAUSES}` in this folder).",
        "",
        *_claims_table(combined["claims"]),
    ]
    for figure in combined.get("figures", []):
        lines += ["", f"![{Path(figure).stem}]({figure})"]
    lines += ["", "## Runs", "", "| run | source | stop | simulated [s] | wall [s] | judged |",
              "|---|---|---|---|---|---|"]  # fmt: skip
    for row in combined["table"]:
        wall = row.get("total_wall_s") or row.get("wall_time_s")
        lines.append(
            f"| {row.get('preset')} | {row['source']} | {row.get('stop_reason') or '—'} | "
            f"{row.get('simulated_time') or '—'} | "
            f"{'—' if wall is None else f'{float(wall):.0f}'} | "
            f"{_judged(row, combined['runs'])} |"
        )
    return lines


def _claims_table(
    claims: Sequence[Mapping[str, Any]], relink: tuple[Path, Path] | None = None
) -> list[str]:
    """The combined claims table's markdown lines: header, rule and one row per claim.

    ``relink`` = (from, to): the links of the *why* column are relative to folder ``from``
    (the combined report's); they are rewritten relative to folder ``to``.
    """
    from poregrain.paper.report import _md

    lines = [CLAIMS_HEADER, "|---|---|---|---|---|---|---|"]
    for c in claims:
        runs = ", ".join(c["runs"])
        if c["missing"] and c["holds"] != "not evaluated":
            runs += f" (missing: {', '.join(c['missing'])})"
        why = str(c.get("why") or "—")
        if relink is not None:
            why = _relinked(why, *relink)
        lines.append(
            f"| {c['claim']} | {runs} | {c['paper']} | {_md(c['ours'])} | {verdict(c)} | "
            f"{_md(why)} | {_md(c['source'])} |"
        )
    return lines


#: the file in a combined report's folder that gives each verdict's cause (the *why*
#: column): one TOML table per claim key, ``holds`` (the verdict it explains: ``"yes"``,
#: ``"no"`` or ``"not measurable"``) and ``why`` (markdown; links relative to the folder)
CAUSES = "causes.toml"


def read_causes(dest: str | os.PathLike) -> dict[str, dict[str, str]]:
    """The causes of ``dest/causes.toml`` by claim key (empty without the file).

    Raises:
        ConfigError: the file is not TOML, or an entry lacks ``holds`` or ``why``.
    """
    import tomllib

    path = Path(dest) / CAUSES
    if not path.exists():
        return {}
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise ConfigError(f"cannot read {path}: {err}", "causes", str(path)) from None
    for key, entry in data.items():
        if not isinstance(entry, dict) or not {"holds", "why"} <= set(entry):
            raise ConfigError(
                f"{path}: [{key}] needs holds = the verdict it explains and why = its cause",
                "causes",
                str(path),
            )
    return {key: {"holds": str(e["holds"]), "why": str(e["why"])} for key, e in data.items()}


def _why(claim: Mapping[str, Any], cause: Mapping[str, str] | None) -> str:
    """The *why* cell of a claim: its cause when that was written for the verdict it has
    now; otherwise it says the cause is missing or was written for another verdict."""
    if cause is None:
        return ""
    if cause["holds"] != claim["holds"]:
        return f"(the cause in {CAUSES} explains the verdict {cause['holds']!r}, not this one)"
    return cause["why"]


_LINK = re.compile(r"\]\(([^()\s#]+)(#[^()\s]*)?\)")


def _relinked(text: str, source: Path, target: Path) -> str:
    """``text`` with its relative markdown links, written from folder ``source``,
    rewritten to be read from folder ``target``."""

    def one(match: re.Match[str]) -> str:
        link, anchor = match.group(1), match.group(2) or ""
        if "://" in link or link.startswith(("/", "mailto:")):
            return match.group(0)
        return f"]({_rel(source / link, target)}{anchor})"

    return _LINK.sub(one, text)


def _judged(row: Mapping[str, Any], runs: Mapping[str, Any]) -> str:
    """How a listed run enters the combined claims: by its published analysis, not at all
    (another part's analysis of the same run key counts instead), or through its part's
    carried-over claims (a part published without analyses)."""
    run = str(row.get("preset"))
    if run not in runs:
        return "—" if row.get("action") == "not finished" else "its part's claims (carried over)"
    if runs[run]["source"] == row["source"]:
        return "analysis"
    return f"no: superseded by {runs[run]['source']}"


#: the header row of a combined report's claims table
CLAIMS_HEADER = "| claim | runs | paper | ours | holds | why | judged |"

#: the lines of a markdown file between which ``campaign --combine … --doc FILE`` writes
#: the combined claims table (docs/reproduction.md has them)
CLAIMS_BEGIN = "<!-- combined claims: begin (poregrain campaign --combine … --doc) -->"
CLAIMS_END = "<!-- combined claims: end -->"


def fill_claims(doc: str | os.PathLike, report: str | os.PathLike) -> Path:
    """Copy the claims table of a combined ``report`` (``report.md`` of
    :func:`combine_published`) into ``doc``, between the lines :data:`CLAIMS_BEGIN` and
    :data:`CLAIMS_END`; the rest of ``doc`` is left as it is. The lines carry no date (the
    report keeps when it was written), and the *why* column's links are rewritten to be
    read from ``doc``'s folder.

    Returns:
        The path of ``doc``.

    Raises:
        ConfigError: ``doc`` cannot be read, or lacks the two marker lines (in this order).
    """
    doc, report = Path(doc), Path(report)
    text, lines, begin, end = _claims_section(doc)
    combined = json.loads((report.parent / "claims.json").read_text())
    link = _rel(report, doc.parent)
    head = f"From [`{link}`]({link}): every claim judged once over the published parts"
    if (report.parent / CAUSES).exists():
        head += f"; the *why* column is from `{CAUSES}` beside it"
    table = [head + ":", ""]
    table += _claims_table(combined["claims"], relink=(report.parent, doc.parent))
    new = lines[: begin + 1] + table + lines[end:]
    doc.write_text("\n".join(new) + ("\n" if text.endswith("\n") else ""))
    return doc


def check_claims_doc(doc: str | os.PathLike) -> None:
    """Raise the ConfigError :func:`fill_claims` would raise for ``doc``, before any work."""
    _claims_section(Path(doc))


def _claims_section(doc: Path) -> tuple[str, list[str], int, int]:
    """(text, lines, index of the begin marker, index of the end marker) of ``doc``."""
    try:
        text = doc.read_text()
    except OSError as err:
        raise ConfigError(f"cannot read {doc} ({err.strerror})", "doc", str(doc)) from None
    lines = text.splitlines()
    try:
        begin = lines.index(CLAIMS_BEGIN)
        end = lines.index(CLAIMS_END, begin + 1)
    except ValueError:
        raise ConfigError(
            f"{doc} has no claims section to fill: put the lines {CLAIMS_BEGIN!r} and "
            f"{CLAIMS_END!r} where the table goes",
            "doc",
            str(doc),
        ) from None
    return text, lines, begin, end
