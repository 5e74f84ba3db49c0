"""Preparing a layer: loose packing → compaction under σ_n until porosity settles.

The preparation sits above the model (it builds :class:`~poregrain.model.Model` objects to
compact a packing): it imports the model, the grains and the walls, and none of them imports
it (docs/architecture.md, "Layers"). σ_n is the walls' (``walls.normal_stress`` of the
:class:`~poregrain.walls.shear_walls.ShearWalls` the run shears with), given once.

Section 5 of the paper: "Each simulation is initiated by compacting a system of loosely
packed grains under some normal stress, σ_n, until the porosity equilibrates." The paper
does not say how; we:

1. place the free grains on a jittered loose lattice between the rough walls;
2. lower the top wall under σ_n with its speed capped (``max_compaction_speed``) while a
   background drag (``drag`` [1/s]) removes kinetic energy and the contacts are frictionless
   by default (``friction``; frictionless compaction gives the densest packings);
3. stop when the wall carries σ_n through contacts within 1 %, the porosity has changed by
   less than ``tolerance`` over the last chunk, and the kinetic energy per grain is below
   1e-9 of the elastic work scale; velocities and spins are then zeroed.

``compaction = "fast"`` (preparation version 3, :func:`compact_fast`) compresses the loose
lattice uniformly at a high speed, then sweeps it at 8 m/s and settles it with the same
test; it takes 6x (24 MPa) to 14x (2.4 MPa) fewer steps for the 24x70 layer and its
cost grows as the rows, not as their square (docs/physics.md, "Preparation").

The ``"loose"`` variant (U14) then removes free grains that carry no load, the
least-loaded first, until the layer reaches ``loose_porosity`` (default 0.2385, the
paper's U14), or, with ``loose_rule = "contacts"``, those with fewer than
``rattler_contacts`` contacts, repeatedly (docs/physics.md, "Preparation").

Packings are cached as ``.npz`` files keyed by every parameter that shapes them, so a layer
is prepared once per machine and reused (``POREGRAIN_CACHE`` or ``~/.cache/poregrain``).
A file is written through a unique temporary file and ``os.replace``, so a reader never
sees a half-written one; processes preparing the same layer at once (``campaign
--workers N`` on a cold cache) serialise on an ``fcntl.flock`` of ``<file>.lock``: the
first computes it, the others wait and then read it. An unreadable cache file is computed
again and replaced.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from .checks import require, require_choice
from .errors import ConfigError
from .grains.hertz_mindlin import HertzMindlin
from .grains.packing import layer_porosity, loose_packing
from .model import Model
from .state import W_V_TOP, W_Y_TOP, Box, GrainState
from .walls.shear_walls import ShearWalls

#: 2: masses and the layer thickness through the C library's pow
#: (:mod:`poregrain.libm`), so that a seed prepares the same layer on every CPU; layers
#: cached by version 1 on AVX-512 machines differ and are prepared again.
PREPARATION_VERSION = 2

#: The opt-in fast compaction (``compaction = "fast"``, :func:`compact_fast`): version 3 of
#: the preparation, in the cache key with its name, so fast and standard packings never mix.
FAST_PREPARATION_VERSION = 3

#: ``prepare_layer``'s compactions: the default one (:func:`compact`, version 2) and the
#: fast one (:func:`compact_fast`, version 3).
COMPACTIONS = ("standard", "fast")


def cache_dir(path: str | os.PathLike | None = None) -> Path:
    """Directory of cached packings."""
    if path:
        return Path(path)
    env = os.environ.get("POREGRAIN_CACHE")
    if env:
        return Path(env)
    return Path.home() / ".cache" / "poregrain"


def _key(params: dict) -> str:
    text = json.dumps(params, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@contextlib.contextmanager
def _cache_lock(path: Path) -> Iterator[None]:
    """Hold an exclusive ``flock`` on ``<path>.lock`` unless ``path`` already exists.

    Where ``fcntl`` is missing (Windows) nothing is locked: two processes may then both
    compute a layer, but the atomic replace still keeps every reader safe.
    """
    if path.exists():
        yield
        return
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_suffix(".lock"), "a") as handle:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle.fileno(), fcntl.LOCK_UN)


def _read_cache(path: Path, density: float) -> tuple[GrainState, Box, dict] | None:
    """The cached layer at ``path``, or None if it is missing or unreadable."""
    if not path.exists():
        return None
    try:
        with np.load(path) as data:
            blocks = data["blocks"]
            state = GrainState(
                data["position"],
                np.zeros_like(data["position"]),
                np.zeros(data["radius"].shape[0]),
                data["radius"],
                int(blocks[0]),
                int(blocks[1]),
                int(blocks[2]),
                density,
            )
            state.contacts = {k: data[k] for k in ("pair_i", "pair_j", "pair_spring")}
            b = data["box"]
            box = Box(float(b[0]), float(b[1]), float(b[2]), float(b[3]))
            report = json.loads(str(data["report"]))
    except Exception:  # truncated or foreign file (no springs, say): prepare the layer again
        return None
    report["cache"] = str(path)
    report["from_cache"] = True
    return state, box, report


def _write_cache(path: Path, state: GrainState, box: Box, report: dict) -> None:
    """Write the layer to ``path`` through a unique temporary file and ``os.replace``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".npz.tmp", dir=path.parent)
    try:
        contacts = state.contacts or {}
        with os.fdopen(fd, "wb") as handle:
            np.savez(
                handle,
                **{k: contacts[k] for k in ("pair_i", "pair_j", "pair_spring") if k in contacts},
                position=state.position,
                radius=state.radius,
                blocks=np.array([state.n_free, state.n_bottom, state.n_top]),
                box=np.array([box.length, box.y_bottom, box.y_top, box.thickness]),
                report=json.dumps(report),
            )
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def compact(
    state: GrainState,
    box: Box,
    contact: HertzMindlin,
    walls: ShearWalls,
    friction: float = 0.0,
    drag: float = 2e4,
    max_speed: float = 4.0,
    tolerance: float = 1e-5,
    max_steps: int = 2_000_000,
    chunk: int = 2000,
    progress: Callable[[int, dict], None] | None = None,
) -> dict:
    """Compact ``state`` in place under the σ_n of ``walls`` (``walls.normal_stress`` [Pa],
    the walls otherwise at rest, their top in the ``"compact"`` mode capped at ``max_speed``
    [m/s]); returns a report dict."""
    normal_stress = walls.normal_stress
    walls = replace(
        walls, shear_velocity=0.0, wall_mass=None, top="compact", max_compaction_speed=max_speed
    )
    model = Model(state, box, replace(contact, friction=friction), walls, drag=drag)
    dt = model.stable_dt()
    steps = 0
    last = None
    settled = False
    mean_r = float(state.radius[: state.n_free].mean())
    energy_scale = normal_stress * box.thickness * (2 * mean_r) ** 2 * 1e-9 + 1e-300
    while steps < max_steps:
        model.advance(chunk, dt)
        steps += chunk
        d = model.diagnostics()
        phi = d["porosity"]
        balance = abs(d["normal_stress"] / normal_stress - 1.0) if normal_stress > 0 else 0.0
        ke_per_grain = d["kinetic_energy"] / max(state.n_free, 1)
        if progress is not None:
            progress(steps, d)
        if (
            last is not None
            and abs(phi - last) < tolerance
            and balance < 0.01
            and ke_per_grain < energy_scale
        ):
            settled = True
            break
        last = phi
    state.velocity[:] = 0.0
    state.omega[:] = 0.0
    # the springs that hold a frictional packing, for a run that starts from them
    pairs = model.pairs.get_state()
    state.contacts = {k: pairs[k] for k in ("pair_i", "pair_j", "pair_spring")}
    box.y_top = float(model.wall[W_Y_TOP])
    return {
        "steps": steps,
        "dt": dt,
        "settled": settled,
        "porosity": layer_porosity(state, box),
        "contact_normal_stress": float(model.diagnostics()["normal_stress"]),
    }


def _drag_for_speed(model: Model, normal_stress: float, speed: float, limit: float) -> float:
    """A drag [1/s] under which half of σ_n can push all the free grains at ``speed``
    [m/s]: ½ σ_n L_x h / (M_free · speed) (σ_n = ``normal_stress`` [Pa]), at most ``limit``
    [1/s]."""
    s = model.state
    mass = float((1.0 / s.inv_mass[: s.n_free]).sum())
    force = normal_stress * model.box.length * model.box.thickness
    return min(float(limit), 0.5 * force / (mass * speed))


def compact_fast(
    state: GrainState,
    box: Box,
    contact: HertzMindlin,
    walls: ShearWalls,
    friction: float = 0.0,
    drag: float = 5e3,
    max_speed: float = 4.0,
    fast_speed: float = 80.0,
    slow_speed: float = 8.0,
    slow_porosity: float = 0.30,
    tolerance: float = 1e-5,
    max_steps: int = 2_000_000,
    chunk: int = 2000,
    progress: Callable[[int, dict], None] | None = None,
) -> dict:
    """Compact ``state`` in place as :func:`compact` does, in fewer steps (preparation v3).

    The loose lattice is compressed affinely instead of being swept up by the top wall: the
    free grains start with the downward velocity of a uniform compression, ``fast_speed``
    [m/s] at the top wall and zero at the bottom one, so that neighbours close their gaps
    at ``fast_speed`` / rows instead of at the wall's speed. The phases:

    1. *fast*: no drag and the top wall (``"compact"`` mode) capped at ``fast_speed``: the
       grains fly ballistically (a uniform compression stays uniform) until their gaps
       close and the layer's porosity reaches ``slow_porosity`` [-] (above any settled one);
    2. *slow*: the grains' velocities scaled down by ``slow_speed / fast_speed``, the wall
       capped at ``slow_speed`` [m/s], a drag under which half of σ_n can push all the
       free grains at that speed (at most ``drag``), until the contacts carry 95 % of σ_n;
    3. *settle*: drag ``drag`` [1/s] (a quarter of :func:`compact`'s: a tall layer creeps
       to its settled porosity sooner under less drag), the cap ``max_speed`` [m/s] and
       :func:`compact`'s settle test (σ_n within 1 %, porosity change below ``tolerance``
       per ``chunk`` steps, kinetic energy per grain below 1e-9 of the elastic work scale),
       then velocities and spins zeroed.

    The fast and slow phases take steps in proportion to the rows (the wall moves at a set
    speed over a height ∝ rows), the settle phase 10 000-30 000: the 24x70 layer settles in
    52 000-56 000 steps at 24 MPa (:func:`compact`: 326 000) and 40 000-44 000 at 2.4 MPa
    (572 000), the 24x280 layer at 2.4 MPa in 116 000.

    Returns a report dict as :func:`compact`'s, with the steps of each phase.
    """
    normal_stress = walls.normal_stress
    base = replace(walls, shear_velocity=0.0, wall_mass=None, top="compact")
    model = Model(
        state,
        box,
        replace(contact, friction=friction),
        replace(base, max_compaction_speed=fast_speed),
        drag=0.0,
    )
    dt = model.stable_dt()
    nf = state.n_free
    mean_r = float(state.radius[:nf].mean())
    energy_scale = normal_stress * box.thickness * (2 * mean_r) ** 2 * 1e-9 + 1e-300
    grain_area = (
        np.pi * (state.radius[:nf] ** 2).sum() + 0.5 * np.pi * (state.radius[nf:] ** 2).sum()
    )
    y_slow = box.y_bottom + grain_area / ((1.0 - slow_porosity) * box.length)
    phases = {"fast": 0, "slow": 0, "settle": 0}
    steps = 0

    def run(n: int, phase: str) -> dict:
        nonlocal steps
        model.advance(n, dt)
        steps += n
        phases[phase] += n
        d = model.diagnostics()
        if progress is not None:
            progress(steps, d)
        return d

    # 1. fast: a uniform compression at fast_speed
    height = box.y_top - box.y_bottom
    if box.y_top > y_slow:
        model.set_drag(0.0)
        state.velocity[:nf, 1] = -fast_speed * (state.position[:nf, 1] - box.y_bottom) / height
        model.wall[W_V_TOP] = -fast_speed
        while steps < max_steps and model.wall[W_Y_TOP] > y_slow:
            left = (model.wall[W_Y_TOP] - y_slow) / (fast_speed * dt)
            d = run(int(min(chunk, max(left, 1.0))) + 1, "fast")
            if d["normal_stress"] > 0.95 * normal_stress:
                break  # jammed above y_slow
        # 2. slow: the same compression at max_speed
        scale = slow_speed / fast_speed
        state.velocity[:nf] *= scale
        model.wall[W_V_TOP] *= scale
    model.set_walls(replace(base, max_compaction_speed=slow_speed))
    model.set_drag(_drag_for_speed(model, normal_stress, slow_speed, drag))
    while steps < max_steps:
        d = run(chunk, "slow")
        if d["normal_stress"] > 0.95 * normal_stress:
            break
    # 3. settle as compact() does
    model.set_walls(replace(base, max_compaction_speed=max_speed))
    model.set_drag(drag)
    last = None
    settled = False
    while steps < max_steps:
        d = run(chunk, "settle")
        phi = d["porosity"]
        balance = abs(d["normal_stress"] / normal_stress - 1.0) if normal_stress > 0 else 0.0
        if (
            last is not None
            and abs(phi - last) < tolerance
            and balance < 0.01
            and d["kinetic_energy"] / max(nf, 1) < energy_scale
        ):
            settled = True
            break
        last = phi
    state.velocity[:] = 0.0
    state.omega[:] = 0.0
    pairs = model.pairs.get_state()
    state.contacts = {k: pairs[k] for k in ("pair_i", "pair_j", "pair_spring")}
    box.y_top = float(model.wall[W_Y_TOP])
    return {
        "steps": steps,
        "dt": dt,
        "settled": settled,
        "porosity": layer_porosity(state, box),
        "contact_normal_stress": float(model.diagnostics()["normal_stress"]),
        "phase_steps": phases,
    }


def _touching(state: GrainState, box: Box, contact: HertzMindlin) -> tuple[np.ndarray, np.ndarray]:
    """(pairs (M, 2), normal force (M,) [N]) of the touching pairs of a layer at rest."""
    pairs, fn, _ = Model(state, box, contact, ShearWalls(shear_velocity=0.0)).contact_forces()
    return pairs, fn


def remove_rattlers(
    state: GrainState, box: Box, contact: HertzMindlin, min_contacts: int = 1
) -> GrainState:
    """Remove the free grains that carry no load: the paper's "loose" preparation (U14).

    Free grains with fewer than ``min_contacts`` touching neighbours (free or wall grains)
    are removed, repeatedly — a removal can leave a neighbour below the count — until none
    is left (the ``min_contacts``-core of the contact network). ``min_contacts = 1`` is the
    paper's literal rule ("all grains that have no contacting neighbors"); ``3`` is the
    stability count of a nearly frictionless disc in 2D (d + 1 contacts), the usual rattler
    definition of jammed packings, for a layer compacted with low friction.
    """
    pairs, _ = _touching(state, box, contact)
    keep = np.ones(state.n, dtype=bool)
    nf = state.n_free
    while True:
        live = keep[pairs[:, 0]] & keep[pairs[:, 1]]
        count = np.bincount(pairs[live].ravel(), minlength=state.n)
        drop = keep & (count < int(min_contacts))
        drop[nf:] = False
        if not drop.any():
            break
        keep &= ~drop
    return _keep(state, keep)


def grain_load(state: GrainState, box: Box, contact: HertzMindlin) -> np.ndarray:
    """Load of each grain: the sum of its contacts' normal forces over its radius [N/m].

    Proportional to the grain's mean stress (the trace of its Love–Weber stress tensor over
    its area, up to a constant), so a grain in a stress chain ranks high and a rattler
    (no contact) is zero.
    """
    pairs, fn = _touching(state, box, contact)
    load = np.bincount(pairs[:, 0], weights=fn, minlength=state.n)
    load += np.bincount(pairs[:, 1], weights=fn, minlength=state.n)
    return load / state.radius


def _keep(state: GrainState, keep: np.ndarray) -> GrainState:
    return GrainState(
        state.position[keep],
        state.velocity[keep],
        state.omega[keep],
        state.radius[keep],
        int(keep[: state.n_free].sum()),
        state.n_bottom,
        state.n_top,
        state.density,
    )


def remove_least_loaded(
    state: GrainState, box: Box, contact: HertzMindlin, porosity: float
) -> tuple[GrainState, dict]:
    """Loosen a compacted layer to ``porosity`` by removing its least-loaded free grains.

    The paper's loose layer (U14) is its dense one with "all grains that have no contacting
    neighbors, and thus are not participating in stress chains" removed, giving 0.2385 from
    0.1719. Our compacted layers hold fewer grains without contacts than that (docs/physics.md,
    "Preparation"), so we continue the paper's ranking: the free grains are ordered by their
    load (:func:`grain_load`; grains without contacts, load 0, first, ties by index) and
    removed in that order until the layer's porosity (:func:`layer_porosity`) is the nearest
    it can be to ``porosity`` (within half a grain's area). The removed grains carry the
    smallest share of the network's load that any removal of that many grains could, so the
    stress chains that hold σ_n stay; the report's ``removed_load_share`` says how much.
    A layer already at or above ``porosity`` is returned unchanged.

    Returns (loose state, report with ``removed``, ``removed_load_share``, ``porosity``).
    """
    nf = state.n_free
    load = grain_load(state, box, contact)
    order = np.argsort(load[:nf], kind="stable")
    area = np.pi * state.radius[order] ** 2
    excess = (porosity - layer_porosity(state, box)) * box.length * box.height
    n = 0
    if excess > 0:
        removed = np.concatenate([[0.0], np.cumsum(area)])
        n = int(np.argmin(np.abs(removed - excess)))
    keep = np.ones(state.n, dtype=bool)
    keep[order[:n]] = False
    total = float(load[:nf].sum())
    share = float(load[order[:n]].sum() / total) if total > 0 else 0.0
    loose = _keep(state, keep)
    return loose, {
        "removed": n,
        "removed_load_share": share,
        "porosity": layer_porosity(loose, box),
    }


def prepare_layer(
    columns: int = 24,
    rows: int = 36,
    diameter: float = 1e-3,
    walls: ShearWalls | None = None,
    contact: HertzMindlin | None = None,
    seed: int = 1,
    preparation: str = "dense",
    friction: float = 0.1,
    rattler_contacts: int = 3,
    loose_rule: str = "least_loaded",
    loose_porosity: float = 0.2385,
    compaction: str = "standard",
    cache: str | os.PathLike | None = None,
    use_cache: bool = True,
    progress: Callable[[int, dict], None] | None = None,
) -> tuple[GrainState, Box, dict]:
    """A compacted layer of ``columns × rows`` free grains between rough walls.

    Args:
        columns: grains per wall (layer width ≈ ``columns`` diameters).
        rows: free grains = ``columns × rows`` (before the loose variant removes some).
        diameter: mean grain diameter d [m].
        walls: the walls the layer is sheared with (default ``ShearWalls()``): the
            compaction is under their σ_n, ``walls.normal_stress`` [Pa] (validated once, by
            ``ShearWalls``); their other settings do not shape the packing.
        contact: grain material (friction of the compaction is ``friction``).
        seed: RNG seed of the packing.
        preparation: ``"dense"`` or ``"loose"`` (free grains removed after compaction).
        friction: contact friction during compaction.
        rattler_contacts: the ``"contacts"`` rule removes the free grains with fewer
            contacts than this, repeatedly (:func:`remove_rattlers`).
        loose_rule: how ``"loose"`` removes grains: ``"least_loaded"`` (the least-loaded
            grains until ``loose_porosity``, :func:`remove_least_loaded`) or
            ``"contacts"`` (by contact count, ``rattler_contacts``).
        loose_porosity: the ``"least_loaded"`` rule's target 2D porosity [-].
        compaction: ``"standard"`` (:func:`compact`, preparation version 2, the packings
            of every committed result) or ``"fast"`` (:func:`compact_fast`, version 3: a
            uniform compression of the loose lattice, 6-14x fewer steps for the 24x70
            layer; other packings of the same seed's grains, cached apart).
        cache: cache directory (default ``POREGRAIN_CACHE`` or ``~/.cache/poregrain``).
        use_cache: read/write the cache.
        progress: ``progress(steps, diagnostics)`` after each chunk.

    Returns:
        (state, box, report) where report holds the porosity, steps and cache file.

    Raises:
        ConfigError: (naming ``layer.rows``) when the compaction has not settled within its
            step limit (:func:`compact`'s ``max_steps``); nothing is cached then; (naming
            ``walls``) when ``walls`` is not a ``ShearWalls``.

    Example:
        >>> from poregrain import ShearWalls
        >>> state, box, report = prepare_layer(12, 12, walls=ShearWalls(normal_stress=2.4e6),
        ...                                    seed=3)  # doctest: +SKIP
    """
    walls = ShearWalls() if walls is None else walls
    if not isinstance(walls, ShearWalls):
        raise ConfigError(
            f"prepare_layer: walls = {walls!r} is not a ShearWalls; the compaction's sigma_n "
            "is the walls' own, e.g. walls=ShearWalls(normal_stress=2.4e6)",
            "walls",
            walls,
        )
    normal_stress = walls.normal_stress
    contact = contact or HertzMindlin()
    require("layer.columns", columns, isinstance(columns, int) and columns >= 3, "an int >= 3")
    require("layer.rows", rows, isinstance(rows, int) and rows >= 1, "an int >= 1")
    require("layer.diameter", diameter, diameter > 0, "> 0 [m]")
    require_choice("layer.preparation", preparation, ("dense", "loose"))
    require_choice("layer.loose_rule", loose_rule, ("least_loaded", "contacts"))
    require("layer.loose_porosity", loose_porosity, 0.0 < loose_porosity < 1.0, "in (0, 1)")
    require_choice("layer.compaction", compaction, COMPACTIONS)
    fast = compaction == "fast"
    params = {
        "version": FAST_PREPARATION_VERSION if fast else PREPARATION_VERSION,
        "columns": columns,
        "rows": rows,
        "diameter": diameter,
        "normal_stress": normal_stress,
        "seed": seed,
        "friction": friction,
        "material": asdict(replace(contact, friction=0.0)),
    }
    if fast:  # the standard key stays as it was: its cached layers stay valid
        params["compaction"] = compaction
    path = cache_dir(cache) / f"layer_{columns}x{rows}_{_key(params)}.npz"
    # concurrent preparers of one layer: the first computes it, the others wait and read
    with _cache_lock(path) if use_cache else contextlib.nullcontext():
        cached = _read_cache(path, contact.density) if use_cache else None
        if cached is not None:
            state, box, report = cached
        else:
            state, box = loose_packing(columns, rows, diameter, seed, contact.density)
            squeeze = compact_fast if fast else compact
            report = squeeze(state, box, contact, walls, friction, progress=progress)
            if fast:
                report["compaction"] = compaction
            if not report["settled"]:
                raise ConfigError(
                    f"the {columns}x{rows} layer did not settle under sigma_n = "
                    f"{normal_stress:.3g} Pa in {report['steps']} compaction steps (porosity "
                    f"{report['porosity']:.4f}, contacts carry "
                    f"{report['contact_normal_stress'] / normal_stress:.2f} sigma_n): the "
                    "wall's descent is slowed by the drag on every grain it pushes, so tall "
                    "layers and low sigma_n compact slowly; use fewer layer.rows or a higher "
                    "walls.normal_stress",
                    "layer.rows",
                    rows,
                )
            report["dense_porosity"] = report["porosity"]
            if use_cache:
                _write_cache(path, state, box, report)
            report["cache"] = str(path) if use_cache else ""
            report["from_cache"] = False
    if preparation == "loose":
        report["loose_rule"] = loose_rule
        if loose_rule == "least_loaded":
            state, removal = remove_least_loaded(state, box, contact, loose_porosity)
            report["loose_porosity"] = float(loose_porosity)
            report["removed_load_share"] = removal["removed_load_share"]
        else:
            state = remove_rattlers(state, box, contact, rattler_contacts)
            report["rattler_contacts"] = int(rattler_contacts)
        report["removed_rattlers"] = int(columns * rows - state.n_free)
        report["porosity"] = layer_porosity(state, box)
    return state, box, report
