"""Convergence study of the numerics on the quantities the paper measures (issue 12).

Run a study (each ``*.toml`` here is a ``poregrain sweep`` file: a Table 1 preset, 5
packings, one numerical factor varied), then tabulate it::

    .venv/bin/poregrain sweep studies/convergence/d12_substeps.toml \\
        --out runs/conv/d12_substeps --workers 2
    .venv/bin/python studies/convergence/table.py runs/conv/d12_substeps [more sweep folders] \\
        [--json out.json] [--markdown out.md]

``--overview`` with the studies' JSON files (``results/*.json``) writes one table of every
cell — each measure's paired difference in its standard errors — the study at a glance::

    .venv/bin/python studies/convergence/table.py --overview \\
        studies/convergence/results/*.json --markdown studies/convergence/results/overview.md \\
        --figure studies/convergence/results/overview.png

For every run the script measures, over t ≥ ``--from`` (default 0.02 s, after the initial
dilation): the sustained liquefaction events per second and the raw μ_a ≤ 0 dips per
second (:func:`poregrain.analysis.drained.sustained_events`), the 1st percentile of μ_a,
the 99.9 % quantile of the node-pressure maximum and the global P extremum, P̄ mean and
standard deviation, the Fig. 18 slope ratio (windowed rate, ``analyze_run``), and the
granular temperature (mean over snapshots of ½⟨|v − ⟨v⟩(y)|²⟩ per free grain, the mean
flow taken per layer of 2 d) [m²/s²]. Each cell (one value of the varied factor) gets
mean ± standard error over its realisations, and — paired by packing seed — the
difference from the first value of the factor (the reference: k = 1, safety 0.1, 2 d,
24 columns) with its standard error.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

MEASURES = (
    ("events_per_s", "sustained events [1/s]"),
    ("dips_per_s", "raw μ_a ≤ 0 dips [1/s]"),
    ("friction_p01", "μ_a 1st percentile"),
    ("friction_mean", "μ_a mean"),
    ("pmax_q999", "node P max, 99.9 % quantile [MPa]"),
    ("p_extremum", "global |P| extremum [MPa]"),
    ("pmean_mean", "P̄ mean [MPa]"),
    ("pmean_std", "P̄ std [MPa]"),
    ("slope_ratio", "Fig. 18 slope / ηζ²/2k0"),
    ("temperature", "granular temperature [m²/s²]"),
)


def _granular_temperature(run: Path, t_from: float, diameter: float) -> float:
    from poregrain.write.hdf5 import read_snapshot, snapshot_indices

    values = []
    for i in snapshot_indices(run):
        snap = read_snapshot(run, i)
        if float(snap["time"]) < t_from:
            continue
        free = np.asarray(snap["group"]) == 0
        v = np.asarray(snap["velocity"], dtype=float)[free]
        y = np.asarray(snap["position"], dtype=float)[free, 1]
        bins = np.floor((y - y.min()) / (2.0 * diameter)).astype(int)
        mean = np.zeros((bins.max() + 1, 2))
        count = np.bincount(bins)
        for k in (0, 1):
            mean[:, k] = np.bincount(bins, v[:, k]) / np.maximum(count, 1)
        fluct = v - mean[bins]
        values.append(0.5 * float((fluct**2).sum(axis=1).mean()))
    return float(np.mean(values)) if values else math.nan


def measure(run: Path, t_from: float = 0.02) -> dict[str, float]:
    """The study's measures of one run folder (NaN where undefined)."""
    from poregrain.analysis.drained import sustained_events
    from poregrain.analysis.measures import liquefaction_events
    from poregrain.analysis.run_analysis import analyze_run
    from poregrain.analysis.run_parameters import run_config, run_parameters
    from poregrain.analysis.series import pressure_extremum
    from poregrain.write.hdf5 import read_timeseries

    ts = read_timeseries(run)
    config = run_config(run)
    params = run_parameters(config, ts)
    time = np.asarray(ts["time"], dtype=float)
    late = time >= t_from
    sub = {k: np.asarray(v)[late] for k, v in ts.items() if np.ndim(v) and len(v) == time.size}
    span = float(sub["time"][-1] - sub["time"][0]) if late.sum() > 1 else math.nan
    events = sustained_events(sub, params)
    raw = liquefaction_events(sub, params)
    mu = np.asarray(sub["friction"], dtype=float)
    out = {
        "events_per_s": events["count"] / span,
        "dips_per_s": raw["count"] / span,
        "friction_p01": float(np.nanpercentile(mu, 1)),
        "friction_mean": float(np.nanmean(mu)),
        "pmax_q999": math.nan,
        "p_extremum": math.nan,
        "pmean_mean": math.nan,
        "pmean_std": math.nan,
        "slope_ratio": math.nan,
        "temperature": _granular_temperature(
            run, t_from, float(config.get("layer", {}).get("diameter", 1e-3))
        ),
        "seed": float(config.get("run", {}).get("seed", math.nan)),
    }
    if "pressure_max" in sub:
        out["pmax_q999"] = float(np.nanquantile(sub["pressure_max"], 0.999)) * 1e-6
        out["p_extremum"] = float(np.nanmax(np.abs(pressure_extremum(sub)))) * 1e-6
        out["pmean_mean"] = float(np.nanmean(sub["pressure_mean"])) * 1e-6
        out["pmean_std"] = float(np.nanstd(sub["pressure_mean"])) * 1e-6
        result = analyze_run(run)
        out["slope_ratio"] = float(result["extremum_slope"].get("ratio_eq36") or math.nan)
    return out


def _mean_se(values: list[float]) -> tuple[float, float, int]:
    v = np.asarray([x for x in values if math.isfinite(x)], dtype=float)
    if v.size == 0:
        return math.nan, math.nan, 0
    se = float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else math.nan
    return float(v.mean()), se, int(v.size)


def _fmt(mean: float, se: float) -> str:
    if not math.isfinite(mean):
        return "n/a"
    return f"{mean:.3g}" + (f" ± {se:.2g}" if math.isfinite(se) else "")


_MISSING = object()


def tabulate(sweep_dir: Path, t_from: float) -> dict:
    """Measures of every finished run of a sweep folder, grouped by the varied value."""
    import tomllib

    spec = tomllib.loads((sweep_dir / "sweep.toml").read_text())
    ((key, values),) = spec["vary"].items()
    cells: dict[str, list[dict]] = {}
    for run in sorted(p for p in sweep_dir.iterdir() if (p / "summary.json").exists()):
        summary = json.loads((run / "summary.json").read_text())
        if summary.get("stop_reason") != "stop_time":
            continue
        section, name = key.split(".", 1)
        value = summary["config"][section].get(name, _MISSING)
        if value is _MISSING:  # a run written before the key existed: its default
            from poregrain.config import load_config

            value = load_config(run / "config.toml").to_dict()[section][name]
        cells.setdefault(repr(value), []).append(measure(run, t_from))
    return {
        "sweep": str(sweep_dir),
        "base": spec.get("base"),
        "key": key,
        "values": [repr(v) for v in values],
        "cells": cells,
    }


def paired(runs: list[dict], ref_by_seed: dict, name: str) -> tuple[float, float, int]:
    """Mean ± s.e. of ``name``'s difference from the reference run of the same seed."""
    return _mean_se(
        [m[name] - ref_by_seed[m["seed"]][name] for m in runs if m["seed"] in ref_by_seed]
    )


def overview_rows(studies: list[dict]) -> list[tuple[str, str, int, list[float]]]:
    """(study, "factor: value (vs reference)", packings paired, z per measure) for every
    studied cell (the study: its sweep folder's name, which says the preset and what is held
    fixed, e.g. ``d12_grid_adjoint``); z = paired difference / its standard error (0 where
    both are 0, NaN where undefined)."""
    rows = []
    for study in studies:
        values, cells = study["values"], study["cells"]
        ref_by_seed = {m["seed"]: m for m in cells.get(values[0], [])}
        factor = study["key"].split(".")[-1]
        for v in values[1:]:
            zs, n = [], 0
            for name, _ in MEASURES:
                dm, dse, dn = paired(cells.get(v, []), ref_by_seed, name)
                n = max(n, dn)
                if dn and dm == 0.0:
                    zs.append(0.0)
                elif dn and math.isfinite(dm) and math.isfinite(dse) and dse > 0:
                    zs.append(dm / dse)
                else:
                    zs.append(math.nan)
            name = Path(study.get("sweep", "")).name or study["base"]
            rows.append((name, f"{factor}: {v} (vs {values[0]})", n, zs))
    return rows


def overview(studies: list[dict], limit: float = 2.0) -> list[str]:
    """One row per studied cell (study, factor, value other than the reference): each
    measure's paired difference in its own standard errors, bold beyond ``limit`` — the
    convergence study at a glance."""
    lines = [
        f"Paired difference from the reference value, in standard errors (Δ/s.e.; **bold**: "
        f"beyond {limit:g}); n = packings paired.",
        "",
        "| study | factor: value (vs reference) | n | "
        + " | ".join(label for _, label in MEASURES)
        + " |",
        "|---|---|---|" + "---|" * len(MEASURES),
    ]
    for base, cell, n, zs in overview_rows(studies):
        row = [
            "n/a" if not math.isfinite(z) else "0" if z == 0.0
            else f"**{z:+.1f}**" if abs(z) > limit else f"{z:+.1f}"
            for z in zs
        ]  # fmt: skip
        lines.append(f"| {base} | {cell} | {n} | " + " | ".join(row) + " |")
    return lines + [""]


def overview_figure(studies: list[dict], path: str, limit: float = 2.0) -> None:
    """The overview as a map: rows the cells, columns the measures, colour the paired z
    (clipped at ±5), the value written in each square and framed beyond ``limit``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = overview_rows(studies)
    z = np.array([r[3] for r in rows], dtype=float)
    fig, ax = plt.subplots(figsize=(11, 0.42 * len(rows) + 2.6))
    ax.imshow(np.clip(z, -5, 5), cmap="RdBu_r", vmin=-5, vmax=5, aspect="auto")
    for i in range(z.shape[0]):
        for j in range(z.shape[1]):
            if math.isfinite(z[i, j]):
                big = abs(z[i, j]) > limit
                ax.text(j, i, f"{z[i, j]:+.1f}", ha="center", va="center", fontsize=8,
                        weight="bold" if big else "normal",
                        color="white" if abs(z[i, j]) > 3.5 else "black")  # fmt: skip
                if big:
                    ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, lw=1.5))
    ax.set_yticks(range(len(rows)), [f"{r[0]}:  {r[1]}  (n={r[2]})" for r in rows], fontsize=8)
    ax.set_xticks(range(len(MEASURES)), [m[1] for m in MEASURES], rotation=35, ha="right",
                  fontsize=8)  # fmt: skip
    ax.set_title(
        f"Convergence study: paired difference / standard error (framed: beyond {limit:g})",
        fontsize=10,
    )
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def markdown(study: dict) -> list[str]:
    key, values, cells = study["key"], study["values"], study["cells"]
    ref = cells.get(values[0], [])
    ref_by_seed = {m["seed"]: m for m in ref}
    lines = [
        f"**{study['base']}, `{key}`** (reference {values[0]}; paired differences by seed)",
        "",
    ]
    lines.append(
        "| measure | " + " | ".join(f"{key.split('.')[-1]} = {v} (n)" for v in values) + " |"
    )
    lines.append("|---|" + "---|" * len(values))
    for name, label in MEASURES:
        row = [label]
        for v in values:
            ms = cells.get(v, [])
            mean, se, n = _mean_se([m[name] for m in ms])
            text = f"{_fmt(mean, se)} ({n})"
            if v != values[0] and ms:
                dm, dse, dn = paired(ms, ref_by_seed, name)
                if dn:
                    text += f"; Δ {_fmt(dm, dse)}"
            row.append(text)
        lines.append("| " + " | ".join(row) + " |")
    return lines + [""]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "sweeps",
        nargs="+",
        help="sweep folders (poregrain sweep --out), or JSON files this script wrote (--json)",
    )
    parser.add_argument(
        "--overview",
        action="store_true",
        help="one table of every cell's paired differences in standard errors",
    )
    parser.add_argument("--figure", help="with --overview: draw the overview map here (PNG)")
    parser.add_argument("--from", dest="t_from", type=float, default=0.02, help="t >= this [s]")
    parser.add_argument("--json", help="write the measures here")
    parser.add_argument("--markdown", help="write the tables here")
    args = parser.parse_args(argv)
    studies = []
    for source in map(Path, args.sweeps):
        if source.suffix == ".json":
            studies += json.loads(source.read_text())
        else:
            studies.append(tabulate(source, args.t_from))
    lines = []
    if args.overview:
        lines = overview(studies)
        if args.figure:
            overview_figure(studies, args.figure)
    else:
        for study in studies:
            lines += markdown(study)
    text = "\n".join(lines)
    print(text)
    for target in (args.json, args.markdown):
        if target:
            Path(target).parent.mkdir(parents=True, exist_ok=True)
    if args.json:
        Path(args.json).write_text(json.dumps(studies, indent=1, default=float))
    if args.markdown:
        Path(args.markdown).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
