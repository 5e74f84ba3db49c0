"""Dimensionless analysis of a sheared fluid-filled granular layer.

Goren, Aharonov, Sparks & Toussaint (2011), sections 4 and 6.3: the Deborah number (Eq. 32)
picks the pore-pressure regime (Fig. 20), each regime has a pressure estimate (Eqs. 34, 38,
42) and a liquefaction potential (Eqs. 40, 41, 43). All quantities are SI: Pa, m, m², m/s,
Pa·s, Pa⁻¹; porosity Φ is the 2D porosity (dimensionless).

Regime thresholds (our choice; the paper only writes De ≪ 1, De ≈ 1, De ≫ 1):

* drained / viscous-like   : De < 10^-1/2 ≈ 0.316   (:data:`DRAINED_MAX_DEBORAH`)
* mixed / viscoelastic     : 10^-1/2 ≤ De ≤ 10^1/2
* undrained / elastic-like : De > 10^1/2 ≈ 3.16    (:data:`UNDRAINED_MIN_DEBORAH`)

"≈ 1" is read as "within half a decade of 1" (log-symmetric). This keeps every run the paper
evaluates with Eq. 40 (D1–D9, D11, D12: De ≤ 0.121) drained, D10 (De = 1) mixed and the
undrained runs (De = ∞) elastic, i.e. it reproduces footnote e of Table 1.

Example:
    >>> a = assess(sigma_n=2.4e6, zeta=0.035, v_sh=0.76, k0=1.97225e-14)
    >>> a.regime, f"{a.deborah:.3g}", f"{a.liquefaction_potential:.2g}"
    ('drained', '0.121', '2.8')

The functions live by concept: :mod:`poregrain.analysis.regime` (scales, De, regime),
:mod:`poregrain.analysis.liquefaction_potential` (pressure estimates, LP, critical values)
and :mod:`poregrain.analysis.assessment` (:func:`assess`); this module gathers them.
"""

from __future__ import annotations

from poregrain.analysis import assessment, liquefaction_potential, regime
from poregrain.analysis.assessment import *  # noqa: F403
from poregrain.analysis.liquefaction_potential import *  # noqa: F403
from poregrain.analysis.regime import *  # noqa: F403

__all__ = [*regime.__all__, *liquefaction_potential.__all__, *assessment.__all__]
