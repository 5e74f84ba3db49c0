"""The kernels' Numba cache is keyed by the package's source, so an edit of any file (an
inlined phase function included) compiles afresh instead of running stale machine code."""

from __future__ import annotations

import shutil
from pathlib import Path

import numba

import poregrain
from poregrain.grains import engine
from poregrain.kernel_cache import kernel_cache_dir, source_key


def test_an_edit_anywhere_changes_the_key(tmp_path: Path) -> None:
    package = Path(poregrain.__file__).parent
    copy = tmp_path / "poregrain"
    shutil.copytree(package, copy, ignore=shutil.ignore_patterns("__pycache__"))
    assert source_key(copy) == source_key(package)
    phase = copy / "grains" / "engine.py"  # inlined into the drivers of poregrain.stepping
    phase.write_text(phase.read_text() + "\n# an edit\n")
    edited = source_key(copy)
    assert edited != source_key(package)
    slots = copy / "grains" / "parameters.py"  # constants Numba freezes into the kernels
    slots.write_text(slots.read_text() + "\n# an edit\n")
    both = source_key(copy)
    assert both != edited
    cli = copy / "cli.py"  # no compiled code: the kernels stay
    cli.write_text(cli.read_text() + "\n# an edit\n")
    assert source_key(copy) == both


def test_the_kernels_cache_in_the_keyed_folder(monkeypatch, tmp_path: Path) -> None:
    key = source_key()
    assert numba.config.CACHE_DIR == str(kernel_cache_dir(key))
    assert engine.contact_forces._cache._cache_path.startswith(numba.config.CACHE_DIR)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert kernel_cache_dir(key) == tmp_path / f"poregrain-{key}"
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert kernel_cache_dir(key) == tmp_path / "xdg" / "poregrain" / "numba" / key
