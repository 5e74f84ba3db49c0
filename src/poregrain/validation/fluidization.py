"""Fluidization validation (Goren et al. 2011, section 3, Fig. 5).

A layer of grains rests on the bottom wall after settling under gravity (buoyant weight,
``g(1 − ρ_f/ρ_s)``); the top wall is fixed well above it. A pressure difference ΔP is then
imposed across the system: the bottom wall drained at P_b = ΔP, the top wall drained at 0.
The fluid force on the free grains sums to exactly ΔP·L_x·h (the discrete ∇P/(1−Φ) of
Eq. 8 telescopes over the grid rows, model.md §3), whatever the flow; their buoyant weight
is (ρ_s − ρ_f) g ΣV_i. The layer is lifted when ΔP exceeds

    ΔP_c = (ρ_s − ρ_f) g ΣV_i/(L_x h) = (ρ_s − ρ_f) g ΣA_i/L_x,

i.e. when the mean gradient across the layer, ∇P = ΔP/H, exceeds the critical
(ρ_s − ρ_f)(1 − Φ) g of Richardson (1971), with Φ = 1 − ΣA_i/(L_x H) the layer's 2D
porosity. H is the layer height: from the bottom wall line to the top of the highest grain.

Measurement: ū_s, the upward grain velocity averaged over the free grains and over the
window (from displacement: ū_s = Δȳ/T). A lifted layer accelerates at
(ΔP/ΔP_c − 1) g_eff, so over T its mean velocity is ū_lift = (ΔP/ΔP_c − 1) g_eff T/2.
Pass: at every ratio <= 0.9, |ū_s| <= 0.05·ū_lift(1.1) ("stays"), and at every ratio
>= 1.1, ū_s >= 0.5·ū_lift(ratio) ("lifted"), over a sweep of >= 6 ratios.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from ..fluid import Drained, PoreFluid
from ..grains.hertz_mindlin import HertzMindlin
from ..model import Model
from ..state import Box, GrainState
from ..walls.shear_walls import ShearWalls
from .suspension import uniform_suspension

G = 9.81


@dataclass(frozen=True)
class FluidizationSetup:
    """Parameters of the fluidization test (SI units).

    Args:
        columns: wall grains per wall (L_x ≈ ``columns`` d).
        height: box height [diameters]; the settled layer fills about ``fill`` of it.
        fill: initial suspension solid fraction (settles into a layer about half the box).
        diameter: mean grain diameter d [m].
        ratios: imposed ΔP/ΔP_c, one run each [-].
        window: measurement time T [s].
        viscosity η [Pa s], fluid_density ρ_f [kg/m³], compressibility β [1/Pa].
        contact: grain material.
        settle_time: longest dry settling under the buoyant weight, with background
            drag ``drag`` [1/s] until every grain is slower than 1e-4 m/s, then 0.02 s
            without drag [s].
        dt_stress: stress [Pa] whose Hertz contact period sets dt; safety: dt/period [-].
        stay_fraction: |ū_s| <= stay_fraction·ū_lift(1.1) counts as "stays" [-];
            lift_fraction: ū_s >= lift_fraction·ū_lift(ratio) counts as "lifted" [-].
        seed: lattice seed.
    """

    columns: int = 12
    height: float = 30.0
    fill: float = 0.3
    diameter: float = 1e-3
    ratios: tuple[float, ...] = (0.5, 0.8, 0.9, 1.1, 1.2, 1.5)
    window: float = 0.02
    viscosity: float = 1e-3
    fluid_density: float = 1000.0
    compressibility: float = 4.5e-10
    contact: HertzMindlin = field(default_factory=HertzMindlin)
    settle_time: float = 0.5
    drag: float = 50.0
    dt_stress: float = 2e4
    safety: float = 0.1
    stay_fraction: float = 0.05
    lift_fraction: float = 0.5
    seed: int = 2


def settled_layer(setup: FluidizationSetup) -> tuple[GrainState, Box, float]:
    """A layer settled dry under the buoyant weight g(1 − ρ_f/ρ_s); returns (state, box, dt)."""
    s = setup
    state, box = uniform_suspension(
        s.columns, s.height, s.fill, s.diameter, s.seed, s.contact.density
    )
    g_eff = G * (1.0 - s.fluid_density / s.contact.density)
    walls = ShearWalls(normal_stress=0.0, shear_velocity=0.0, top="fixed")
    model = Model(state, box, s.contact, walls, gravity=(0.0, -g_eff), drag=s.drag)
    dt = model.stable_dt(s.safety, stress=s.dt_stress)
    chunk = max(1, int(0.005 / dt))
    nf = state.n_free
    for _ in range(int(s.settle_time / (chunk * dt)) + 1):
        model.advance(chunk, dt)
        if float(np.abs(model.state.velocity[:nf]).max()) < 1e-4:
            break
    model.set_drag(0.0)
    model.advance(4 * chunk, dt)
    st = model.state
    st.velocity[:] = 0.0
    st.omega[:] = 0.0
    return st, model.box, dt


def run_fluidization(
    setup: FluidizationSetup, ratio: float, layer: tuple[GrainState, Box, float] | None = None
) -> dict[str, Any]:
    """One run at ΔP = ``ratio``·ΔP_c; returns ū_s [m/s], the gradients [Pa/m] and the verdict
    inputs."""
    s = setup
    state0, box, dt = layer or settled_layer(s)
    state = state0.copy()
    nf = state.n_free
    rho_b = s.contact.density - s.fluid_density
    g_eff = G * rho_b / s.contact.density
    dp_c = rho_b * G * float(state.volume[:nf].sum()) / (box.length * box.thickness)
    top = float((state.position[:nf, 1] + state.radius[:nf]).max())
    H = top - box.y_bottom
    porosity = 1.0 - float((np.pi * state.radius[:nf] ** 2).sum()) / (box.length * H)
    fluid = PoreFluid(
        compressibility=s.compressibility,
        viscosity=s.viscosity,
        density=s.fluid_density,
        permeability_prefactor=(0.5 * float(state.radius[:nf].mean()) * 2) ** 2 / 540.0,
        bottom=Drained(ratio * dp_c),
        top=Drained(0.0),
        forcing="velocity_divergence",
    )
    walls = ShearWalls(normal_stress=0.0, shear_velocity=0.0, top="fixed")
    model = Model(state, box, s.contact, walls, fluid, gravity=(0.0, -G), buoyancy=True)
    y0 = float(state.position[:nf, 1].mean())
    n = int(math.ceil(s.window / dt))
    model.advance(n, dt)
    T = n * dt
    mean_u = (float(model.state.position[:nf, 1].mean()) - y0) / T
    u_lift = max(ratio - 1.0, 0.0) * g_eff * T / 2.0
    return {
        "ratio": ratio,
        "pressure_difference": ratio * dp_c,
        "critical_pressure_difference": dp_c,
        "gradient": ratio * dp_c / H,
        "critical_gradient": rho_b * (1.0 - porosity) * G,
        "layer_height": H,
        "porosity": porosity,
        "mean_velocity": mean_u,
        "lift_velocity_theory": u_lift,
        "final_velocity": float(model.state.velocity[:nf, 1].mean()),
        "window": T,
        "dt": dt,
        "n_free": nf,
    }


def run(setup: FluidizationSetup | None = None, progress=None) -> dict[str, Any]:
    """The sweep of Fig. 5 and the verdict (see the module docstring)."""
    s = setup or FluidizationSetup()
    layer = settled_layer(s)
    runs = []
    for k, r in enumerate(s.ratios):
        runs.append(run_fluidization(s, r, layer))
        if progress:
            progress(f"ΔP/ΔP_c = {r} ({k + 1}/{len(s.ratios)})")
    g_eff = G * (1.0 - s.fluid_density / s.contact.density)
    u_ref = 0.1 * g_eff * runs[0]["window"] / 2.0
    stays = [abs(p["mean_velocity"]) <= s.stay_fraction * u_ref for p in runs if p["ratio"] <= 0.9]
    lifted = [
        p["mean_velocity"] >= s.lift_fraction * p["lift_velocity_theory"]
        for p in runs
        if p["ratio"] >= 1.1
    ]
    checks = {
        "stays_below": bool(stays) and all(stays),
        "lifted_above": bool(lifted) and all(lifted),
        "enough_points": len(runs) >= 6,
        "brackets_threshold": any(p["ratio"] <= 0.9 for p in runs)
        and any(p["ratio"] >= 1.1 for p in runs),
    }
    return {
        "name": "fluidization",
        "figure": "Fig. 5",
        "theory": "lifted iff ∇P > (ρ_s − ρ_f)(1 − Φ) g (Richardson 1971); ū_lift = "
        "(ΔP/ΔP_c − 1) g_eff T/2",
        "runs": runs,
        "error": {
            "max_abs_velocity_below": max(
                (abs(p["mean_velocity"]) for p in runs if p["ratio"] <= 0.9), default=None
            ),
            "stay_bound": s.stay_fraction * u_ref,
            "min_lift_ratio_above": min(
                (p["mean_velocity"] / p["lift_velocity_theory"] for p in runs if p["ratio"] >= 1.1),
                default=None,
            ),
        },
        "tolerance": {"stay_fraction": s.stay_fraction, "lift_fraction": s.lift_fraction},
        "checks": checks,
        "passed": all(checks.values()),
        "setup": {
            **{k: v for k, v in asdict(s).items() if k != "contact"},
            "contact": asdict(s.contact),
            "fluid": "bottom Drained(ΔP), top Drained(0), forcing velocity_divergence, "
            "k_c = r²/540",
        },
    }


def quick_setup() -> FluidizationSetup:
    """The ``--quick`` sweep: 12 columns, six ratios 0.5–1.5."""
    return FluidizationSetup()


def full_setup() -> FluidizationSetup:
    """The full sweep: 24 columns, ten ratios 0.5–1.5, longer window."""
    return FluidizationSetup(
        columns=24,
        ratios=(0.5, 0.7, 0.8, 0.9, 0.95, 1.05, 1.1, 1.2, 1.3, 1.5),
        window=0.03,
    )
