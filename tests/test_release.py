"""Release metadata agrees (pyproject, CITATION.cff, CHANGELOG) and the docs stay inside the
repository (no paths to files outside it; relative links resolve)."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOC_FILES = [ROOT / "README.md", ROOT / "CHANGELOG.md", *sorted((ROOT / "docs").glob("*.md"))]


def _version() -> str:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]


def test_citation_and_changelog_match_the_version() -> None:
    yaml = pytest.importorskip("yaml")
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software"
    assert str(cff["version"]) == _version()
    paper = cff["preferred-citation"]
    assert paper["doi"] == "10.1007/s00024-011-0320-4"
    assert [a["family-names"] for a in paper["authors"]] == [
        "Goren",
        "Aharonov",
        "Sparks",
        "Toussaint",
    ]
    assert (paper["journal"], paper["volume"], paper["start"], paper["end"], paper["year"]) == (
        "Pure and Applied Geophysics",
        168,
        2289,
        2323,
        2011,
    )
    assert paper in cff["references"]
    changelog = (ROOT / "CHANGELOG.md").read_text()
    assert re.search(rf"^## {re.escape(_version())} — \d{{4}}-\d\d-\d\d$", changelog, re.M)
    assert "## Unreleased" in changelog


@pytest.mark.parametrize("path", DOC_FILES, ids=lambda p: p.name)
def test_docs_link_only_inside_the_repository(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    assert "../shared" not in text and "/work/" not in text
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if re.match(r"[a-z]+://", target) or target.startswith("#"):
            continue
        resolved = (path.parent / target.split("#")[0]).resolve()
        assert resolved.is_relative_to(ROOT), f"{path.name}: {target} leaves the repository"
        assert resolved.exists(), f"{path.name}: {target} does not exist"
