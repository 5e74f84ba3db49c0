"""Campaign runner: the Table 1 shear experiments of Goren et al. (2011), analysed and
compared with the paper's claims: the ``poregrain campaign`` command
(:func:`poregrain.paper.campaign.run_campaign`; with ``--combine``,
:func:`poregrain.paper.publish.combine_published`).
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from poregrain.ensemble.cli import add_pool_arguments, exit_status
from poregrain.paper.campaign import CAMPAIGNS, run_campaign

__all__ = ["register"]


def _campaign_command(args: argparse.Namespace) -> int:
    from poregrain.errors import PoregrainError

    presets = [p.strip() for p in args.presets.split(",") if p.strip()] if args.presets else None
    try:
        duration = float(args.duration) if args.duration is not None else None
        if duration is not None and not (duration > 0 and math.isfinite(duration)):
            raise ValueError(
                f"--duration must be a positive number of seconds, not {args.duration}"
            )
        try:
            workers = int(args.workers)
        except ValueError:
            raise ValueError(f"--workers must be a whole number, not {args.workers!r}") from None
        if args.combine:
            from poregrain.paper.publish import (
                check_claims_doc,
                combine_published,
                fill_claims,
                verdict,
            )

            if args.doc:
                check_claims_doc(args.doc)  # (before writing anything)
            path = combine_published(args.combine, args.out, name=args.name)
            if args.doc:
                print(f"claims table: {fill_claims(args.doc, path)}")
            for claim in json.loads((path.parent / "claims.json").read_text())["claims"]:
                print(f"{verdict(claim).replace('**', '')}:  {claim['claim']}")
            print(f"report: {path}")
            return 0
        result = run_campaign(
            args.name,
            args.out,
            workers=workers,
            duration=duration,
            presets=presets,
            scheduler=args.scheduler,
            overrides=args.set or [],
            doc=args.doc,
            realisations=args.realisations,
            report_only=args.report_only,
            publish=args.publish,
            only=args.only.split(",") if args.only is not None else None,
        )
    except (PoregrainError, ValueError) as err:
        print(f"poregrain campaign: error: {str(err).splitlines()[0]}", file=sys.stderr)
        return 2
    failed = [r["preset"] for r in result["table"] if r.get("error")]
    for claim in result["claims"]:
        print(f"{claim['holds']:>13}  {claim['claim']}")
    print(f"report: {result['report']}")
    return exit_status(failed)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``campaign`` to the main parser's subcommands."""
    p = subparsers.add_parser(
        "campaign",
        help="run and analyse the Table 1 experiments (resumable), write report.md",
        description=__doc__.splitlines()[0],
    )
    p.add_argument("name", choices=sorted(CAMPAIGNS), help="campaign (table1)")
    p.add_argument("--out", required=True, help="campaign folder (one run folder per preset)")
    add_pool_arguments(p)
    p.add_argument("--duration", help="simulated shear time of every run [s] (default 0.5)")
    p.add_argument("--presets", help="comma-separated subset, e.g. D1,D2")
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override for every run, e.g. --set layer.rows=6 (repeatable)",
    )
    p.add_argument(
        "--doc",
        help="also write the report there; with --combine: replace the claims table "
        "between that file's marker lines (docs/reproduction.md has them)",
    )
    p.add_argument(
        "--realisations",
        default="1",
        help="runs per preset with packing seeds s, s+1, ... into <preset>/r<i>/ (default 1)",
    )
    p.add_argument(
        "--only",
        metavar="RUNS",
        help="comma-separated runs of the plan to run and report, e.g. D2/r3 (with "
        "--realisations 3: the third packing of D2 alone)",
    )
    p.add_argument(
        "--report-only",
        action="store_true",
        help="run nothing: judge the runs already finished in --out and write the report",
    )
    p.add_argument(
        "--publish",
        metavar="DIR",
        help="also copy the small results (report, analyses, figures) into DIR to commit",
    )
    p.add_argument(
        "--combine",
        action="append",
        metavar="DIR",
        help="run nothing: judge the claims over these published folders (repeatable) "
        "and write the report into --out",
    )
    p.set_defaults(func=_campaign_command)
