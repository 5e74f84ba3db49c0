"""The memory a run needs, estimated and checked against the machine before anything is
allocated (`check_memory`, called by :func:`poregrain.runner.run_case`)."""

from __future__ import annotations

import os
from pathlib import Path

from .config import Config
from .errors import ConfigError

__all__ = [
    "BASE_BYTES",
    "BYTES_PER_FLUID_CELL",
    "BYTES_PER_GRAIN",
    "BYTES_PER_GRAIN_THREAD",
    "available_memory",
    "check_memory",
    "estimate_memory",
]

#: Rough memory of the model per grain [bytes] (state, forces, neighbour pairs, contact
#: history, preparation), measured ≈ 1.6 kB on a 12x40 layer and rounded up; plus per
#: Numba thread and grain 24 bytes of block sums, and per fluid cell 512 bytes.
BYTES_PER_GRAIN = 2048
BYTES_PER_GRAIN_THREAD = 24
BYTES_PER_FLUID_CELL = 512
BASE_BYTES = 64 * 2**20


def available_memory() -> int | None:
    """Memory a new allocation can use now [bytes]: ``MemAvailable`` of ``/proc/meminfo``
    (or ``os.sysconf`` available pages), capped by a cgroup v2 limit; None if unknown."""
    found: list[int] = []
    try:
        with open("/proc/meminfo", encoding="ascii", errors="replace") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    found.append(int(line.split()[1]) * 1024)
                    break
    except (OSError, ValueError, IndexError):
        pass
    if not found:
        try:
            found.append(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
        except (OSError, ValueError, AttributeError):
            pass
    try:
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        used = Path("/sys/fs/cgroup/memory.current").read_text().strip()
        if limit != "max":
            found.append(max(0, int(limit) - int(used)))
    except (OSError, ValueError):
        pass
    return min(found) if found else None


def estimate_memory(config: Config, threads: int | None = None) -> dict[str, float]:
    """A rough estimate of the memory a run of ``config`` needs [bytes].

    Counts ``layer.columns × layer.rows`` free grains plus two wall rows, Numba's block sums
    per thread (``threads``, default ``NUMBA_NUM_THREADS`` or the CPU count) and, with
    fluid, the cells of the grid (spacing ``fluid.grid_spacing`` mean diameters). Output
    goes to disk as it is written and is not counted.

    Returns:
        ``{"grains", "fluid_cells", "bytes"}``.
    """
    lay = config["layer"]
    columns, rows = int(lay["columns"]), int(lay["rows"])
    grains = float(columns) * (rows + 2) + 2 * columns
    if threads is None:
        try:
            threads = int(os.environ.get("NUMBA_NUM_THREADS") or os.cpu_count() or 1)
        except ValueError:
            threads = os.cpu_count() or 1
    cells = 0.0
    fluid = config["fluid"]
    if fluid["enabled"]:
        spacing = max(float(fluid["grid_spacing"]), 1e-300)
        cells = (columns / spacing + 3.0) * ((rows + 4.0) / spacing + 3.0)
    total = (
        BASE_BYTES
        + grains * (BYTES_PER_GRAIN + BYTES_PER_GRAIN_THREAD * max(1, threads))
        + cells * BYTES_PER_FLUID_CELL
    )
    return {"grains": grains, "fluid_cells": cells, "bytes": total}


def check_memory(config: Config, available: int | None = None) -> dict[str, float]:
    """Refuse ``config`` if :func:`estimate_memory` exceeds the available memory.

    Args:
        config: the configuration to check.
        available: the memory to compare with [bytes]; default :func:`available_memory`
            (no check when unknown).

    Returns:
        The estimate.

    Raises:
        ConfigError: naming the estimate and the available memory.
    """
    estimate = estimate_memory(config)
    free = available_memory() if available is None else available
    if free is not None and estimate["bytes"] > free:
        lay = config["layer"]
        raise ConfigError(
            f"the run needs about {_bytes(estimate['bytes'])} of memory "
            f"({estimate['grains']:.3g} grains for a {lay['columns']}x{lay['rows']} layer"
            + (f", {estimate['fluid_cells']:.3g} fluid cells" if estimate["fluid_cells"] else "")
            + f"), more than the {_bytes(free)} this machine has available; reduce "
            "layer.rows/layer.columns (or raise fluid.grid_spacing)",
            "layer.rows",
            lay["rows"],
        )
    return estimate


def _bytes(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if n < 1024 or unit == "PiB":
            return f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} PiB"  # pragma: no cover
