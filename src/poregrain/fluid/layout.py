"""Layout of the pore fluid's packed arrays: named slots (style rule 14) and the scratch blocks.

- ``iparams`` (int64) and ``rparams`` (float64): the ``IP_*`` and ``RP_*`` slots below, every
  one filled by :func:`poregrain.fluid.field.pack_parameters` — the one path by which a fluid
  parameter reaches the kernels, which read it by name (``rparams[RP_BETA]``). A new
  kernel-visible parameter is its field in ``pore_fluid.py``, its slot here, its line in
  ``pack_parameters`` and its use in the kernel.
- ``clock`` (float64, `N_CLOCK`): the fluid's scalar state, the ``C_*`` slots (sub-step
  clock, solve count, the walls' fluid forces at the last solve and their change per step,
  the audit's sums, the adjoint force's x-tractions on the walls).
- ``work`` (float64, `work_size`): node blocks (each ``ny·nx``, row-major, node ``(i, j)`` at
  ``i·nx + j``), line blocks and the staggered velocity sums. Blocks ``B_GX``, ``B_GY`` (the
  cached ∇P/(1−Φ) on the nodes [Pa/m]; with the adjoint force, ``IP_COUPLING =
  COUPLING_ADJOINT``, the face fields of `poregrain.fluid.pressure.face_gradient_field`
  [Pa]), ``B_SOLID`` (the free grains' solid fraction of the last solve) and
  ``B_VAPOUR`` (the cavitation floor's vapour) are state and checkpointed (`STATE_BLOCKS`);
  the rest is scratch of one solve.
"""

from __future__ import annotations

from collections import namedtuple

from numba import njit

#: The arrays of the fluid a driver and `poregrain.fluid.step.fluid_step` read: P, Φ, Φ at the
#: last solve (ny, nx) [Pa], [-], [-]; the clock (`N_CLOCK`) and the work array; the packed
#: parameters (int64 ``fip``, float64 ``frp``); grain positions at the last solve ``ref``
#: (N, 2) [m]; ``held`` (2, N, 2): each grain's fluid force at the last solve and its change
#: per grain step [N]; the out-of-plane thickness h [m].
FluidArrays = namedtuple(
    "FluidArrays",
    ["P", "phi", "phi_prev", "clock", "work", "fip", "frp", "ref", "held", "thickness"],
)

# No fast-math: with reassociation/contraction the results depended on whether a kernel was
# compiled fresh or loaded from the cache (measured: a different demo run), which breaks
# determinism across processes.
FASTMATH = False

# --- iparams layout ------------------------------------------------------------------------
IP_NX = 0
IP_NY = 1
IP_BC_BOTTOM = 2
IP_BC_TOP = 3
IP_FORCING = 4
IP_MODE = 5
IP_SUBSTEPS = 6
IP_HOLD = 7
IP_USE_FLOOR = 8
IP_USE_CAP = 9
IP_COUPLING = 10  # the grains' fluid force: COUPLING_CENTRAL or COUPLING_ADJOINT
N_IPARAMS = 11

# --- rparams layout [SI] --------------------------------------------------------------------
RP_BETA = 0  # compressibility β [1/Pa]
RP_ETA = 1  # viscosity η [Pa s]
RP_KC = 2  # Carman–Kozeny prefactor k_c [m²]
RP_K_FLOOR = 3  # permeability floor [m²]
RP_K_CAP = 4  # permeability cap [m²]
RP_PB_BOTTOM = 5  # bottom reservoir pressure P_b [Pa]
RP_COND_BOTTOM = 6  # bottom boundary-layer conductance k_b/(η δ) [m/(Pa s)]
RP_PB_TOP = 7
RP_COND_TOP = 8
RP_CAVITATION = 9  # cavitation floor of P [Pa] (NaN = off)
N_RPARAMS = 10

# --- codes ------------------------------------------------------------------------------------
BC_DRAINED = 0
BC_UNDRAINED = 1
BC_PARTIAL = 2
FORCING_POROSITY_RATE = 0
FORCING_VELOCITY_DIVERGENCE = 1
MODE_COUPLED = 0
MODE_PRESCRIBED = 1
COUPLING_CENTRAL = 0  # −V ∇P/(1−Φ), central differences on the nodes (Eq. 8)
COUPLING_ADJOINT = 1  # the adjoint of the staggered ∇·u_s (energy-consistent)

# --- clock layout ---------------------------------------------------------------------------
C_COUNTER = 0  # grain steps since the last fluid solve
C_ELAPSED = 1  # time since the last fluid solve [s]
C_MEAN_DPHIDT = 2  # area-weighted mean dΦ/dt over the last solve interval [1/s]
C_N_SOLVES = 3  # number of fluid solves so far
C_FORCE_BOTTOM = 4  # fluid force on the bottom wall along +y at the last solve [N] (held)
C_FORCE_TOP = 5  # fluid force on the top wall along +y at the last solve [N]
C_RATE_BOTTOM = 6  # its change per grain step, extrapolated between solves [N]
C_RATE_TOP = 7
# the fluid side of the energy audit (`Model(energy_audit=True)`; docs/physics.md), per solve
# [J]: on when C_AUDIT != 0; the stored energy ½ Σ βΦP² V at the audit's start and after the
# last solve, and the running sums of what changed it
C_AUDIT = 8
C_E_F0 = 9  # stored energy when the audit started [J]
C_E_LAST = 10  # stored energy after the last solve [J]
C_E_FORCING = 11  # the forcing's p dV work on the fluid, −Σ V Δt ∇·u_s P (Eq. 15) [J]
C_E_STORAGE = 12  # change of ½βΦP²V by Φ and the cell volumes at fixed P [J]
C_E_DARCY = 13  # Darcy dissipation Σ_faces Δt (k/η) |ΔP|²-form at the solved P [J]
C_E_BOUNDARY = 14  # work of the boundaries (drained rows' flux, partially drained walls) [J]
C_E_CAVITATION = 15  # change by the cavitation floor [J]
C_E_WALLS = 16  # work of the fluid's forces on the moving walls [J]
#: the adjoint force's x-traction on the wall grains at the last solve [N] and its change
#: per grain step (extrapolated between solves, as the y forces); 0 with the central force
C_FORCE_X_BOTTOM = 17
C_FORCE_X_TOP = 18
C_RATE_X_BOTTOM = 19
C_RATE_X_TOP = 20
N_CLOCK = 21
#: the audit's slots (reset when an audit starts)
C_AUDIT_END = C_E_WALLS + 1

# --- work layout ------------------------------------------------------------------------------
#: Node blocks: 0 gx, 1 gy (the cached ∇P/(1−Φ), state), 2 perm, 3 div / x-face
#: transmissibilities, 4 ux_num / y-face transmissibilities, 5 ux_den / elimination factors,
#: 6 uy_num / cyclic correction vector, 7 uy_den / forcing increments, 8 solid_free (state;
#: the free-grain solid area while depositing), 9 vapour (state). Blocks 2–7 are scratch.
N_NODE_BLOCKS = 10
#: Line scratch, each max(nx, ny) long: 0 bottom wall area, 1 top wall area, 2 row storage
#: factors, 3 row diagonals b_0 of the cyclic solve; from `L_WALL_FACES` (adjoint force
#: only) the wall grains' x-face sums of the deposit on their own row (`deposit_wall_faces`
#: of :mod:`poregrain.fluid.transfer`): bottom Σ s A, bottom Σ s A u_x, top Σ s A, top
#: Σ s A u_x (the first nx entries of blocks 4–7).
N_LINE_BLOCKS = 9
L_WALL_FACES = 4
B_GX, B_GY, B_PERM, B_TX, B_TY, B_ELIM, B_CYC, B_DLOG, B_SOLID = 0, 1, 2, 3, 4, 5, 6, 7, 8
#: block 9: vapour of the cavitation floor per node, as a volume fraction of the node's pore
#: volume created while P was held at the floor (state; 0 without a floor)
B_VAPOUR = 9
#: the node blocks a checkpoint keeps
STATE_BLOCKS = (B_GX, B_GY, B_SOLID, B_VAPOUR)

#: Porosity is clipped to [PHI_MIN, PHI_MAX] on the nodes (keeps k, 1/(1-Φ) and ln Φ finite).
PHI_MIN = 1e-3
PHI_MAX = 1.0 - 1e-3

#: |u| below which ln(1+u) is its degree-7 Taylor polynomial (relative error < u⁷/8 < 2e-22).
LOG1P_SERIES_MAX = 1e-3


@njit(cache=True)
def work_size(nx, ny):
    """Length of the float64 ``work`` array for an (ny, nx) grid."""
    return N_NODE_BLOCKS * nx * ny + N_LINE_BLOCKS * max(nx, ny) + velocity_size(nx, ny)


@njit(inline="always")
def velocity_size(nx, ny):
    """Length of the staggered solid-velocity accumulators at the end of ``work``: u_x
    (num, den) interleaved per node, then u_y (num, den) on ny + 1 padded rows (see
    `deposit_grains`)."""
    return 2 * nx * ny + 2 * (ny + 1) * nx


@njit(inline="always")
def _node_block(work, k, nx, ny):
    o = k * nx * ny
    return work[o : o + nx * ny].reshape((ny, nx))


@njit(inline="always")
def _flat_block(work, k, nx, ny):
    o = k * nx * ny
    return work[o : o + nx * ny]


@njit(inline="always")
def _line_block(work, nx, ny):
    o = N_NODE_BLOCKS * nx * ny
    return work[o : o + N_LINE_BLOCKS * max(nx, ny)]


@njit(inline="always")
def _wall_face_lines(work, nx, ny):
    """The wall grains' x-face sums (line blocks `L_WALL_FACES` …, see `N_LINE_BLOCKS`):
    (W_bottom, N_bottom, W_top, N_top), each of length nx."""
    m = max(nx, ny)
    o = N_NODE_BLOCKS * nx * ny + L_WALL_FACES * m
    return (work[o : o + nx], work[o + m : o + m + nx], work[o + 2 * m : o + 2 * m + nx],
            work[o + 3 * m : o + 3 * m + nx])  # fmt: skip


@njit(inline="always")
def _velocity_blocks(work, nx, ny):
    o = N_NODE_BLOCKS * nx * ny + N_LINE_BLOCKS * max(nx, ny)
    return work[o : o + 2 * nx * ny], work[o + 2 * nx * ny : o + velocity_size(nx, ny)]


@njit(inline="always")
def needs_velocity(iparams):
    """True when a solve needs the staggered solid velocity sums: the Eq. 15 forcing (not
    held), or the adjoint force, which reads the sums' weights."""
    if iparams[IP_COUPLING] == COUPLING_ADJOINT:
        return True
    return iparams[IP_HOLD] == 0 and iparams[IP_FORCING] == FORCING_VELOCITY_DIVERGENCE
