"""Griffe extension for the API reference (``make docs``): docstring sections titled
``Example:`` (the project's style) are read as Google-style ``Examples:`` sections, so their
doctests render as code instead of as text with ``[...]`` taken for links."""

from __future__ import annotations

import re
from typing import Any

import griffe

_EXAMPLE = re.compile(r"(?m)^(\s*)Example:[ \t]*$")


class ExampleSections(griffe.Extension):
    """Rename ``Example:`` section titles to ``Examples:`` before the docstring is parsed."""

    def on_instance(self, *, obj: Any, **kwargs: Any) -> None:
        docstring = getattr(obj, "docstring", None)
        if docstring is not None and docstring.value:
            docstring.value = _EXAMPLE.sub(r"\1Examples:", docstring.value)
