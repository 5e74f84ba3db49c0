"""The Python examples in the docs run as written."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path
from types import SimpleNamespace

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"


def _python_blocks(path: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", path.read_text(), flags=re.S)


@pytest.mark.parametrize("index", [0])
def test_user_guide_api_example_runs(tmp_path, monkeypatch, index):
    code = _python_blocks(DOCS / "user_guide.md")[index]
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(code, "user_guide.md", "exec"), namespace)  # noqa: S102
    assert (tmp_path / "runs" / "api" / "output.h5").exists()
    assert namespace["sim"].stop_reason == "stop_time"


def _studies_hook():
    spec = importlib.util.spec_from_file_location("studies_hook", DOCS / "hooks" / "studies.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _page(path: Path) -> SimpleNamespace:
    root = DOCS.parent
    uri = path.relative_to(DOCS) if path.is_relative_to(DOCS) else path.relative_to(root)
    return SimpleNamespace(file=SimpleNamespace(abs_src_path=str(path), src_uri=uri.as_posix()))


def test_the_studies_hook_maps_repository_links_to_the_site() -> None:
    """docs/hooks/studies.py (``make docs``): a page's links into studies/ go to the site's
    copies at ``studies/...``; links inside docs/, to anchors and to the web stay."""
    hook = _studies_hook()
    config = {"docs_dir": str(DOCS)}
    text = (
        "![f](../studies/table1/figures/campaign_slope.png) [r](../studies/table1/report.md#runs) "
        "[p](physics.md#eq) [w](https://doi.org/x) [a](#top) [s](../src/poregrain/model.py)"
    )
    assert hook.on_page_markdown(text, _page(DOCS / "reproduction.md"), config, None) == (
        "![f](studies/table1/figures/campaign_slope.png) [r](studies/table1/report.md#runs) "
        "[p](physics.md#eq) [w](https://doi.org/x) [a](#top) [s](../src/poregrain/model.py)"
    )
    readme = DOCS.parent / "studies" / "table1" / "README.md"
    text = "[d](../../docs/reproduction.md) [q](parts/d9/report.md) ![g](figures/campaign_fig8.png)"
    assert hook.on_page_markdown(text, _page(readme), config, None) == (
        "[d](../../reproduction.md) [q](parts/d9/report.md) ![g](figures/campaign_fig8.png)"
    )
