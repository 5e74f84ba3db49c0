"""Sedimentation validation (Goren et al. 2011, section 3, Fig. 4, Eq. 25).

Grains start at rest in a uniform suspension of solid fraction 1 − Φ between a fixed bottom
wall and a fixed top wall and settle under gravity through the fluid. The bottom wall is
undrained (impermeable floor) and the top wall drained at P_b = 0 (open to a reservoir), so
in the steady settling the zero net volume flux (1 − Φ)u_s + Φu_f = 0 of the paper's
derivation holds exactly (no fluid enters through the floor).

Theory. Zero net flux with Darcy (Eq. 12) gives u_s = k(Φ)∇P/η. The grains fall without
acceleration when the fluid force of Eq. 8 balances their weight, m_i g_eff = V_i ∇P/(1−Φ),
i.e. ∇P = ρ_eff g (1 − Φ). With Eq. 24, (1 + 2Φ) = 3[1 − (2/3)(1 − Φ)] and k_c = r²/540:

    u_s/u_sed = −[1 − (2/3)(1 − Φ)]³/(1 − Φ) ẑ,   u_sed = r² ρ_eff g/(20 η)   (Eq. 25)

The paper writes ρ_eff = ρ_s. In our model P is the excess over hydrostatic pressure, so the
hydrostatic part's gradient ρ_f g — the buoyancy ρ_f V_i g on each grain — is implied and
gravity acts on the grains with g(1 − ρ_f/ρ_s) (``Model(buoyancy=True)``): the weight the
excess pressure must carry is (ρ_s − ρ_f)V_i g, hence ρ_eff = ρ_s − ρ_f. The paper's
ρ_s form is what the same derivation gives for a weightless fluid, i.e. our model with
``buoyancy=False``; the theory here follows the model's flag (default: buoyant, ρ_s − ρ_f).

The pressure is forced by ∇·u_s (Eq. 15, ``forcing="velocity_divergence"``). Eq. 18's
porosity-rate form drops the advection u_s·∇Φ (Eq. 17), which is the whole forcing of a
uniform suspension translating downward: it would put the pressure build-up at the fronts
instead of along the suspension.

Measurement (the paper's rules). At sample times the granular velocity (Eq. 22 weights)
and the porosity are taken on the grid nodes and averaged along the periodic x into grid
rows (the settling is one-dimensional; a single node holds only a few grains); rows with
downward speed below 0.5 max(u_s), with (1 − Φ) < 0.25, and the two wall rows are excluded;
the rest are averaged in space, the samples in time. Samples start after ``start`` relaxation times
τ = ρ_s k(Φ)(1 − Φ)/η, the time constant with which a suspension started from rest
approaches its terminal velocity (5τ: within 1 %). The viscosity defaults to 1e-2 Pa s (ten
times water), which makes τ ≤ 6 ms and lets the suspension reach its terminal speed within
a fraction of a grain diameter of fall; Eq. 25 scaled by u_sed does not depend on η.

Where the paper is ambiguous, and the two readings run (:func:`run_readings`):

* ρ: the paper prints ∇P = ρ_s g (1 − Φ) and u_sed = r² ρ_s g/(20η), where the
  fluidization test beside it uses ρ_s − ρ_f. Reading ``"model"`` (ours, the default):
  gravity with buoyancy, ρ_eff = ρ_s − ρ_f, in the model and the theory. Reading
  ``"printed"``: ρ_eff = ρ_s in both, i.e. the model without buoyancy
  (``buoyancy=False``, a weightless fluid), the only model for which the printed ∇P is
  the force balance. The literal mixture — a buoyant model against the printed u_sed —
  needs no run: it is our reading times (ρ_s − ρ_f)/ρ_s = 0.621 for quartz in water, a
  bias of −37.9 % at every solid fraction.
* η: the test prints no viscosity; the paper's runs use water, 1e-3 Pa s. Eq. 25 in
  units of u_sed does not depend on η, but the fall before the terminal speed does:
  about u_term · 5τ ∝ 1/η², 0.4 d at 1e-2 Pa s and 40–150 d at 1e-3 Pa s (solid
  fractions 0.4–0.3), more than the 60 d box holds. Both readings therefore run at
  η = 1e-2 Pa s.

The plan of the two-reading run, fixed before it ran: :func:`full_setup` (24 columns ×
60 d, solid fractions 0.3, 0.35, …, 0.6, first sample after 5τ, averaging window 0.15 s
with 60 samples), packings (lattice seeds) 1, 2 and 3, both readings; the verdict of each
reading is the mean bias u_s/u_s(Eq. 25) − 1 ± its standard error over the packings,
per solid fraction. Where the whole set would take more than about 15 minutes of one
core, only the first solid fraction (0.3) is run, and the cost is reported.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from ..fluid import Drained, PoreFluid, Undrained
from ..grains.hertz_mindlin import HertzMindlin
from ..model import Model
from ..walls.shear_walls import ShearWalls
from .common import node_solid_velocity
from .suspension import uniform_suspension

G = 9.81


def eq25(solid_fraction: np.ndarray | float) -> np.ndarray | float:
    """Eq. 25: settling speed u_s/u_sed [-] (downward, positive) at 2D solid fraction 1 − Φ."""
    c = np.asarray(solid_fraction, dtype=float)
    return (1.0 - 2.0 / 3.0 * c) ** 3 / c


def sedimentation_velocity(radius: float, density: float, viscosity: float, g: float = G) -> float:
    """u_sed = r² ρ_eff g/(20 η) [m/s] (Eq. 25) for mean radius r [m], ρ_eff [kg/m³], η [Pa s]."""
    return radius * radius * density * g / (20.0 * viscosity)


@dataclass(frozen=True)
class SedimentationSetup:
    """Parameters of the sedimentation test (SI units).

    Args:
        columns: wall grains per wall (L_x ≈ ``columns`` d).
        height: box height between the wall lines [diameters].
        solid_fractions: initial uniform 2D solid fractions 1 − Φ, one run each [-].
        diameter: mean grain diameter d [m].
        viscosity: η [Pa s]; fluid_density ρ_f [kg/m³]; compressibility β [1/Pa].
        buoyancy: gravity acts with ρ_s − ρ_f (model and theory alike).
        contact: grain material (the paper's quartz by default).
        grid_spacing: fluid grid spacing [diameters].
        start: first sample after ``start`` relaxation times τ [-].
        window: averaging window after the first sample [s].
        samples: number of samples in the window [-].
        dt_stress: stress [Pa] whose Hertz contact period sets dt (impacts on the
            sediment at the terminal speed are ~1e4 Pa); safety: dt/period [-].
        tolerance: pass bound on |u_s/u_s(Eq. 25) − 1| at every solid fraction [-].
        min_points: at least this many solid fractions must be measured [-].
        seed: lattice seed.
    """

    columns: int = 12
    height: float = 30.0
    solid_fractions: tuple[float, ...] = (0.35, 0.4, 0.5, 0.55)
    diameter: float = 1e-3
    viscosity: float = 1e-2
    fluid_density: float = 1000.0
    compressibility: float = 4.5e-10
    buoyancy: bool = True
    contact: HertzMindlin = field(default_factory=HertzMindlin)
    grid_spacing: float = 2.0
    start: float = 5.0
    window: float = 0.01
    samples: int = 10
    dt_stress: float = 5e4
    safety: float = 0.1
    tolerance: float = 0.15
    min_points: int = 4
    seed: int = 1


def relaxation_time(solid_fraction: float, kc: float, density: float, viscosity: float) -> float:
    """τ = ρ_s k(Φ)(1 − Φ)/η [s]: m du/dt = m g_eff − V η u/(k(1−Φ)) relaxes with it."""
    phi = 1.0 - solid_fraction
    k = kc * (1.0 + 2.0 * phi) ** 3 / (1.0 - phi) ** 2
    return density * k * solid_fraction / viscosity


def run_sedimentation(setup: SedimentationSetup, solid_fraction: float) -> dict[str, Any]:
    """One settling run from a uniform suspension of ``solid_fraction``.

    Returns the space–time averaged settling speed and solid fraction, u_sed, their ratio,
    Eq. 25 at the measured solid fraction and the relative error, plus the samples.
    """
    s = setup
    state, box = uniform_suspension(
        s.columns, s.height, solid_fraction, s.diameter, s.seed, s.contact.density
    )
    r = float(state.radius[: state.n_free].mean())
    kc = r * r / 540.0
    fluid = PoreFluid(
        compressibility=s.compressibility,
        viscosity=s.viscosity,
        density=s.fluid_density,
        permeability_prefactor=kc,
        grid_spacing=s.grid_spacing,
        bottom=Undrained(),
        top=Drained(0.0),
        forcing="velocity_divergence",
    )
    walls = ShearWalls(normal_stress=0.0, shear_velocity=0.0, top="fixed")
    model = Model(state, box, s.contact, walls, fluid, gravity=(0.0, -G), buoyancy=s.buoyancy)
    dt = model.stable_dt(s.safety, stress=s.dt_stress)
    rho_eff = s.contact.density - (s.fluid_density if s.buoyancy else 0.0)
    u_sed = sedimentation_velocity(r, rho_eff, s.viscosity)
    tau = relaxation_time(solid_fraction, kc, s.contact.density, s.viscosity)
    t0 = s.start * tau
    n0 = int(math.ceil(t0 / dt))
    model.advance(n0, dt)
    every = max(1, int(round(s.window / max(s.samples - 1, 1) / dt)))
    field_ = model.fluid.field
    samples = []
    for k in range(s.samples):
        if k:
            model.advance(every, dt)
        u_nodes = -node_solid_velocity(model.state, field_)[..., 1]
        # grid rows: node values averaged along the periodic x (the problem is 1D in y)
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            u = np.nanmean(u_nodes, axis=1)
        solid = 1.0 - field_.porosity.mean(axis=1)
        ok = np.isfinite(u)
        ok[0] = ok[-1] = False
        umax = float(np.max(u[ok]))
        sel = ok & (u >= 0.5 * umax) & (solid >= 0.25)
        if not sel.any():
            continue
        samples.append(
            {
                "time": model.steps * dt,
                "speed": float(u[sel].mean()),
                "solid_fraction": float(solid[sel].mean()),
                "rows": int(sel.sum()),
                "profile_speed": u.tolist(),
                "profile_solid_fraction": solid.tolist(),
            }
        )
    speed = float(np.mean([p["speed"] for p in samples]))
    solid_m = float(np.mean([p["solid_fraction"] for p in samples]))
    theory = float(eq25(solid_m))
    ratio = speed / u_sed
    return {
        "initial_solid_fraction": solid_fraction,
        "solid_fraction": solid_m,
        "speed": speed,
        "u_sed": u_sed,
        "ratio": ratio,
        "theory": theory,
        "error": ratio / theory - 1.0,
        "tau": tau,
        "dt": dt,
        "steps": model.steps,
        "n_free": state.n_free,
        "samples": samples,
    }


def run(setup: SedimentationSetup | None = None, progress=None) -> dict[str, Any]:
    """All runs of Fig. 4 and the verdict: |error| <= tolerance at >= min_points fractions."""
    s = setup or SedimentationSetup()
    runs = []
    for k, c in enumerate(s.solid_fractions):
        runs.append(run_sedimentation(s, c))
        if progress:
            progress(f"solid fraction {c} ({k + 1}/{len(s.solid_fractions)})")
    ok = [abs(p["error"]) <= s.tolerance for p in runs]
    checks = {"each_within_tolerance": all(ok), "enough_points": len(runs) >= s.min_points}
    rho_eff = s.contact.density - (s.fluid_density if s.buoyancy else 0.0)
    return {
        "name": "sedimentation",
        "figure": "Fig. 4",
        "theory": "Eq. 25: u_s/u_sed = [1 - 2/3 (1-Φ)]^3/(1-Φ), u_sed = r² ρ_eff g/(20η), "
        f"ρ_eff = {'ρ_s - ρ_f' if s.buoyancy else 'ρ_s'} = {rho_eff:g} kg/m³",
        "runs": runs,
        "error": {"max_abs_relative": max(abs(p["error"]) for p in runs)},
        "tolerance": {"relative": s.tolerance, "min_points": s.min_points},
        "checks": checks,
        "passed": all(checks.values()),
        "setup": {
            **{k: v for k, v in asdict(s).items() if k != "contact"},
            "contact": asdict(s.contact),
            "rho_eff": rho_eff,
            "fluid": "bottom Undrained(), top Drained(0), forcing velocity_divergence (Eq. 15), "
            "k_c = r²/540",
        },
    }


def quick_setup() -> SedimentationSetup:
    """The ``--quick`` size: 12 columns × 30 d, solid fractions 0.35–0.55."""
    return SedimentationSetup()


def full_setup() -> SedimentationSetup:
    """The full size: 24 columns × 60 d, solid fractions 0.3–0.6, longer averaging.

    The averaging window is 0.15 s (60 samples): with 0.05 s (20 samples) single
    fractions scattered by up to ±15 % between runs (0.35: −15.1 % with 0.05 s, +7.1 % with
    0.15 s), i.e. the shorter window does not resolve the mean settling speed.
    """
    return SedimentationSetup(
        columns=24,
        height=60.0,
        solid_fractions=(0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6),
        window=0.15,
        samples=60,
    )


#: the two readings of the paper's ρ (module docstring): name → buoyancy
READINGS = {"model": True, "printed": False}


def run_readings(
    setup: SedimentationSetup | None = None,
    seeds: Sequence[int] = (1, 2, 3),
    readings: Sequence[str] = ("model", "printed"),
    solid_fractions: Sequence[float] | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """The two-reading plan (module docstring): each reading × packing × solid fraction.

    Args:
        setup: base setup (default :func:`full_setup`); its ``buoyancy`` and ``seed`` are
            replaced by each reading's and packing's.
        seeds: lattice seeds, one packing each.
        readings: names of :data:`READINGS`.
        solid_fractions: default the setup's.
        progress: called with a line after each run.

    Returns:
        ``{"readings": {name: {"rho_eff" [kg/m³], "fractions": [{"solid_fraction",
        "errors", "bias", "bias_se", "n", "wall_s"}]}}, "seeds", "setup"}`` — ``bias`` is the
        mean of u_s/u_s(Eq. 25) − 1 over the packings and ``bias_se`` its standard error.

    Raises:
        ValueError: an unknown reading.
    """
    import time

    base = setup or full_setup()
    fractions = tuple(base.solid_fractions if solid_fractions is None else solid_fractions)
    out: dict[str, Any] = {"seeds": list(seeds), "readings": {}}
    for name in readings:
        if name not in READINGS:
            raise ValueError(f"reading must be one of {sorted(READINGS)}, not {name!r}")
        s = replace(base, buoyancy=READINGS[name])
        rows = []
        for c in fractions:
            errors, walls = [], []
            for seed in seeds:
                t0 = time.perf_counter()
                errors.append(run_sedimentation(replace(s, seed=seed), c)["error"])
                walls.append(time.perf_counter() - t0)
                if progress:
                    progress(f"{name} 1-Phi={c} seed {seed}: {errors[-1]:+.4f} ({walls[-1]:.0f} s)")
            n = len(errors)
            mean = float(np.mean(errors))
            se = float(np.std(errors, ddof=1) / math.sqrt(n)) if n > 1 else math.nan
            rows.append(
                {"solid_fraction": c, "errors": errors, "bias": mean, "bias_se": se, "n": n,
                 "wall_s": walls}
            )  # fmt: skip
        rho = s.contact.density - (s.fluid_density if s.buoyancy else 0.0)
        out["readings"][name] = {"rho_eff": rho, "fractions": rows}
    out["setup"] = {k: v for k, v in asdict(base).items() if k != "contact"}
    return out
