"""The ``validate`` subcommand.

``poregrain validate {effective-stress|sedimentation|fluidization|all} [--quick] [--out DIR]``
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .report import TESTS, run_test, verdict, write_docs, write_results


def _cmd_validate(args: argparse.Namespace) -> int:
    names = TESTS if args.test == "all" else (args.test,)
    out = Path(args.out)
    results = {}
    for name in names:

        def progress(msg: str, name: str = name) -> None:
            if not args.no_progress:
                print(f"  {name}: {msg}", file=sys.stderr, flush=True)

        results[name] = run_test(name, args.quick, progress)
        print(verdict(results[name]), flush=True)
    path = write_results(results, out)
    print(f"wrote {path}")
    if args.docs:
        print(f"wrote {write_docs(path, Path(args.docs))}")
    return 0 if all(r["passed"] for r in results.values()) else 1


def register(subparsers) -> None:
    """Add the ``validate`` subcommand."""
    p = subparsers.add_parser(
        "validate",
        help="run the paper's section-3 validation tests (Figs. 2-5)",
        description="Effective stress (Figs. 2-3), sedimentation (Fig. 4, Eq. 25) and "
        "fluidization (Fig. 5). Exit status 0 if all pass, 1 if any fails.",
    )
    p.add_argument("test", choices=(*TESTS, "all"))
    p.add_argument("--quick", action="store_true", help="reduced sizes (CI)")
    p.add_argument("--out", default="validation", help="output folder (default ./validation)")
    p.add_argument(
        "--docs",
        default=None,
        help="also write DOCS/validation.md, its figures into DOCS/../studies/validation/figures",
    )
    p.add_argument("--no-progress", action="store_true")
    p.set_defaults(func=_cmd_validate)
