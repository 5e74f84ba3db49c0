"""The import paths of release 0.2.0 that moved (issue 28) still work, and warn: the modules
``poregrain.campaign`` and ``poregrain.sweep`` are thin re-exports of their new homes."""

from __future__ import annotations

import importlib
import sys

import pytest


@pytest.mark.parametrize(
    ("old", "homes"),
    [
        (
            "poregrain.campaign",
            (
                "poregrain.paper.campaign",
                "poregrain.paper.claims",
                "poregrain.paper.cli",
                "poregrain.paper.report",
                "poregrain.ensemble.plan",
                "poregrain.ensemble.legs",
            ),
        ),
        ("poregrain.sweep", ("poregrain.ensemble.sweep",)),
    ],
)
def test_an_old_path_warns_and_gives_the_same_objects(old, homes, monkeypatch) -> None:
    monkeypatch.delitem(sys.modules, old, raising=False)
    with pytest.warns(DeprecationWarning, match=old.replace(".", r"\.") + " is deprecated"):
        module = importlib.import_module(old)
    monkeypatch.delitem(sys.modules, old)  # the next import warns again
    new = [importlib.import_module(home) for home in homes]
    assert module.__all__
    for name in module.__all__:  # each name is its new home's object, not a copy
        assert any(getattr(home, name, None) is getattr(module, name) for home in new), name
