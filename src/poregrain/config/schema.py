"""The configuration schema: tables built from the parameter classes, and the tables without one.

``[grains]``, ``[walls]`` and ``[fluid]`` come from the constructors' field metadata
(:data:`CONSTRUCTORS`, :func:`poregrain.parameters.fields_of`): a keyword declared with
:func:`~poregrain.parameters.parameter` is a key here, with its default, unit, range and doc.
``[fluid]`` adds ``enabled`` (no fluid = ``fluid=None``), and its ``bottom``/``top`` keywords
are sub-tables (``[fluid.bottom] kind = "partially_drained" …``) built from the boundary
condition classes (:data:`SUBTABLE_KINDS`). ``[run]``, ``[layer]`` and ``[gravity]`` have no
parameter class and keep their fields here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from poregrain.fluid.boundary_conditions import BOUNDARY_KINDS
from poregrain.fluid.pore_fluid import PoreFluid
from poregrain.grains.hertz_mindlin import HertzMindlin
from poregrain.parameters import Field, fields_of
from poregrain.walls.loading import Loading
from poregrain.walls.shear_walls import ShearWalls

#: Configuration table → the parameter class built from it (``runner.build_model``).
CONSTRUCTORS: dict[str, type] = {
    "grains": HertzMindlin,
    "walls": ShearWalls,
    "loading": Loading,
    "fluid": PoreFluid,
}

#: What a sub-table (a ``dict`` field) may hold: ``kind`` → the class built from it.
SUBTABLE_KINDS: dict[str, type] = dict(BOUNDARY_KINDS)


def _f(name: str, default: float, doc: str, unit: str = "", **kw: Any) -> Field:
    return Field(name, float, float(default), doc, unit, **kw)


def _positive(name: str, default: float, doc: str, unit: str = "", **kw: Any) -> Field:
    return _f(name, default, doc, unit, minimum=0.0, exclusive_minimum=True, **kw)


def _nonneg(name: str, default: float, doc: str, unit: str = "", **kw: Any) -> Field:
    return _f(name, default, doc, unit, minimum=0.0, **kw)


@dataclass(frozen=True)
class TableSchema:
    """One table of the configuration: its name, doc and fields (in documentation order)."""

    name: str
    doc: str
    fields: tuple[Field, ...]


_RUN = TableSchema(
    "run",
    "Clock, stop criteria, scheduling of outputs and checkpoints.",
    (
        _positive("duration", 0.02, "simulated shear time (stop time)", "s"),
        Field("seed", int, 1, "random seed of the packing", minimum=0),
        _nonneg("dt", 0.0, "time step", "s", note="0 = automatic from the contact stiffness"),
        _f(
            "dt_safety",
            0.1,
            "fraction of the critical contact time step used when dt = 0",
            minimum=0.0,
            exclusive_minimum=True,
            maximum=0.3,
        ),
        Field(
            "parallel",
            bool,
            False,
            "use all cores (one parallel region per chunk of steps; results depend on "
            "the thread count, not on timing)",
        ),
        Field(
            "energy_audit",
            bool,
            False,
            "add the energy audit to the time series (work of the walls, the fluid and "
            "gravity on the grains, contact dissipation, elastic energy, the residual; "
            "docs/physics.md); runs on one core",
        ),
        _nonneg(
            "wall_time_limit",
            0.0,
            "stop (with a checkpoint) after this much wall time",
            "s",
            note="0 = none",
        ),
        _positive("checkpoint_interval", 300.0, "wall time between checkpoints", "s"),
        _positive(
            "output_interval",
            1e-5,
            "simulated time between scalar outputs (Φ̄, P̄, P extrema, μ_a; fine enough "
            "for the rate windows of the drained analysis, docs/physics.md)",
            "s",
        ),
        _positive("snapshot_interval", 5e-3, "simulated time between field snapshots", "s"),
        _nonneg(
            "snapshot_burst_start",
            0.0,
            "start of a window of extra, denser snapshots (e.g. around an event found in an "
            "earlier run of the same configuration and seed: the rerun follows the same "
            "trajectory); no window while snapshot_burst_end <= snapshot_burst_start",
            "s",
        ),
        _nonneg("snapshot_burst_end", 0.0, "end of the dense-snapshot window", "s"),
        _positive(
            "snapshot_burst_interval",
            1e-4,
            "simulated time between snapshots inside the window (at most 10000 in it)",
            "s",
        ),
        _f(
            "steady_from",
            0.5,
            "start of the steady-state window for averages, as a fraction of duration",
            minimum=0.0,
            maximum=1.0,
            exclusive_maximum=True,
        ),
        Field("progress", bool, True, "show a progress bar"),
    ),
)

_LAYER = TableSchema(
    "layer",
    "Size and preparation of the granular layer.",
    (
        Field("columns", int, 24, "layer width in mean grain diameters", minimum=3),
        Field("rows", int, 36, "layer height in mean grain diameters (about 2ζ/d)", minimum=1),
        _positive("diameter", 1e-3, "mean grain diameter d", "m"),
        Field(
            "preparation",
            str,
            "dense",
            "initial packing: compacted (dense) or with "
            "grains without contacts removed (loose, U14)",
            choices=("dense", "loose"),
        ),
        _nonneg(
            "preparation_friction",
            0.1,
            "grain friction during compaction (0.1 gives 2D porosity 0.174 for the "
            "24x70 layer at 2.4 MPa; the paper reports 0.1719)",
        ),
        Field(
            "compaction",
            str,
            "standard",
            "how the loose lattice is compacted: standard (preparation version 2, the wall "
            "sweeps it at 4 m/s; every committed result) or fast (version 3: a uniform "
            "compression, then an 8 m/s sweep and the same settle test; 6-14x fewer steps "
            "for 24x70, steps growing as the rows; other packings of the same grains)",
            choices=("standard", "fast"),
        ),
        Field(
            "loose_rule",
            str,
            "least_loaded",
            "how the loose preparation removes free grains from the compacted layer: the "
            "least-loaded first (grains without contacts, then the weakest) until "
            "loose_porosity, or by contact count (rattler_contacts, repeatedly; its porosity "
            "depends on the packing: 0.24-0.30 for the 24x70 layer at 2.4 MPa)",
            choices=("least_loaded", "contacts"),
        ),
        _f(
            "loose_porosity",
            0.2385,
            "loose preparation, least_loaded rule: target 2D porosity, reached within half a "
            "grain's area (0.2385: the paper's U14)",
            minimum=0.0,
            maximum=1.0,
            exclusive_minimum=True,
            exclusive_maximum=True,
        ),
        Field(
            "rattler_contacts",
            int,
            3,
            "loose preparation, contacts rule: free grains with fewer contacts are removed, "
            "repeatedly (3: the 2D stability count of a nearly frictionless disc; 1: only "
            "grains without contacts, the paper's literal rule)",
            minimum=1,
        ),
        Field(
            "contact_history",
            bool,
            False,
            "start the run from the contact springs of the preparation, so that a packing "
            "compacted with friction starts at rest (dense only; false: springs start at "
            "zero, and a friction-0.5 packing at 0.15 MPa then compacts 68 µm in its first "
            "1.2 ms)",
        ),
        Field(
            "packing_cache",
            str,
            "",
            "directory of cached packings",
            note='"" = default cache directory',
        ),
    ),
)

_GRAVITY = TableSchema(
    "gravity",
    "Body force on grains (and fluid).",
    (
        _f("x", 0.0, "gravity along x", "m/s²"),
        _f("y", 0.0, "gravity along y", "m/s²"),
        Field("buoyancy", bool, True, "subtract the fluid's hydrostatic weight"),
    ),
)

#: Keys of a constructor's table that the constructor does not take.
_EXTRA: dict[str, tuple[Field, ...]] = {
    "fluid": (Field("enabled", bool, True, "couple a pore fluid (false = dry grains)"),),
}

_TABLE_DOC = {
    "grains": "Hertz–Mindlin contact law and grain material (Eqs. 4–7).",
    "walls": "Rough shear walls: bottom fixed, top under σ_n moving at V_sh.",
    "loading": "How the top wall is driven along x (walls/loading.py): constant V_sh (Table 1), "
    "velocity steps, spring-slider, stress control, cyclic shear.",
    "fluid": "Pore fluid: Eq. 15 on a grid, Carman–Kozeny permeability (Eq. 24), boundaries.",
}


def constructor_table(name: str, cls: type, doc: str = "") -> TableSchema:
    """The schema of a table built from the parameter class ``cls`` (its configuration
    fields, after the table's extra keys); a sub-table's default is the TOML table of its
    default object."""
    fields = []
    for f in fields_of(cls, config_only=True):
        if f.type is dict:
            f = Field(f.name, dict, subtable_of(f.default), f.doc, note=f.note)
        fields.append(f)
    return TableSchema(name, doc, (*_EXTRA.get(name, ()), *fields))


def subtable_of(obj: Any) -> dict[str, Any]:
    """``{"kind": ..., **fields}`` of a sub-table object (a boundary condition), as TOML."""
    out: dict[str, Any] = {"kind": type(obj).kind}
    for f in fields_of(type(obj), config_only=True):
        value = getattr(obj, f.name)
        out[f.name] = f.off if value is None else value
    return out


def subtable_fields() -> dict[str, tuple[Field, tuple[str, ...]]]:
    """Every key a sub-table may hold → (its :class:`Field`, the kinds that take it);
    ``kind`` first. A key shared by several kinds must be declared alike in each."""
    kinds = tuple(SUBTABLE_KINDS)
    out: dict[str, tuple[Field, tuple[str, ...]]] = {
        "kind": (Field("kind", str, kinds[0], "boundary condition", choices=kinds), kinds)
    }
    for kind, cls in SUBTABLE_KINDS.items():
        for f in fields_of(cls, config_only=True):
            if f.name in out:
                known, users = out[f.name]
                assert (known.unit, known.bounds()) == (f.unit, f.bounds()), f.name
                out[f.name] = (known, (*users, kind))
            else:
                out[f.name] = (f, (kind,))
    return out


def kind_defaults(kind: str) -> dict[str, Any]:
    """The sub-table of ``kind`` with its defaults (required keys absent)."""
    out: dict[str, Any] = {"kind": kind}
    for f in fields_of(SUBTABLE_KINDS[kind], config_only=True):
        if f.default is not None:
            out[f.name] = f.default
    return out


def kind_keys(kind: str) -> tuple[str, ...]:
    """The keys a sub-table of ``kind`` takes, ``kind`` first, in declaration order."""
    return ("kind", *(f.name for f in fields_of(SUBTABLE_KINDS[kind], config_only=True)))


def build_schema(constructors: Mapping[str, type]) -> dict[str, dict[str, Field]]:
    """Table name → key → :class:`Field`, in documentation order, for these constructors."""
    tables = [
        _RUN,
        _LAYER,
        *(constructor_table(n, c, _TABLE_DOC.get(n, "")) for n, c in constructors.items()),
        _GRAVITY,
    ]
    return {t.name: {f.name: f for f in t.fields} for t in tables}


#: The schema: section name → field name → :class:`Field`, in documentation order.
SCHEMA: Mapping[str, Mapping[str, Field]] = build_schema(CONSTRUCTORS)
#: One-line doc of each section.
SECTION_DOC: dict[str, str] = {t.name: t.doc for t in (_RUN, _LAYER, _GRAVITY)} | {
    name: _TABLE_DOC.get(name, "") for name in CONSTRUCTORS
}
#: Every ``section.key`` and ``section.subtable.key`` (for did-you-mean).
ALL_KEYS: list[str] = [
    f"{s}.{k}" if f.type is not dict else f"{s}.{k}.{sub}"
    for s, fields in SCHEMA.items()
    for k, f in fields.items()
    for sub in (subtable_fields() if f.type is dict else (None,))
]


def defaults() -> dict[str, dict[str, Any]]:
    """A fresh ``{section: {key: default}}`` (sub-tables as fresh dicts)."""
    return {
        s: {k: dict(f.default) if f.type is dict else f.default for k, f in fields.items()}
        for s, fields in SCHEMA.items()
    }


def _check_defaults() -> None:
    """The defaults must satisfy their own schema (checked at import)."""
    for fields in SCHEMA.values():
        for f in fields.values():
            if f.type is dict:
                assert f.default["kind"] in SUBTABLE_KINDS, f.name
            else:
                assert f.check(f.default) == f.default, f.name


_check_defaults()
