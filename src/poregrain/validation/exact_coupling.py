"""Exact coupled tests of the grain–fluid coupling (docs/physics.md, "Exact coupled tests").

Three measurements with a closed-form expectation, for either fluid force on the grains
(``fluid.grain_force``: ``"central"``, Eq. 8 on node gradients, or ``"adjoint"``):

* `undrained_step` — undrained load sharing (Skempton's B, oedometric): a small step Δσ_n
  on a layer with both walls undrained, against the same step on the same layer dry.
* `oscillation_energy` — an undamped, frictionless, locally undrained layer set oscillating
  by a load step: kinetic + contact elastic + fluid storage + the load's potential.
* `grid_transfer` — a prescribed sinusoidal compaction along x of a given wavelength in grid
  cells: the force the grains get against the continuum −V ∂P/∂x/(1−Φ) of the same
  compaction.

`undrained_step` and `oscillation_energy` take a prepared layer ``(state, box, report)``
(`poregrain.prepare_layer`); `grid_transfer` builds its own square lattice.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from ..errors import InstabilityError
from ..fluid import PoreFluid, Undrained
from ..fluid.field import FluidField
from ..grains.hertz_mindlin import HertzMindlin
from ..model import Model
from ..state import W_FLUID_TOP, W_V_TOP, W_Y_BOTTOM, W_Y_TOP
from ..walls.shear_walls import ShearWalls
from .effective_stress import force_balance

#: k_c [m²] of the "locally undrained" layer: no Darcy flow within a run (at Φ = 0.2 the
#: diffusivity k/(βηΦ) is 5e-12 m²/s, D Δt/dx² ≈ 1e-25 per step on a 2 mm grid)
NO_FLOW_PREFACTOR = 1e-25


def _height(model: Model) -> float:
    return float(model.wall[W_Y_TOP] - model.wall[W_Y_BOTTOM])


def _settled_mean(model: Model, dt: float, steps: int, chunk: int, what) -> float:
    """Advance ``steps`` in chunks; the mean of ``what(model)`` over the last half."""
    values = []
    for _ in range(steps // chunk):
        model.advance(chunk, dt)
        values.append(what(model))
    return float(np.mean(values[len(values) // 2 :]))


def undrained_step(
    layer,
    normal_stress: float,
    grain_force: str = "central",
    step: float = 0.02,
    settle: int = 5000,
    steps: int = 20000,
    chunk: int = 500,
    permeability_prefactor: float = 4.6e-10,
    contact: HertzMindlin | None = None,
) -> dict[str, Any]:
    """Undrained load sharing: a load step ``step``·σ_n0 on the layer, dry and undrained.

    The layer (``(state, box, report)`` of `poregrain.prepare_layer`, compacted at σ_n0 =
    ``normal_stress`` [Pa]) starts from its preparation's contact springs (at rest),
    settles ``settle`` steps under σ_n0, then takes the step and ``steps`` more; heights
    and the mean pore pressure are averaged over the second half of those (``chunk``
    samples). Dry: M = Δσ_n/Δε, the constrained modulus wall to wall. Undrained (both walls
    undrained, ``permeability_prefactor`` k_c [m²]): Δε and ΔP̄ (the control-volume mean of
    the grid, `CoupledFluid.diagnostics`), against

        ΔP/Δσ_n = 1/(1 + Φβ M),   Δε = Δσ_n/(M + 1/(Φβ)),

    with Φ the fluid's storage porosity Σ_n Φ_n V_n / Σ_n V_n (the grid's control-volume
    mean, wall rows' half cells and the walls' inner half grains included: the diagnostic
    ``grid_porosity``) at the step.

    Returns a dict of the measured and expected values (SI units).
    """
    state, box, _ = layer
    sigma = float(normal_stress)
    contact = contact or HertzMindlin()
    d_sigma = step * sigma

    def run(fluid):
        model = Model(state.copy(), box, contact, ShearWalls(sigma, 0.0), fluid=fluid,
                      contact_history=True)  # fmt: skip
        dt = model.stable_dt(0.1, stress=sigma + d_sigma)
        h0 = _settled_mean(model, dt, settle, chunk, _height)
        p0 = model.fluid.diagnostics()["pressure_mean"] if fluid else 0.0
        phi = model.fluid.diagnostics()["grid_porosity"] if fluid else float("nan")
        model.set_walls(ShearWalls(sigma + d_sigma, 0.0))
        if fluid is None:
            h1 = _settled_mean(model, dt, steps, chunk, _height)
            return -(h1 - h0) / h0, 0.0, phi
        samples = []
        for _ in range(steps // chunk):
            model.advance(chunk, dt)
            samples.append((_height(model), model.fluid.diagnostics()["pressure_mean"]))
        late = np.array(samples[len(samples) // 2 :])
        return -(late[:, 0].mean() - h0) / h0, float(late[:, 1].mean()) - p0, phi

    strain_dry, _, _ = run(None)
    modulus = d_sigma / strain_dry
    fluid = PoreFluid(bottom=Undrained(), top=Undrained(), grain_force=grain_force,
                      permeability_prefactor=permeability_prefactor)  # fmt: skip
    strain, d_p, phi = run(fluid)
    beta = fluid.compressibility
    b_expected = 1.0 / (1.0 + phi * beta * modulus)
    strain_expected = d_sigma / (modulus + 1.0 / (phi * beta))
    return {
        "grain_force": grain_force,
        "normal_stress": sigma,
        "step": d_sigma,
        "modulus_dry": modulus,
        "strain_dry": strain_dry,
        "storage_porosity": phi,
        "fluid_modulus": 1.0 / (phi * beta),
        "B": d_p / d_sigma,
        "B_expected": b_expected,
        "strain": strain,
        "strain_expected": strain_expected,
    }


def oscillation_energy(
    layer,
    normal_stress: float,
    grain_force: str = "adjoint",
    step: float = 0.1,
    steps: int = 4000,
    every: int = 10,
    settle: int = 30000,
    permeability_prefactor: float = NO_FLOW_PREFACTOR,
    safety: float = 0.1,
    scale: float | None = None,
) -> dict[str, Any]:
    """Energy of an undamped, frictionless, undrained layer set oscillating.

    The layer (compacted at σ_n0 = ``normal_stress`` [Pa]) is first settled dry and
    frictionless under σ_n0 (with the default damping,
    ``settle`` steps: a packing compacted with friction rearranges when friction is
    removed); then both walls are made undrained, damping and friction are set to zero, and
    the load steps to (1 + ``step``)·σ_n0 at t = 0: the layer oscillates about its new
    height. Every ``every`` steps the energy

        E = K + K_wall + U_contacts + Σ_n ½ β Φ_n P_n² V_n + σ_n L_x h y_top

    is taken. The kinetic terms are ½ m v_n·v_{n+1} (the grains' and the top wall's): for
    the symplectic Euler step the model uses, that product with the potential at x_n is the
    discrete energy the scheme keeps (exactly for a harmonic oscillator), while ½ m v_n²
    swings by ≈ ωΔt/2 of the energy each period. The scale is the oscillation's energy about
    the new equilibrium, E_osc = ½ Δσ_n L_x h (y_0 − ȳ) (ȳ the mean top-wall height; for a
    linear system stepped by a force ΔF from rest, ½ k δ² = ½ ΔF δ), or ``scale`` [J] if
    given (a run that goes unstable has no mean height to speak of).

    The energy audit runs alongside. Its coupling residual compares the forcing's p dV work
    (at the pressure before the solve and the velocities after the kick) with the fluid's
    work on the grains (its force times the mean of the velocities before and after the
    kick) and on the walls (their fluid force after the solve): conventions that differ at
    O(Δt) per step. The two differences, −½ Σ F·(v_{n+1} − v_n) Δt on the grains and
    Σ (F_wall,n+1 − F_wall,n) v_wall Δt on the top wall, are summed here step by step, and
    the residual without them is the coupling's own.

    Returns a dict: ``drift`` (E at the end − E_0)/E_osc, ``drift_max`` (the largest
    |E − E_0|/E_osc), ``periods`` (half the crossings of the mean height), ``e_osc`` [J],
    ``coupling_residual`` (the audit's, over the peak p dV work), ``convention`` (the two
    convention terms, same scale), ``coupling_residual_own`` (the difference), ``darcy``
    (Darcy dissipation over E_osc), ``failed_at`` (the step of an `InstabilityError`, or
    None; the numbers are then those up to the last sample).
    """
    state, box, _ = layer
    sigma = float(normal_stress)
    settle_model = Model(state.copy(), box, HertzMindlin(friction=0.0), ShearWalls(sigma, 0.0))
    settle_model.advance(settle, settle_model.stable_dt())
    settled_box = replace(box, y_top=float(settle_model.wall[W_Y_TOP]))
    fluid = PoreFluid(bottom=Undrained(), top=Undrained(), grain_force=grain_force,
                      permeability_prefactor=permeability_prefactor)  # fmt: skip
    load = (1.0 + step) * sigma
    model = Model(settle_model.state.copy(), settled_box, HertzMindlin(friction=0.0, damping=0.0),
                  ShearWalls(load, 0.0), fluid=fluid, energy_audit=True)  # fmt: skip
    dt = model.stable_dt(safety, stress=load)
    s = model.state
    nf = s.n_free
    area = model.box.area
    h = model.box.thickness
    wall_mass = model.top_wall_mass
    energy, height, forcing = [], [], []
    grains_term = 0.0
    wall_term = 0.0
    failed_at = None

    def one_step():
        nonlocal grains_term, wall_term
        force = model.ext[:nf].copy()
        f_wall = model.wall[W_FLUID_TOP]
        v0 = s.velocity[:nf].copy()
        model.advance(1, dt)
        grains_term += -0.5 * float((force * (s.velocity[:nf] - v0)).sum()) * dt
        wall_term += (model.wall[W_FLUID_TOP] - f_wall) * model.wall[W_V_TOP] * dt
        return v0

    try:
        for _ in range(steps // every):
            u = model.elastic_energy()
            e_fluid = model.fluid.field.stored_energy(h)
            y = float(model.wall[W_Y_TOP])
            v_wall = model.wall[W_V_TOP]
            terms = model.energy_terms()
            v0 = one_step()
            k = 0.5 * float((s.mass[:nf] * (v0 * s.velocity[:nf]).sum(axis=1)).sum())
            k_wall = 0.5 * wall_mass * v_wall * model.wall[W_V_TOP]
            energy.append(k + k_wall + u + e_fluid + load * area * y)
            height.append(y)
            forcing.append(terms["work_fluid_forcing"])
            for _ in range(every - 1):
                one_step()
    except InstabilityError as error:
        failed_at = error.step if error.step is not None else model.steps
    terms = model.energy_terms()
    energy = np.array(energy)
    height = np.array(height)
    mean = height.mean()
    e_osc = 0.5 * (load - sigma) * area * (height[0] - mean) if scale is None else scale
    crossings = int(np.count_nonzero(np.diff(np.sign(height - mean)) != 0))
    peak = max(max(forcing), terms["work_fluid_forcing"])
    residual = terms["energy_coupling_residual"] if failed_at is None else float("nan")
    convention = grains_term + wall_term
    return {
        "grain_force": grain_force,
        "dt": dt,
        "steps": model.steps,
        "failed_at": failed_at,
        "periods": crossings / 2,
        "e_osc": e_osc,
        "drift": float((energy[-1] - energy[0]) / e_osc),
        "drift_max": float(np.abs(energy - energy[0]).max() / e_osc),
        "coupling_residual": residual / peak,
        "convention": convention / peak,
        "coupling_residual_own": (residual - convention) / peak,
        "peak_forcing": peak,
        "darcy": terms["dissipation_darcy"] / e_osc,
    }


def transfer_theory(wavelength: float) -> dict[str, float]:
    """Ratios of the grid's response to the continuum for a sinusoid of ``wavelength`` grid
    cells, in the limit of many grains per cell (docs/physics.md, "Exact coupled tests").

    With z = π/λ and S = sin z / z: the velocity deposit onto the faces and the gather back
    to the grains each multiply a mode by S² (a hat function of width 2 dx), each face
    difference by S; the central difference on the nodes by sin(2z)/(2z) = S cos z. So the
    node pressure is S³ of the continuum's, the adjoint force S⁶ and the central force
    S⁶ cos z of the continuum force. At λ = 2 (the Nyquist wavelength) the face differences
    sample the mode at its extremes (u_x = U sin κx vanishes on the nodes) and their
    interpolant is a triangle wave, whose fundamental is 8/π² of its amplitude instead of
    S² = 4/π²: the adjoint force is then S⁴·8/π²; the central difference of a Nyquist mode
    is zero.

    >>> {k: round(v, 4) for k, v in transfer_theory(2).items()}
    {'pressure': 0.258, 'adjoint': 0.1331, 'central': 0.0}
    """
    z = math.pi / wavelength
    s = math.sin(z) / z
    gather = s**2
    if wavelength == 2:  # Nyquist: the faces sample the mode at its extremes
        gather = 8.0 / math.pi**2
    return {"pressure": s**3, "adjoint": s**4 * gather, "central": s**6 * math.cos(z) + 0.0}


def grid_transfer(
    wavelength: int,
    grain_force: str,
    columns: int = 60,
    rows: int = 16,
    diameter: float = 1e-3,
    shift: float = 0.25,
) -> dict[str, Any]:
    """The force of a prescribed sinusoidal compaction against the continuum's.

    A square lattice of touching grains (spacing d = ``diameter``, radius d/2, porosity
    Φ = 1 − π/4), 2·``columns`` per row at x = (k + ``shift``) d and ``rows`` − 1 rows,
    between two walls of half grains; the fluid grid has ``columns`` cells of 2 d along x,
    spacing 2 d along y. The grains move with u_x = U sin(κx), κ = 2π/(λ dx) (λ =
    ``wavelength`` cells, a divisor of ``columns``), the walls stand still; one fluid solve of
    Δt without Darcy flow gives P = −Δt ∇·u_s/(βΦ) on the nodes and the force on each grain
    (prescribed motion: nothing acts back). The continuum: P_c = −Δt U κ cos(κx)/(βΦ), force
    F_c = −V ∂P_c/∂x/(1−Φ). Measured on the grains whose stencils stay clear of the
    wall rows, which the walls' grains (at rest) also reach (y in [2 dy, H − 2 dy]: the
    central y difference on row 1 reaches row 0): ``ratio`` = Σ F·F_c/Σ |F_c|² (1 = the
    continuum's amplitude), ``error`` = √(Σ |F − F_c|²/Σ |F_c|²), and ``pressure`` the node
    pressure's amplitude over the continuum's (rows 2 … ny − 3).
    """
    if columns % wavelength:
        raise ValueError(f"wavelength {wavelength} cells must divide columns = {columns}")
    a = float(diameter)
    mx = 2 * columns
    radius = 0.5 * a
    xs = (np.arange(mx) + shift) * a
    ys = np.arange(1, rows) * a
    fx, fy = np.meshgrid(xs, ys)
    height = rows * a
    pos = np.vstack([np.column_stack([fx.ravel(), fy.ravel()]),
                     np.column_stack([xs, np.zeros(mx)]),
                     np.column_stack([xs, np.full(mx, height)])])  # fmt: skip
    pos = np.ascontiguousarray(pos)
    n_free = fx.size
    r = np.full(len(pos), radius)
    volume = 4.0 / 3.0 * np.pi * r**3
    thickness = float(volume[0] / (np.pi * radius**2))
    length = mx * a
    fluid = PoreFluid(bottom=Undrained(), top=Undrained(), grain_force=grain_force,
                      permeability_prefactor=NO_FLOW_PREFACTOR)  # fmt: skip
    field = FluidField(fluid, length, 0.0, height, a)
    if field.nx != columns:
        raise ValueError(f"grid has {field.nx} columns, expected {columns}")
    field.initialize(pos, r, n_free, mx, 0.0, height, thickness)
    dx = field.dx
    dy = field.dy()
    kappa = 2.0 * np.pi / (wavelength * dx)
    speed, dt = 1e-3, 1e-7
    vel = np.zeros_like(pos)
    vel[:n_free, 0] = speed * np.sin(kappa * pos[:n_free, 0])
    force, _, _ = field.step(pos, vel, r, volume, n_free, mx, 0.0, height, thickness, dt)
    phi = 1.0 - np.pi / 4.0
    beta = fluid.compressibility
    amp = dt * speed * kappa / (beta * phi)  # P_c = −amp cos(κx)
    x = pos[:n_free, 0]
    y = pos[:n_free, 1]
    f_c = -volume[:n_free] * amp * kappa * np.sin(kappa * x) / (1.0 - phi)
    inner = (y >= 2 * dy - 1e-12) & (y <= height - 2 * dy + 1e-12)
    fx_grid = force[:n_free, 0][inner]
    fy_grid = force[:n_free, 1][inner]
    fc = f_c[inner]
    norm = float((fc**2).sum())
    ratio = float((fx_grid * fc).sum()) / norm
    error = math.sqrt(float(((fx_grid - fc) ** 2).sum() + (fy_grid**2).sum()) / norm)
    P = field.pressure[2:-2]
    cos = -np.cos(kappa * field.grid_x())
    p_ratio = float((P * cos).sum()) / float((cos**2).sum() * P.shape[0]) / amp
    return {
        "wavelength": wavelength,
        "grain_force": grain_force,
        "ratio": ratio,
        "error": error,
        "pressure": p_ratio,
        "theory": transfer_theory(wavelength),
        "grains": int(inner.sum()),
    }


def dry_modulus(layer, normal_stress: float, step: float = 0.02, settle: int = 5000,
                steps: int = 20000, chunk: int = 500,
                contact: HertzMindlin | None = None) -> float:  # fmt: skip
    """The layer's constrained modulus M = Δσ_n/Δε [Pa], wall to wall, for a dry load step
    ``step``·σ_n0 (σ_n0 = ``normal_stress`` [Pa]; the preparation's springs, ``settle``
    steps before the step and ``steps`` after it, the heights averaged over the last half)."""
    state, box, _ = layer
    sigma = float(normal_stress)
    model = Model(state.copy(), box, contact or HertzMindlin(), ShearWalls(sigma, 0.0),
                  contact_history=True)  # fmt: skip
    dt = model.stable_dt(0.1, stress=sigma * (1.0 + 2.0 * step))
    h0 = _settled_mean(model, dt, settle, chunk, _height)
    model.set_walls(ShearWalls(sigma * (1.0 + step), 0.0))
    h1 = _settled_mean(model, dt, steps, chunk, _height)
    return step * sigma / (-(h1 - h0) / h0)


def held_pressure_alpha(layer, normal_stress: float, modulus: float, grain_force: str,
                        walls: str = "drained", step: float = 0.02, settle: int = 5000,
                        steps: int = 25000, chunk: int = 500,
                        contact: HertzMindlin | None = None) -> dict[str, Any]:  # fmt: skip
    """The effective-stress coefficient α wall to wall (the paper's measure, section 3) and
    the force balance that predicts it.

    One experiment of the effective-stress validation (`poregrain.validation.effective_stress`)
    on the layer: the load steps by Δσ_n = 2·``step``·σ_n0 and a uniform pore pressure
    P = ``step``·σ_n0 is held inside (Eq. 15 not solved), the walls ``"drained"`` (P_b = 0 on
    the wall rows, as in the validation) or ``"undrained"`` (impermeable pistons). With the
    dry modulus M (`dry_modulus`, same step size), the wall-to-wall strain gives
    α = (Δσ_n − M Δε)/P.

    Prediction from the forces (a uniform, linear skeleton): the compressive stress the
    contacts carry across height y balances what acts above it, σ(y) = Δσ_n − F_top/A −
    Σ_{y_i > y} F_i/A (F_top the fluid's force on the top wall, F_i on grain i, both along
    +y; A = L_x h), and the layer shortens by ∫σ dy/M. Equating with (Δσ_n − αP)H/M:

        α = [F_top H + Σ_i F_i (y_i − y_bottom)] / (P A H).

    When the fluid pushes the walls (F_top = P A, no force on grains) α = 1; when its
    outward push lands on grains at distances δ_b, δ_t from the wall lines, α = 1 −
    (δ_b + δ_t)/H: the grains between them and the walls still carry the full load.

    Returns α (``alpha``), its prediction (``alpha_forces``), the fluid's force on each wall
    and the outward force on the grains near each wall over P A, the force centroids'
    distances from the wall lines [m] and the layer height [m].
    """
    from ..fluid import Drained

    state, box, _ = layer
    sigma = float(normal_stress)
    pressure = step * sigma
    d_sigma = 2.0 * pressure
    bc = {"drained": Drained, "undrained": Undrained}[walls]
    fluid = PoreFluid(bottom=bc(), top=bc(), grain_force=grain_force)
    model = Model(state.copy(), box, contact or HertzMindlin(), ShearWalls(sigma, 0.0),
                  fluid=fluid, contact_history=True)  # fmt: skip
    dt = model.stable_dt(0.1, stress=sigma + 2.0 * d_sigma)
    h0 = _settled_mean(model, dt, settle, chunk, _height)
    model.set_walls(ShearWalls(sigma + d_sigma, 0.0))
    model.fluid.set_uniform_pressure(model, pressure, hold=True)
    h1 = _settled_mean(model, dt, steps, chunk, _height)
    strain = -(h1 - h0) / h0
    return {
        "grain_force": grain_force,
        "walls": walls,
        "pressure": pressure,
        "step": d_sigma,
        "modulus_dry": modulus,
        "strain": strain,
        "alpha": (d_sigma - modulus * strain) / pressure,
        **force_balance(model, pressure),
    }
