"""Plain JSON data from poregrain's results, and an atomic JSON file writer.

One helper for every JSON poregrain writes (``summary.json``, ``analysis.json``,
``campaign.json``, ``validation.json``, the HDF5 ``config`` attribute, the analysis
commands' output): mappings become dicts with string keys, tuples lists, NumPy arrays and
scalars Python values, paths strings, any other object its ``repr``; non-finite floats
(NaN, ±inf, which strict JSON has no spelling for) become ``null`` by default.

Example:
    >>> import numpy as np
    >>> plain({"a": np.float64("nan"), "b": (1, np.int64(2)), 3: np.array([0.5])})
    {'a': None, 'b': [1, 2], '3': [0.5]}
    >>> plain([float("inf")], nonfinite="text"), plain([float("inf")], nonfinite="keep")
    (['inf'], [inf])
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

import numpy as np

__all__ = ["plain", "write_json"]

NonFinite = Literal["null", "text", "keep"]


def _float(value: float, nonfinite: NonFinite) -> Any:
    if math.isfinite(value) or nonfinite == "keep":
        return value
    if nonfinite == "text":
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return None


def plain(value: Any, *, nonfinite: NonFinite = "null") -> Any:
    """A copy of ``value`` that :func:`json.dumps` writes as strict JSON.

    Args:
        value: Nested mappings, lists, tuples, NumPy arrays/scalars, paths and scalars.
        nonfinite: What NaN and ±inf become: ``"null"`` (default, ``None``), ``"text"``
            (the strings ``"nan"``, ``"inf"``, ``"-inf"``) or ``"keep"`` (left as floats;
            ``json.dumps`` then writes ``NaN``/``Infinity``, which is not strict JSON).
    """
    if isinstance(value, Mapping):
        return {str(k): plain(v, nonfinite=nonfinite) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v, nonfinite=nonfinite) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist(), nonfinite=nonfinite)
    if isinstance(value, np.generic):
        return plain(value.item(), nonfinite=nonfinite)
    if isinstance(value, float):
        return _float(value, nonfinite)
    if isinstance(value, Path):
        return str(value)
    if value is None or isinstance(value, str | int | bool):
        return value
    return repr(value)


def write_json(
    path: str | os.PathLike[str],
    data: Any,
    *,
    indent: int = 1,
    newline: bool = False,
    ensure_ascii: bool = True,
) -> Path:
    """Write :func:`plain` ``(data)`` to ``path`` atomically (a temporary file, then rename).

    Args:
        path: The JSON file; its folder must exist.
        data: What to write (see :func:`plain`; NaN/inf become ``null``).
        indent: JSON indentation, default 1.
        newline: End the file with a newline, default ``False``.
        ensure_ascii: As in :func:`json.dumps`, default ``True``.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    path = Path(path)
    text = json.dumps(plain(data), indent=indent, ensure_ascii=ensure_ascii)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}-", suffix=".json.tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text + ("\n" if newline else ""))
        os.chmod(tmp, 0o644)  # mkstemp makes it private; these files are meant to be read
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
