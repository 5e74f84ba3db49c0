"""The default grain force by the rule of docs/physics.md ("The default grain force: the
rule, fixed before its runs"), read from committed results.

Part (a), the exact coupled tests, per force from ``studies/exact/results/exact.json`` (what
``python studies/exact/table.py`` writes), with the thresholds of
``tests/test_coupling_exact.py``: undrained load sharing B and strain within 3 % of their
expected values; the undamped oscillation without failure over ≥ 20 periods, its energy
drift below 1 % and the audit's own coupling residual below 1 %; the grid-scale ratios
within 10 % (λ = 2) or 5 % of the force's own theory.

Part (b), per preset (D9, D11, D12): the paired difference (by packing seed) of the
node-pressure 99.9 % quantile and of the global |P| extremum from ``fluid.grid_spacing``
2.0 to 1.5, from the convergence table's JSON (``studies/convergence/table.py --json``) of
the ``d*_refine_adjoint.toml`` sweeps. A measure passes when |mean Δ| ≤ 2 s.e. of Δ; a
preset counts only with all 5 packings paired. Several JSON files of one preset (a sweep
run over more than one session, e.g. with ``--only``) are merged by seed.

The decision: the adjoint force is the default when it passes (a) and (b) at all three
presets; the central force passes (b) or not, it cannot be the default if it fails (a);
if neither passes, the default stays central. With presets missing the verdict is
"incomplete" and the default stays as it is::

    python studies/coupling/default_rule.py studies/coupling/results/d12_refine_adjoint.json \
        studies/coupling/results/d11_refine_adjoint.json [...] \
        --json studies/coupling/results/default_rule.json \
        --markdown studies/coupling/results/default_rule.md
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
EXACT = ROOT / "studies" / "exact" / "results" / "exact.json"
#: the rule's thresholds (docs/physics.md; not to be moved)
PRESETS = ("D9", "D11", "D12")
PACKINGS = 5
LIMIT_SE = 2.0
MEASURES = (("pmax_q999", "node P max, 99.9 % quantile [MPa]"),
            ("p_extremum", "global \\|P\\| extremum [MPa]"))  # fmt: skip
COARSE, FINE = "2.0", "1.5"


def part_a(exact: dict, force: str) -> tuple[bool, list[str]]:
    """Whether ``force`` passes the exact coupled tests, and the failed conditions."""
    failed = []
    u = exact["undrained"][force]
    for name in ("B", "strain"):
        if abs(u[name] / u[f"{name}_expected"] - 1.0) > 0.03:
            failed.append(f"load sharing: {name} {u[name]:.4g} vs {u[f'{name}_expected']:.4g}")
    o = exact["oscillation"][f"{force}, no flow"]
    if o["failed_at"] is not None or o["periods"] < 20:
        failed.append(f"energy: {o['periods']} periods, failed at {o['failed_at']}")
    if not o["drift_max"] < 0.01:
        failed.append(f"energy: drift {o['drift_max']:.3g} of the oscillation energy")
    if not abs(o["coupling_residual_own"]) < 0.01:
        failed.append(f"energy: audit coupling residual {o['coupling_residual_own']:.3g}")
    for row in exact["grid"]:
        theory = row["theory"][force]
        ratio = row[force]["ratio"]
        tol = 0.10 if row["wavelength"] == 2 else 0.05
        ok = abs(ratio) < 1e-3 if abs(theory) < 1e-12 else abs(ratio / theory - 1.0) <= tol
        if not ok:
            failed.append(f"grid scale: λ = {row['wavelength']}: {ratio:.3g} vs {theory:.3g}")
    return not failed, failed


def merge(studies: list[dict]) -> dict[str, dict[str, dict[float, dict]]]:
    """{preset: {grid value: {seed: measures}}} from convergence-table studies of
    ``fluid.grid_spacing``; a seed measured twice in one cell is an error."""
    out: dict[str, dict[str, dict[float, dict]]] = {}
    for study in studies:
        if study["key"] != "fluid.grid_spacing":
            raise ValueError(f"{study.get('sweep')}: varies {study['key']}, not fluid.grid_spacing")
        for value, runs in study["cells"].items():
            cell = out.setdefault(study["base"], {}).setdefault(value, {})
            for m in runs:
                if m["seed"] in cell:
                    raise ValueError(f"{study['base']} grid {value}: seed {m['seed']:g} twice")
                cell[m["seed"]] = m
    return out


def part_b(cells: dict[str, dict[float, dict]]) -> dict:
    """One preset's refinement: per measure the paired Δ (mean, s.e., n) and whether it
    stays within the limit; ``complete`` when all packings are paired."""
    coarse, fine = cells.get(COARSE, {}), cells.get(FINE, {})
    seeds = sorted(set(coarse) & set(fine))
    row = {"seeds": seeds, "complete": len(seeds) >= PACKINGS, "measures": {}}
    for name, _ in MEASURES:
        d = np.array([fine[s][name] - coarse[s][name] for s in seeds], dtype=float)
        mean = float(d.mean()) if d.size else math.nan
        se = float(d.std(ddof=1) / math.sqrt(d.size)) if d.size > 1 else math.nan
        ref = float(np.mean([coarse[s][name] for s in seeds])) if seeds else math.nan
        row["measures"][name] = {
            "coarse": ref, "delta": mean, "se": se, "n": int(d.size),
            "within": bool(math.isfinite(se) and abs(mean) <= LIMIT_SE * se),
        }  # fmt: skip
    row["passes"] = row["complete"] and all(m["within"] for m in row["measures"].values())
    return row


def decide(exact: dict, studies: list[dict]) -> dict:
    a = {f: part_a(exact, f) for f in ("central", "adjoint")}
    merged = merge(studies)
    b = {p: part_b(merged[p]) for p in PRESETS if p in merged}
    missing = [p for p in PRESETS if p not in b or not b[p]["complete"]]
    failed = [p for p, r in b.items() if r["complete"] and not r["passes"]]
    if failed:
        verdict = f"the adjoint force fails (b) at {', '.join(failed)}"
        if not a["central"][0]:
            verdict = f"neither force passes: the central force fails (a), {verdict}"
        default = "central"
    elif missing:
        verdict, default = f"incomplete: (b) not yet judged at {', '.join(missing)}", "central"
    elif a["adjoint"][0]:
        verdict, default = "the adjoint force passes (a) and (b)", "adjoint"
    else:
        verdict, default = "the adjoint force fails (a)", "central"
    return {
        "part_a": {f: {"passes": ok, "failed": why} for f, (ok, why) in a.items()},
        "part_b_adjoint": b,
        "verdict": verdict,
        "default": default,
    }


def _fmt(x: float, digits: int = 3) -> str:
    return "n/a" if not math.isfinite(x) else f"{x:.{digits}g}"


def markdown(result: dict) -> str:
    lines = ["**Part (a), the exact coupled tests** (`studies/exact/results/exact.json`)", ""]
    for force, r in result["part_a"].items():
        lines.append(
            f"- {force}: " + ("passes" if r["passes"] else "fails: " + "; ".join(r["failed"]))
        )
    lines += ["", "**Part (b), the adjoint force, grid 2 d → 1.5 d** (paired by seed; limit "
              f"|Δ| ≤ {LIMIT_SE:g} s.e., {PACKINGS} packings)", "",
              "| preset | packings | "
              + " | ".join(f"{label}: 2 d, Δ ± s.e." for _, label in MEASURES)
              + " | passes |", "|---|---|" + "---|" * len(MEASURES) + "---|"]  # fmt: skip
    for preset in PRESETS:
        r = result["part_b_adjoint"].get(preset)
        if r is None:
            lines.append(f"| {preset} | 0 | " + " | ".join("not run" for _ in MEASURES) + " | – |")
            continue
        cells = []
        for name, _ in MEASURES:
            m = r["measures"][name]
            z = abs(m["delta"]) / m["se"] if m["se"] and math.isfinite(m["se"]) else math.nan
            cells.append(f"{_fmt(m['coarse'])}, {_fmt(m['delta'], 2)} ± {_fmt(m['se'], 2)} "
                         f"({_fmt(z, 2)} s.e.)")  # fmt: skip
        ok = "yes" if r["passes"] else ("no" if r["complete"] else "incomplete")
        lines.append(f"| {preset} | {len(r['seeds'])} | " + " | ".join(cells) + f" | {ok} |")
    lines += ["", f"**Verdict:** {result['verdict']}; the default is `{result['default']}`.", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("studies", nargs="+", help="convergence-table JSON files (--json)")
    parser.add_argument("--exact", default=str(EXACT), help="the exact tests' JSON")
    parser.add_argument("--json", help="write the decision here")
    parser.add_argument("--markdown", help="write the tables here")
    args = parser.parse_args(argv)
    studies = [s for f in args.studies for s in json.loads(Path(f).read_text())]
    result = decide(json.loads(Path(args.exact).read_text()), studies)
    text = markdown(result)
    print(text)
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1, default=float) + "\n")
    if args.markdown:
        Path(args.markdown).write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
