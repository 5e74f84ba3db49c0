"""Running an ensemble of runs, for any study: plan, execute, record, sweep.

Nothing here knows the paper (:mod:`poregrain.paper` builds its Table 1 campaign on it):

* :mod:`~poregrain.ensemble.plan` — every run's configuration (presets × realisations) and
  what its folder needs (skip a finished run, resume an interrupted one, start afresh);
* :mod:`~poregrain.ensemble.execute` — the runs in worker processes (a local pool or Dask),
  each run through :func:`poregrain.runner.run_case` and analysed;
* :mod:`~poregrain.ensemble.legs` — the record of each leg of a run;
* :mod:`~poregrain.ensemble.sweep` — ``poregrain sweep``: every combination of a few
  configuration values, run and tabulated in ``sweep.nc``;
* :mod:`~poregrain.ensemble.cli` — what the ensemble commands share.
"""
