"""mkdocs hook (``make docs``): the studies' results in the built site.

docs/ holds the pages for users; the results that back them (combined reports, analysis
figures) live under ``studies/``, one folder per study beside the files that regenerate
them. mkdocs builds only what is under ``docs_dir``, so this hook

* adds every markdown page and image under ``studies/`` to the site at the same path
  (``studies/table1/report.md`` → ``site/studies/table1/report/``), and
* rewrites each page's relative links to the copies, so that one link works both in the
  repository (relative to the file, e.g. ``../studies/table1/report.md`` from
  docs/reproduction.md) and in the site.

Links to files outside docs/ and studies/ are left as they are (mkdocs then reports them).
"""

from __future__ import annotations

import posixpath
import re
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
STUDIES = ROOT / "studies"

#: the kinds of file under studies/ copied into the site (pages and the figures they show)
KINDS = frozenset({".md", ".png", ".gif", ".svg", ".jpg"})

_LINK = re.compile(r"(\]\()([^)\s]+)(\))")


def on_files(files: Any, config: Any) -> Any:
    """Add the studies' pages and figures to the site, at ``studies/...``."""
    from mkdocs.structure.files import File

    for path in sorted(STUDIES.rglob("*")):
        if path.is_file() and path.suffix.lower() in KINDS:
            uri = path.relative_to(ROOT).as_posix()
            files.append(File.generated(config, uri, abs_src_path=str(path)))
    return files


def _site_uri(path: Path, docs: Path) -> str | None:
    """The site path of a repository file: relative to docs/, or ``studies/...``; None for
    a file the site does not hold."""
    if path.is_relative_to(docs):
        return path.relative_to(docs).as_posix()
    if path.is_relative_to(STUDIES):
        return path.relative_to(ROOT).as_posix()
    return None


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """Rewrite the page's relative links from repository paths to site paths."""
    docs = Path(config["docs_dir"]).resolve()
    here = Path(page.file.abs_src_path).resolve().parent
    base = posixpath.dirname(page.file.src_uri)

    def rewrite(match: re.Match[str]) -> str:
        target = match.group(2)
        if re.match(r"[a-z][a-z0-9+.-]*:", target) or target.startswith(("#", "/")):
            return match.group(0)
        path, sep, fragment = target.partition("#")
        uri = _site_uri((here / path).resolve(), docs)
        if uri is None:
            return match.group(0)
        new = posixpath.relpath(uri, base or ".") + sep + fragment
        return match.group(1) + new + match.group(3)

    return _LINK.sub(rewrite, markdown)
