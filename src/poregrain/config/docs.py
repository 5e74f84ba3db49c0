"""The configuration in words: ``docs/config.md``'s generated tables and preset descriptions."""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from poregrain.config.loading import load_config
from poregrain.config.presets import list_presets, resolve_preset
from poregrain.config.schema import SCHEMA, SECTION_DOC, SUBTABLE_KINDS, defaults, subtable_fields
from poregrain.config.values import toml_table
from poregrain.parameters import Field, number_text, toml_value


def describe_preset(name: str) -> str:
    """The preset's description followed by the settings it changes, as TOML.

    Raises:
        ConfigError: for an unknown name (with a suggestion).
    """
    resolved = resolve_preset(name)
    description = list_presets()[resolved]
    values = load_config(preset=resolved).to_dict()
    base = defaults()
    lines = [description]
    for section, entries in values.items():
        changed = {k: v for k, v in entries.items() if v != base[section][k]}
        if changed:
            lines.extend(line for line in toml_table(section, changed) if line)
    return "\n".join(lines)


def schema_markdown() -> str:
    """The configuration reference: one Markdown table per section (and one for the
    boundary-condition sub-tables).

    Columns: key, type, default, unit, allowed, doc. ``docs/config.md`` embeds this text
    (``python -m poregrain.config docs/config.md`` refreshes it; a test checks it).
    """
    out: list[str] = []
    for section, fields in SCHEMA.items():
        subtables: list[str] = []
        out += [f"### `[{section}]`", "", SECTION_DOC[section], ""]
        out += ["| key | type | default | unit | allowed | doc |", "|---|---|---|---|---|---|"]
        for key, f in fields.items():
            if f.type is dict:
                subtables.append(f"{section}.{key}")
                row = [
                    f"`{key}`",
                    "table",
                    f"`{_inline_table(f.default)}`",
                    "",
                    f"a `[{section}.{key}]` sub-table, below",
                    f.doc,
                ]
            else:
                row = [
                    f"`{key}`",
                    f.type.__name__,
                    f"`{toml_value(f.default)}`",
                    f.unit,
                    _markdown_allowed(f),
                    f.doc,
                ]
            out.append(_row(row))
        out.append("")
        if subtables:
            out += _subtables_markdown(subtables)
    return "\n".join(out).rstrip() + "\n"


def _subtables_markdown(names: list[str]) -> list[str]:
    out = ["#### " + ", ".join(f"`[{name}]`" for name in names), ""]
    out += [
        "A boundary condition of the pore pressure (`poregrain.fluid.boundary_conditions`): "
        "`kind` picks the class, the other keys are its keywords. Changing `kind` in a "
        "later layer starts the sub-table afresh.",
        "",
        "| key | type | default | unit | allowed | kinds | doc |",
        "|---|---|---|---|---|---|---|",
    ]
    for key, (f, kinds) in subtable_fields().items():
        default = "required" if f.default is None else f"`{toml_value(f.default)}`"
        used = ", ".join(f'`"{k}"`' for k in kinds) if key != "kind" else "all"
        doc = _kind_doc(f) if key == "kind" else f.doc
        out.append(
            _row([f"`{key}`", f.type.__name__, default, f.unit, _markdown_allowed(f), used, doc])
        )
    out.append("")
    return out


def _kind_doc(f: Field) -> str:
    names = [f'`"{k}"` = `{cls.__name__}`' for k, cls in SUBTABLE_KINDS.items()]
    return f"{f.doc}: " + ", ".join(names)


def _row(cells: list[str]) -> str:
    return "| " + " | ".join(cell.replace("|", "\\|") for cell in cells) + " |"


def _inline_table(table: Mapping[str, Any]) -> str:
    return "{" + ", ".join(f"{k} = {toml_value(v)}" for k, v in table.items()) + "}"


def _markdown_allowed(f: Field) -> str:
    if f.type is bool:
        text = "`true`, `false`"
    elif f.choices is not None:
        text = ", ".join(f'`"{c}"`' for c in f.choices)
    elif f.type is str:
        text = "any string"
    else:
        text = f.bounds() or "any finite"
        if f.type is int and not f.bounds():
            text = "any integer"
        if f.off is not None:
            text += f", or {number_text(f.off)}"
    if f.note:
        text += f"; {f.note}"
    return text


def presets_markdown() -> str:
    """A Markdown table of the bundled presets (name, description)."""
    rows = ["| preset | description |", "|---|---|"]
    rows += [f"| `{name}` | {text} |" for name, text in list_presets().items()]
    return "\n".join(rows) + "\n"


_BEGIN = "<!-- BEGIN GENERATED: {} -->"
_END = "<!-- END GENERATED: {} -->"


def _generated_blocks() -> dict[str, str]:
    return {"presets": presets_markdown(), "schema": schema_markdown()}


def update_docs(path: str | Path) -> bool:
    """Rewrite the generated blocks of ``docs/config.md``; return True if the file changed."""
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    new = text
    for name, body in _generated_blocks().items():
        begin, end = _BEGIN.format(name), _END.format(name)
        pattern = re.compile(re.escape(begin) + r".*?" + re.escape(end), re.DOTALL)
        if not pattern.search(new):
            raise ValueError(f"{path} lacks the markers {begin} … {end}")
        new = pattern.sub(lambda _m, b=begin, e=end, body=body: f"{b}\n{body}{e}", new)
    if new != text:
        path.write_text(new, encoding="utf-8")
    return new != text


def main(argv: Iterable[str] | None = None) -> int:
    """``python -m poregrain.config [docs/config.md]``: refresh the generated docs blocks."""
    import sys

    args = list(sys.argv[1:] if argv is None else argv)
    path = args[0] if args else "docs/config.md"
    changed = update_docs(path)
    print(f"{path}: {'updated' if changed else 'up to date'}")
    return 0
