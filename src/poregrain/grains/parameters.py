"""Named slots of the grain engine's packed arrays (style rule 14: kernels read by name).

The grain and wall parameters reach the kernels as two small arrays, filled by
:meth:`poregrain.model.Model._pack` through these names; the contact law's per-pair constants
are one (M, `N_PCONST`) array. Numba freezes module-level integers into the compiled code,
so ``rp[R_SIGMA_N]`` costs what ``rp[5]`` did (the same machine code: chosen over
records/named tuples of scalars, which would change every kernel's signature for no gain —
the golden-results test checks the bits).

``rp`` (float64, `N_REAL`): the contact law (K_n, K_s [Pa], γ, μ), the box (L_x [m]), the
top wall's load (σ_n [Pa], area L_x h [m²], V_sh [m/s], mass [kg]), body force (g_x, g_y
[m/s²], already multiplied by the buoyancy factor 1 − ρ_f/ρ_s), the checks (overlap limit as
a fraction of the smaller radius, (skin/2)² [m²], the lowest y a grain may reach [m], the
margin above the top wall [m]) and the preparation-only drag rate [1/s] and wall speed cap
of the ``"compact"`` top-wall mode [m/s].

``ip`` (int64, `N_INT`): damping mode (0 natural, 1 literal), the block sizes (free, bottom,
top grains) and the top wall mode (0 stress-controlled, 1 fixed, 2 stress-controlled with a
capped speed and drag).

``pconst`` (float64, (M, `N_PCONST`)): the per-pair constants of the contact law, one row
per listed pair, filled at each neighbour-list build
(:func:`poregrain.grains.engine.pair_constants`): R_i + R_j [m], K_n√R_ij and K_s√R_ij (the
prefactors of Eqs. 4–7), the damping coefficient, R_i and R_j [m], and μ_r R* [m] (the
rolling resistance's torque per newton of F_n).

The wall state's slots (``W_*``) are named with the state, in :mod:`poregrain.state`.

The loading slots (``R_LOAD_*``, ``I_LOADING``, ``I_N_SEGMENTS``, the segment table after
``N_REAL``) are filled by :func:`poregrain.walls.loading.pack`.
"""

from __future__ import annotations

# rp: real parameters
R_KN = 0
R_KS = 1
R_GAMMA = 2
R_MU = 3
R_LENGTH = 4
R_SIGMA_N = 5
R_WALL_AREA = 6
R_V_SHEAR = 7
R_WALL_MASS = 8
R_GX = 9
R_GY = 10
R_OVERLAP_LIMIT = 11
R_HALF_SKIN2 = 12
R_Y_LOW = 13
R_Y_MARGIN = 14
R_DRAG = 15
R_SPEED_CAP = 16
# the loading of the top wall along x (poregrain.walls.loading; meaning by kind)
R_LOAD_A = 17
R_LOAD_B = 18
R_LOAD_C = 19
N_REAL = 20
#: velocity-step segments (end time [s], V [m/s]) follow the fixed slots
R_SEGMENTS = N_REAL

# ip: integer parameters
I_DAMPING = 0
I_N_FREE = 1
I_N_BOTTOM = 2
I_N_TOP = 3
I_TOP_MODE = 4
I_LOADING = 5  # the loading kind (poregrain.walls.loading.KINDS)
I_N_SEGMENTS = 6
I_ROLLING = 7  # 1 with rolling resistance (μ_r > 0): the pair loop's torque term compiled in
N_INT = 8

# pconst: per-pair constants (columns)
PC_RADII = 0  # R_i + R_j [m]
PC_KN = 1  # K_n √R_ij
PC_KS = 2  # K_s √R_ij
PC_DAMPING = 3  # the normal damping coefficient c
PC_R_I = 4  # R_i [m]
PC_R_J = 5  # R_j [m]
PC_ROLL = 6  # μ_r R* [m], the rolling resistance (0 without it)
N_PCONST = 7

# energy: the audit's running sums [J] (Model(energy_audit=True); empty when off). Works on
# the free grains (contacts' forces and torques, the fluid, the body force, the drag), the
# walls' work into the layer's contacts and what the contacts dissipate; E_K0/E_U0 hold the
# kinetic and elastic energy when the audit started; E_STIFFNESS is ½ Δk̃_s Δs² summed: the
# incremental tangential spring of Eq. 7 is not conservative when its stiffness k̃_s ∝ ξ^½
# changes under a held Δs (measured: a sticking oblique collision loses 1.9 % of its energy).
E_WORK_CONTACTS = 0
E_WORK_FLUID = 1
E_WORK_GRAVITY = 2
E_WORK_DRAG = 3
E_WORK_WALLS = 4
E_DAMPING = 5
E_FRICTION = 6
E_K0 = 7
E_U0 = 8
E_STIFFNESS = 9  # energy the tangential spring gains when k̃_s changes with ξ (Eq. 7's law)
N_ENERGY = 10
