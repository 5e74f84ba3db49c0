"""``poregrain bench``: grain-steps per second on the reference layer, and where time goes.

The reference layer is the paper's 24×70 dry layer (≈1680 grains) at σ_n = 24 MPa sheared at
0.76 m/s, prepared once and cached. It is first sheared for a warm-up so the contact network
is that of steady shear, then timed:

* ``grain_steps_per_s``: serial kernels (one core), fused ``Model.advance``;
* ``grain_steps_per_s_parallel``: the multi-threaded kernels on all cores;
* ``coupled_grain_steps_per_s`` (``_parallel``): the same with the pore fluid of the
  default `PoreFluid` (drained, k_c = 4.6e-11 m², Eq. 15 forcing, solved every grain step:
  ``coupled_substeps`` = 1, the default the convergence study supports, docs/physics.md),
  serial and on all cores, and ``coupled_over_dry`` (``_parallel``): the ratio of the
  coupled to the dry step cost in the same mode; ``coupled_auto_grain_steps_per_s``,
  ``coupled_auto_over_dry`` and ``coupled_auto_substeps``: serial, the automatic
  sub-stepped scheme (``substeps = 0``), an option whose differences from every-step
  solves are measured in docs/physics.md (not a converged default);
  ``coupled_adjoint_grain_steps_per_s`` and ``coupled_adjoint_over_dry``: serial, every
  step, with the adjoint grain force (``fluid.grain_force = "adjoint"``, an option);
* ``phases``: shares of the serial step spent in neighbours (list rebuilds, amortised),
  forces (contacts), integration, walls (wall sums and top-wall motion), fluid (one
  ``fluid_step`` of the default fluid on the warmed-up grains, called from a compiled loop
  with the grains alternately at two consecutive steps' positions) and output (one
  time-series row per default output interval, amortised); each timed on its own
  (``phase_us``), so they need not add up to ``step_us`` exactly;
* ``reference_us``: one pass of `reference_kernel`, a fixed compiled kernel with the memory
  pattern of a grain step (a gather/scatter pair loop with a square root over 1728 points,
  then a streaming update of them) that never changes with poregrain's code. Its time is the
  machine's yardstick: ``poregrain bench --compare BASELINE.json`` divides every phase by it,
  here and in the baseline, so that a baseline measured on one machine judges another. It
  is the least of four timings spread through the bench (``reference_us_samples``: at the
  start, after the dry and after the coupled timings, at the end; three with the dry
  bench only), each the best of
  ``repeats``, as every phase is: on a shared machine one timing can read half as fast
  again for a second or two (45 against 60–80 µs, seconds apart).

``--compare``: `compare` prints each phase's change against a baseline (a ``--json`` output
of an earlier version, normalised by its own ``reference_us``) and fails when a phase is
more than `SLOWER_LIMIT` slower. Phases under `MIN_SHARE` of the step (the walls' and the
output's fraction of a microsecond) are printed but not judged: their timing noise is larger
than the limit.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import replace

import numpy as np
from numba import njit

from .grains import engine
from .grains.hertz_mindlin import HertzMindlin
from .grains.parameters import I_N_BOTTOM, I_N_FREE, I_TOP_MODE, R_LENGTH
from .model import Model
from .preparation import prepare_layer
from .stepping.serial import integrate
from .walls.motion import move_walls, wall_sums
from .walls.shear_walls import ShearWalls


@njit(cache=True)
def _time_forces(n, pos, vel, omega, pi, pj, spring, pconst, m, rp, ip, dt, force):
    no_audit = np.zeros(0)
    for _ in range(n):
        engine.contact_forces(pos, vel, omega, pi, pj, spring, pconst, m, rp, ip, dt, force,
                              no_audit)  # fmt: skip


@njit(cache=True)
def _time_integrate(n, pos, vel, omega, inv_mass, inv_inertia, force, ext, disp, rp, ip, wall,
                    dt):  # fmt: skip
    no_audit = np.zeros(0)
    for _ in range(n):
        integrate(pos, vel, omega, inv_mass, inv_inertia, force, ext, disp, rp, ip, wall, dt,
                  no_audit)  # fmt: skip


@njit(cache=True)
def _time_walls(n, pos, vel, omega, disp, force, rp, ip, wall, dt):
    nf = ip[I_N_FREE]
    nb = ip[I_N_BOTTOM]
    nn = pos.shape[0]
    for _ in range(n):
        wall_sums(force, nf, nb, nn, wall)
        move_walls(pos, vel, omega, disp, rp, ip, wall, dt, nf, nb, nn, rp[R_LENGTH])


#: a phase more than this fraction slower than the baseline fails ``--compare``
SLOWER_LIMIT = 0.15
#: phases that are less than this share of the baseline's step are reported, not judged
MIN_SHARE = 0.02
#: the version of `reference_kernel` (a baseline with another one cannot be compared)
REFERENCE_VERSION = 1


@njit(cache=True)
def reference_kernel(passes, pos, acc, pi, pj):
    """The yardstick (do not edit: baselines are normalised by its time): ``passes`` times a
    pair loop over (``pi``, ``pj``) accumulating a soft-sphere force into ``acc`` (gather,
    square root, scatter) and a streaming update of ``pos``."""
    total = 0.0
    n = pos.shape[0]
    for _ in range(passes):
        for p in range(pi.shape[0]):
            i = pi[p]
            j = pj[p]
            dx = pos[j, 0] - pos[i, 0]
            dy = pos[j, 1] - pos[i, 1]
            r = math.sqrt(dx * dx + dy * dy) + 1e-12
            f = (1.0 - r) * math.sqrt(abs(1.0 - r)) / r
            acc[i, 0] -= f * dx
            acc[i, 1] -= f * dy
            acc[j, 0] += f * dx
            acc[j, 1] += f * dy
        for g in range(n):
            pos[g, 0] += 1e-9 * acc[g, 0]
            pos[g, 1] += 1e-9 * acc[g, 1]
            total += acc[g, 0]
            acc[g, 0] = 0.0
            acc[g, 1] = 0.0
    return total


def reference_us(repeats: int = 5, passes: int = 2000) -> float:
    """The time of one `reference_kernel` pass [µs] (best of ``repeats``): 1728 points on a
    jittered lattice of unit spacing, each paired with its right and upper neighbours and
    one random near neighbour (~5200 pairs), as a grain layer's contact list."""
    rng = np.random.default_rng(0)
    side = 48
    n = side * 36
    grid = np.arange(n)
    pos = np.empty((n, 2))
    pos[:, 0] = grid % side + 0.1 * rng.random(n)
    pos[:, 1] = grid // side + 0.1 * rng.random(n)
    right = np.where(grid % side < side - 1, grid + 1, grid - side + 1)
    up = (grid + side) % n
    near = (grid + rng.integers(1, 3 * side, n)) % n
    pi = np.concatenate([grid, grid, grid]).astype(np.int64)
    pj = np.concatenate([right, up, near]).astype(np.int64)
    order = np.argsort(pi, kind="stable")
    pi, pj = pi[order], pj[order]
    acc = np.zeros((n, 2))
    reference_kernel(1, pos, acc, pi, pj)
    return 1e6 * _best(lambda: reference_kernel(passes, pos, acc, pi, pj), repeats) / passes


def _best(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def _fluid_phase(model: Model, dt: float, calls: int, repeats: int) -> float:
    """One `fluid_step` [s] of ``model``'s fluid on its grains as they are: the fluid's arrays
    copied, the grains alternately where they are and one grain step later (so every call
    solves a real porosity change), called ``calls`` times from a compiled loop; best of
    ``repeats``. The model is left as it was."""
    from .fluid import layout as K
    from .fluid.bench import fluid_step_loop
    from .state import W_Y_BOTTOM, W_Y_TOP

    snap = model.get_state()
    pos_a = model.state.position.copy()
    yt_a = float(model.wall[W_Y_TOP])
    model.advance(1, dt)
    pos_b = model.state.position.copy()
    yt_b = float(model.wall[W_Y_TOP])
    model.set_state(snap)
    arrays = model.fluid.field.arrays(model.box.thickness)
    fl = K.FluidArrays(*(a.copy() if isinstance(a, np.ndarray) else a for a in arrays))
    s = model.state
    args = (fl, pos_a, pos_b, s.velocity.copy(), s.radius, s.volume, s.n_free,
            s.n_bottom, float(model.box.length), float(model.wall[W_Y_BOTTOM]),
            yt_a, yt_b, dt, np.zeros_like(pos_a))  # fmt: skip
    fluid_step_loop(2, *args)
    return _best(lambda: fluid_step_loop(calls, *args), repeats) / calls


def reference_model(
    parallel: bool = False, fluid=None, rows: int = 70, normal_stress: float = 24e6
) -> Model:
    """The bench layer (cached packing), ready to shear."""
    contact = HertzMindlin()
    walls = ShearWalls(normal_stress, 0.76)
    state, box, _ = prepare_layer(24, rows, 1e-3, walls, contact, seed=1, friction=0.1)
    return Model(state, box, contact, walls, fluid=fluid, parallel=parallel)


def run_bench(
    steps: int = 20000, warmup: int = 20000, repeats: int = 5, coupled: bool = True, rows: int = 70
) -> dict:
    """Measure; returns the JSON-able result (see module docstring)."""
    samples = [reference_us(repeats)]  # the yardstick, sampled through the bench
    base = reference_model(rows=rows)
    dt = base.stable_dt()
    base.advance(warmup, dt)
    snap = base.get_state()
    n = base.state.n

    def timed(model: Model) -> float:
        model.set_state(snap)
        model.advance(10, dt)
        model.set_state(snap)
        return _best(lambda: model.advance(steps, dt), repeats)

    serial = timed(base)
    builds0 = base.pairs.builds
    base.set_state(snap)
    base.advance(steps, dt)
    rebuilds = base.pairs.builds - builds0
    # (all serial timings first: after a parallel region the idle OpenMP threads spin,
    # which can slow a serial thread on the other core)
    # phases (serial kernels, same state)
    base.set_state(snap)
    s, p = base.state, base.pairs
    k = max(steps // 4, 100)
    force = np.zeros_like(base.force)
    args = (
        s.position.copy(),
        s.velocity.copy(),
        s.omega.copy(),
        p.pair_i,
        p.pair_j,
        p.spring.copy(),
        p.pconst,
        p.m,
        base.rp,
        base.ip,
        dt,
        force,
    )
    _time_forces(1, *args)
    t_forces = _best(lambda: _time_forces(k, *args), repeats) / k
    wall = base.wall.copy()
    wargs = (
        s.position.copy(),
        s.velocity.copy(),
        s.omega.copy(),
        base.disp.copy(),
        np.zeros_like(base.force),
        base.rp,
        base.ip,
        wall,
        dt,
    )
    _time_walls(1, *wargs)
    t_walls = _best(lambda: _time_walls(k, *wargs), repeats) / k
    # (at rest, top wall held: the same arithmetic, and nothing drifts while it is timed)
    ip_fixed = base.ip.copy()
    ip_fixed[I_TOP_MODE] = 1
    iargs = (
        s.position.copy(),
        np.zeros_like(s.velocity),
        s.omega.copy(),
        s.inv_mass,
        s.inv_inertia,
        np.zeros_like(base.force),
        base.ext,
        np.zeros_like(base.disp),
        base.rp,
        ip_fixed,
        base.wall.copy(),
        dt,
    )
    _time_integrate(1, *iargs)
    t_integ = _best(lambda: _time_integrate(k, *iargs), repeats) / k
    t_build = _best(base._rebuild, repeats) * rebuilds / steps
    t_out = _best(base.diagnostics, repeats) / max(1, round(1e-4 / dt))
    t_step = serial / steps
    samples.append(reference_us(repeats))
    phases = {
        "neighbours": t_build,
        "forces": t_forces,
        "integration": t_integ,
        "walls": t_walls,
        "output": t_out,
    }
    wet = t_wet = None
    if coupled:
        from .fluid.pore_fluid import PoreFluid

        def wet_model(fluid, parallel=False):
            # the dry warm-up state with this fluid's own state (its sub-steps chosen)
            model = reference_model(fluid=fluid, rows=rows, parallel=parallel)
            state = dict(snap)
            model.advance(10, dt)
            state.update({k2: v for k2, v in model.get_state().items() if k2.startswith("fluid_")})
            model.set_state(state)
            model.advance(10, dt)
            model.set_state(state)
            return model

        wet = wet_model(PoreFluid())
        t_wet = _best(lambda: wet.advance(steps, dt), repeats)
        substeps = wet.fluid.substeps
        t_fluid = _fluid_phase(wet, dt, k, repeats)
        auto = wet_model(PoreFluid(substeps=0))
        t_auto = _best(lambda: auto.advance(steps, dt), repeats)
        adjoint = wet_model(PoreFluid(grain_force="adjoint"))
        t_adjoint = _best(lambda: adjoint.advance(steps, dt), repeats)
        samples.append(reference_us(repeats))
    par = reference_model(parallel=True, rows=rows)
    t_par = timed(par)
    result = {
        "rows": rows,
        "grains": int(n),
        "free_grains": int(s.n_free),
        "dt": dt,
        "steps": steps,
        "normal_stress": base.walls.normal_stress,
        "shear_velocity": base.walls.shear_velocity,
        "grain_steps_per_s": n * steps / serial,
        "grain_steps_per_s_parallel": n * steps / t_par,
        "parallel_speedup": serial / t_par,
        "threads": _threads(),
        "rebuild_interval_steps": steps / max(rebuilds, 1),
        "step_us": 1e6 * t_step,
    }
    if coupled:
        from .fluid.pore_fluid import PoreFluid

        result["coupled_grain_steps_per_s"] = n * steps / t_wet
        result["coupled_over_dry"] = t_wet / serial
        result["coupled_substeps"] = int(substeps)
        result["coupled_auto_grain_steps_per_s"] = n * steps / t_auto
        result["coupled_auto_over_dry"] = t_auto / serial
        result["coupled_auto_substeps"] = int(auto.fluid.substeps)
        result["coupled_adjoint_grain_steps_per_s"] = n * steps / t_adjoint
        result["coupled_adjoint_over_dry"] = t_adjoint / serial
        phases["fluid"] = t_fluid
        wet_par = wet_model(PoreFluid(), parallel=True)
        t_wet_par = _best(lambda: wet_par.advance(steps, dt), repeats)
        result["coupled_grain_steps_per_s_parallel"] = n * steps / t_wet_par
        result["coupled_over_dry_parallel"] = t_wet_par / t_par
    from .provenance import collect

    result["provenance"] = collect(parallel=None)
    samples.append(reference_us(repeats))
    result["reference_us"] = min(samples)
    result["reference_us_samples"] = samples
    result["reference_version"] = REFERENCE_VERSION
    total = sum(phases.values())
    result["phases"] = {name: v / total for name, v in phases.items()}
    result["phase_us"] = {name: 1e6 * v for name, v in phases.items()}
    return result


def _threads() -> int:
    import numba

    return int(numba.get_num_threads())


def format_bench(r: dict) -> str:
    lines = [
        f"reference layer: {r['free_grains']} free grains ({r['grains']} with walls), "
        f"sigma_n = {r['normal_stress']:.3g} Pa, V_sh = {r['shear_velocity']} m/s, "
        f"dt = {r['dt']:.3e} s, {r['steps']} steps",
        f"  serial (1 core)      {r['grain_steps_per_s']:.3e} grain-steps/s "
        f"({r['step_us']:.1f} us/step)",
        f"  parallel ({r['threads']} threads) {r['grain_steps_per_s_parallel']:.3e} grain-steps/s "
        f"(x{r['parallel_speedup']:.2f})",
    ]
    if "coupled_grain_steps_per_s" in r:
        lines.append(
            f"  coupled (serial)     {r['coupled_grain_steps_per_s']:.3e} grain-steps/s "
            f"(coupled/dry step cost x{r['coupled_over_dry']:.2f}; fluid solved every "
            f"{r['coupled_substeps']} step(s), the default)"
        )
        lines.append(
            f"  coupled, sub-stepped {r['coupled_auto_grain_steps_per_s']:.3e} "
            f"grain-steps/s (coupled/dry step cost x{r['coupled_auto_over_dry']:.2f}; "
            f"substeps = 0: every {r['coupled_auto_substeps']} steps, an option)"
        )
    if "coupled_adjoint_grain_steps_per_s" in r:
        lines.append(
            f"  coupled, adjoint     {r['coupled_adjoint_grain_steps_per_s']:.3e} "
            f"grain-steps/s (coupled/dry step cost x{r['coupled_adjoint_over_dry']:.2f}; "
            "every step, fluid.grain_force = adjoint, an option)"
        )
    if "coupled_grain_steps_per_s_parallel" in r:
        lines.append(
            f"  coupled ({r['threads']} threads) {r['coupled_grain_steps_per_s_parallel']:.3e} "
            f"grain-steps/s (coupled/dry step cost x{r['coupled_over_dry_parallel']:.2f})"
        )
    lines.append("  share of time per phase:")
    for name, share in r["phases"].items():
        lines.append(f"    {name:<12} {100 * share:5.1f} %  ({r['phase_us'][name]:.2f} us/step)")
    return "\n".join(lines)


def compare(result: dict, baseline: dict) -> tuple[str, bool]:
    """The change of each phase (and of the whole serial step, dry and coupled) from
    ``baseline`` to ``result``, both normalised by their own ``reference_us``; returns the
    report and whether every judged phase is within `SLOWER_LIMIT`."""
    for name, r in (("result", result), ("baseline", baseline)):
        if "reference_us" not in r or "phase_us" not in r:
            raise ValueError(
                f"the {name} has no reference_us/phase_us: it is not the --json output of a "
                "poregrain bench with --compare support (regenerate the baseline)"
            )
    if baseline.get("reference_version") != result.get("reference_version"):
        raise ValueError(
            f"baseline reference_version {baseline.get('reference_version')} != "
            f"{result.get('reference_version')}: the yardstick changed, regenerate the baseline"
        )
    scale_now = result["reference_us"]
    scale_base = baseline["reference_us"]
    rows = [(k, baseline["phase_us"][k], result["phase_us"][k]) for k in baseline["phase_us"]
            if k in result["phase_us"]]  # fmt: skip
    rows.append(("step (dry)", baseline["step_us"], result["step_us"]))
    if "coupled_over_dry" in baseline and "coupled_over_dry" in result:
        rows.append(
            (
                "step (coupled)",
                baseline["step_us"] * baseline["coupled_over_dry"],
                result["step_us"] * result["coupled_over_dry"],
            )
        )
    lines = [
        f"reference kernel: {scale_now:.1f} us here, {scale_base:.1f} us in the baseline "
        f"(times below in reference units; limit +{100 * SLOWER_LIMIT:.0f} %)",
        f"  {'phase':<15} {'baseline':>9} {'now':>9} {'change':>8}",
    ]
    ok = True
    for name, base_us, now_us in rows:
        b = base_us / scale_base
        n = now_us / scale_now
        change = n / b - 1.0 if b > 0 else 0.0
        judged = base_us >= MIN_SHARE * baseline["step_us"] or name.startswith("step")
        verdict = "" if judged else "  (not judged: < 2 % of the step)"
        if judged and change > SLOWER_LIMIT:
            verdict = "  SLOWER"
            ok = False
        lines.append(f"  {name:<15} {b:9.4f} {n:9.4f} {100 * change:+7.1f} %{verdict}")
    lines.append("within the limit" if ok else "a phase is slower than the limit")
    return "\n".join(lines), ok


def main_json(r: dict) -> str:
    return json.dumps(r, indent=2)


__all__ = ["compare", "format_bench", "reference_model", "reference_us", "replace", "run_bench"]
