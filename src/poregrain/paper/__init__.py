"""What is particular to Goren et al. (2011): Table 1, the paper's claims and the report.

The generic pieces any study uses live elsewhere: the measures of one run in
:mod:`poregrain.analysis`, the planning and execution of an ensemble of runs in
:mod:`poregrain.ensemble`. This package holds what only makes sense for the paper:

* :mod:`~poregrain.paper.table1` — Table 1 as data, its De and LP recomputed;
  :mod:`~poregrain.paper.paper_numbers` — where the paper's printed numbers disagree with its
  equations; :mod:`~poregrain.paper.commands` — ``poregrain table1`` and ``poregrain assess``.
* :mod:`~poregrain.paper.claims` — the paper's claims judged on ensembles (their thresholds
  in :mod:`~poregrain.paper.claim_thresholds`, the rules of the paper's other statements in
  :mod:`~poregrain.paper.paper_claims`).
* :mod:`~poregrain.paper.campaign` — the Table 1 campaign (``poregrain campaign table1``,
  :mod:`~poregrain.paper.cli`) on the ensemble machinery; its report
  (:mod:`~poregrain.paper.report`), its figures (:mod:`~poregrain.paper.figures`: Fig. 8,
  Fig. 18 over the runs, Figs. 15d/16c), its published parts and their combined claims table
  (:mod:`~poregrain.paper.publish`).
"""
