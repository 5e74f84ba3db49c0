"""Tabulate and draw the loading-protocol runs of docs/protocols.md.

    python studies/protocols/report.py [RUNS_DIR]   (default runs/protocols)

Reads each run folder (analysis by :func:`poregrain.analysis.run_analysis.analyze_run`, which
holds the protocol's measures, :mod:`poregrain.analysis.protocols`), writes
``studies/protocols/results.json`` and the figures under ``studies/protocols/figures/``
(docs/protocols.md shows them).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from poregrain.analysis.regime import carman_kozeny, deborah  # noqa: E402
from poregrain.analysis.run_analysis import analyze_run  # noqa: E402
from poregrain.json_data import write_json  # noqa: E402
from poregrain.write.readers import read_timeseries  # noqa: E402

HERE = Path(__file__).parent
FIGURES = HERE / "figures"


def _wall_times(runs: Path) -> dict[str, float]:
    out = {}
    f = runs / "wall_times.txt"
    if f.exists():
        for line in f.read_text().splitlines():
            name, seconds, _ = line.split()
            out[name] = float(seconds)
    return out


def main(runs: Path) -> None:
    FIGURES.mkdir(parents=True, exist_ok=True)
    names = []
    for f in sorted(HERE.glob("runs*.txt")):  # runs.txt, then the later batches
        for line in f.read_text().splitlines():
            if line and line.split()[0] not in names:
                names.append(line.split()[0])
    walls = _wall_times(runs)
    results, series = {}, {}
    for name in names:
        folder = runs / name
        if not (folder / "summary.json").exists():
            print(f"{name}: no finished run in {folder}")
            continue
        a = analyze_run(folder)
        summary = json.loads((folder / "summary.json").read_text())
        cfg = summary["config"]
        entry = {
            "wall_time_s": walls.get(name, math.nan),
            "duration_s": cfg["run"]["duration"],
            "protocol": a.get("protocol", {}),
            "sigma_n": a["parameters"]["sigma_n"],
            "permeability_prefactor": cfg["fluid"]["permeability_prefactor"],
            "fluid": cfg["fluid"]["enabled"],
            "steady_friction": a["steady"].get("friction", math.nan),
        }
        if name.startswith("vs_"):
            zeta = a["parameters"]["zeta"]
            k0 = carman_kozeny(0.2, cfg["fluid"]["permeability_prefactor"])
            entry["deborah_at_1m_s"] = deborah(zeta, 1.0, k0)
        results[name] = entry
        series[name] = read_timeseries(folder)
    write_json(HERE / "results.json", results)
    _figures(results, series)
    print(json.dumps({k: {kk: v[kk] for kk in v if kk != "protocol"} for k, v in results.items()},
                     indent=1, default=str))  # fmt: skip


def _figures(results: dict, series: dict) -> None:
    vs = sorted(
        (n for n in results if n.startswith("vs_")), key=lambda n: results[n]["deborah_at_1m_s"]
    )
    if vs:
        fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(10, 3.8))
        for n in vs:
            ts = series[n]
            ax0.plot(
                ts["time"],
                ts["friction"],
                lw=0.5,
                label=f"De = {results[n]['deborah_at_1m_s']:.2g}",
            )
        ax0.set_xlabel("t [s]"), ax0.set_ylabel("μ_a"), ax0.legend(fontsize=8)
        ax0.set_title("velocity steps 0.3 → 1 → 0.3 m/s")
        for k, marker in ((0, "o"), (1, "s")):
            de = [results[n]["deborah_at_1m_s"] for n in vs]
            amb = [results[n]["protocol"]["steps"][k]["a_minus_b"] for n in vs]
            err = [results[n]["protocol"]["steps"][k]["a_minus_b_se"] for n in vs]
            ax1.errorbar(de, amb, yerr=err, marker=marker, ls="-", capsize=3,
                         label=("step up" if k == 0 else "step down"))  # fmt: skip
        ax1.axhline(0, color="k", lw=0.5)
        ax1.set_xscale("log"), ax1.set_xlabel("De at 1 m/s"), ax1.set_ylabel("a − b")
        ax1.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(FIGURES / "velocity_steps.png", dpi=120)
        plt.close(fig)
    pairs = (("spring", "spring-slider: spring stress and wall velocity"),
             ("stress", "stress ramp: wall velocity against τ/σ_n"))  # fmt: skip
    for prefix, title in pairs:
        names = [n for n in (f"{prefix}_dry", f"{prefix}_fluid") if n in results]
        if not names:
            continue
        fig, axes = plt.subplots(len(names), 1, figsize=(9, 2.6 * len(names)), squeeze=False)
        for ax, n in zip(axes[:, 0], names, strict=True):
            ts = series[n]
            sigma = results[n]["sigma_n"]
            if prefix == "spring":
                ax.plot(ts["time"], ts["drive_stress"] / sigma, lw=0.6, color="C0")
                ax.set_ylabel("τ_spring/σ_n", color="C0")
                tw = ax.twinx()
                tw.plot(ts["time"], ts["top_velocity"], lw=0.4, color="C3")
                tw.set_ylabel("V_wall [m/s]", color="C3")
                p = results[n]["protocol"]
                ax.set_title(
                    f"{n}: {p['count']} slip events, stick-slip: {p['stick_slip']}", fontsize=9
                )
                ax.set_xlabel("t [s]")
            else:
                ratio = ts["drive_stress"] / sigma
                ax.semilogy(ratio, np.maximum(np.abs(ts["top_velocity"]), 1e-6), lw=0.6)
                p = results[n]["protocol"]
                if p.get("runaway"):
                    ax.axvline(p["threshold_ratio"], color="k", ls="--", lw=0.8)
                ax.set_xlabel("τ/σ_n"), ax.set_ylabel("|V_wall| [m/s]")
                ax.set_title(
                    f"{n}: runaway at τ/σ_n = {p.get('threshold_ratio', math.nan):.3f}", fontsize=9
                )
        fig.suptitle(title, fontsize=10)
        fig.tight_layout()
        fig.savefig(FIGURES / f"{prefix}.png", dpi=120)
        plt.close(fig)
    groups = {
        "cyclic_water": (("cyclic_", "cycf_", "cycs_"), "pore water (β = 4.5e-10 1/Pa)"),
        "cyclic_gassy": (("cycg_",), "gassy pore water (β = 1e-7 1/Pa)"),
        "cyclic_springs": (("cych_",), "pore water, the run starting from the springs"),
    }
    for figname, (prefixes, what) in groups.items():
        cyc = [n for n in results if n.startswith(prefixes)]
        if not cyc:
            continue
        fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(10, 3.8))
        for n in cyc:
            ts = series[n]
            sigma = results[n]["sigma_n"]
            ax0.plot(ts["time"], ts["pressure_mean"] / sigma, lw=0.6, label=n)
            per = results[n]["protocol"].get("per_cycle", [])
            if per:
                ax1.plot([c["cycle"] for c in per], [c["max_pressure_ratio"] for c in per], "o-",
                         label=n)  # fmt: skip
        ax0.set_xlabel("t [s]"), ax0.set_ylabel("P̄/σ_n"), ax0.legend(fontsize=7)
        ax1.set_xlabel("cycle"), ax1.set_ylabel("max P̄/σ_n in the cycle"), ax1.legend(fontsize=7)
        fig.suptitle(f"cyclic shear, σ_n = 0.15 MPa, undrained, {what}", fontsize=10)
        fig.tight_layout()
        fig.savefig(FIGURES / f"{figname}.png", dpi=120)
        plt.close(fig)
    u = [n for n in ("U13_free", "U13_cavitation") if n in results]
    if u:
        fig, ax = plt.subplots(figsize=(7, 3.5))
        for n in u:
            ts = series[n]
            ax.plot(ts["time"], ts["pressure_mean"] / 1e6, lw=0.7, label=f"{n}: P̄")
            ax.plot(ts["time"], ts["pressure_min"] / 1e6, lw=0.4, ls=":", label=f"{n}: P_min")
        ax.set_xlabel("t [s]"), ax.set_ylabel("P [MPa]"), ax.legend(fontsize=7)
        ax.set_title(
            "U13 with and without the cavitation floor (−1.96 MPa, 200 m of water)", fontsize=9
        )
        fig.tight_layout()
        fig.savefig(FIGURES / "U13_cavitation.png", dpi=120)
        plt.close(fig)


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("runs/protocols"))
