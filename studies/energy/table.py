"""Energy audit per fluid sub-step scheme (issue 12): tabulate a sweep run with the audit.

    .venv/bin/poregrain sweep studies/energy/d12_substeps.toml --out runs/energy/d12_substeps
    .venv/bin/python studies/energy/table.py runs/energy/d12_substeps \\
        [--json studies/energy/results/d12_substeps.json] [--markdown ...md]

Per run (``summary.json`` → ``energy_audit``, sums over the whole run) the terms are
divided by the walls' work: the residual (energy the time stepping created), the fluid's
work on the grains, the contacts' dissipation (damping + sliding) and the closure (round-off
check); the fluid side: the compaction's p dV work on the fluid and its Darcy dissipation
over the walls' work, the fluid solve's residual and the coupling residual over the p dV
work. Each scheme gets mean ± standard error over its packings and, paired by seed, the
differences of the residual and of the coupling residual from the reference scheme: the
first value of the varied key (``--factor``, default ``fluid.substeps``) in the sweep's
``sweep.toml`` (k = 1). Another factor, e.g. the grain force::

    .venv/bin/python studies/energy/table.py runs/conv/d12_grain_force --factor fluid.grain_force
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tomllib
from pathlib import Path

import numpy as np

TERMS = (
    ("residual", "residual / W_walls"),
    ("fluid", "W_fluid / W_walls"),
    ("dissipation", "(D_damping + D_friction) / W_walls"),
    ("closure", "|closure| / W_walls"),
    ("forcing", "fluid: compaction's p dV work / W_walls"),
    ("darcy", "fluid: Darcy dissipation / W_walls"),
    ("fluid_residual", "fluid: solve's residual / p dV work"),
    ("coupling", "coupling residual / p dV work"),
)
NAN = math.nan


def _value(cfg: dict, key: str):
    for part in key.split("."):
        cfg = cfg[part]
    return cfg


def _order(folders: list[Path], factor: str, values) -> list:
    """The factor's values in the order of the sweep file's ``[vary]`` list (else sorted)."""
    for f in folders:
        try:
            listed = tomllib.loads((f / "sweep.toml").read_text()).get("vary", {}).get(factor)
        except (OSError, ValueError):
            listed = None
        if listed:
            return [v for v in listed if v in values] + sorted(set(values) - set(listed))
    return sorted(values)


def _run(folder: Path, factor: str = "fluid.substeps") -> dict | None:
    try:
        s = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    a = s.get("energy_audit")
    if not a or s.get("stop_reason") != "stop_time":
        return None
    w = a["work_walls"]
    cfg = s["config"]
    return {
        "scheme": _value(cfg, factor),
        "seed": cfg["run"]["seed"],
        "residual": a["energy_residual"] / w,
        "fluid": a["work_fluid"] / w,
        "dissipation": (a["dissipation_damping"] + a["dissipation_friction"]) / w,
        "closure": abs(a["energy_closure"]) / w,
        "forcing": a.get("work_fluid_forcing", NAN) / w,
        "darcy": a.get("dissipation_darcy", NAN) / w,
        "fluid_residual": a.get("energy_fluid_residual", NAN) / a.get("work_fluid_forcing", NAN),
        "coupling": a.get("energy_coupling_residual", NAN) / a.get("work_fluid_forcing", NAN),
        "work_walls_J": w,
    }


def _mse(values) -> tuple[float, float, int]:
    v = np.asarray([x for x in values if math.isfinite(x)], dtype=float)
    if v.size == 0:
        return math.nan, math.nan, 0
    se = float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else math.nan
    return float(v.mean()), se, int(v.size)


def table(folders: list[Path], factor: str = "fluid.substeps") -> dict:
    runs = [
        r for f in folders for d in sorted(f.iterdir()) if d.is_dir() and (r := _run(d, factor))
    ]
    schemes = _order(folders, factor, {r["scheme"] for r in runs})
    ref = {r["seed"]: r for r in runs if r["scheme"] == schemes[0]}
    out = {"factor": factor, "runs": runs, "cells": {}}
    for k in schemes:
        rows = [r for r in runs if r["scheme"] == k]
        cell = {name: _mse(r[name] for r in rows) for name, _ in TERMS}
        for name in ("residual", "coupling"):
            diffs = [r[name] - ref[r["seed"]][name] for r in rows if r["seed"] in ref]
            cell[f"{name}_paired"] = _mse(diffs)
        out["cells"][str(k)] = cell
    return out


def markdown(data: dict) -> str:
    cells = data["cells"]
    short = data.get("factor", "fluid.substeps").split(".")[-1]
    ref = next(iter(cells), "?")
    head = "| measure | " + " | ".join(f"{short} = {k}" for k in cells) + " |"
    lines = [head, "|---|" + "---|" * len(cells)]
    paired = (
        ("residual_paired", f"residual − its {short} = {ref} value, paired"),
        ("coupling_paired", f"coupling residual − its {short} = {ref} value, paired"),
    )
    for name, label in (*TERMS, *paired):
        parts = []
        for cell in cells.values():
            m, se, n = cell[name]
            parts.append(f"{m:.3g} ± {se:.2g} ({n})" if n > 1 else f"{m:.3g} ({n})")
        lines.append(f"| {label} | " + " | ".join(parts) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folders", nargs="+", type=Path)
    p.add_argument("--json", type=Path)
    p.add_argument("--markdown", type=Path)
    p.add_argument("--factor", default="fluid.substeps", help="the varied configuration key")
    args = p.parse_args(argv)
    data = table(args.folders, args.factor)
    text = markdown(data)
    print(text)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(data, indent=1) + "\n")
    if args.markdown:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
