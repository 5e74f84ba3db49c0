"""What the commands that run an ensemble share (``poregrain campaign``, ``poregrain sweep``):
where the runs run (:func:`add_pool_arguments`) and the exit status (:func:`exit_status`)."""

from __future__ import annotations

import argparse
import sys

__all__ = ["add_pool_arguments", "exit_status"]


def exit_status(failed: list[str]) -> int:
    """1 after naming the failed runs on stderr, else 0 (campaign and sweep commands)."""
    if failed:
        print(f"failed runs: {', '.join(failed)} (see <run>/run.log)", file=sys.stderr)
        return 1
    return 0


def add_pool_arguments(p: argparse.ArgumentParser) -> None:
    """``--workers`` and ``--scheduler``: where the runs of a campaign or sweep run."""
    p.add_argument("--workers", default="1", help="local processes (default 1)")
    p.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786")
