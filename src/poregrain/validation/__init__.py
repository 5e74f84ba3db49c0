"""The paper's section-3 validation tests (Goren et al. 2011, Figs. 2–5, Eq. 25).

Each test's physics setup is a library function a user can call with their own parameters:

* :mod:`.effective_stress` — Figs. 2–3: Δε against Δσ_n and Δσ_n − αP (α = 1);
* :mod:`.sedimentation` — Fig. 4: u_s/u_sed against 1 − Φ, Eq. 25;
* :mod:`.fluidization` — Fig. 5: ū_s against ∇P, threshold (ρ_s − ρ_f)(1 − Φ)g.

:mod:`.exact_coupling` holds the exact coupled tests of the grain–fluid coupling (undrained
load sharing, the energy of an undamped oscillation, the grid-scale force transfer;
docs/physics.md).

:mod:`.report` writes ``validation.json``, the figures and ``docs/validation.md``
(its figures under ``studies/validation/figures/``);
:mod:`.commands` adds ``poregrain validate`` to the CLI.
"""
