"""The source tree's shape (issue 13): small modules, no import circle, one-way layers of the
core, short kernel signatures.

Static checks with :mod:`ast` over ``src/poregrain``; nothing is imported.

* every ``.py`` module has at most :data:`MAX_LINES` lines;
* the imports among poregrain modules form no circle. Every ``import``/``from … import``
  counts, wherever it stands: at module level, inside a function (a lazy import dodges the
  import-time error of a circle, not the circle), and under ``if TYPE_CHECKING:``. An edge
  goes to the module named; ``from pkg import name`` goes to ``pkg.name`` when that is a
  module, else to ``pkg`` (its ``__init__``). Parent packages run implicitly by an import
  are not edges (every module would otherwise meet ``poregrain/__init__``);
* the core's layers (:data:`LAYERS`, docs/architecture.md "Layers") are one-way: a module of
  the core imports modules of its own layer or of a lower one, never of a higher layer and
  never a module outside the core (the core sits below everything else);
* the core and the studies are apart (issue 28; docs/architecture.md, "The core and the
  studies"): every module belongs to one of :data:`CORE` (the model and its parts, the
  simulation, the configuration, the I/O), :data:`APPLICATION` (the runner, the CLI),
  :data:`STUDIES` (analysis, plot, validation, ensemble, paper) or :data:`DEPRECATED`; a core
  module imports only core modules; a study package imports none of the packages
  :data:`APART` lists for it (the generic ensemble machinery nothing of the paper's); no
  module imports a deprecated path;
* no packed array (:data:`PACKED`: the per-pair constants, the grains' and the fluid's
  parameters, the wall state, the fluid's clock) is indexed by a number: its slots and
  columns are named (``pconst[p, PC_KN]``, ``rparams[RP_BETA]``, ``wall[W_Y_TOP]``);
* no function decorated with Numba's ``njit`` (``@njit``, ``@njit(...)``, ``@numba.njit``,
  ``@nb.njit(...)``) takes more than :data:`MAX_KERNEL_ARGS` parameters.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = "poregrain"
MAX_LINES = 650
MAX_KERNEL_ARGS = 20
#: Names of the packed arrays whose slots are named constants (never indexed by a number)
PACKED = frozenset({"pconst", "rp", "ip", "rparams", "iparams", "frp", "fip", "wall", "clock"})
#: The core's layers, lowest first (docs/architecture.md, "Layers"): each entry is a module
#: or a package (with every module under it).
LAYERS = (
    ("poregrain.errors", "poregrain.checks", "poregrain.parameters", "poregrain.libm"),
    ("poregrain.state",),
    ("poregrain.grains",),
    ("poregrain.walls",),
    ("poregrain.fluid",),
    ("poregrain.stepping",),
    ("poregrain.coupling",),
    ("poregrain.model",),
    ("poregrain.preparation",),
)
#: The core (docs/architecture.md, "The core and the studies"): the layers above, the
#: simulation and its scheduled operations, the configuration and the I/O. A module or a
#: package; the package root ``poregrain`` (its ``__init__``, the user API) is one module.
CORE = (
    PACKAGE,
    *(entry for layer in LAYERS for entry in layer),
    "poregrain.simulation",
    "poregrain.operations",
    "poregrain.schedules",
    "poregrain.clock",
    "poregrain.write",
    "poregrain.config",
    "poregrain.json_data",
    "poregrain.version",
    "poregrain.kernel_cache",
    "poregrain.provenance",
    "poregrain.memory",
    "poregrain.run_folder",
)
#: Above the core, below the studies: ``poregrain run`` as a function (the runner: the core's
#: objects built from a configuration, run, summarised and drawn, ``plot.run``), the benchmark
#: and the command line (it registers every study's command).
APPLICATION = ("poregrain.runner", "poregrain.bench", "poregrain.cli")
#: The studies: the measures and figures of a run, the validation setups, the generic
#: ensemble machinery, and what is the paper's own (Table 1, its claims, the report).
STUDIES = (
    "poregrain.analysis",
    "poregrain.plot",
    "poregrain.validation",
    "poregrain.ensemble",
    "poregrain.paper",
)
#: Old import paths kept as deprecated re-exports (release 0.2.0's); nothing imports them.
DEPRECATED = ("poregrain.campaign", "poregrain.sweep")
#: Study package → the study packages it must not import.
APART = {
    "poregrain.analysis": ("poregrain.validation", "poregrain.ensemble", "poregrain.paper"),
    "poregrain.plot": ("poregrain.validation", "poregrain.ensemble", "poregrain.paper"),
    "poregrain.validation": (
        "poregrain.analysis",
        "poregrain.plot",
        "poregrain.ensemble",
        "poregrain.paper",
    ),
    "poregrain.ensemble": ("poregrain.validation", "poregrain.paper"),
}


def _modules() -> dict[str, Path]:
    """Dotted module name → file, for every module of the package."""
    out = {}
    for path in sorted((SRC / PACKAGE).rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _is_package(path: Path) -> bool:
    return path.name == "__init__.py"


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The poregrain modules that module ``name`` imports, anywhere in its body."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = name if _is_package(path) else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name in modules:
                    found.add(alias.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                if sub in modules:
                    found.add(sub)
                elif target in modules:
                    found.add(target)
    found.discard(name)
    return found


def import_graph() -> dict[str, set[str]]:
    """Module → the poregrain modules it imports."""
    modules = _modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def import_circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    circles: list[list[str]] = []
    counter = 0

    def visit(v: str) -> None:
        nonlocal counter
        index[v] = low[v] = counter
        counter += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(circles)


def layer_of(module: str) -> int | None:
    """The index in :data:`LAYERS` of the layer holding ``module``, None outside the core."""
    for rank, layer in enumerate(LAYERS):
        if any(module == entry or module.startswith(entry + ".") for entry in layer):
            return rank
    return None


def layer_climbs(graph: dict[str, set[str]]) -> list[tuple[str, str]]:
    """(importer, imported) for every import of a core module that goes to a higher layer
    or out of the core."""
    climbs = []
    for module, targets in sorted(graph.items()):
        rank = layer_of(module)
        if rank is None:
            continue
        for target in sorted(targets):
            other = layer_of(target)
            if other is None or other > rank:
                climbs.append((module, target))
    return climbs


def within(module: str, entries: tuple[str, ...]) -> bool:
    """Whether ``module`` is one of ``entries`` or under one of them (the package root
    ``poregrain`` counts as a module, not as the folder of every module)."""
    return any(module == e or (e != PACKAGE and module.startswith(e + ".")) for e in entries)


def part_of(module: str) -> str | None:
    """Which part of the package ``module`` is in: ``"core"``, ``"application"``,
    ``"studies"`` or ``"deprecated"``; None if no part holds it."""
    for name, entries in (("core", CORE), ("application", APPLICATION), ("studies", STUDIES),
                          ("deprecated", DEPRECATED)):  # fmt: skip
        if within(module, entries):
            return name
    return None


def apart_crossings(graph: dict[str, set[str]]) -> list[tuple[str, str]]:
    """(importer, imported) for every import that crosses the line between the core and the
    studies: a core module importing a module outside the core, a study package importing
    one that :data:`APART` forbids it, any module importing a :data:`DEPRECATED` path."""
    out = []
    for module, targets in sorted(graph.items()):
        for target in sorted(targets):
            core_climbs = part_of(module) == "core" and part_of(target) != "core"
            banned = any(
                within(module, (study,)) and within(target, banned)
                for study, banned in APART.items()
            )
            if core_climbs or banned or within(target, DEPRECATED):
                out.append((module, target))
    return out


def numbered_slots(source: str) -> list[tuple[int, str]]:
    """(line, text) of every subscript of a :data:`PACKED` array (``x[...]`` or
    ``obj.x[...]``) with an integer literal among its indices."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.Subscript):
            continue
        value = node.value
        name = getattr(value, "id", None) or getattr(value, "attr", None)
        if name not in PACKED:
            continue
        index = node.slice.elts if isinstance(node.slice, ast.Tuple) else [node.slice]
        if any(isinstance(e, ast.Constant) and isinstance(e.value, int) for e in index):
            found.append((node.lineno, ast.unparse(node)))
    return found


def _is_njit(decorator: ast.expr) -> bool:
    target = decorator.func if isinstance(decorator, ast.Call) else decorator
    if isinstance(target, ast.Name):
        return target.id == "njit"
    if isinstance(target, ast.Attribute):
        return target.attr == "njit"
    return False


def kernel_signatures() -> list[tuple[str, int, str, int]]:
    """(file, line, function, number of parameters) of every ``njit`` function."""
    out = []
    for path in sorted((SRC / PACKAGE).rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef) and any(map(_is_njit, node.decorator_list)):
                a = node.args
                n = len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs)
                n += (a.vararg is not None) + (a.kwarg is not None)
                out.append((str(path.relative_to(SRC)), node.lineno, node.name, n))
    return out


def test_no_module_over_the_line_limit() -> None:
    too_long = {}
    for path in sorted((SRC / PACKAGE).rglob("*.py")):
        n = len(path.read_text(encoding="utf-8").splitlines())
        if n > MAX_LINES:
            too_long[str(path.relative_to(SRC))] = n
    assert not too_long, f"modules over {MAX_LINES} lines: {too_long}"


def test_no_import_circle() -> None:
    circles = import_circles(import_graph())
    assert not circles, f"import circles among poregrain modules: {circles}"


def test_the_core_layers_are_one_way() -> None:
    climbs = layer_climbs(import_graph())
    assert not climbs, f"imports that climb the core's layers ({LAYERS}): {climbs}"


def test_every_module_is_in_one_part() -> None:
    unplaced = [m for m in sorted(import_graph()) if part_of(m) is None]
    assert not unplaced, f"modules in none of CORE, APPLICATION, STUDIES, DEPRECATED: {unplaced}"
    overlap = [m for m in CORE if within(m, APPLICATION + STUDIES + DEPRECATED)]
    assert not overlap, overlap


def test_the_core_and_the_studies_are_apart() -> None:
    crossings = apart_crossings(import_graph())
    assert not crossings, (
        "imports across the line between the core and the studies (a core module importing "
        f"outside the core, a study package importing one APART forbids it, an import of a "
        f"deprecated path): {crossings}"
    )


def test_no_packed_array_is_indexed_by_a_number() -> None:
    numbered = {}
    for path in sorted((SRC / PACKAGE).rglob("*.py")):
        found = numbered_slots(path.read_text(encoding="utf-8"))
        if found:
            numbered[str(path.relative_to(SRC))] = found
    assert not numbered, f"packed arrays indexed by a number, not a named slot: {numbered}"


def test_no_kernel_over_the_argument_limit() -> None:
    wide = [s for s in kernel_signatures() if s[3] > MAX_KERNEL_ARGS]
    assert not wide, f"njit functions over {MAX_KERNEL_ARGS} parameters: {wide}"


def test_the_checks_see_what_they_check() -> None:
    """The helpers find imports, circles and kernels (guards against a silently empty scan)."""
    graph = import_graph()
    assert "poregrain.model" in graph and "poregrain.simulation" in graph
    assert any(graph.values())
    assert import_circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert import_circles({"a": {"b"}, "b": set()}) == []
    assert len(kernel_signatures()) > 10
    src = "pconst[p, 0] = 1\nrs = pconst[p, PC_RADII]\nm.wall[1]\nrp[R_MU]\nx[0]\nwall[:3]\n"
    assert numbered_slots(src) == [(1, "pconst[p, 0]"), (3, "m.wall[1]")]
    # every layer holds modules, and the climbs are found
    for layer in LAYERS:
        assert all(any(m == e or m.startswith(e + ".") for m in graph) for e in layer), layer
    assert layer_of("poregrain.grains.engine") < layer_of("poregrain.walls.motion")
    assert layer_of("poregrain.write.hdf5") is None
    fake = {
        "poregrain.grains.engine": {"poregrain.walls.loading", "poregrain.state"},
        "poregrain.model": {"poregrain.preparation", "poregrain.write.hdf5"},
        "poregrain.runner": {"poregrain.model"},
    }
    assert layer_climbs(fake) == [
        ("poregrain.grains.engine", "poregrain.walls.loading"),
        ("poregrain.model", "poregrain.preparation"),
        ("poregrain.model", "poregrain.write.hdf5"),
    ]
    # the parts: the root is one module; a climb out of the core, a study reaching another
    # that APART forbids it and any use of a deprecated path are found
    assert part_of(PACKAGE) == "core" and part_of("poregrain.write.hdf5") == "core"
    assert part_of("poregrain.runner") == "application"
    assert part_of("poregrain.paper.claims") == "studies" and part_of("poregrain.sweep")
    assert part_of("poregrain.elsewhere") is None
    fake = {
        "poregrain.model": {"poregrain.state", "poregrain.plot.run"},
        "poregrain.write.hdf5": {"poregrain.runner"},
        "poregrain.ensemble.plan": {"poregrain.paper.claims", "poregrain.config"},
        "poregrain.paper.report": {"poregrain.ensemble.legs", "poregrain.campaign"},
        "poregrain.runner": {"poregrain.plot.run"},
    }
    assert apart_crossings(fake) == [
        ("poregrain.ensemble.plan", "poregrain.paper.claims"),
        ("poregrain.model", "poregrain.plot.run"),
        ("poregrain.paper.report", "poregrain.campaign"),
        ("poregrain.write.hdf5", "poregrain.runner"),
    ]
    src = "@njit\ndef f(a):\n pass\n@numba.njit(cache=True)\ndef g(a, b):\n pass\n"
    decorated = [
        n
        for n in ast.walk(ast.parse(src))
        if isinstance(n, ast.FunctionDef) and any(map(_is_njit, n.decorator_list))
    ]
    assert [n.name for n in decorated] == ["f", "g"]
