"""Does a Table 1 layer start at rest without its preparation's contact springs?

For each preset's layer (D3 = every D-run's 24x70 layer at 24 MPa; U13 dense and U14 loose,
24x70 at 2.4 MPa), packing seeds 1-3: the dry layer held at rest (V_sh = 0, the same sigma_n)
for STEPS steps, with the springs of the compaction (``layer.contact_history = true``) and
without them (the default: springs start at zero). Measured: how far the top wall sinks
[m], as a change of layer porosity, and the kinetic energy left [J].

    python studies/packing/contact_history.py            # writes results.json beside it

The packings come from the cache (prepared once per seed).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from poregrain.config import load_config
from poregrain.runner import build_model

STEPS = 6000
PRESETS = ("D3", "U13", "U14")
SEEDS = (1, 2, 3)


def settle(preset: str, seed: int, history: bool) -> dict[str, float]:
    config = load_config(
        preset=preset,
        overrides=[
            f"run.seed={seed}",
            "fluid.enabled=false",
            "walls.shear_velocity=0.0",
            f"layer.contact_history={str(history).lower()}",
        ],
    )
    model, info = build_model(config)
    d0 = model.diagnostics()
    model.advance(STEPS, info["dt"])
    d1 = model.diagnostics()
    return {
        "sink_m": d0["wall_height"] - d1["wall_height"],
        "porosity_change": d1["porosity"] - d0["porosity"],
        "porosity_initial": d0["porosity"],
        "kinetic_energy_J": d1["kinetic_energy"],
        "dt_s": info["dt"],
    }


def main() -> int:
    out = {"steps": STEPS, "runs": []}
    for preset in PRESETS:
        for seed in SEEDS:
            row = {"preset": preset, "seed": seed}
            for history in (False, True):
                row["with_springs" if history else "without_springs"] = settle(
                    preset, seed, history
                )
            out["runs"].append(row)
            a, b = row["without_springs"], row["with_springs"]
            print(
                f"{preset} seed {seed}: dPhi without {a['porosity_change']:.2e}, with "
                f"{b['porosity_change']:.2e}; sink {a['sink_m']:.2e} vs {b['sink_m']:.2e} m",
                flush=True,
            )
    path = Path(__file__).with_name("results.json")
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
