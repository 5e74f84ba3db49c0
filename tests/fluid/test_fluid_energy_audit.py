"""The fluid side of the energy audit (docs/physics.md, "Energy audit"): a pressure mode
relaxing through drained walls stores ½βΦP²V and dissipates it by Darcy flow, at the rate
of its diffusion; what the books miss is the backward-Euler step's own damping, first order
in Δt."""

import math

import numpy as np
import pytest
from fluid_lattice import make_lattice

from poregrain.fluid import FluidField, PoreFluid, Undrained


def relax(dt: float, t_end: float, uniform: bool = False, **kw):
    """The slowest drained mode P = A sin(π y/H) (or a uniform P) relaxing in a layer at
    rest for t_end [s]; returns (field, audit terms, stored energy at the start)."""
    lat = make_lattice()
    f = FluidField(PoreFluid(**kw), lat["Lx"], lat["y_bottom"], lat["y_top"], lat["a"])
    pos, vel, h = lat["pos"], lat["vel"], lat["thickness"]
    f.initialize(pos, lat["radius"], lat["n_free"], lat["n_bottom"])
    y = f.grid_y()
    f.pressure[:] = 1e6 if uniform else 1e6 * np.sin(np.pi * (y - y[0]) / (y[-1] - y[0]))[:, None]
    f.start_audit(h)
    e0 = f.stored_energy(h)
    force = np.zeros((len(pos), 2))
    for _ in range(round(t_end / dt)):
        f.step(pos, vel, lat["radius"], lat["volume"], lat["n_free"], lat["n_bottom"],
               lat["y_bottom"], lat["y_top"], h, dt, force, prescribed=True)  # fmt: skip
    return f, f.audit_terms(h), e0


def decay_time(f: FluidField) -> float:
    """τ of the mode's pressure, H²/(π² D) with D = k/(ηβΦ) at the lattice porosity."""
    phi = float(f.porosity[1:-1].mean())
    d = f.fluid.permeability(phi) / (f.fluid.viscosity * f.fluid.compressibility * phi)
    height = f.y_top - f.y_bottom
    return height**2 / (math.pi**2 * d)


def test_relaxing_mode_dissipates_its_stored_energy_at_the_diffusion_rate() -> None:
    f, _, _ = relax(1e-9, 1e-9)
    tau = decay_time(f)
    runs = [relax(tau / n, tau) for n in (50, 100, 200)]
    for _, terms, e0 in runs:
        assert terms["work_fluid_forcing"] == 0.0  # nothing moves
        assert terms["work_fluid_boundary"] == 0.0  # drained at P = 0
        assert terms["work_fluid_storage"] == pytest.approx(0.0, abs=1e-12 * e0)
        # energy ∝ P² decays at 2/τ (continuum; the 11-node grid's mode is within 2 %)
        assert terms["energy_fluid"] / e0 == pytest.approx(math.exp(-2.0), rel=0.05)
        assert terms["dissipation_darcy"] == pytest.approx(e0 - terms["energy_fluid"], rel=0.05)
    residual = [terms["energy_fluid_residual"] / e0 for _, terms, e0 in runs]
    assert all(r < 0.0 for r in residual)  # backward Euler damps: the books lose energy
    assert abs(residual[-1]) < 0.01
    for coarse, fine in zip(residual, residual[1:], strict=False):
        assert 0.4 < fine / coarse < 0.6  # first order in Δt


def test_undrained_layer_at_uniform_pressure_keeps_its_energy() -> None:
    _, terms, e0 = relax(1e-7, 1e-5, uniform=True, bottom=Undrained(), top=Undrained())
    assert e0 > 0.0
    assert terms["energy_fluid"] == pytest.approx(e0, rel=1e-12)
    assert terms["dissipation_darcy"] == pytest.approx(0.0, abs=1e-12 * e0)
    assert terms["energy_fluid_residual"] == pytest.approx(0.0, abs=1e-12 * e0)
