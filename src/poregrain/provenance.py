"""Provenance of a run: what code, on what machine, with how many threads.

Results depend on more than the configuration: the thread count of the parallel kernels
(forces are summed per thread block, so runs with different thread counts differ at
round-off), the versions of NumPy and Numba, and the code revision. :func:`collect` gathers
these into one JSON-able dict, which :func:`poregrain.runner.run_case` stores as
``provenance`` in ``summary.json`` and as the root attribute ``provenance`` (JSON text) of
``output.h5``.

Keys (every value a str, int, bool or None):

* ``poregrain_version``: :data:`poregrain.__version__` (from the installed package metadata);
* ``git_describe``: ``git describe --always --dirty`` of the package's source folder, only
  when that folder is a tracked part of a git checkout (absent for an installed wheel);
* ``python_version``, ``numpy_version``, ``numba_version``, ``h5py_version``;
* ``numba_threads``: ``numba.get_num_threads()``; ``parallel``: whether the run used the
  multi-threaded kernels (``run.parallel``); ``numba_threading_layer`` when known;
* ``omp_wait_policy``: the ``OMP_WAIT_POLICY`` environment variable, if set;
* ``cpu_model``: ``model name`` of ``/proc/cpuinfo`` (or ``platform.processor()``),
  ``cpu_count``: ``os.cpu_count()``; ``platform``: ``platform.platform()``;
  ``hostname``.

Example:
    >>> from poregrain.provenance import collect
    >>> info = collect(parallel=False)
    >>> sorted(k for k in ("numba_threads", "numpy_version", "cpu_model") if k in info)
    ['cpu_model', 'numba_threads', 'numpy_version']
"""

from __future__ import annotations

import functools
import os
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

__all__ = ["collect", "cpu_model", "git_describe"]


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``; else ``platform.processor()``; else "")."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as handle:
            for line in handle:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or ""


@functools.lru_cache(maxsize=1)
def git_describe(directory: str | None = None) -> str | None:
    """``git describe --always --dirty`` of the folder holding poregrain's source.

    Returns None when git is missing, the folder is not in a git checkout, or the package
    files are not tracked there (e.g. an installed copy inside some other repository).
    """
    where = Path(directory) if directory else Path(__file__).resolve().parent

    def git(*args: str) -> str | None:
        try:
            done = subprocess.run(
                ["git", "-C", str(where), *args],
                capture_output=True,
                text=True,
                timeout=10,
                check=False,
            )
        except (OSError, subprocess.SubprocessError):
            return None
        return done.stdout.strip() if done.returncode == 0 else None

    if git("ls-files", "--error-unmatch", "__init__.py") is None:
        return None
    return git("describe", "--always", "--dirty") or None


def _version(module: str) -> str | None:
    try:
        mod = __import__(module)
    except ImportError:
        return None
    return str(getattr(mod, "__version__", None))


def collect(parallel: bool | None = None) -> dict[str, Any]:
    """Everything besides the configuration that a run's results depend on.

    Args:
        parallel: whether the run uses the multi-threaded kernels (``run.parallel``);
            None when not known.

    Returns:
        A JSON-able dict (see the module docstring for the keys). ``git_describe`` is left
        out when not available.

    Note: asking Numba for its thread count starts its threading layer; call this after
    ``OMP_WAIT_POLICY`` is settled (see :func:`poregrain.runner.run_case`).
    """
    from . import __version__

    info: dict[str, Any] = {
        "poregrain_version": __version__,
        "python_version": platform.python_version(),
        "python_implementation": platform.python_implementation(),
        "numpy_version": _version("numpy"),
        "numba_version": _version("numba"),
        "h5py_version": _version("h5py"),
        "parallel": parallel,
    }
    try:
        import numba

        info["numba_threads"] = int(numba.get_num_threads())
        try:
            info["numba_threading_layer"] = str(numba.threading_layer())
        except ValueError:  # no parallel region has run yet
            info["numba_threading_layer"] = None
    except ImportError:  # pragma: no cover - numba is a dependency
        info["numba_threads"] = None
    info["omp_wait_policy"] = os.environ.get("OMP_WAIT_POLICY")
    described = git_describe()
    if described:
        info["git_describe"] = described
    info["cpu_model"] = cpu_model()
    info["cpu_count"] = os.cpu_count()
    info["platform"] = platform.platform()
    info["hostname"] = platform.node()
    info["executable"] = sys.executable
    return info
