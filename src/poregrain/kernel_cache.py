"""Where Numba caches the compiled kernels: a folder keyed by the package's source.

Numba checks a cached kernel against the modification time of the file that defines it
alone. poregrain's drivers inline the phase functions of other files (`poregrain.stepping`
inlines `poregrain.grains.engine`, `poregrain.fluid.step`, …), so an edit of one of those
files would leave the drivers' cached machine code in use: the old pressure solve, or the
pair loop as it was before the edit, would run until the cache was cleared. So the kernels
are cached in a folder named by a hash of the kernel sources (every module of the grain,
fluid, stepping and walls folders, and any other module that mentions ``njit``): an edit
of any of them, or another version, compiles into a fresh folder; an edit elsewhere (the
CLI, the analysis) keeps the compiled kernels.

The folder is ``$NUMBA_CACHE_DIR/poregrain-<hash>`` when ``NUMBA_CACHE_DIR`` is set, else
``$XDG_CACHE_HOME/poregrain/numba/<hash>`` (``~/.cache/poregrain/numba/<hash>``). Numba has
one cache folder per process, so other Numba code imported after poregrain caches there
too (each kernel under its own file's name: nothing collides).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__all__ = ["KERNEL_FOLDERS", "kernel_cache_dir", "kernel_sources", "source_key", "use_kernel_cache"]

_PACKAGE = Path(__file__).resolve().parent


#: folders whose every module may reach compiled code (kernels, and the named slots Numba
#: freezes into them, e.g. ``grains/parameters.py``)
KERNEL_FOLDERS = ("grains", "fluid", "stepping", "walls")


def kernel_sources(root: Path = _PACKAGE) -> list[Path]:
    """The files whose edit must recompile: every module of :data:`KERNEL_FOLDERS` and any
    other module that mentions ``njit``."""
    out = []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root)
        if rel.parts[0] in KERNEL_FOLDERS or b"njit" in path.read_bytes():
            out.append(path)
    return out


def source_key(root: Path = _PACKAGE) -> str:
    """A 16-hex-digit hash of the names and contents of :func:`kernel_sources`."""
    digest = hashlib.sha1()
    for path in kernel_sources(root):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def kernel_cache_dir(key: str | None = None) -> Path:
    """The folder the kernels of this source are cached in (see the module's text)."""
    key = key or source_key()
    base = os.environ.get("NUMBA_CACHE_DIR")
    if base:
        return Path(base) / f"poregrain-{key}"
    xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(xdg) / "poregrain" / "numba" / key


def use_kernel_cache() -> Path:
    """Point Numba's cache at :func:`kernel_cache_dir`; call before any kernel is defined."""
    from numba import config

    folder = kernel_cache_dir()
    config.CACHE_DIR = str(folder)
    return folder
