"""The physical model: grains, contact law, walls and (optionally) the pore fluid.

``Model`` owns physics and state and knows no files (style rule 1). Its hot path is
:meth:`Model.advance`, which runs many steps inside compiled code (see
``docs/architecture.md``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, replace

import numpy as np

from .errors import InstabilityError
from .fluid import layout as fl
from .grains import engine
from .grains import parameters as gp
from .grains.hertz_mindlin import HertzMindlin
from .grains.neighbours import PairList
from .grains.packing import layer_porosity
from .grains.stepsize import time_step
from .state import (
    N_WALL,
    W_DRIVE,
    W_FLUID_X_TOP,
    W_LOAD_POINT,
    W_TIME,
    W_TRAVEL,
    W_V_X,
    W_Y_BOTTOM,
    W_Y_TOP,
    Box,
    GrainState,
    WallState,
)
from .stepping.arrays import GrainArrays, PairArrays, dry_fluid
from .stepping.execution import Serial, Threads
from .walls.loading import Loading, normal_load
from .walls.shear_walls import ShearWalls

#: `Model.max_height` in initial layer heights.
WALL_ESCAPE_FACTOR = 100.0


class Model:
    """Grains between rough walls, optionally filled with pore fluid.

    Args:
        grains: the grains (free and wall blocks), modified in place as the model runs.
        box: periodic length, wall lines, out-of-plane thickness h (copied).
        contact: contact law and grain material (Eqs. 4–7).
        walls: loading of the top wall (σ_n [Pa], V_sh [m/s]).
        fluid: a :class:`poregrain.fluid.PoreFluid`, or ``None`` for dry grains.
        gravity: (g_x, g_y) [m/s²]; default none (the paper's shear runs have no gravity).
        buoyancy: with a fluid, gravity acts with ρ_s − ρ_f (P is the excess pressure).
        skin: Verlet skin [m]; default 0.1 mean diameter.
        overlap_limit: a contact overlapping more than this fraction of the smaller radius
            stops the run as unstable.
        parallel: use the multi-threaded kernels.
        drag: background drag rate [1/s] (packing preparation only).
        loading: how the top wall is driven along x (:class:`poregrain.walls.loading.Loading`);
            default: the constant V_sh of ``walls`` (the paper's runs).
        contact_history: start from the contact springs of the preparation
            (``grains.contacts``), so that a frictional packing starts at rest; default
            False: springs start at zero (a packing compacted with friction then settles
            at the start).
        energy_audit: keep the energy audit's running sums (`energy`, named slots ``E_*``
            of :mod:`poregrain.grains.parameters`) and add them to `diagnostics`; the audit
            runs the serial driver (``parallel`` is then ignored).
    """

    def __init__(
        self,
        grains: GrainState,
        box: Box,
        contact: HertzMindlin | None = None,
        walls: ShearWalls | None = None,
        fluid=None,
        gravity: tuple[float, float] = (0.0, 0.0),
        buoyancy: bool = True,
        skin: float | None = None,
        overlap_limit: float = 0.2,
        parallel: bool = False,
        drag: float = 0.0,
        loading: Loading | None = None,
        contact_history: bool = False,
        energy_audit: bool = False,
    ) -> None:
        self.state = grains
        self.box = replace(box)  # the model moves the top wall: never mutate the caller's box
        #: a layer this many times its initial height has lost its top wall (a diagnosis)
        self.max_height = WALL_ESCAPE_FACTOR * (box.y_top - box.y_bottom)
        self.contact = contact or HertzMindlin(density=grains.density)
        self.walls = walls or ShearWalls()
        self.loading = loading or Loading()
        self.loading.check_against(self.walls.normal_stress)
        self.gravity = (float(gravity[0]), float(gravity[1]))
        self.buoyancy = bool(buoyancy)
        self.overlap_limit = float(overlap_limit)
        self.parallel = bool(parallel)
        self.drag = float(drag)
        n = grains.n
        mean_d = 2.0 * float(grains.radius[: grains.n_free].mean()) if grains.n_free else 1e-3
        self.mean_diameter = mean_d
        self.skin = float(skin) if skin is not None else 0.1 * mean_d
        self.pairs = PairList(n, self.skin)
        #: contact force and torque of the step (N, 3) [N, N, N m] (scratch, zero between steps)
        self.force = np.zeros((n, 3))
        #: fluid force on each grain (N, 2) [N], computed at the end of a step for the next
        self.ext = np.zeros((n, 2))
        #: displacement since the last neighbour build (N, 2) [m]
        self.disp = np.zeros((n, 2))
        #: how chunks of steps run (poregrain.stepping.execution): one core or thread blocks
        self.energy_audit = bool(energy_audit)
        #: the energy audit's running sums [J] (``gp.E_*``; empty when the audit is off)
        self.energy = np.zeros(gp.N_ENERGY if self.energy_audit else 0)
        self.execution = Threads(n) if self.parallel and not self.energy_audit else Serial()
        self._dry_fluid = dry_fluid()
        self.info = np.zeros(2, dtype=np.int64)
        #: the walls' state and last contact forces (slots ``W_*`` of `poregrain.state`)
        self.wall = np.zeros(N_WALL)
        self.walls_state = WallState(self.wall)
        self.wall[W_Y_BOTTOM] = box.y_bottom
        self.wall[W_Y_TOP] = box.y_top
        self.steps = 0
        self.fluid = None
        if fluid is not None:
            from .coupling import CoupledFluid

            self.fluid = CoupledFluid(fluid, self)
        self._pack()
        if contact_history and grains.contacts is not None:
            self.pairs.set_state(grains.contacts)  # carried into the first build
        self._rebuild()
        if self.fluid is not None:
            self.fluid.initialize(self)
        if self.energy_audit:
            self.energy[gp.E_K0] = self.kinetic_energy()
            self.energy[gp.E_U0] = self.elastic_energy()
            if self.fluid is not None:
                self.fluid.field.start_audit(self.box.thickness)

    # ------------------------------------------------------------------ setup
    @property
    def top_wall_mass(self) -> float:
        """Mass of the top wall [kg] (default: its grains as full spheres)."""
        if self.walls.wall_mass is not None:
            return float(self.walls.wall_mass)
        return float(self.state.mass[self.state.top].sum())

    def _pack(self) -> None:
        c = self.contact
        s = self.state
        gx, gy = self.gravity
        if self.fluid is not None and self.buoyancy:
            factor = 1.0 - self.fluid.params.density / s.density
            gx, gy = gx * factor, gy * factor
        r_max = float(s.radius.max())
        rp = np.zeros(gp.N_REAL)
        rp[gp.R_KN] = c.normal_prefactor
        rp[gp.R_KS] = c.tangential_prefactor
        rp[gp.R_GAMMA] = c.damping
        rp[gp.R_MU] = c.friction
        rp[gp.R_LENGTH] = self.box.length
        rp[gp.R_SIGMA_N] = self.walls.normal_stress
        rp[gp.R_WALL_AREA] = self.box.area
        rp[gp.R_V_SHEAR] = self.walls.shear_velocity
        rp[gp.R_WALL_MASS] = self.top_wall_mass
        rp[gp.R_GX] = gx
        rp[gp.R_GY] = gy
        rp[gp.R_OVERLAP_LIMIT] = self.overlap_limit
        rp[gp.R_HALF_SKIN2] = (0.5 * self.skin) ** 2
        rp[gp.R_Y_LOW] = self.box.y_bottom - 2.0 * r_max
        rp[gp.R_Y_MARGIN] = 2.0 * r_max
        rp[gp.R_DRAG] = self.drag
        rp[gp.R_SPEED_CAP] = self.walls.max_compaction_speed
        ip = np.zeros(gp.N_INT, dtype=np.int64)
        ip[gp.I_DAMPING] = c.damping_code
        ip[gp.I_N_FREE] = s.n_free
        ip[gp.I_N_BOTTOM] = s.n_bottom
        ip[gp.I_N_TOP] = s.n_top
        ip[gp.I_TOP_MODE] = self.walls.top_code
        ip[gp.I_ROLLING] = int(c.rolling_friction > 0.0)
        self.rp = self.loading.pack(rp, ip)
        self.ip = ip
        if self.pairs.m:
            self._pair_constants()

    def set_contact(self, contact: HertzMindlin) -> None:
        """Swap the contact law (e.g. friction after preparation)."""
        self.contact = contact
        self._pack()

    def set_walls(self, walls: ShearWalls) -> None:
        self.walls = walls
        self._pack()

    def set_drag(self, drag: float) -> None:
        self.drag = float(drag)
        self._pack()

    def _rebuild(self) -> None:
        s = self.state
        self.pairs.rebuild(s.position, s.radius, s.n_free, self.box.length)
        self.disp[:] = 0.0
        self._pair_constants()

    def _pair_constants(self) -> None:
        s = self.state
        p = self.pairs
        c = self.contact
        engine.pair_constants(
            p.pair_i,
            p.pair_j,
            p.m,
            s.radius,
            s.inv_mass,
            c.normal_prefactor,
            c.tangential_prefactor,
            c.damping,
            c.damping_code,
            c.rolling_friction,
            p.pconst,
        )
        self.execution.split(p, self.state.n_free)

    # ------------------------------------------------------------------ stepping
    def step(self, dt: float) -> None:
        """One time step of ``dt`` [s]: grains (Eqs. 8, 9) then, with a fluid, Φ and u_s to
        the grid, P by ADI (Eq. 15) and ∇P/(1−Φ) back for the next step."""
        self.advance(1, dt)

    def advance(self, n_steps: int, dt: float) -> int:
        """Run ``n_steps`` steps of ``dt`` [s] in compiled code; returns ``n_steps``.

        Raises:
            InstabilityError: NaN, a grain or the top wall leaving the layer, an overlap beyond
                ``overlap_limit`` of the smaller radius, or a division by zero in the compiled
                step; the message names the step, the grain and the likely cause.
        """
        done = 0
        s = self.state
        g = GrainArrays(s.position, s.velocity, s.omega, s.inv_mass, s.inv_inertia, s.radius,
                        s.volume, self.force, self.ext, self.disp, self.energy)  # fmt: skip
        fluid = self.fluid
        while done < n_steps:
            todo = n_steps - done
            p = self.pairs
            pa = PairArrays(p.pair_i, p.pair_j, p.spring, p.pconst, p.m)
            if fluid is not None:
                fl = fluid.before_chunk(self, dt)
            else:
                fl = self._dry_fluid
            try:
                k = self.execution.advance(todo, dt, g, pa, self.rp, self.ip, self.wall,
                                           self.info, fl, fluid is not None, p)  # fmt: skip
            except ZeroDivisionError as err:  # compiled code divides like Python: x/0 raises
                self.box.y_top = float(self.wall[W_Y_TOP])
                raise InstabilityError(
                    f"division by zero in the compiled step within {todo} steps after step "
                    f"{self.steps} ({err}): a parameter far outside its physical range (e.g. a "
                    "permeability or viscosity that makes the fluid's diffusivity overflow)",
                    step=self.steps,
                    cause="division",
                ) from None
            if fluid is not None:
                fluid.after_chunk(self)
            done += k
            self.steps += k
            status = int(self.info[0])
            if status == engine.TEAM_FAIL:
                continue  # retried with the two-region driver (use_team is now False)
            if status == engine.REBUILD:
                self._check_wall(dt)  # (a runaway wall would make the cell grid huge)
                self._rebuild()
            elif status != engine.OK:
                self.box.y_top = float(self.wall[W_Y_TOP])
                raise self._diagnose(status, int(self.info[1]), dt)
        self.box.y_top = float(self.wall[W_Y_TOP])
        return done

    @property
    def use_team(self) -> bool:
        """Run the one-region team driver when there are threads for it (parallel models)."""
        return self.execution.use_team

    @use_team.setter
    def use_team(self, value: bool) -> None:
        if isinstance(self.execution, Threads):
            self.execution.use_team = bool(value)

    def team_ready(self) -> bool:
        """True when a chunk of steps would run on the team driver."""
        return isinstance(self.execution, Threads) and self.execution.team_ready()

    def _check_wall(self, dt: float) -> None:
        height = float(self.wall[W_Y_TOP] - self.wall[W_Y_BOTTOM])
        if np.isfinite(height) and height <= self.max_height:
            return
        self.box.y_top = float(self.wall[W_Y_TOP])
        mass = self.top_wall_mass
        raise InstabilityError(
            f"the top wall left the layer (height {height:.4e} m, more than "
            f"{WALL_ESCAPE_FACTOR:g}x the initial height) at step {self.steps}; likely cause: "
            f"a top wall too light for the time step (wall mass {mass:.3e} kg, dt = {dt:.3e} "
            "s; walls.wall_mass = 0 uses the mass of its grains)",
            step=self.steps,
            cause="wall",
        )

    def _diagnose(self, status: int, index: int, dt: float) -> InstabilityError:
        tstep = time_step(self.contact, self.state, self.box, self.walls.normal_stress, 1.0)
        hint = (
            f"dt = {dt:.3e} s against a fastest contact period of {tstep['period']:.3e} s "
            f"(dt/period = {dt / tstep['period']:.3f}; stable runs use <= 0.1)"
        )
        if status == engine.NAN:
            msg = (
                f"NaN in the position of grain {index}; likely cause: time step too large ({hint})"
            )
            return InstabilityError(msg, step=self.steps, grain=index, cause="time step")
        if status == engine.ESCAPE:
            y = self.state.position[index, 1]
            msg = (
                f"grain {index} left the layer (y = {y:.4e} m, walls at "
                f"{self.wall[W_Y_BOTTOM]:.4e} and {self.wall[W_Y_TOP]:.4e} m); likely "
                f"cause: time step or a too soft contact for the load ({hint})"
            )
            return InstabilityError(msg, step=self.steps, grain=index, cause="escape")
        if index >= 0:
            i, j = int(self.pairs.pair_i[index]), int(self.pairs.pair_j[index])
            grain = i
            where = f"between grains {i} and {j}"
        else:
            grain = -1
            where = "at some contact"
        msg = (
            f"overlap beyond {self.overlap_limit:.0%} of the smaller radius {where}; "
            f"likely cause: time step too large or stiffness too low for σ_n ({hint})"
        )
        return InstabilityError(msg, step=self.steps, grain=grain, cause="overlap")

    def check(self) -> None:
        """Check the state for NaN or grains outside the layer (cheap; run on a schedule)."""
        s = self.state
        pos = s.position[: s.n_free]
        if not np.isfinite(pos).all() or not np.isfinite(s.velocity).all():
            bad = (
                int(np.nonzero(~np.isfinite(pos).all(axis=1))[0][0])
                if not np.isfinite(pos).all()
                else -1
            )
            raise InstabilityError(
                f"NaN in the grain state (grain {bad}) at step {self.steps}",
                step=self.steps,
                grain=bad,
                cause="nan",
            )
        if self.fluid is not None:
            self.fluid.check(self)

    # ------------------------------------------------------------------ measurements
    def stable_dt(self, safety: float = 0.1, stress: float | None = None) -> float:
        """Stable time step [s] (see :func:`time_step`)."""
        stress = self.walls.normal_stress if stress is None else stress
        return time_step(self.contact, self.state, self.box, stress, safety)["dt"]

    def contact_forces(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(pairs (M, 2), normal force (M,) [N], tangential force (M,) [N]) of touching pairs."""
        s = self.state
        p = self.pairs
        fn, ft = engine.pair_forces(
            s.position,
            s.velocity,
            s.omega,
            p.pair_i,
            p.pair_j,
            p.spring,
            p.pconst,
            p.m,
            self.rp,
            self.ip,
        )
        touching = fn > 0.0
        pairs = np.stack([p.pair_i[: p.m], p.pair_j[: p.m]], axis=1)[touching]
        return pairs, fn[touching], ft[touching]

    def diagnostics(self) -> dict[str, float]:
        """Scalars of the time series (SI units): porosity [-], wall_height [m],
        shear_stress τ [Pa], normal_stress (contacts on the top wall) [Pa], friction
        μ_a = τ/σ_n [-], coordination [-], kinetic_energy [J]; with a fluid also
        pressure_mean/min/max [Pa] and porosity_rate [1/s], and with the adjoint grain force
        fluid_shear_stress τ_f = −F_x/(L_x h) [Pa], the fluid's x-traction on the top wall's
        grains. τ and μ_a are the contacts' (the paper's μ_a = τ/σ_n from the forces the
        grains put on the wall); the wall's whole resistance to shear is τ + τ_f."""
        s = self.state
        area = self.box.area
        sigma = self.walls.normal_stress
        fx_top, fy_top = self.walls_state.contact_top
        tau = -fx_top / area
        pairs, fn, _ = self.contact_forces()
        nf = s.n_free
        if nf:
            ends = pairs.ravel()
            coord = float(np.count_nonzero(ends < nf)) / nf
        else:
            coord = 0.0
        ke = self.kinetic_energy()
        out = {
            "porosity": layer_porosity(s, self.box),
            "wall_height": self.box.height,
            "shear_stress": float(tau),
            "normal_stress": float(fy_top / area),
            "friction": float(tau / sigma) if sigma > 0 else float("nan"),
            "coordination": coord,
            "kinetic_energy": ke,
        }
        if self.loading.kind != "velocity":  # the loading's imposed and measured quantities
            w = self.wall
            out["top_velocity"] = float(w[W_V_X])
            out["top_travel"] = float(w[W_TRAVEL])
            out["load_point"] = float(w[W_LOAD_POINT])
            out["drive_stress"] = float(w[W_DRIVE] / area)
            out["normal_load"] = float(normal_load(self.rp, self.ip, float(w[W_TIME])) / area)
        if self.energy_audit:
            out.update(self.energy_terms(ke))
        if self.fluid is not None:
            out.update(self.fluid.diagnostics())
            if self.fluid.params.grain_force == "adjoint":  # (the central force has none)
                out["fluid_shear_stress"] = float(-self.wall[W_FLUID_X_TOP] / area)
        return out

    def kinetic_energy(self) -> float:
        """Kinetic energy of the free grains, translation and rotation [J]."""
        s = self.state
        nf = s.n_free
        v = s.velocity[:nf]
        ke = 0.5 * float((s.mass[:nf] * (v**2).sum(axis=1)).sum())
        return ke + 0.5 * float((s.inertia[:nf] * s.omega[:nf] ** 2).sum())

    def elastic_energy(self) -> float:
        """Elastic energy in the contacts [J] (`poregrain.grains.engine.contact_energy`)."""
        p = self.pairs
        return float(
            engine.contact_energy(
                self.state.position, p.pair_i, p.pair_j, p.spring, p.pconst, p.m, self.rp
            )  # fmt: skip
        )

    def energy_terms(self, kinetic: float | None = None) -> dict[str, float]:
        """The energy audit since it started [J] (``energy_audit=True``; docs/physics.md).

        ``work_contacts``, ``work_fluid``, ``work_gravity``, ``work_drag``: work of each
        force on the free grains; ``work_walls``: what the walls put into the contacts;
        ``dissipation_damping``/``dissipation_friction``: what the contacts dissipated;
        ``energy_elastic``: stored in the contacts now; ``work_tangential_stiffness``: the
        energy the incremental tangential spring gains when its stiffness changes with the
        overlap (the law's own, not the scheme's). ``energy_closure`` = ΔK − (sum of the
        works on the grains): zero to round-off (the integrator's bookkeeping).
        ``energy_residual`` = ΔK + ΔU + dissipation − work of the walls, fluid, gravity,
        drag and tangential stiffness: the energy the time stepping created (> 0) or lost
        (< 0); the fluid counts as an outside force here.

        With a pore fluid, its side too (`FluidField.audit_terms`): ``energy_fluid`` (stored,
        ½ Σ βΦP²V), ``work_fluid_forcing`` (what the grains' compaction put into it),
        ``work_fluid_storage`` (Φ and cell-volume changes at fixed P), ``dissipation_darcy``,
        ``work_fluid_boundary``, ``work_fluid_cavitation``, ``work_fluid_walls`` (the fluid's
        work on the walls), ``energy_fluid_residual`` (the fluid solve's own energy error:
        its backward-Euler damping and splitting) and ``energy_coupling_residual`` =
        forcing + work of the fluid on grains and walls: the energy the two-way coupling
        creates (> 0) or loses (< 0); exact coupling keeps it 0.
        """
        e = self.energy
        if e.size == 0:
            raise ValueError("the energy audit is off: build the Model with energy_audit=True")
        ke = self.kinetic_energy() if kinetic is None else kinetic
        u = self.elastic_energy()
        d_k = ke - e[gp.E_K0]
        d_u = u - e[gp.E_U0]
        on_grains = e[gp.E_WORK_CONTACTS] + e[gp.E_WORK_FLUID] + e[gp.E_WORK_GRAVITY]
        on_grains += e[gp.E_WORK_DRAG]
        outside = e[gp.E_WORK_WALLS] + e[gp.E_WORK_FLUID] + e[gp.E_WORK_GRAVITY]
        outside += e[gp.E_WORK_DRAG]
        out = {
            "energy_elastic": u,
            "work_contacts": float(e[gp.E_WORK_CONTACTS]),
            "work_fluid": float(e[gp.E_WORK_FLUID]),
            "work_gravity": float(e[gp.E_WORK_GRAVITY]),
            "work_drag": float(e[gp.E_WORK_DRAG]),
            "work_walls": float(e[gp.E_WORK_WALLS]),
            "dissipation_damping": float(e[gp.E_DAMPING]),
            "dissipation_friction": float(e[gp.E_FRICTION]),
            "work_tangential_stiffness": float(e[gp.E_STIFFNESS]),
            "energy_closure": float(d_k - on_grains),
            "energy_residual": float(
                d_k + d_u + e[gp.E_DAMPING] + e[gp.E_FRICTION] - outside - e[gp.E_STIFFNESS]
            ),
        }
        if self.fluid is not None:
            side = self.fluid.field.audit_terms(self.box.thickness)
            out.update(side)
            out["energy_coupling_residual"] = (
                side["work_fluid_forcing"] + out["work_fluid"] + side["work_fluid_walls"]
            )
        return out

    def contact_stress(self, pairs: np.ndarray, fn: np.ndarray) -> np.ndarray:
        """Contact-borne mean normal stress of each grain [Pa]: Σ_c R_i F_n / (2 A_i h)."""
        s = self.state
        acc = np.zeros(s.n)
        np.add.at(acc, pairs[:, 0], fn * s.radius[pairs[:, 0]])
        np.add.at(acc, pairs[:, 1], fn * s.radius[pairs[:, 1]])
        return acc / (2.0 * math.pi * s.radius**2 * self.box.thickness)

    def snapshot(self) -> dict[str, np.ndarray]:
        """Copies of the grain fields, contacts and (with a fluid) the grid fields."""
        s = self.state
        pairs, fn, ft = self.contact_forces()
        out = {
            "position": s.position.copy(),
            "radius": s.radius.copy(),
            "velocity": s.velocity.copy(),
            "omega": s.omega.copy(),
            "group": s.group.copy(),
            "contact_stress": self.contact_stress(pairs, fn),
            "contact_pairs": pairs.astype(np.int64),
            "contact_normal_force": fn,
            "contact_tangential_force": ft,
            "box_length": np.float64(self.box.length),
            "y_bottom": np.float64(self.box.y_bottom),
            "y_top": np.float64(self.box.y_top),
        }
        if self.fluid is not None:
            out.update(self.fluid.snapshot(self))
        return out

    # ------------------------------------------------------------------ state for restart
    def get_state(self) -> dict:
        """Everything needed to continue bit-identically."""
        s = self.state
        out = {
            "position": s.position.copy(),
            "velocity": s.velocity.copy(),
            "omega": s.omega.copy(),
            "radius": s.radius.copy(),
            "blocks": np.array([s.n_free, s.n_bottom, s.n_top]),
            "density": s.density,
            "wall": self.wall.copy(),
            "disp": self.disp.copy(),
            "ext": self.ext.copy(),
            "box": np.array(
                [self.box.length, self.box.y_bottom, self.box.y_top, self.box.thickness]
            ),
            "steps": self.steps,
        }
        if self.energy_audit:
            out["energy"] = self.energy.copy()
        out.update(self.pairs.get_state())
        if self.fluid is not None:
            out.update({f"fluid_{k}": v for k, v in self.fluid.get_state().items()})
        return out

    def set_state(self, state: dict) -> None:
        """Continue from `get_state` (today's layout: a checkpoint written by an older
        version is upgraded as it is read, :mod:`poregrain.write.upgrade`)."""
        s = self.state
        if state["position"].shape != s.position.shape:
            raise ValueError(f"checkpoint has {state['position'].shape[0]} grains, model has {s.n}")
        wall = np.asarray(state["wall"])
        if wall.shape != self.wall.shape:
            raise ValueError(
                f"the state's wall has {wall.size} slots, this version's {self.wall.size}: a "
                "state of an older layout (read it with poregrain.write.checkpoint."
                "read_checkpoint, which upgrades it)"
            )
        s.position[:] = state["position"]
        s.velocity[:] = state["velocity"]
        s.omega[:] = state["omega"]
        self.wall[:] = wall
        self.disp[:] = state["disp"]
        self.ext[:] = state["ext"]
        self.box.y_top = float(state["box"][2])
        self.steps = int(state["steps"])
        self.pairs.set_state(state)
        self.force[:] = 0.0
        self._pair_constants()
        if self.energy_audit:  # the audit goes on, or starts here for a state without one
            if "energy" in state:
                self.energy[:] = state["energy"]
            else:
                self.energy[:] = 0.0
                self.energy[gp.E_K0] = self.kinetic_energy()
                self.energy[gp.E_U0] = self.elastic_energy()
        if self.fluid is not None:
            self.fluid.set_state(
                {k[len("fluid_") :]: v for k, v in state.items() if k.startswith("fluid_")}
            )
            clock = self.fluid.field.clock
            if not self.energy_audit:
                clock[fl.C_AUDIT] = 0.0
            elif clock[fl.C_AUDIT] == 0.0 or "energy" not in state:  # starts here
                self.fluid.field.start_audit(self.box.thickness)

    def describe(self) -> dict:
        """Parameters of the model as plain data (for summaries)."""
        out = {
            "contact": asdict(self.contact),
            "walls": asdict(self.walls),
            "loading": asdict(self.loading),
            "top_wall_mass": self.top_wall_mass,
            "grains": {
                "n_free": self.state.n_free,
                "n_bottom": self.state.n_bottom,
                "n_top": self.state.n_top,
                "mean_diameter": self.mean_diameter,
            },
            "box": asdict(self.box),
            "gravity": list(self.gravity),
            "buoyancy": self.buoyancy,
            "skin": self.skin,
            "overlap_limit": self.overlap_limit,
            "energy_audit": self.energy_audit,
        }
        if self.fluid is not None:
            out["fluid"] = self.fluid.describe()
        return out
