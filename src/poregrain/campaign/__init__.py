"""Campaign runner: the Table 1 shear experiments of Goren et al. (2011), analysed and
compared with the paper's claims (sections 5–6, model.md §8).

:func:`run_campaign` runs each preset (default all of Table 1: D1…D12, U13, U14) as a
separate process — a :class:`concurrent.futures.ProcessPoolExecutor` with ``workers``
processes, or the workers of a Dask cluster when ``scheduler`` is an address (or a
``distributed.Client``) — each into ``out/<preset>/`` through
:func:`poregrain.runner.run_case` (``progress=False``), then analyses it
(:func:`poregrain.analysis.run_analysis.write_analysis`).

**Resuming.** Run the same command again after an interruption: a finished run
(``summary.json`` with ``stop_reason == "stop_time"``) is not redone; an interrupted one
continues from its newest checkpoint (``run_case(..., resume=True)``; checkpoints are written
every ``run.checkpoint_interval`` seconds of wall time and on SIGINT/SIGTERM); one without a
checkpoint starts again. A folder whose stored configuration differs from the requested
one is refused before anything runs.

Finally ``out/report.md`` (figures in ``out/figures/``, data in ``out/campaign.json``) holds
the wall time per run, the figures (each run's time series, a Fig. 18-style slope plot, a
Fig. 15d/16c-style plot) and the claims table: each claim with the paper's number, ours and
whether it holds. A claim whose runs are missing is marked "not evaluated".

CLI: ``poregrain campaign table1 --out DIR [--workers N] [--realisations N] [--duration S]
[--presets D1,D2] [--scheduler ADDRESS] [--set KEY=VALUE] [--doc PATH]``.
"""

from poregrain.campaign.cli import _campaign_command as _campaign_command
from poregrain.campaign.cli import register
from poregrain.campaign.execute import LEGS_FILE, run_campaign
from poregrain.campaign.execute import run_dask as _run_dask  # noqa: F401  (old path)
from poregrain.campaign.execute import run_pool as _run_pool  # noqa: F401  (old path)
from poregrain.campaign.plan import (
    CAMPAIGNS,
    FRESH,
    RESUME,
    SKIP,
    _config_for,  # noqa: F401  (old path, used by tests)
    plan_configs,
    plan_run,
)
from poregrain.campaign.report import write_report
from poregrain.paper.claims import (  # the claims the report judges (one home: claims.py)
    CLAIMS,
    EQ34_TOLERANCE,
    R_GOOD,
    SLOPE_FACTOR,
    U14_FRICTION,
    U14_PRESSURE_SHARE,
    evaluate_claims,
)

__all__ = [
    "CAMPAIGNS",
    "CLAIMS",
    "EQ34_TOLERANCE",
    "FRESH",
    "LEGS_FILE",
    "R_GOOD",
    "RESUME",
    "SKIP",
    "SLOPE_FACTOR",
    "U14_FRICTION",
    "U14_PRESSURE_SHARE",
    "evaluate_claims",
    "plan_configs",
    "plan_run",
    "register",
    "run_campaign",
    "write_report",
]
