"""The Python examples in the docs run as written."""

from __future__ import annotations

import re
from pathlib import Path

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
