"""Table 1 of Goren et al. (2011) as data, and its De and LP columns recomputed.

Every run is stored with its printed parameters and printed De and LP (as strings, so the
number of printed digits is kept). :func:`evaluate_table1` recomputes De (Eq. 32) and LP
(Eq. 40, 43 or 41, chosen by the regime, Fig. 20) with
:func:`~poregrain.analysis.dimensionless.assess` and compares them with the printed values to
the printed digits.

Findings (reproduced by ``tests/paper/test_table1.py``):

* k0 must be taken from Eq. 24 with Φ = 0.2 and the k_c of section 5 (4.6e-11 … 4.6e-15 m²,
  and 4.6e-10 m² for the undrained runs' k_i), i.e. k0 = 4.2875 k_c = 1.97225e-10 … m²
  (footnote c). The printed k0 = 1.97e-10 is that value rounded: taken literally it gives
  De = 1.2152e-5, which prints as 1.22e-5, not 1.21e-5.
* With that k0 every De and LP entry of D1–D11, U13 and U14's De, and D12's LP are reproduced
  to the printed digits.
* D12: De at the printed ζ = 0.018 m is 6.24e-2, not 6.41e-2. The printed De needs
  ζ ∈ [0.018468, 0.018497] m (we quote :data:`D12_ZETA_FOR_PRINTED_DE` = 0.01848 m: 2.7 %
  above 0.018, within the 3 % fluctuation of footnote b, and 0.018 is a 2-digit rounding of
  it). But LP_d scales with ζ exactly as De does (De/LP_d = 2βΦσ_n/λ = 0.0432 for D11 and
  D12), so at ζ = 0.01848 m LP = 1.48, which prints as 1.5, not 1.4. No single ζ reproduces
  both printed D12 entries. We keep the printed ζ = 0.018 m as the default (LP matches, De
  does not); ``zeta_overrides={"D12": D12_ZETA_FOR_PRINTED_DE}`` gives the other choice.
* U13 prints no LP (it dilates: Eq. 41 would be negative). U14's LP = 1.7 needs the run's own
  ΔΦ (Eq. 41); it does not follow from the listed parameters. With Φ = 0.2 it corresponds to
  ΔΦ = −2.94e-4 (with U14's initial Φ = 0.2385: −3.33e-4). The text's ΔΦ = −2e-4 (Fig. 16a)
  gives LP_u = 1.16 (Φ = 0.2) or 1.02 (Φ = 0.2385), i.e. "LP_u ≥ 1" as the text says.

Example:
    >>> rows = {r.run: r for r in evaluate_table1()}
    >>> rows["D10"].deborah, rows["D10"].lp_formula, rows["D10"].lp_match
    (1.0, 'Eq. 43', True)
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

from poregrain.analysis.dimensionless import (
    DEFAULT_LAMBDA,
    TABLE1_POROSITY,
    WATER_COMPRESSIBILITY,
    assess,
    carman_kozeny,
    critical_delta_porosity,
)

#: ζ [m] that reproduces D12's printed De = 6.41e-2 (any ζ in [0.018468, 0.018497] does).
D12_ZETA_FOR_PRINTED_DE = 0.01848


@dataclass(frozen=True)
class Table1Run:
    """One row of Table 1 as printed.

    Attributes:
        run: name (D = drained, U = undrained).
        sigma_n: normal stress σ_n [Pa].
        zeta: printed (maximum) half thickness ζ [m].
        k_c: Carman–Kozeny prefactor k_c [m²] (section 5) giving k_i by Eq. 24 at Φ = 0.2.
        k0_printed: printed k0 [m²] (0 for undrained).
        k_internal_printed: printed k_i [m²] (in parentheses for undrained runs).
        v_sh: shear velocity V_sh [m/s].
        drained: True for drained boundaries (k_b = ∞), False for undrained (k_b = 0).
        paper_de: printed De (``"INF"`` for ∞).
        paper_lp: printed LP (``"–"`` where none is printed).
        initial_porosity: initial porosity where the paper gives it (U13, U14), else None.
    """

    run: str
    sigma_n: float
    zeta: float
    k_c: float
    k0_printed: float
    k_internal_printed: float
    v_sh: float
    drained: bool
    paper_de: str
    paper_lp: str
    initial_porosity: float | None = None

    @property
    def k_internal(self) -> float:
        """Internal permeability k_i = Eq. 24 at Φ = 0.2 [m²] (footnote c)."""
        return carman_kozeny(TABLE1_POROSITY, self.k_c)

    @property
    def k0(self) -> float:
        """Permeability scale factor [m²]: k_i drained, 0 undrained (Eq. 28)."""
        return self.k_internal if self.drained else 0.0


def _d(name: str, sigma_mpa: float, zeta: float, k_c: float, v: float, de: str, lp: str):
    k_i = float(f"{carman_kozeny(TABLE1_POROSITY, k_c):.2e}")
    return Table1Run(name, sigma_mpa * 1e6, zeta, k_c, k_i, k_i, v, True, de, lp)


_KI_UNDRAINED = 1.97e-9

#: The 14 runs of Table 1, in the paper's order.
TABLE1_RUNS: tuple[Table1Run, ...] = (
    _d("D1", 24, 0.035, 4.6e-11, 0.76, "1.21e-5", "2.8e-5"),
    _d("D2", 24, 0.035, 4.6e-11, 7.6, "1.21e-4", "2.8e-4"),
    _d("D3", 24, 0.035, 4.6e-12, 0.76, "1.21e-4", "2.8e-4"),
    _d("D4", 24, 0.035, 4.6e-12, 7.6, "1.21e-3", "2.8e-3"),
    _d("D5", 24, 0.035, 4.6e-13, 0.76, "1.21e-3", "2.8e-3"),
    _d("D6", 24, 0.035, 4.6e-13, 7.6, "1.21e-2", "2.8e-2"),
    _d("D7", 24, 0.035, 4.6e-14, 0.76, "1.21e-2", "2.8e-2"),
    _d("D8", 24, 0.035, 4.6e-14, 7.6, "1.21e-1", "2.8e-1"),
    _d("D9", 24, 0.035, 4.6e-15, 0.76, "1.21e-1", "2.8e-1"),
    _d("D10", 24, 0.035, 4.6e-15, 7.6, "1", "9.7e-2"),
    _d("D11", 2.4, 0.035, 4.6e-15, 0.76, "1.21e-1", "2.8"),
    _d("D12", 2.4, 0.018, 4.6e-15, 0.76, "6.41e-2", "1.4"),
    Table1Run("U13", 2.4e6, 0.035, 4.6e-10, 0.0, _KI_UNDRAINED, 0.76, False, "INF", "–", 0.1719),
    Table1Run("U14", 2.4e6, 0.035, 4.6e-10, 0.0, _KI_UNDRAINED, 0.76, False, "INF", "1.7", 0.2385),
)

_NOTES: dict[str, str] = {
    "D1": "printed k0 = 1.97e-10 taken literally gives De = 1.2152e-5 (1.22e-5); "
    "k0 = 4.2875 k_c = 1.97225e-10 gives the printed 1.21e-5",
    "D10": "zeta > D_i/u0, so l = D_i/u0 and De = k_i/k0 = 1 (section 4.2); LP by Eq. 43",
    "D12": "printed De needs zeta = 0.01848 m (any in [0.018468, 0.018497]); at that zeta "
    "LP = 1.48 (prints 1.5): no single zeta gives both printed entries",
    "U13": "dilates (dense start): no LP printed",
    "U14": "LP needs the run's own dPhi (Eq. 41): 1.7 <=> dPhi = -2.94e-4 at Phi = 0.2 "
    "(-3.33e-4 at Phi = 0.2385); the text's dPhi = -2e-4 gives 1.16 (1.02)",
}


def significant_digits(printed: str) -> int:
    """Number of significant digits of a printed mantissa (``"1.21e-5"`` → 3, ``"1"`` → 1)."""
    mantissa = printed.lower().split("e")[0].lstrip("+-").replace(".", "").lstrip("0")
    return max(len(mantissa), 1)


def matches_printed(value: float | None, printed: str) -> bool | None:
    """True when ``value`` rounds to ``printed`` at its printed digits.

    ``"INF"`` matches ∞; ``"–"`` (nothing printed) matches ``None``; a ``None`` value
    against a printed number cannot be checked and gives ``None``.

    Example:
        >>> matches_printed(1.2138e-5, "1.21e-5"), matches_printed(1.2152e-5, "1.21e-5")
        (True, False)
    """
    text = printed.strip()
    if text in ("–", "-", ""):
        return value is None
    if value is None:
        return None
    if text.upper() == "INF":
        return math.isinf(value) and value > 0
    if not math.isfinite(value):
        return False
    n = significant_digits(text)
    return f"{value:.{n - 1}e}" == f"{float(text):.{n - 1}e}"


@dataclass(frozen=True)
class Table1Row:
    """A recomputed Table 1 row (SI units) beside the printed values."""

    run: str
    drained: bool
    sigma_n: float
    zeta: float
    zeta_printed: float
    k_c: float
    k0: float
    k_internal: float
    v_sh: float
    diffusion_length: float
    length: float
    length_branch: str
    deborah: float
    regime: str
    lp: float | None
    lp_formula: str
    delta_porosity: float | None
    paper_de: str
    paper_lp: str
    de_match: bool | None
    lp_match: bool | None
    note: str

    def to_dict(self) -> dict[str, Any]:
        """Plain dict of the row, with short aliases ``De`` and ``LP``."""
        out = asdict(self)
        out["De"] = self.deborah
        out["LP"] = self.lp
        return out


def evaluate_run(
    run: Table1Run,
    zeta: float | None = None,
    delta_porosity: float | None = None,
    lam: float = DEFAULT_LAMBDA,
) -> Table1Row:
    """Recompute one run's De and LP with Φ = 0.2, u0 = V_sh (footnote d) and water.

    Args:
        run: the run.
        zeta: half thickness to use [m]; default the printed ζ.
        delta_porosity: ΔΦ for Eq. 41 (undrained runs); default None (no LP_u).
        lam: λ of Eqs. 40/43; default 0.01.
    """
    z = run.zeta if zeta is None else zeta
    a = assess(
        run.sigma_n,
        z,
        run.v_sh,
        run.k0,
        k_internal=run.k_internal,
        porosity=TABLE1_POROSITY,
        delta_porosity=delta_porosity,
        lam=lam,
    )
    lp = a.liquefaction_potential  # None for undrained runs without ΔΦ (Eq. 41)
    note = _NOTES.get(run.run, "")
    if zeta is not None and zeta != run.zeta:
        note = f"zeta overridden: {zeta:g} m (printed {run.zeta:g} m). " + note
    return Table1Row(
        run=run.run,
        drained=run.drained,
        sigma_n=run.sigma_n,
        zeta=z,
        zeta_printed=run.zeta,
        k_c=run.k_c,
        k0=a.k0,
        k_internal=a.k_internal,
        v_sh=run.v_sh,
        diffusion_length=a.diffusion_length,
        length=a.length,
        length_branch=a.length_branch,
        deborah=a.deborah,
        regime=a.regime,
        lp=lp,
        lp_formula=a.lp_formula,
        delta_porosity=delta_porosity,
        paper_de=run.paper_de,
        paper_lp=run.paper_lp,
        de_match=matches_printed(a.deborah, run.paper_de),
        lp_match=matches_printed(lp, run.paper_lp),
        note=note,
    )


def evaluate_table1(
    zeta_overrides: Mapping[str, float] | None = None,
    delta_porosity: Mapping[str, float] | None = None,
    lam: float = DEFAULT_LAMBDA,
) -> list[Table1Row]:
    """Recompute De and LP for all 14 runs of Table 1.

    Args:
        zeta_overrides: run name → ζ [m] to use instead of the printed one
            (e.g. ``{"D12": D12_ZETA_FOR_PRINTED_DE}``).
        delta_porosity: run name → ΔΦ for Eq. 41 (e.g. ``{"U14": -2e-4}``).
        lam: λ of Eqs. 40/43; default 0.01.

    Raises:
        ValueError: for an unknown run name.
    """
    zeta_overrides = dict(zeta_overrides or {})
    delta_porosity = dict(delta_porosity or {})
    names = {r.run for r in TABLE1_RUNS}
    for key in (*zeta_overrides, *delta_porosity):
        if key not in names:
            raise ValueError(f"unknown Table 1 run {key!r}; allowed: {', '.join(sorted(names))}")
    return [
        evaluate_run(r, zeta_overrides.get(r.run), delta_porosity.get(r.run), lam)
        for r in TABLE1_RUNS
    ]


def delta_porosity_for_lp(
    lp: float,
    sigma_n: float,
    phi: float = TABLE1_POROSITY,
    beta: float = WATER_COMPRESSIBILITY,
) -> float:
    """ΔΦ giving LP_u = ``lp`` by Eq. 41: ΔΦ = −lp β Φ (1−Φ) σ_n.

    Example (U14's printed LP = 1.7):
        >>> f"{delta_porosity_for_lp(1.7, 2.4e6):.3e}"
        '-2.938e-04'
    """
    return lp * critical_delta_porosity(beta, phi, sigma_n)
