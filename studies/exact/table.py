"""The numbers of the exact coupled tests (docs/physics.md, "Exact coupled tests"), per fluid
force on the grains: undrained load sharing, the undamped oscillation's energy, the
effective stress wall to wall, the grid-scale transfer table. About a minute on one core::

    .venv/bin/python studies/exact/table.py [--json studies/exact/results/exact.json]
        [--markdown studies/exact/results/exact.md]

The same measurements as ``tests/test_coupling_exact.py``
(`poregrain.validation.exact_coupling`), on the same 12×12 layer at 2.4 MPa; beside them the
oscillation at the paper's undrained permeability (k_c = 4.6e-10 m², Darcy flow between the
nodes) and at half the time step.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import poregrain as pg
from poregrain.validation import exact_coupling as ex

SIGMA = 2.4e6
FORCES = ("central", "adjoint")
WAVELENGTHS = (2, 3, 4, 6, 10, 20)


def measure() -> dict:
    layer = pg.prepare_layer(12, 12, walls=pg.ShearWalls(SIGMA), seed=3)
    out: dict = {"undrained": {}, "oscillation": {}, "grid": []}
    for force in FORCES:
        out["undrained"][force] = ex.undrained_step(layer, SIGMA, force)
    ref = ex.oscillation_energy(layer, SIGMA, "adjoint")
    cases = {
        "no flow": {},
        "no flow, dt/2": {"safety": 0.05, "steps": 8000},
        "k_c = 4.6e-10": {"permeability_prefactor": 4.6e-10},
    }
    for name, kw in cases.items():
        for force in FORCES:
            r = ex.oscillation_energy(layer, SIGMA, force, scale=ref["e_osc"], **kw)
            out["oscillation"][f"{force}, {name}"] = r
    modulus = ex.dry_modulus(layer, SIGMA)
    out["effective_stress"] = [
        ex.held_pressure_alpha(layer, SIGMA, modulus, force, walls)
        for walls in ("undrained", "drained")
        for force in FORCES
    ]
    for lam in WAVELENGTHS:
        row = {"wavelength": lam, "theory": ex.transfer_theory(lam)}
        for force in FORCES:
            r = ex.grid_transfer(lam, force)
            row[force] = {k: r[k] for k in ("ratio", "error", "pressure")}
        out["grid"].append(row)
    return out


def _g(x, digits=4) -> str:
    if x is None:
        return "—"
    return f"{float(x):.{digits}g}"


def markdown(data: dict) -> str:
    lines = ["**Undrained load sharing** (Δσ_n = 0.02 σ_n, 12×12 layer at 2.4 MPa)", ""]
    lines.append("| force | M dry [GPa] | Φ storage | ΔP/Δσ_n | expected | Δε | expected |")
    lines.append("|---|---|---|---|---|---|---|")
    for force, r in data["undrained"].items():
        lines.append(
            f"| {force} | {r['modulus_dry'] / 1e9:.4g} | {r['storage_porosity']:.5g} | "
            f"{r['B']:.5g} | {r['B_expected']:.5g} | {r['strain']:.5g} | "
            f"{r['strain_expected']:.5g} |"
        )
    lines += ["", "**Undamped oscillation** (load step 0.1 σ_n; E over the adjoint run's E_osc)",
              ""]  # fmt: skip
    lines.append(
        "| force, case | steps done | periods | max abs(E − E_0)/E_osc | (E_end − E_0)/E_osc | "
        "audit coupling residual / peak p dV | without its convention terms | "
        "Darcy / E_osc | unstable at step |"
    )
    lines.append("|---|---|---|---|---|---|---|---|---|")
    for name, r in data["oscillation"].items():
        lines.append(
            f"| {name} | {r['steps']} | {r['periods']:g} | {_g(r['drift_max'], 3)} | "
            f"{_g(r['drift'], 3)} | {_g(r['coupling_residual'], 3)} | "
            f"{_g(r['coupling_residual_own'], 3)} | {_g(r['darcy'], 3)} | "
            f"{r['failed_at'] if r['failed_at'] is not None else '—'} |"
        )
    lines += ["", "**Effective stress wall to wall** (Δσ_n = 0.04 σ_n, P = 0.02 σ_n held inside)",
              ""]  # fmt: skip
    lines.append(
        "| walls | force | α wall to wall | α from the forces | fluid on top wall / PA | "
        "on bottom wall / PA | on grains, top / PA | bottom / PA | centroids from the walls "
        "[mm] |"
    )
    lines.append("|---|---|---|---|---|---|---|---|---|")
    for r in data["effective_stress"]:
        lines.append(
            f"| {r['walls']} | {r['grain_force']} | {r['alpha']:.4f} | "
            f"{r['alpha_forces']:.4f} | {r['wall_top']:.3f} | {r['wall_bottom']:.3f} | "
            f"{r['grains_top']:.3f} | {r['grains_bottom']:.3f} | "
            f"{1e3 * r['centroid_bottom']:.2f}, {1e3 * r['centroid_top']:.2f} |"
        )
    lines += ["", "**Grid scale** (prescribed u_x = U sin κx, square lattice, 2 d grid): force "
              "over the continuum's, measured (theory)", ""]  # fmt: skip
    lines.append(
        "| λ [cells] | λ [d] | node P / continuum | central: ratio | central: rms error | "
        "adjoint: ratio | adjoint: rms error |"
    )
    lines.append("|---|---|---|---|---|---|---|")
    for row in data["grid"]:
        th = row["theory"]
        c, a = row["central"], row["adjoint"]
        lines.append(
            f"| {row['wavelength']} | {2 * row['wavelength']} | {c['pressure']:.3f} "
            f"({th['pressure']:.3f}) | {c['ratio']:.3f} ({th['central']:.3f}) | "
            f"{c['error']:.3f} | {a['ratio']:.3f} ({th['adjoint']:.3f}) | {a['error']:.3f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path)
    ap.add_argument("--markdown", type=Path)
    args = ap.parse_args(argv)
    data = measure()
    text = markdown(data)
    print(text)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(data, indent=1, default=float))
    if args.markdown:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
