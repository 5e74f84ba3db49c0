"""Sedimentation (Fig. 4, Eq. 25) with both readings of the paper's ρ, over several packings.

The plan is the one fixed in ``poregrain.validation.sedimentation`` (its module docstring)
before these runs: :func:`~poregrain.validation.sedimentation.full_setup` (24 columns × 60 d,
solid fractions 0.3, 0.35, …, 0.6, first sample after 5 τ, averaging window 0.15 s with 60
samples, η = 1e-2 Pa s), lattice seeds 1, 2 and 3, and the two readings:

* ``model``: gravity with buoyancy, ρ_eff = ρ_s − ρ_f in the model and in u_sed;
* ``printed``: ρ_eff = ρ_s as the paper prints ∇P = ρ_s g (1 − Φ), i.e. the model without
  buoyancy (a weightless fluid), the one model for which that force balance holds.

The verdict, per reading and solid fraction, fixed before the runs: the bias is
u_s/u_s(Eq. 25) − 1, its mean ± standard error over the packings. A solid fraction
*agrees* when |mean bias| ≤ 0.15 (the validation's committed tolerance,
``SedimentationSetup.tolerance``); its bias is *resolved* when |mean bias| > 2 s.e. A reading
reproduces Fig. 4 when every solid fraction agrees.

The runs split by reading, seed and solid fraction (one JSON each run), so they can share
cores or sessions; ``--table`` merges every JSON of the results folder::

    python studies/validation/sedimentation_readings.py --readings model --seeds 1,2,3
    python studies/validation/sedimentation_readings.py --readings printed --seeds 1,2,3
    python studies/validation/sedimentation_readings.py --table --doc docs/reproduction.md

Results: ``studies/validation/results/sedimentation/<reading>_s<seed>_<fraction>.json``
(one run each, samples trimmed), ``studies/validation/results/sedimentation_readings.{json,md}``
and the figure ``studies/validation/figures/sedimentation_readings.png``; ``--doc`` refills
the table between the marker lines ``<!-- sedimentation readings: begin -->`` and ``…: end -->``
of a page.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from poregrain.validation.sedimentation import READINGS, full_setup, run_sedimentation

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "studies" / "validation" / "results"
RUNS = RESULTS / "sedimentation"
TOLERANCE = 0.15  # |mean bias| bound (SedimentationSetup.tolerance, committed before)
RESOLVED = 2.0  # a bias is resolved beyond this many standard errors
FIGURE = ROOT / "studies" / "validation" / "figures" / "sedimentation_readings.png"
BEGIN, END = "<!-- sedimentation readings: begin -->", "<!-- sedimentation readings: end -->"


def _run_path(reading: str, seed: int, fraction: float) -> Path:
    return RUNS / f"{reading}_s{seed}_{fraction:.2f}.json"


def run(readings: list[str], seeds: list[int], fractions: list[float] | None) -> None:
    """Run each reading × seed × solid fraction not yet in the results folder."""
    base = full_setup()
    fracs = list(base.solid_fractions) if fractions is None else fractions
    RUNS.mkdir(parents=True, exist_ok=True)
    total = len(readings) * len(seeds) * len(fracs)
    k = 0
    for name in readings:
        if name not in READINGS:
            raise SystemExit(f"--readings: {name!r} is not one of {sorted(READINGS)}")
        setup = replace(base, buoyancy=READINGS[name])
        for seed in seeds:
            for c in fracs:
                k += 1
                path = _run_path(name, seed, c)
                if path.exists():
                    print(f"[{k}/{total}] {path.name}: done already", flush=True)
                    continue
                t0 = time.perf_counter()
                res = run_sedimentation(replace(setup, seed=seed), c)
                wall = time.perf_counter() - t0
                res = {key: v for key, v in res.items() if key != "samples"}
                res.update(reading=name, seed=seed, buoyancy=setup.buoyancy, wall_s=wall)
                path.write_text(json.dumps(res, indent=1) + "\n")
                print(
                    f"[{k}/{total}] {name} seed {seed} 1-Phi {c:.2f}: u_s/u_sed "
                    f"{res['ratio']:.4f}, Eq. 25 {res['theory']:.4f}, bias {res['error']:+.4f}"
                    f" ({wall:.0f} s)",
                    flush=True,
                )


def table() -> dict:
    """Merge the per-run JSONs: mean bias ± s.e. per reading and solid fraction."""
    runs = [json.loads(p.read_text()) for p in sorted(RUNS.glob("*.json"))]
    if not runs:
        raise SystemExit(f"no runs in {RUNS}")
    out: dict = {"tolerance": TOLERANCE, "resolved_at_se": RESOLVED, "readings": {}}
    for name in READINGS:
        mine = [r for r in runs if r["reading"] == name]
        if not mine:
            continue
        rows = []
        for c in sorted({r["initial_solid_fraction"] for r in mine}):
            rs = [r for r in mine if r["initial_solid_fraction"] == c]
            rs.sort(key=lambda r: r["seed"])
            err = np.array([r["error"] for r in rs])
            n = len(err)
            se = float(err.std(ddof=1) / math.sqrt(n)) if n > 1 else math.nan
            mean = float(err.mean())
            rows.append(
                {
                    "initial_solid_fraction": c,
                    "solid_fraction": float(np.mean([r["solid_fraction"] for r in rs])),
                    "ratio": float(np.mean([r["ratio"] for r in rs])),
                    "theory": float(np.mean([r["theory"] for r in rs])),
                    "seeds": [r["seed"] for r in rs],
                    "errors": err.tolist(),
                    "bias": mean,
                    "bias_se": se,
                    "n": n,
                    "agrees": abs(mean) <= TOLERANCE,
                    "resolved": bool(n > 1 and abs(mean) > RESOLVED * se),
                    "wall_s": [r["wall_s"] for r in rs],
                }
            )
        complete = all(r["n"] >= 3 for r in rows) and len(rows) == len(full_setup().solid_fractions)
        out["readings"][name] = {
            "rho_eff": "rho_s - rho_f" if READINGS[name] else "rho_s",
            "fractions": rows,
            "complete": complete,
            "reproduces_fig4": complete and all(r["agrees"] for r in rows),
        }
    return out


def markdown(res: dict) -> str:
    lines = [
        "# Sedimentation (Fig. 4, Eq. 25): both readings of ρ, mean bias over the packings",
        "",
        "Written by `python studies/validation/sedimentation_readings.py --table`; the plan and"
        " the verdict's rule are in that script's docstring (fixed before the runs). Bias ="
        " u_s/u_s(Eq. 25) − 1, mean ± s.e. over the packings (lattice seeds); *agrees*:"
        f" |mean| ≤ {TOLERANCE:.2f}; *resolved*: |mean| > {RESOLVED:g} s.e.",
        "",
    ]
    for name, rd in res["readings"].items():
        verdict = (
            ("reproduces Fig. 4" if rd["reproduces_fig4"] else "does not reproduce Fig. 4")
            if rd["complete"]
            else "incomplete (fewer than 3 packings or solid fractions missing)"
        )
        lines += [
            f"## Reading `{name}`: ρ_eff = {rd['rho_eff'].replace('rho', 'ρ')} — {verdict}",
            "",
            "| initial 1 − Φ | measured 1 − Φ | u_s/u_sed | Eq. 25 | bias (mean ± s.e.) | n "
            "| agrees | resolved |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in rd["fractions"]:
            se = "—" if math.isnan(r["bias_se"]) else f"{100 * r['bias_se']:.1f}"
            lines.append(
                f"| {r['initial_solid_fraction']:.2f} | {r['solid_fraction']:.3f} | "
                f"{r['ratio']:.3f} | {r['theory']:.3f} | {100 * r['bias']:+.1f} ± {se} % | "
                f"{r['n']} | {'yes' if r['agrees'] else 'no'} | "
                f"{'yes' if r['resolved'] else 'no'} |"
            )
        lines.append("")
    return "\n".join(lines)


def figure(res: dict, path: Path = FIGURE) -> Path:
    """u_s/u_sed (mean ± s.e. over the packings) against 1 − Φ for each reading, and Eq. 25."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from poregrain.validation.sedimentation import eq25

    fig, ax = plt.subplots(1, 2, figsize=(9.0, 3.6))
    c = np.linspace(0.28, 0.62, 200)
    ax[0].plot(c, eq25(c), "k-", lw=1, label="Eq. 25")
    for (name, rd), mark in zip(res["readings"].items(), ("o", "s"), strict=False):
        rows = rd["fractions"]
        x = [r["solid_fraction"] for r in rows]
        y = [r["ratio"] for r in rows]
        se = [r["bias_se"] * r["theory"] for r in rows]
        label = f"{name} (ρ_eff = {rd['rho_eff'].replace('rho', 'ρ')})"
        ax[0].errorbar(x, y, yerr=se, fmt=mark, ms=4, capsize=2, label=label)
        ax[1].errorbar(
            x,
            [100 * r["bias"] for r in rows],
            yerr=[100 * r["bias_se"] for r in rows],
            fmt=mark,
            ms=4,
            capsize=2,
            label=name,
        )
    ax[0].set(xlabel="solid fraction 1 − Φ", ylabel="u_s / u_sed")
    ax[0].legend(fontsize=8)
    ax[1].axhline(0.0, color="k", lw=0.8)
    for b in (-100 * TOLERANCE, 100 * TOLERANCE):
        ax[1].axhline(b, color="0.6", lw=0.8, ls="--")
    ax[1].set(xlabel="solid fraction 1 − Φ", ylabel="bias u_s/u_s(Eq. 25) − 1 [%]")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def fill_doc(doc: Path, md: str) -> None:
    """Replace the text between the page's marker lines with the tables (the title dropped,
    each reading's heading as a bold line)."""
    text = doc.read_text()
    if BEGIN not in text or END not in text:
        raise SystemExit(f"{doc}: no marker lines {BEGIN!r} … {END!r}")
    lines = []
    for line in md.splitlines()[2:]:
        lines.append(f"**{line[3:]}.**" if line.startswith("## ") else line)
    head, rest = text.split(BEGIN, 1)
    tail = rest.split(END, 1)[1]
    doc.write_text(head + BEGIN + "\n" + "\n".join(lines).strip() + "\n" + END + tail)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--readings", default="model,printed", help="comma list of readings")
    p.add_argument("--seeds", default="1,2,3", help="comma list of lattice seeds")
    p.add_argument("--fractions", default=None, help="comma list of solid fractions (default all)")
    p.add_argument("--table", action="store_true", help="merge the results and write the table")
    p.add_argument("--doc", default=None, help="with --table: refill this page's marker block")
    a = p.parse_args(argv)
    if a.table:
        res = table()
        (RESULTS / "sedimentation_readings.json").write_text(json.dumps(res, indent=1) + "\n")
        md = markdown(res)
        (RESULTS / "sedimentation_readings.md").write_text(md)
        print(md)
        print(f"wrote {figure(res)}")
        if a.doc:
            fill_doc(Path(a.doc), md)
            print(f"refilled {a.doc}")
        return 0
    fr = None if a.fractions is None else [float(x) for x in a.fractions.split(",")]
    run(a.readings.split(","), [int(x) for x in a.seeds.split(",")], fr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
