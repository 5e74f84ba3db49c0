"""poregrain's version: the installed distribution's, else the source tree's ``pyproject.toml``.

Its own module so that every part of the package can record it without importing
``poregrain/__init__`` (which imports most of the package).

Example:
    >>> isinstance(__version__, str)
    True
"""

from __future__ import annotations

__all__ = ["__version__"]


def _package_version() -> str:
    """The installed distribution's version (pyproject.toml is the one source)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("poregrain")
    except PackageNotFoundError:  # an uninstalled source tree: read its pyproject.toml
        import tomllib
        from pathlib import Path

        pyproject = Path(__file__).resolve().parents[2] / "pyproject.toml"
        try:
            return str(tomllib.loads(pyproject.read_text())["project"]["version"])
        except (OSError, KeyError, ValueError):
            return "0+unknown"


__version__ = _package_version()
