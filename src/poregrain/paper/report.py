"""The campaign's report: ``report.md``, ``campaign.json`` and the links to its figures.

:func:`write_report` reads each run's ``analysis.json``, judges the paper's claims on them
(:func:`poregrain.paper.claims.evaluate_claims`), draws the campaign figures
(:func:`poregrain.paper.figures.campaign_figures`) and writes the tables: claims, and runs
with their wall time over all legs.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from poregrain.ensemble.legs import now, read_legs
from poregrain.json_data import write_json
from poregrain.paper.claims import (
    EQ34_TOLERANCE,
    R_GOOD,
    SLOPE_FACTOR,
    U14_FRICTION,
    U14_PRESSURE_SHARE,
    _f,
    _num,
    evaluate_claims,
)
from poregrain.paper.figures import campaign_figures

__all__ = ["write_report"]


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
        records: ``{preset: record}`` from the runs (:func:`poregrain.ensemble.execute.run_one`).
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
    figures = campaign_figures(root, records, analyses) if analyze else []
    rows = []
    for p, r in records.items():
        legs = read_legs(Path(r["directory"]))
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
        "written": now(),
        "settings": dict(settings or {}),
        "runs": {p: dict(r) for p, r in records.items()},
        "table": rows,
        "claims": claims,
        "figures": [str(f) for f in figures],
    }
    write_json(root / "campaign.json", data)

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
        "and the rule applies to the means (`poregrain.paper.claims`).",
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
            ("analysis_correlation.png", "P̄ with dΦ̄/dt and with Φ̄ (Figs. 9, 10)"),
            ("analysis_slope.png", "P extremum vs −dΦ̄/dt (Fig. 18)"),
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
