"""Exact coupled tests, for both fluid forces on the grains (``fluid.grain_force``): each
against a closed-form expectation (derivations in docs/physics.md, "Exact coupled tests";
the measurements are `poregrain.validation.exact_coupling`; the table there is made by
``python studies/exact/table.py``)."""

from __future__ import annotations

import doctest

import pytest

import poregrain as pg
from poregrain.validation import exact_coupling as ex

SIGMA = 2.4e6
FORCES = ["central", "adjoint"]


@pytest.fixture(scope="module")
def layer():
    """The 12×12 layer compacted at 2.4 MPa (cached; shared with the energy-audit tests)."""
    return pg.prepare_layer(12, 12, walls=pg.ShearWalls(SIGMA), seed=3)


@pytest.mark.parametrize("grain_force", FORCES)
def test_undrained_load_sharing_is_skempton_b(layer, grain_force):
    """A step Δσ_n = 0.02 σ_n on the layer with both walls undrained (k_c = 4.6e-10 m²: the
    pressure is uniform within a step) against the same step dry.

    Derivation. The walls are impermeable pistons and the grains incompressible, so the
    fluid's mass in the layer is fixed and its pore volume changes with the layer's volume
    V: β Φ V ΔP = −ΔV = V Δε. Summed over the nodes, Eq. 15's forcing is exactly this:
    Σ_n β Φ_n V_n ΔP_n = −Δt Σ_n V_n ∇·u_s = −Δt L_x h (v_top − v_bottom) (the staggered
    divergence telescopes to the walls), so Φ is the storage porosity Σ Φ_n V_n / Σ V_n (the
    grid's control-volume mean, the diagnostic ``grid_porosity``). The load is shared by the
    skeleton, whose stress grows by M Δε (M the constrained modulus, measured dry on the
    same layer wall to wall), and the fluid on the pistons: Δσ_n = M Δε + ΔP. Hence
    ΔP/Δσ_n = 1/(1 + Φ β M) and Δε = Δσ_n/(M + 1/(Φβ)). Tolerance 3 % on each (measured:
    −0.03 % on both, both forces; M = 1.60 GPa, Φ = 0.1759, 1/(Φβ) = 12.6 GPa, B = 0.887).
    """
    r = ex.undrained_step(layer, SIGMA, grain_force)
    assert 1.0e9 < r["modulus_dry"] < 3.0e9  # a Hertz packing at 2.4 MPa (measured 1.60 GPa)
    assert r["B"] == pytest.approx(r["B_expected"], rel=0.03)
    assert r["strain"] == pytest.approx(r["strain_expected"], rel=0.03)


@pytest.fixture(scope="module")
def oscillation(layer):
    """The oscillation measurement per force (the central run is scaled by the adjoint
    run's oscillation energy: the two start from the same state and load)."""
    adjoint = ex.oscillation_energy(layer, SIGMA, "adjoint")
    central = ex.oscillation_energy(layer, SIGMA, "central", scale=adjoint["e_osc"])
    return {"adjoint": adjoint, "central": central}


CENTRAL_ENERGY = (
    "the central force is not the transpose of the ∇·u_s forcing: in the locally undrained "
    "layer the grid-scale pressure it does not feel grows, and with it the grains' kinetic "
    "energy (measured: |E − E_0| up to 5.1e5 E_osc within the 4000 steps, 5.5e5 at half the "
    "time step; the kinetic energy grows about 3.4-fold every 300 steps after step ~900)"
)


@pytest.mark.parametrize(
    "grain_force",
    [pytest.param("central", marks=pytest.mark.xfail(strict=True, reason=CENTRAL_ENERGY)),
     "adjoint"],
)  # fmt: skip
def test_undamped_undrained_oscillation_conserves_energy(oscillation, grain_force):
    """An undamped, frictionless, locally undrained layer (both walls undrained, no Darcy
    flow: k_c = 1e-25 m²) set oscillating by a load step of 0.1 σ_n keeps

        E = K + K_wall + U_contacts + Σ ½ β Φ_n P_n² V_n + σ_n L_x h y_top

    within 1 % of its oscillation energy E_osc = ½ Δσ_n L_x h (y_0 − ȳ) over ≥ 20 periods
    (4000 steps). Derivation: with no damping, friction or flow, the only forces are the
    contacts' (potential U), the load's (potential σ_n L_x h y_top) and the fluid's; a fluid
    force that is the transpose of the forcing −(1/βΦ)∇·u_s derives from the stored energy
    ½βΦP²V, so E is a constant of the continuous dynamics; the symplectic Euler step keeps
    it with the kinetic terms as ½ m v_n·v_{n+1} (`oscillation_energy`) up to O(Δt²). The
    adjoint force is that transpose (tests/fluid/test_adjoint_force.py); the central one is
    not, so it is expected to fail (xfail, strict).

    The energy audit's coupling residual, stripped of the two O(Δt) convention terms it
    carries (the fluid's work on the grains at the mean of the velocities before and after
    the kick, the walls' fluid force after the solve; summed step by step), is below 1 % of
    the peak p dV work. Measured (adjoint): drift 9e-4 E_osc, 24.5 periods, the audit's raw
    residual −4.48 × the peak p dV work, equal to the convention terms to 6e-7 (halving Δt
    halves both drift and raw residual: first order, the audit's conventions)."""
    r = oscillation[grain_force]
    assert r["failed_at"] is None
    assert r["periods"] >= 20
    assert r["drift_max"] < 0.01
    assert abs(r["coupling_residual_own"]) < 0.01


@pytest.mark.parametrize("wavelength", [2, 3, 4, 6, 10, 20])
@pytest.mark.parametrize("grain_force", FORCES)
def test_grid_scale_force_against_the_continuum(wavelength, grain_force):
    """A prescribed compaction u_x = U sin(κx) of λ grid cells on a square lattice (two
    grains per cell and direction, the default 2 d grid): the force on the grains over the
    continuum's −V ∂P/∂x/(1−Φ) of the same compaction.

    Expected (`transfer_theory`, z = π/λ, S = sin z/z): the deposit onto the faces and the
    gather back to the grains each filter a mode by S² (bilinear hats), a face difference by
    S, the nodes' central difference by S cos z: the adjoint force is S⁶ of the continuum,
    the central force S⁶ cos z (zero at λ = 2, where the adjoint gets S⁴·8/π²: the faces
    sample the Nyquist mode at its extremes). The theory takes the stencils' sums as
    integrals; two grains per cell sample each hat, and the first alias of a stage is
    (z/(z + 2π))² of it (4 % at λ = 2, 2 % at λ = 3, < 1 % beyond): tolerance 10 % at
    λ = 2, 5 % beyond (measured: −5.4 %, −2.3 %, −1.3 %, −0.6 %, −0.2 %, −0.05 %, the same
    for both forces: the pressure stage and the gather). At λ = 20 both are within 5 % of the
    continuum (measured 0.963 central, 0.975 adjoint)."""
    r = ex.grid_transfer(wavelength, grain_force)
    theory = r["theory"][grain_force]
    if theory == 0.0:
        assert abs(r["ratio"]) < 1e-3
    else:
        assert r["ratio"] == pytest.approx(theory, rel=0.10 if wavelength == 2 else 0.05)
    assert r["pressure"] == pytest.approx(r["theory"]["pressure"], rel=0.05)
    if wavelength == 20:
        assert r["ratio"] == pytest.approx(1.0, abs=0.05)


def test_transfer_theory_examples():
    assert doctest.testmod(ex, verbose=False).failed == 0


@pytest.fixture(scope="module")
def modulus(layer):
    """The layer's dry constrained modulus for a 0.02 σ_n step [Pa] (measured 1.61 GPa)."""
    return ex.dry_modulus(layer, SIGMA)


@pytest.mark.parametrize("grain_force", FORCES)
def test_effective_stress_wall_to_wall_follows_the_wall_force_balance(layer, modulus,
                                                                       grain_force):  # fmt: skip
    """The effective-stress coefficient measured as the paper measures it, wall to wall: a
    load step Δσ_n = 0.04 σ_n with P = 0.02 σ_n held inside (the validation's experiment).

    With undrained walls the fluid pushes the walls themselves (P L_x h each, no force on
    the grains): α = 1 within 2 %. With drained walls, the validation's (P_b = 0), the
    outward push lands on grains within the first grid cells and on the walls only in part
    (the adjoint force's mirror share); α is then the force balance of
    `held_pressure_alpha`, α = [F_top H + Σ_i F_i (y_i − y_b)]/(P A H) (derivation there),
    within 2 %. Measured on this layer (H = 12.6 mm): undrained α = 1.003 (both forces);
    drained central α = 0.762 against 0.768 (fluid on the walls 0, on the grains 1.026 and
    1.011 P A, centroids 1.6 mm from the wall lines), adjoint 0.832 against 0.831 (walls
    0.27 and 0.28 P A, grains 0.73 and 0.72 P A, centroids 1.5 mm). The deficit expected
    from the centroids, 1 − (δ_b + δ_t)/H ≈ 0.75 (central; the adjoint force puts a quarter
    of the push on the walls), is what the check α < 0.9 asserts."""
    undrained = ex.held_pressure_alpha(layer, SIGMA, modulus, grain_force, "undrained")
    assert undrained["wall_top"] == pytest.approx(1.0, rel=1e-9)
    assert undrained["alpha"] == pytest.approx(1.0, abs=0.02)
    drained = ex.held_pressure_alpha(layer, SIGMA, modulus, grain_force, "drained")
    assert drained["alpha"] == pytest.approx(drained["alpha_forces"], abs=0.02)
    # the deficit is where the fluid's push lands: not (all) on the walls
    assert drained["alpha"] < 0.9
    outward = drained["wall_top"] + drained["grains_top"]
    assert outward == pytest.approx(1.0, abs=0.05)  # the fluid's total push is about P A
