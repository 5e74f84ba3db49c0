"""Kernel tests: interpolation, porosity, implicit diffusion against exact solutions."""

import numpy as np
import pytest
import reference_kernels as K
from fluid_lattice import compacted, make_lattice

BETA = 4.5e-10
ETA = 1e-3
PHI = 0.2


def diffusion_setup(nx, ny, H, Lx, r):
    """Uniform Φ, k on an (ny, nx) grid; dt giving per-step diffusion number r = D dt/dy²."""
    k = 1e-12
    D = k / (BETA * ETA * PHI)
    dy = H / (ny - 1)
    dt = r * dy**2 / D
    phi = np.full((ny, nx), PHI)
    perm = np.full((ny, nx), k)
    line = np.zeros(K.N_LINE_BLOCKS * max(nx, ny))
    return D, dt, Lx / nx, dy, phi, perm, line


def run_diffusion(P, phi, perm, dt, dx, dy, line, n, bcb=K.BC_DRAINED, bct=K.BC_DRAINED,
                  cb=0.0, ct=0.0):  # fmt: skip
    for _ in range(n):
        K.implicit_diffusion(P, phi, perm, dt, dx, dy, BETA, ETA, bcb, 0.0, cb, bct, 0.0, ct, line)


def terzaghi(y, H, T, n_terms=4001):
    """Uniform P0 = 1 between drained walls (P = 0 at y = 0, H): Σ_odd 4/(mπ) sin e^{−m²π²T}."""
    m = np.arange(1, n_terms, 2)[:, None]
    return (4.0 / (m * np.pi) * np.sin(m * np.pi * y / H) * np.exp(-(m**2) * np.pi**2 * T)).sum(0)


# ---------------------------------------------------------------------------- laws
def test_carman_kozeny_eq24():
    assert K.carman_kozeny(0.2, 4.6e-11) == pytest.approx(4.2875 * 4.6e-11, rel=1e-12)


# ---------------------------------------------------------------------------- grain -> grid
def test_interpolation_weights_sum_to_one():
    rng = np.random.default_rng(0)
    lat = make_lattice()
    n = 500
    pos = np.column_stack([rng.uniform(0, lat["Lx"], n), rng.uniform(-1e-4, 0.0201, n)])
    ones = np.ones((11, 12))
    out = np.zeros(n)
    K.interpolate_to_grains(out, ones, pos, n, lat["Lx"], 0.0, 0.02, np.ones(n))
    assert np.abs(out - 1.0).max() < 1e-14
    # deposit of unit "areas": the total deposited equals the number of grains
    As = np.zeros((11, 12))
    r = np.full(n, 1.0 / np.sqrt(np.pi))
    K.deposit_solid_area(As, np.zeros_like(As), pos, r, n, 0, lat["Lx"], 0.0, 0.02)
    assert As.sum() == pytest.approx(n, rel=1e-13)


@pytest.mark.parametrize("shift", [0.0, 0.37])
@pytest.mark.parametrize("ay_factor", [1.0, 0.95])
def test_uniform_lattice_porosity(shift, ay_factor):
    lat = make_lattice(mx=24, my=20, shift=shift, ay=1e-3 * ay_factor)
    ny, nx = 11, 12  # dx = 2a, dy = 2ay: commensurate
    phi = np.zeros((ny, nx))
    solid = np.zeros_like(phi)
    K.compute_porosity(phi, solid, lat["pos"], lat["radius"], lat["n_free"], lat["n_bottom"],
                       lat["Lx"], lat["y_bottom"], lat["y_top"])  # fmt: skip
    rel = np.abs(phi / lat["phi_exact"] - 1.0)
    assert rel[1:-1].max() < 1e-2, rel[1:-1].max()  # interior rows
    assert rel[[0, -1]].max() < 1e-2, rel[[0, -1]].max()  # wall rows
    assert rel.max() < 1e-10  # in fact exact
    # free-grain solid fraction: 1 − Φ inside, half of it on the wall rows (wall half grains)
    assert np.allclose(solid[1:-1], 1 - phi[1:-1], rtol=1e-12)
    assert np.allclose(solid[[0, -1]], 0.5 * (1 - phi[[0, -1]]), rtol=1e-12)


def test_uniform_compaction_velocity_divergence_is_exact():
    lat = make_lattice(mx=24, my=20)
    H = lat["y_top"] * 0.99
    rate = -0.5  # dH/dt [m/s]
    pos, vel = compacted(lat, H, rate)
    ny, nx = 11, 12
    ux, uxd, uy, uyd, div = (np.zeros((ny, nx)) for _ in range(5))
    vb, vt = K.solid_velocity(ux, uxd, uy, uyd, pos, vel, lat["radius"], lat["n_free"],
                              lat["n_bottom"], lat["Lx"], 0.0, H)  # fmt: skip
    assert vb == 0.0 and vt == pytest.approx(rate)
    K.velocity_divergence(div, ux, uy, vb, vt, lat["Lx"] / nx, H / (ny - 1))
    assert np.abs(div / (rate / H) - 1.0).max() < 1e-10


def _random_layer(seed=4, mx=24, my=20):
    """Jittered lattice with random velocities; some grains within dy/2 of each wall."""
    lat = make_lattice(mx=mx, my=my)
    rng = np.random.default_rng(seed)
    pos = lat["pos"].copy()
    nf = lat["n_free"]
    pos[:nf] += rng.uniform(-0.45e-3, 0.45e-3, (nf, 2))
    pos[:nf, 0] %= lat["Lx"]
    pos[:nf, 1] = np.clip(pos[:nf, 1], 1e-5, lat["y_top"] - 1e-5)
    vel = rng.normal(0.0, 0.3, pos.shape)
    vel[nf:, 1] = 0.0
    vel[nf + lat["n_bottom"] :, 1] = -0.2  # the top wall compacts
    vel[nf:, 0] = np.where(np.arange(len(pos) - nf) < lat["n_bottom"], 0.0, 0.76)
    return lat, pos, vel


@pytest.mark.parametrize("mean", [False, True])
def test_fused_grain_pass_equals_separate_passes(mean):
    """`deposit_grains` + `staggered_divergence` (one grain pass, padded rows folded as
    mirror images) give the areas of `deposit_areas` and the ∇·u_s of `solid_velocity` +
    `velocity_divergence`; with ``mean`` the velocities come from the displacement since
    ``ref`` (here ref = pos − v Δt, so the same velocities up to rounding)."""
    lat, pos, vel = _random_layer()
    nx, ny = 12, 11
    H = lat["y_top"]
    n, nf, nb, Lx = nx * ny, lat["n_free"], lat["n_bottom"], lat["Lx"]
    idx, idy = nx / Lx, (ny - 1) / H
    As, wb, wt = np.zeros(n), np.zeros(nx), np.zeros(nx)
    K.deposit_areas(As, wb, wt, pos, lat["radius"], nf, nb, nx, ny, idx, idy, 0.0)
    ux, uxd, uy, uyd, div = (np.zeros((ny, nx)) for _ in range(5))
    vb, vt = K.solid_velocity(ux, uxd, uy, uyd, pos, vel, lat["radius"], nf, nb, Lx, 0.0, H)
    K.velocity_divergence(div, ux, uy, vb, vt, Lx / nx, H / (ny - 1))
    dtf = 1e-6
    ref = pos - vel * dtf
    ref[:, 0] %= Lx
    solid, wb2, wt2 = np.zeros(n), np.zeros(nx), np.zeros(nx)
    uxa, uya, div2 = np.zeros(2 * n), np.zeros(2 * (ny + 1) * nx), np.zeros(n)
    vb2, vt2 = K.deposit_grains(solid, wb2, wt2, uxa, uya, pos, vel, ref, lat["radius"], nf,
                                nb, nx, ny, idx, idy, 0.0, True, mean, 1.0 / dtf, Lx)  # fmt: skip
    K.staggered_divergence(div2, uxa, uya, vb2, vt2, nx, ny, Lx / nx, H / (ny - 1))
    tol = 1e-9 if mean else 1e-12  # (pos − ref)/Δt loses digits to the subtraction
    assert np.allclose(solid, As, rtol=1e-13, atol=0)
    assert np.allclose(wb2, wb, rtol=1e-13) and np.allclose(wt2, wt, rtol=1e-13)
    assert vb2 == pytest.approx(vb, abs=tol) and vt2 == pytest.approx(vt, rel=tol)
    scale = np.abs(div).max()
    assert np.abs(div2.reshape(ny, nx) - div).max() < tol * scale
    assert np.abs(uxa[0::2].reshape(ny, nx) - ux).max() < tol * 0.3
    if mean:
        assert np.array_equal(ref, pos)  # the next interval starts here


def test_fused_grain_pass_uniform_compaction_is_exact():
    lat = make_lattice(mx=24, my=20)
    H = lat["y_top"] * 0.99
    rate = -0.5
    pos, vel = compacted(lat, H, rate)
    nx, ny = 12, 11
    n = nx * ny
    solid, wb, wt, div = np.zeros(n), np.zeros(nx), np.zeros(nx), np.zeros(n)
    uxa, uya = np.zeros(2 * n), np.zeros(2 * (ny + 1) * nx)
    vb, vt = K.deposit_grains(solid, wb, wt, uxa, uya, pos, vel, pos, lat["radius"],
                              lat["n_free"], lat["n_bottom"], nx, ny, nx / lat["Lx"],
                              (ny - 1) / H, 0.0, True, False, 1.0, lat["Lx"])  # fmt: skip
    K.staggered_divergence(div, uxa, uya, vb, vt, nx, ny, lat["Lx"] / nx, H / (ny - 1))
    assert np.abs(div / (rate / H) - 1.0).max() < 1e-10


# ---------------------------------------------------------------------------- pressure solve
@pytest.mark.parametrize("r, ny, T", [(1e-2, 21, 0.2), (1.0, 41, 0.2), (1e4, 2001, 0.2)])
def test_terzaghi_consolidation(r, ny, T):
    """Uniform initial P0 between drained walls vs the Terzaghi series; error = RMS over the
    nodes of (P − P_exact)/P0 (normalised by the initial amplitude P0)."""
    H, nx = 0.02, 3
    D, dt, dx, dy, phi, perm, line = diffusion_setup(nx, ny, H, 0.006, r)
    n = int(round(T * H**2 / (D * dt)))
    P = np.ones((ny, nx))
    run_diffusion(P, phi, perm, dt, dx, dy, line, n)
    y = np.linspace(0, H, ny)
    exact = terzaghi(y, H, D * dt * n / H**2)
    err = np.sqrt(np.mean((P[:, 1] - exact) ** 2))
    print(f"Terzaghi r={r:g}: {n} steps, L2/P0 = {err:.3e}")
    assert err < 1e-2
    assert np.abs(P - P[:, :1]).max() < 1e-12  # x-sweep leaves x-uniform data alone


@pytest.mark.parametrize("r, ny", [(1e-2, 21), (1.0, 41), (1e4, 2001)])
def test_sine_mode_decay_drained(r, ny):
    """P = sin(πy/H) between drained walls decays as exp(−Dπ²t/H²); L2 error / initial peak."""
    H, nx, T = 0.02, 3, 0.1
    D, dt, dx, dy, phi, perm, line = diffusion_setup(nx, ny, H, 0.006, r)
    n = max(1, int(round(T * H**2 / (D * dt))))
    y = np.linspace(0, H, ny)
    P = np.repeat(np.sin(np.pi * y / H)[:, None], nx, axis=1)
    run_diffusion(P, phi, perm, dt, dx, dy, line, n)
    exact = np.sin(np.pi * y / H) * np.exp(-D * np.pi**2 * n * dt / H**2)
    err = np.sqrt(np.mean((P[:, 0] - exact) ** 2))
    print(f"sine r={r:g}: {n} steps, L2/P0 = {err:.3e}")
    assert err < 1e-2


def test_periodic_x_and_2d_mode():
    """P = cos(2πx/Lx) sin(πy/H): the split (x then y) against the exact 2D decay."""
    nx, ny, H, Lx = 40, 41, 0.02, 0.04
    D, dt, dx, dy, phi, perm, line = diffusion_setup(nx, ny, H, Lx, 1.0)
    lam = D * ((np.pi / H) ** 2 + (2 * np.pi / Lx) ** 2)
    n = int(round(0.5 / (lam * dt)))
    x = np.arange(nx) * dx
    y = np.linspace(0, H, ny)
    shape = np.sin(np.pi * y / H)[:, None] * np.cos(2 * np.pi * x / Lx)[None, :]
    P = shape.copy()
    run_diffusion(P, phi, perm, dt, dx, dy, line, n)
    err = np.sqrt(np.mean((P - shape * np.exp(-lam * n * dt)) ** 2))
    print(f"2D mode: {n} steps, L2/P0 = {err:.3e}")
    assert err < 1e-2


@pytest.mark.parametrize("bc", [K.BC_DRAINED, K.BC_UNDRAINED])
def test_no_oscillation_at_diffusion_number_1e6(bc):
    nx, ny, H = 12, 41, 0.02
    D, dt, dx, dy, phi, perm, line = diffusion_setup(nx, ny, H, 0.024, 1e6)
    P = np.zeros((ny, nx))
    P[: ny // 2, :] = 1.0
    P[ny // 2, 5] = 3.0  # a spike as well
    if bc == K.BC_DRAINED:
        P[0], P[-1] = 0.0, 0.0
    for _ in range(3):
        p0 = P.copy()
        run_diffusion(P, phi, perm, dt, dx, dy, line, 1, bc, bc)
        assert P.min() >= p0.min() - 1e-12 and P.max() <= p0.max() + 1e-12
        col = P[:, 0]
        if bc == K.BC_DRAINED:  # monotone up to the centre, then down: no wiggles
            half = np.argmax(col)
            assert np.all(np.diff(col[: half + 1]) >= -1e-12)
            assert np.all(np.diff(col[half:]) <= 1e-12)
        assert P.min() >= -1e-12


def test_undrained_diffusion_conserves_fluid_content():
    nx, ny = 12, 21
    D, dt, dx, dy, phi, perm, line = diffusion_setup(nx, ny, 0.02, 0.024, 50.0)
    rng = np.random.default_rng(1)
    phi = rng.uniform(0.15, 0.3, (ny, nx))
    perm = K.carman_kozeny(phi, 1e-12)
    P = rng.normal(size=(ny, nx))
    w = np.ones(ny)
    w[0] = w[-1] = 0.5
    m0 = (w[:, None] * phi * P).sum()
    run_diffusion(P, phi, perm, dt, dx, dy, line, 20, K.BC_UNDRAINED, K.BC_UNDRAINED)
    assert (w[:, None] * phi * P).sum() == pytest.approx(m0, rel=1e-12, abs=1e-12)


def test_partially_drained_limits():
    """Robin wall: huge k_b/δ → drained solution, tiny → undrained."""
    nx, ny = 3, 41
    D, dt, dx, dy, phi, perm, line = diffusion_setup(nx, ny, 0.02, 0.006, 1.0)
    ref = {}
    cases = [
        ("drained", K.BC_DRAINED, 0.0),
        ("undrained", K.BC_UNDRAINED, 0.0),
        ("p_open", K.BC_PARTIAL, 1e6),
        ("p_closed", K.BC_PARTIAL, 1e-30),
    ]
    for name, bc, c in cases:
        P = np.ones((ny, nx))
        if bc == K.BC_DRAINED:
            P[0] = P[-1] = 0.0
        run_diffusion(P, phi, perm, dt, dx, dy, line, 200, bc, bc, c, c)
        ref[name] = P
    assert np.abs(ref["p_open"] - ref["drained"]).max() < 1e-4
    assert np.abs(ref["p_closed"] - ref["undrained"]).max() < 1e-12
