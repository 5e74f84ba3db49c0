"""Effective-stress validation (Goren et al. 2011, section 3, Figs. 2–3).

A packing of grains of variable size, periodic in x between rough walls, is settled under
the confining stress σ_n0. Each experiment then applies a step Δσ_n to the top wall and,
at the same time, a uniform pore pressure P held constant as if the pores were connected
to a reservoir (Eq. 15 is not solved: ``CoupledFluid.set_uniform_pressure(model, P,
hold=True)``). Both walls are drained at P_b = 0, so the pressure drops from P to 0 across
the grid cells next to the walls: only the grains there feel a gradient force
(−V_i ∇P/(1−Φ), Eq. 8), directed outward and adding up to P·L_x·h on each side
(model.md §3). A dry series (no fluid) is the reference. After settling, the vertical strain
Δε = −ΔL/L is measured.

Nur & Byerlee's law with incompressible grains (α = 1) predicts Δε = f(Δσ_n − αP) with the
dry curve f; the wet Δε against Δσ_n alone is then poorly correlated when P is spread.

Where the strain is measured matters at the precision asked (5 %). The pressure drop, and
with it the outward force on the grains, is spread over the first two grid rows (grid
spacing 2 d): the grains between a wall line and the force centroid (≈ 1.5 d from it) carry
the full σ_n, not σ_n − P. Wall-to-wall strain therefore sees α ≈ 1 − 2·(1.5 d)/H (≈ 0.85
for H = 25 d; → 1 as H grows). The default gauge is the distance between two bands of
grains ``gauge_offset`` diameters inside each wall (beyond the force zone), i.e. the strain
of the sample itself — what a strain gauge glued on a Nur–Byerlee sample measures. Both
are recorded.

The verdict is taken on the paper's measure, the wall-to-wall strain (``measure =
"walls"``, the default), against what the fluid's forces predict for it rather than
against 1 (`force_balance`): the contacts across height y carry σ(y) = Δσ_n − F_top/A −
Σ_{y_i > y} F_i/A, so a uniform linear skeleton shortens as if loaded by Δσ_n − α_F P with

    α_F = [F_top H + Σ_i F_i (y_i − y_bottom)] / (P A H),

F_top the fluid's force on the top wall, F_i on grain i (both along +y), A = L_x h, H the
wall-to-wall height. α_F = 1 when the fluid pushes the walls themselves (undrained walls);
with drained walls the push lands on grains about 1.5 d inside each wall and α_F ≈ 1 −
2·1.5 d/H. The wall-to-wall α must match α_F within ``balance_tolerance`` (2 %); the gauge
α is reported beside it (``measure = "gauge"`` judges it against 1 instead).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from ..fluid import Drained, PoreFluid
from ..grains.hertz_mindlin import HertzMindlin
from ..model import Model
from ..preparation import prepare_layer
from ..state import W_FLUID_BOTTOM, W_FLUID_TOP, W_FY_TOP, W_Y_BOTTOM, W_Y_TOP, Box, GrainState
from ..walls.shear_walls import ShearWalls
from .common import linear_fit


@dataclass(frozen=True)
class EffectiveStressSetup:
    """Parameters of the effective-stress test (SI units).

    Args:
        columns, rows: layer of ``columns × rows`` free grains (``prepare_layer``).
        diameter: mean grain diameter d [m].
        normal_stress: confining stress σ_n0 of the prepared packing [Pa].
        max_step: largest effective stress step Δσ_n − P, as a fraction of σ_n0 [-].
        n_points: experiments per series (dry and wet) [-].
        seed: packing seed.
        contact: grain material; the test runs with its friction (compaction is frictionless).
        measure: ``"walls"`` (wall-to-wall strain, the paper's measure, default: α judged
            against the force balance α_F) or ``"gauge"`` (interior bands: α judged against
            1) for the pass/fail; both are always recorded.
        gauge_offset, gauge_width: gauge bands start ``gauge_offset`` d inside each wall
            line and are ``gauge_width`` d wide [diameters].
        tolerance: settled when the gauge and wall distances change by less than this
            fraction over one chunk and the wall's contact force balances its load to
            1e-4, twice in a row.
        chunk, max_steps: steps per settling check and the cap [-].
        safety: time step as a fraction of the fastest contact period [-].
        slope_tolerance, alpha_tolerance: pass bounds on |slope_wet/slope_dry − 1| and
            |α − 1| [-] (gauge); ``balance_tolerance``: bound on |α − α_F| (walls) [-];
            ``r2_effective_min``, ``r2_total_max``: R² bounds of the wet series against
            Δσ_n − α_ref P (linear; α_ref = α_F for the walls, 1 for the gauge) and against
            Δσ_n (poorly correlated).
        cache: packing cache directory (default ``POREGRAIN_CACHE`` or ~/.cache/poregrain).
    """

    columns: int = 12
    rows: int = 36
    diameter: float = 1e-3
    normal_stress: float = 2.4e6
    max_step: float = 0.25
    n_points: int = 8
    seed: int = 3
    contact: HertzMindlin = field(default_factory=HertzMindlin)
    measure: str = "walls"
    gauge_offset: float = 5.0
    gauge_width: float = 3.0
    tolerance: float = 1e-7
    chunk: int = 2000
    max_steps: int = 600_000
    safety: float = 0.1
    slope_tolerance: float = 0.05
    alpha_tolerance: float = 0.05
    balance_tolerance: float = 0.02
    r2_effective_min: float = 0.95
    r2_total_max: float = 0.5
    cache: str | None = None

    def __post_init__(self) -> None:
        if self.measure not in ("gauge", "walls"):
            raise ValueError(f"measure = {self.measure!r}: must be 'gauge' or 'walls'")
        if self.n_points < 3:
            raise ValueError(f"n_points = {self.n_points}: must be >= 3")


def force_balance(model: Model, pressure: float) -> dict[str, float]:
    """The effective-stress coefficient α_F that the fluid's forces predict for the
    wall-to-wall strain (module docstring), with the fluid's force on each wall and on the
    free grains near each wall over P·A, and the grains' force centroids' distances from the
    wall lines [m]. ``pressure``: the held pore pressure P [Pa], > 0."""
    if not pressure > 0.0:
        raise ValueError(f"pressure = {pressure!r}: must be > 0 [Pa]")
    nf = model.state.n_free
    f = model.ext[:nf, 1]
    y = model.state.position[:nf, 1]
    yb, yt = float(model.wall[W_Y_BOTTOM]), float(model.wall[W_Y_TOP])
    height = yt - yb
    pa = pressure * model.box.area
    f_top = float(model.wall[W_FLUID_TOP])
    f_bottom = float(model.wall[W_FLUID_BOTTOM])
    up, down = f > 0.0, f < 0.0
    centroid_b = float((f[down] * (y[down] - yb)).sum() / f[down].sum()) if down.any() else 0.0
    centroid_t = float((f[up] * (yt - y[up])).sum() / f[up].sum()) if up.any() else 0.0
    return {
        "alpha_forces": (f_top * height + float((f * (y - yb)).sum())) / (pa * height),
        "wall_top": f_top / pa,
        "wall_bottom": -f_bottom / pa,
        "grains_top": float(f[up].sum()) / pa,
        "grains_bottom": float(-f[down].sum()) / pa,
        "centroid_bottom": centroid_b,
        "centroid_top": centroid_t,
        "height": height,
    }


def loading_pairs(n: int, max_step: float, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """(Δσ_n, P) pairs [units of max_step·σ_n0] for the wet series.

    The effective steps Δσ_n − P are spread evenly over (0, 1]; Δσ_n is spread over [1, 2]
    in the order (a fixed permutation) least correlated with Δσ_n − P, so that the wet
    Δε against Δσ_n alone is poorly correlated while P = Δσ_n − (Δσ_n − P) >= 0.
    Multiply by ``max_step·σ_n0`` for Pa.
    """
    eff = np.arange(1, n + 1) / n
    rng = np.random.default_rng(seed)
    best, best_c = np.arange(n), 2.0
    for _ in range(4000):
        perm = rng.permutation(n)
        c = abs(float(np.corrcoef(eff, perm)[0, 1]))
        if c < best_c:
            best, best_c = perm, c
    total = 1.0 + best / (n - 1)
    return total * max_step, (total - eff) * max_step


class EffectiveStressTest:
    """The experiment series of Fig. 3 on one prepared packing.

    >>> test = EffectiveStressTest(EffectiveStressSetup(rows=24, n_points=4))  # doctest: +SKIP
    >>> result = test.run()  # doctest: +SKIP
    """

    def __init__(self, setup: EffectiveStressSetup | None = None) -> None:
        self.setup = setup or EffectiveStressSetup()
        self._reference: tuple[GrainState, Box, float, dict] | None = None

    # ----------------------------------------------------------------- preparation
    def reference(self) -> tuple[GrainState, Box, float, dict]:
        """(settled state, box, dt [s], gauges) at σ_n0 with the test's friction."""
        if self._reference is not None:
            return self._reference
        s = self.setup
        walls = ShearWalls(s.normal_stress, 0.0)
        state, box, report = prepare_layer(
            s.columns, s.rows, s.diameter, walls, s.contact, s.seed, cache=s.cache
        )
        model = Model(state, box, s.contact, walls)
        dt = model.stable_dt(s.safety, stress=s.normal_stress * (1.0 + 2.0 * s.max_step))
        gauges = {"bottom": np.arange(1), "top": np.arange(2, 3), "preparation": report}
        steps = self._settle(model, dt, gauges, s.normal_stress)
        gauges.update(self._gauge_grains(model))
        steps += self._settle(model, dt, gauges, s.normal_stress)
        gauges["reference_steps"] = steps
        self._reference = (model.state.copy(), replace(model.box), dt, gauges)
        return self._reference

    def _gauge_grains(self, model: Model) -> dict[str, np.ndarray]:
        """Free grains of the two gauge bands that carry load (>= 3 contacts: rattlers,
        free to drift, would add noise to the gauge length)."""
        s = self.setup
        st = model.state
        pairs, _, _ = model.contact_forces()
        count = np.bincount(pairs.ravel(), minlength=st.n)[: st.n_free]
        y = st.position[: st.n_free, 1]
        d = s.diameter
        yb, yt = model.box.y_bottom, model.box.y_top
        a, b = s.gauge_offset * d, (s.gauge_offset + s.gauge_width) * d
        ok = count >= 3
        lo = np.nonzero(ok & (y > yb + a) & (y < yb + b))[0]
        hi = np.nonzero(ok & (y < yt - a) & (y > yt - b))[0]
        return {"bottom": lo, "top": hi}

    def _lengths(self, model: Model, gauges: dict) -> tuple[float, float]:
        y = model.state.position[:, 1]
        gauge = float(y[gauges["top"]].mean() - y[gauges["bottom"]].mean())
        return gauge, model.box.height

    def _settle(self, model: Model, dt: float, gauges: dict, load: float) -> int:
        s = self.setup
        last = self._lengths(model, gauges)
        steps = 0
        calm = 0
        while steps < s.max_steps:
            model.advance(s.chunk, dt)
            steps += s.chunk
            now = self._lengths(model, gauges)
            change = max(abs(a - b) / max(abs(a), 1e-300) for a, b in zip(now, last))
            wall = (model.wall[W_FY_TOP] + model.wall[W_FLUID_TOP]) / model.box.area
            calm = calm + 1 if change < s.tolerance and abs(wall / load - 1.0) < 1e-4 else 0
            if calm >= 2:
                return steps
            last = now
        return -steps

    # ----------------------------------------------------------------- experiments
    def run_point(self, step: float, pressure: float, wet: bool) -> dict[str, Any]:
        """One experiment: load step Δσ_n [Pa] and held pore pressure P [Pa] (wet) or dry.

        Returns Δσ_n, P, the gauge and wall-to-wall strains Δε [-] (compression > 0), the
        steps to settle (negative: not settled within ``max_steps``), the fluid force
        on the free grains [N] against P·L_x·h and (wet) the force balance's α_F
        (`force_balance`).
        """
        s = self.setup
        ref, box, dt, gauges = self.reference()
        g0, h0 = self._lengths_state(ref, box, gauges)
        fluid = PoreFluid(bottom=Drained(0.0), top=Drained(0.0)) if wet else None
        model = Model(ref.copy(), box, s.contact, ShearWalls(s.normal_stress + step, 0.0), fluid)
        if wet:
            model.fluid.set_uniform_pressure(model, pressure, hold=True)
        steps = self._settle(model, dt, gauges, s.normal_stress + step)
        g1, h1 = self._lengths(model, gauges)
        out = {
            "step": step,
            "pressure": pressure if wet else 0.0,
            "strain_gauge": -(g1 - g0) / g0,
            "strain_walls": -(h1 - h0) / h0,
            "steps": steps,
        }
        if wet:
            ext = model.ext[: model.state.n_free, 1]
            out["fluid_force_up"] = float(ext[ext > 0].sum())
            out["fluid_force_down"] = float(-ext[ext < 0].sum())
            out["expected_force"] = pressure * model.box.area
            if pressure > 0.0:  # α_F is a ratio to P
                out.update(force_balance(model, pressure))
        return out

    @staticmethod
    def _lengths_state(state: GrainState, box: Box, gauges: dict) -> tuple[float, float]:
        y = state.position[:, 1]
        return float(y[gauges["top"]].mean() - y[gauges["bottom"]].mean()), box.height

    def run(self, progress=None) -> dict[str, Any]:
        """Both series and their evaluation (see :func:`evaluate`)."""
        s = self.setup
        scale = s.max_step * s.normal_stress
        totals, pressures = loading_pairs(s.n_points, 1.0)
        dry_steps = np.arange(1, s.n_points + 1) / s.n_points
        dry, wet = [], []
        for k, ds in enumerate(dry_steps):
            dry.append(self.run_point(ds * scale, 0.0, wet=False))
            if progress:
                progress(f"dry {k + 1}/{s.n_points}")
        for k, (ds, p) in enumerate(zip(totals, pressures)):
            wet.append(self.run_point(ds * scale, p * scale, wet=True))
            if progress:
                progress(f"wet {k + 1}/{s.n_points}")
        _, box, dt, gauges = self.reference()
        result = evaluate(dry, wet, s)
        result["setup"] = {
            **{k: v for k, v in asdict(s).items() if k != "contact"},
            "contact": asdict(s.contact),
            "dt": dt,
            "layer_height": box.height,
            "gauge_length": self._lengths_state(self.reference()[0], box, gauges)[0],
            "gauge_grains": [len(gauges["bottom"]), len(gauges["top"])],
            "porosity": gauges["preparation"]["porosity"],
            "fluid": "PoreFluid(bottom=Drained(0), top=Drained(0)), P held uniform inside",
        }
        return result


def _series_fits(dry: list[dict], wet: list[dict], key: str, alpha_ref: float = 1.0
                 ) -> dict[str, Any]:  # fmt: skip
    ds_d = np.array([p["step"] for p in dry])
    e_d = np.array([p[key] for p in dry])
    ds_w = np.array([p["step"] for p in wet])
    P_w = np.array([p["pressure"] for p in wet])
    e_w = np.array([p[key] for p in wet])
    fd = linear_fit(ds_d, e_d)
    fe = linear_fit(ds_w - alpha_ref * P_w, e_w)
    ft = linear_fit(ds_w, e_w)
    A = np.stack([np.ones_like(ds_w), ds_w, -P_w], axis=1)
    coef, *_ = np.linalg.lstsq(A, e_w, rcond=None)
    return {
        "dry": fd,
        "wet_vs_effective": fe,
        "wet_vs_step": ft,
        "alpha": float(coef[2] / coef[1]),
        "alpha_ref": alpha_ref,
        "slope_ratio": fe["slope"] / fd["slope"],
    }


def evaluate(dry: list[dict], wet: list[dict], setup: EffectiveStressSetup) -> dict[str, Any]:
    """Fits of Fig. 3 and the verdict.

    * dry slope: Δε = a + b Δσ_n over the dry series [1/Pa];
    * wet slope and R²_eff: Δε against Δσ_n − α_ref P (Fig. 3b; α_ref = 1 for the gauge,
      the mean force-balance α_F of the wet experiments for the walls);
    * R²_step: wet Δε against Δσ_n alone (Fig. 3a);
    * α: least squares of Δε = a + b Δσ_n − c P over the wet series, α = c/b.

    Pass (on ``setup.measure``): |b_wet/b_dry − 1| <= slope_tolerance,
    |α − 1| <= alpha_tolerance (gauge) or |α − α_F| <= balance_tolerance (walls),
    R²_eff >= r2_effective_min, R²_step <= r2_total_max.
    """
    balance = [p["alpha_forces"] for p in wet if "alpha_forces" in p]
    alpha_f = float(np.mean(balance)) if balance else 1.0
    refs = {"strain_gauge": 1.0, "strain_walls": alpha_f}
    fits = {key: _series_fits(dry, wet, key, ref) for key, ref in refs.items()}
    walls = setup.measure == "walls"
    f = fits["strain_walls" if walls else "strain_gauge"]
    alpha_ok = (
        abs(f["alpha"] - alpha_f) <= setup.balance_tolerance
        if walls
        else abs(f["alpha"] - 1.0) <= setup.alpha_tolerance
    )
    checks = {
        "slope_ratio": abs(f["slope_ratio"] - 1.0) <= setup.slope_tolerance,
        "alpha": alpha_ok,
        "r2_effective": f["wet_vs_effective"]["r2"] >= setup.r2_effective_min,
        "r2_step": f["wet_vs_step"]["r2"] <= setup.r2_total_max,
        "settled": all(p["steps"] > 0 for p in dry + wet),
    }
    return {
        "name": "effective-stress",
        "figure": "Figs. 2-3",
        "dry": dry,
        "wet": wet,
        "fits": fits,
        "measure": setup.measure,
        "theory": "Δε = f_dry(Δσ_n − αP), α = 1 (Nur & Byerlee 1971, incompressible grains)",
        "alpha_forces": alpha_f,
        "error": {
            "slope_ratio_minus_1": f["slope_ratio"] - 1.0,
            "alpha_minus_1": f["alpha"] - 1.0,
            "alpha_minus_forces": f["alpha"] - alpha_f,
            "alpha_gauge_minus_1": fits["strain_gauge"]["alpha"] - 1.0,
            "r2_effective": f["wet_vs_effective"]["r2"],
            "r2_step": f["wet_vs_step"]["r2"],
        },
        "tolerance": {
            "slope_ratio": setup.slope_tolerance,
            "alpha": setup.alpha_tolerance,
            "alpha_balance": setup.balance_tolerance,
            "r2_effective_min": setup.r2_effective_min,
            "r2_step_max": setup.r2_total_max,
        },
        "checks": checks,
        "passed": all(checks.values()),
    }


def quick_setup() -> EffectiveStressSetup:
    """The ``--quick`` size (CI): 12 × 36 grains, 6 experiments per series."""
    return EffectiveStressSetup(columns=12, rows=36, n_points=6)


def full_setup() -> EffectiveStressSetup:
    """The full size: the paper's 24 × 70 layer, 10 experiments per series."""
    return EffectiveStressSetup(columns=24, rows=70, n_points=10)
