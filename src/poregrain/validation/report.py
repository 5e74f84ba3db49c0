"""Run the validation tests, write ``validation.json``, the figures and ``docs/validation.md``
(the figures it shows under ``studies/validation/figures/``).

matplotlib (Agg) is imported only inside the figure functions.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..json_data import write_json
from . import effective_stress, fluidization, sedimentation

TESTS = ("effective-stress", "sedimentation", "fluidization")
PAPER_FIGURES = {
    "effective-stress": "Figs. 2-3",
    "sedimentation": "Fig. 4",
    "fluidization": "Fig. 5",
}


def run_test(name: str, quick: bool, progress: Callable[[str], None] | None = None) -> dict:
    """Run one test at the ``--quick`` or full size; returns its result record."""
    t0 = time.perf_counter()
    if name == "effective-stress":
        s = effective_stress.quick_setup() if quick else effective_stress.full_setup()
        out = effective_stress.EffectiveStressTest(s).run(progress)
    elif name == "sedimentation":
        s = sedimentation.quick_setup() if quick else sedimentation.full_setup()
        out = sedimentation.run(s, progress)
    elif name == "fluidization":
        s = fluidization.quick_setup() if quick else fluidization.full_setup()
        out = fluidization.run(s, progress)
    else:
        raise ValueError(f"unknown validation test {name!r}: one of {TESTS}")
    out["quick"] = quick
    out["wall_time_s"] = time.perf_counter() - t0
    return out


def verdict(result: dict) -> str:
    """One line: name, PASS/FAIL and the headline numbers."""
    e = result["error"]
    name = result["name"]
    if name == "effective-stress":
        measure = result.get("measure", "gauge")
        head = (
            f"alpha (walls) - alpha_F = {e['alpha_minus_forces']:+.3f} (alpha_F "
            f"{result['alpha_forces']:.3f}), alpha (gauge) - 1 = {e['alpha_gauge_minus_1']:+.3f}"
            if measure == "walls" and "alpha_minus_forces" in e
            else f"alpha-1 = {e['alpha_minus_1']:+.3f}"
        )
        nums = (
            f"{head}, slope_wet/slope_dry-1 = "
            f"{e['slope_ratio_minus_1']:+.3f}, R2(ds-P) = {e['r2_effective']:.3f}, "
            f"R2(ds) = {e['r2_step']:.3f}"
        )
    elif name == "sedimentation":
        nums = "errors vs Eq. 25: " + ", ".join(
            f"{p['solid_fraction']:.2f}:{p['error']:+.1%}" for p in result["runs"]
        )
    else:
        nums = (
            f"max |u| below = {e['max_abs_velocity_below']:.2e} m/s (bound "
            f"{e['stay_bound']:.2e}), min u/u_lift above = {e['min_lift_ratio_above']:.2f}"
        )
    flag = "PASS" if result["passed"] else "FAIL"
    return f"{name}: {flag} ({result['figure']}; {nums}; {result['wall_time_s']:.0f} s)"


# ------------------------------------------------------------------------------ figures
def figure(result: dict, path: Path) -> Path:
    """The paper's figure for ``result`` as a PNG at ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    name = result["name"]
    if name == "effective-stress":
        fig, axes = plt.subplots(1, 2, figsize=(9, 3.8))
        key = "strain_gauge" if result["measure"] == "gauge" else "strain_walls"
        dry, wet = result["dry"], result["wet"]
        ref = result["fits"][key].get("alpha_ref", 1.0)  # α_F for the walls, 1 for the gauge
        for ax, xk in zip(axes, ("step", "effective")):
            xd = [p["step"] / 1e6 for p in dry]
            xw = [(p["step"] - (ref * p["pressure"] if xk == "effective" else 0.0)) / 1e6
                  for p in wet]  # fmt: skip
            ax.plot(xd, [p[key] * 1e3 for p in dry], "kx", ms=8, label="dry")
            ax.plot(xw, [p[key] * 1e3 for p in wet], "o", mfc="none", color="C0", label="wet")
            f = result["fits"][key]["dry"]
            xs = np.linspace(0, max(xd + xw), 10)
            ax.plot(xs, (f["intercept"] + f["slope"] * xs * 1e6) * 1e3, "k:", lw=1)
            ax.set_ylabel("Δε [10⁻³]")
            ax.legend(loc="upper left")
        fits = result["fits"][key]
        axes[0].set_xlabel("Δσ_n [MPa]")
        axes[0].set_title(f"(a) wet R² = {fits['wet_vs_step']['r2']:.2f}")
        axes[1].set_xlabel(
            "Δσ_n − P [MPa]"
            if ref == 1.0
            else f"Δσ_n − α_F P [MPa] (force balance α_F = {ref:.3f})"
        )
        axes[1].set_title(f"(b) α = {fits['alpha']:.3f}, slope wet/dry = {fits['slope_ratio']:.3f}")
    elif name == "sedimentation":
        fig, ax = plt.subplots(figsize=(5, 4))
        c = np.linspace(0.2, 0.65, 100)
        ax.plot(c, sedimentation.eq25(c), "k-", label="Eq. 25")
        ax.plot(
            [p["solid_fraction"] for p in result["runs"]],
            [p["ratio"] for p in result["runs"]],
            "o",
            mfc="none",
            label="simulations",
        )
        ax.set_xlabel("1 − Φ")
        ax.set_ylabel("|u_s| / u_sed")
        ax.set_title(
            "Sedimentation (u_sed with " + result["setup"]["rho_eff"].__str__() + " kg/m³)"
        )
        ax.legend()
    else:
        fig, ax = plt.subplots(figsize=(5, 4))
        runs = result["runs"]
        x = [p["ratio"] for p in runs]
        ax.plot(x, [p["mean_velocity"] * 1e3 for p in runs], "o", mfc="none", label="simulations")
        xs = np.linspace(min(x), max(x), 100)
        T = runs[0]["window"]
        g_eff = 9.81 * (
            1 - result["setup"]["fluid_density"] / result["setup"]["contact"]["density"]
        )
        ax.plot(xs, np.maximum(xs - 1, 0) * g_eff * T / 2 * 1e3, "k:", label="rigid plug")
        ax.axvline(1.0, color="k", lw=0.8)
        ax.set_xlabel("∇P / [(ρ_s − ρ_f)(1 − Φ) g]")
        ax.set_ylabel("ū_s [mm/s]")
        ax.set_title("Fluidization")
        ax.legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# ------------------------------------------------------------------------------ outputs
def write_results(results: dict[str, dict], out: Path) -> Path:
    """Write ``out/validation.json`` and one PNG per test; returns the JSON path."""
    out.mkdir(parents=True, exist_ok=True)
    for name, res in results.items():
        res["figure_file"] = figure(res, out / f"{name}.png").name
    return write_json(out / "validation.json", results, ensure_ascii=False)


def markdown(results: dict[str, Any], figures: str = "../studies/validation/figures") -> str:
    """``docs/validation.md`` from a ``validation.json`` record; ``figures`` is the figures'
    folder relative to the page."""
    lines = [
        "# Validation: the paper's section-3 tests",
        "",
        "Generated by `poregrain.validation.report.markdown` from `validation.json` "
        "(`poregrain validate all --out DIR`); do not edit by hand.",
        "",
        "| test | paper | size | verdict | headline |",
        "|---|---|---|---|---|",
    ]
    for name, r in results.items():
        head = verdict(r).split("; ", 1)[1].rstrip(")").replace("|", "/")
        lines.append(
            f"| {name} | {PAPER_FIGURES[name]} | {'quick' if r['quick'] else 'full'} | "
            f"{'PASS' if r['passed'] else 'FAIL'} | {head} |"
        )
    for name, r in results.items():
        lines += ["", f"## {name} ({PAPER_FIGURES[name]})", "", f"Theory: {r['theory']}.", ""]
        lines.append(f"![{name}]({figures}/{r.get('figure_file', name + '.png')})")
        lines.append("")
        if name == "effective-stress":
            lines += ["| strain measure | α | expected α | slope wet/dry | R²(Δσ_n − α P) | "
                      "R²(Δσ_n) |",
                      "|---|---|---|---|---|---|"]  # fmt: skip
            for key in ("strain_gauge", "strain_walls"):
                f = r["fits"][key]
                lines.append(
                    f"| {key} | {f['alpha']:.4f} | {f.get('alpha_ref', 1.0):.4f} | "
                    f"{f['slope_ratio']:.4f} | {f['wet_vs_effective']['r2']:.4f} | "
                    f"{f['wet_vs_step']['r2']:.4f} |"
                )
            st = r["setup"]
            lines += [
                "",
                f"Layer {st['columns']} × {st['rows']} grains, σ_n0 = {st['normal_stress']:g} Pa, "
                f"H = {st['layer_height'] * 1e3:.2f} mm, gauge length "
                f"{st['gauge_length'] * 1e3:.2f} mm; pass/fail on `{r['measure']}`. "
                "The wall-to-wall strain (the paper's measure) is judged against the α that "
                "the fluid's forces predict for it, α_F = [F_top H + Σ F_i (y_i − y_b)]/(P A H) "
                "(`poregrain.validation.effective_stress.force_balance`): with drained walls "
                "the pressure drop, and the outward force on the grains, is spread over the "
                "first grid rows, about 1.5 d inside each wall, and the grains between it and "
                "the wall carry the full σ_n, so α_F ≈ 1 − 2·1.5 d/H. The gauge strain (bands "
                "inside the layer) is judged against 1.",
                "",
                "| Δσ_n [MPa] | P [MPa] | Δε gauge | Δε walls |",
                "|---|---|---|---|",
            ]
            for p in r["dry"] + r["wet"]:
                lines.append(
                    f"| {p['step'] / 1e6:.3f} | {p['pressure'] / 1e6:.3f} | "
                    f"{p['strain_gauge']:.3e} | {p['strain_walls']:.3e} |"
                )
        elif name == "sedimentation":
            lines += [
                "| initial 1 − Φ | measured 1 − Φ | u_s/u_sed | Eq. 25 | error |",
                "|---|---|---|---|---|",
            ]
            for p in r["runs"]:
                lines.append(
                    f"| {p['initial_solid_fraction']:.2f} | {p['solid_fraction']:.3f} | "
                    f"{p['ratio']:.3f} | {p['theory']:.3f} | {p['error']:+.1%} |"
                )
            lines += ["", f"Setup: {r['setup']['fluid']}; η = {r['setup']['viscosity']} Pa s; "
                      f"ρ_eff = {r['setup']['rho_eff']:g} kg/m³. "
                      f"Tolerance ±{r['tolerance']['relative']:.0%}."]  # fmt: skip
        else:
            lines += [
                "| ΔP/ΔP_c | ∇P [Pa/m] | critical ∇P [Pa/m] | ū_s [m/s] | plug theory [m/s] |",
                "|---|---|---|---|---|",
            ]
            for p in r["runs"]:
                lines.append(
                    f"| {p['ratio']:.2f} | {p['gradient']:.4g} | {p['critical_gradient']:.4g} | "
                    f"{p['mean_velocity']:.3e} | {p['lift_velocity_theory']:.3e} |"
                )
        lines += ["", "Checks: " + ", ".join(f"{k} = {v}" for k, v in r["checks"].items()), ""]
        lines.append(f"Wall time {r['wall_time_s']:.0f} s.")
    return "\n".join(lines) + "\n"


def write_docs(json_paths: Path | list[Path], docs: Path, figures: Path | None = None) -> Path:
    """Write ``docs/validation.md`` and copy the figures it shows into ``figures``.

    ``json_paths``: one ``validation.json`` or several (merged in order, later tests win),
    e.g. full runs of some tests and quick runs of others; each section states its size.
    ``figures``: default ``studies/validation/figures`` beside ``docs`` (the repository's
    layout: docs/ holds the page, studies/ the results behind it); the page links the
    figures relative to itself.
    """
    import os
    import shutil

    paths = [Path(json_paths)] if isinstance(json_paths, str | Path) else list(json_paths)
    results: dict[str, Any] = {}
    sources: dict[str, Path] = {}
    for jp in paths:
        for name, r in json.loads(Path(jp).read_text()).items():
            results[name] = r
            sources[name] = Path(jp).parent
    results = {n: results[n] for n in TESTS if n in results}
    docs = Path(docs)
    dest = docs.parent / "studies" / "validation" / "figures" if figures is None else Path(figures)
    dest.mkdir(parents=True, exist_ok=True)
    for name, r in results.items():
        shutil.copyfile(sources[name] / r["figure_file"], dest / r["figure_file"])
    path = docs / "validation.md"
    link = Path(os.path.relpath(dest.resolve(), docs.resolve())).as_posix()
    path.write_text(markdown(results, figures=link))
    return path


if __name__ == "__main__":  # python -m poregrain.validation.report DOCS JSON [JSON ...]
    import sys

    print(write_docs([Path(p) for p in sys.argv[2:]], Path(sys.argv[1])))
