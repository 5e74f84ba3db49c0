"""The demo's numbers in README.md and docs/output.md are those of the demo
(``studies/demo/readme.py`` writes them from the run's ``summary.json``): against the
committed summary here, against a fresh run of the demo configuration with ``--slow``."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from poregrain.config import load_config
from poregrain.run_folder import config_fingerprint

ROOT = Path(__file__).resolve().parents[1]


def _script():
    spec = importlib.util.spec_from_file_location("demo_readme", ROOT / "studies/demo/readme.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


readme = _script()


@pytest.mark.parametrize("page", readme.PAGES, ids=lambda p: p.name)
def test_the_pages_quote_the_committed_summary(page: Path) -> None:
    record = json.loads(readme.SUMMARY.read_text())
    block = readme.block_of(page.read_text(), str(page))
    assert block == readme.lines(record), f"stale: run `python studies/demo/readme.py` ({page})"
    assert "P̄/σ_n = " in block[0] and "μ_a = " in " ".join(block)


def test_the_committed_summary_is_of_the_demo_configuration() -> None:
    record = json.loads(readme.SUMMARY.read_text())
    assert record["config_fingerprint"] == config_fingerprint(load_config(preset="demo")), (
        "the demo preset changed: `make demo`, then `python studies/demo/readme.py runs/demo "
        "--figures`"
    )
    assert record["seed"] == load_config(preset="demo")["run"]["seed"]


def test_the_block_needs_its_two_markers_in_order() -> None:
    good = f"a\n{readme.BEGIN}\nold\n{readme.END}\nb\n"
    assert readme.fill(good, ["new", "text"]) == f"a\n{readme.BEGIN}\nnew\ntext\n{readme.END}\nb\n"
    for bad in ("no markers", f"{readme.END}\n{readme.BEGIN}", f"{readme.BEGIN}\n{readme.BEGIN}\n"):
        with pytest.raises(ValueError, match="once each, in order"):
            readme.block_of(bad)


def test_the_numbers_follow_the_summary() -> None:
    record = json.loads(readme.SUMMARY.read_text())
    changed = json.loads(json.dumps(record))
    changed["headline"]["pressure_mean"]["mean"] = -0.5 * record["normal_stress"]
    changed["headline"]["friction"]["std"] = 0.123
    text = " ".join(readme.lines(changed))
    assert "P̄/σ_n = −0.50" in text and "± 0.12 (mean ± standard deviation" in text
    assert text != " ".join(readme.lines(record))


@pytest.mark.slow  # the demo itself: ≈ 10 s of shear once the kernels and the layer are cached
def test_the_pages_quote_a_fresh_demo_run(tmp_path: Path) -> None:
    from poregrain.runner import run_case

    summary = run_case(load_config(preset="demo"), tmp_path / "demo", progress=False, figures=False)
    assert summary["stop_reason"] == "stop_time"
    fresh = readme.lines(readme.keep(summary))
    for page in readme.PAGES:
        assert readme.block_of(page.read_text(), str(page)) == fresh, (
            f"{page.name} quotes other numbers than the demo gives: `make demo`, then "
            "`python studies/demo/readme.py runs/demo --figures`"
        )
