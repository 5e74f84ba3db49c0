"""Where Numba caches the compiled kernels: a folder keyed by the package's source.

Numba checks a cached kernel against the modification time of the file that defines it
alone. poregrain's drivers inline the phase functions of other files (`poregrain.stepping`
inlines `poregrain.grains.engine`, `poregrain.fluid.step`, …), so an edit of one of those
files left the drivers' cached machine code in use: a stale kernel ran the old pressure
solve once (2026-12-16), and an edit of the pair loop was ignored until the cache was
cleared (2026-12-17). So the kernels are cached in a folder named by a hash of every
``.py`` file of the package: any edit, or another version, compiles into a fresh folder.

The folder is ``$NUMBA_CACHE_DIR/poregrain-<hash>`` when ``NUMBA_CACHE_DIR`` is set, else
``$XDG_CACHE_HOME/poregrain/numba/<hash>`` (``~/.cache/poregrain/numba/<hash>``). Numba has
one cache folder per process, so other Numba code imported after poregrain caches there
too (each kernel under its own file's name: nothing collides).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__all__ = ["kernel_cache_dir", "source_key", "use_kernel_cache"]

_PACKAGE = Path(__file__).resolve().parent


def source_key(root: Path = _PACKAGE) -> str:
    """A 16-hex-digit hash of the names and contents of every ``.py`` file under ``root``."""
    digest = hashlib.sha1()
    for path in sorted(root.rglob("*.py")):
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
