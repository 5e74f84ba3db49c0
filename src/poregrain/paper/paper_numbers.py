"""Where the paper's own numbers disagree with its equations (Goren et al. 2011).

Each entry recomputes a printed number from the equation the paper says gives it, with the
paper's own inputs (water, Φ = 0.2 and u0 = V_sh of Table 1's footnote d, λ = 0.01, the
text's ΔΦ), so none of the values below is typed in: :func:`disagreements` computes them.
``poregrain table1`` lists them under the table, and ``poregrain assess`` names the Table 1
runs an assessed layer matches and their entries (:func:`table1_matches`).

The entries (reproduced by ``tests/paper/test_paper_numbers.py``):

* U14's LP (Table 1: 1.7) against Eq. 41 with the ΔΦ = −2e-4 of the text (section 6.3,
  Fig. 16a): 1.02 at U14's initial Φ = 0.2385, 1.16 at footnote d's Φ = 0.2; 1.7 needs
  ΔΦ = −2.94e-4 (Φ = 0.2) or −3.33e-4 (Φ = 0.2385).
* D12's De (6.41e-2) against Eq. 32 at its printed ζ = 0.018 m: 6.24e-2. The ζ that gives
  6.41e-2 (0.01848 m) gives LP = 1.48 by Eq. 40, which prints 1.5, not the printed 1.4.
* The printed k0 (1.97e-10 … 1.97e-14 m², three digits) taken literally gives D1's De as
  1.22e-5, not the printed 1.21e-5, and misses the printed De of D2–D9 and D11 too: the De
  and LP columns use k0 = 4.2875 k_c unrounded.
* Section 6.3 calls P_d/σ_n of D6 and D7 "≈ 1"; Eq. 39 gives 2.81 (LP/λ of Table 1).
* U14's volumetric strain, "0.027 %" for ΔΦ = −2e-4 (section 6.2.1): ΔΦ/(1 − Φ0) =
  0.0263 % at Φ0 = 0.2385 (0.025 % at Φ = 0.2); 0.027 % needs |ΔΦ| ≥ 2.02e-4.
* Footnote e of Table 1 names Eq. 41 for "simulation D14": there is no D14; U14 is meant
  (the only LP_u printed).

Checked and consistent (not listed): every other De and LP entry (:mod:`.table1`), Eq. 42's
233 MPa and LP_m ≈ 0.1 for D10, P_d/σ_n > 10 for D8–D9 (28.1) and > 100 for D11–D12 (281,
145), the field examples' V_sh > 0.3 m/s and ΔΦ = −6e-4, and ΔΦ = −2e-4 for P̄ = σ_n by
Eq. 34.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from poregrain.analysis.dimensionless import (
    DEFAULT_LAMBDA,
    TABLE1_POROSITY,
    WATER_COMPRESSIBILITY,
    WATER_VISCOSITY,
    deborah,
    lp_drained,
    lp_undrained,
)
from poregrain.paper.table1 import (
    D12_ZETA_FOR_PRINTED_DE,
    TABLE1_RUNS,
    Table1Run,
    delta_porosity_for_lp,
    matches_printed,
)

__all__ = ["TEXT_DELTA_POROSITY", "Disagreement", "disagreements", "table1_matches"]

#: U14's porosity reduction as the text prints it (section 6.3, Fig. 16a)
TEXT_DELTA_POROSITY = -2e-4

#: U14's volumetric strain as the text prints it (section 6.2.1), as a fraction
TEXT_U14_STRAIN = 0.027e-2


@dataclass(frozen=True)
class Disagreement:
    """A printed number against what the paper's equation gives.

    Attributes:
        runs: the Table 1 runs it concerns.
        where: where the number is printed.
        printed: the number as printed.
        computed: what the equation gives, with the inputs named.
    """

    runs: tuple[str, ...]
    where: str
    printed: str
    computed: str

    def text(self) -> str:
        """One line: where, printed, computed."""
        return f"{self.where}: printed {self.printed}; {self.computed}"


def _run(name: str) -> Table1Run:
    return next(r for r in TABLE1_RUNS if r.run == name)


def disagreements() -> list[Disagreement]:
    """Every disagreement between the paper's printed numbers and its equations."""
    beta, eta, phi, lam = WATER_COMPRESSIBILITY, WATER_VISCOSITY, TABLE1_POROSITY, DEFAULT_LAMBDA
    u14, d12, d1 = _run("U14"), _run("D12"), _run("D1")
    phi0 = u14.initial_porosity or phi
    dphi = TEXT_DELTA_POROSITY
    lp0 = lp_undrained(dphi, beta, phi0, u14.sigma_n)
    lp_table = lp_undrained(dphi, beta, phi, u14.sigma_n)
    need = delta_porosity_for_lp(float(u14.paper_lp), u14.sigma_n, phi)
    need0 = delta_porosity_for_lp(float(u14.paper_lp), u14.sigma_n, phi0)
    de12 = deborah(d12.zeta, d12.v_sh, d12.k0, k_i=d12.k_internal)
    lp12 = lp_drained(eta, d12.v_sh, D12_ZETA_FOR_PRINTED_DE, d12.k0, d12.sigma_n)
    de1 = deborah(d1.zeta, d1.v_sh, d1.k0_printed, k_i=d1.k0_printed)
    literal = [  # the runs whose De the printed k0 does not reproduce
        r.run
        for r in TABLE1_RUNS
        if r.drained
        and not matches_printed(deborah(r.zeta, r.v_sh, r.k0_printed, k_i=r.k0_printed), r.paper_de)
        and matches_printed(deborah(r.zeta, r.v_sh, r.k0, k_i=r.k_internal), r.paper_de)
    ]
    ratios = {n: lp_drained(eta, _run(n).v_sh, 0.035, _run(n).k0, 24e6) / lam for n in ("D6", "D7")}
    strain0, strain = -dphi / (1 - phi0), -dphi / (1 - phi)
    return [
        Disagreement(
            ("U14",),
            "Table 1, U14's LP (Eq. 41)",
            u14.paper_lp,
            f"the text's ΔΦ = {dphi:g} gives LP_u = {lp0:.3g} at U14's Φ0 = {phi0:g} "
            f"({lp_table:.3g} at Φ = {phi:g}); {u14.paper_lp} needs ΔΦ = {need:.3g} "
            f"({need0:.3g} at Φ0)",
        ),
        Disagreement(
            ("D12",),
            "Table 1, D12's De (Eq. 32)",
            d12.paper_de,
            f"{de12:.3g} at the printed ζ = {d12.zeta:g} m; the ζ = "
            f"{D12_ZETA_FOR_PRINTED_DE:g} m that gives {d12.paper_de} gives LP = {lp12:.3g} "
            f"(Eq. 40), printed {d12.paper_lp}",
        ),
        Disagreement(
            tuple(literal),
            "Table 1, the k0 column against De (Eq. 32)",
            f"k0 = {d1.k0_printed:g} m² (D1)",
            f"taken literally it gives D1's De = {de1:.4g} (prints {de1:.2e}, not "
            f"{d1.paper_de}); the printed k0 misses the printed De of {', '.join(literal)}: "
            "the De and LP columns use k0 = 4.2875 k_c unrounded",
        ),
        Disagreement(
            ("D6", "D7"),
            "section 6.3, P_d/σ_n of D6 and D7 (Eq. 39)",
            "≈ 1",
            ", ".join(f"{n}: {v:.3g}" for n, v in ratios.items()),
        ),
        Disagreement(
            ("U14",),
            "section 6.2.1, U14's volumetric strain for ΔΦ = −2e-4",
            f"{TEXT_U14_STRAIN:.3%}",
            f"ΔΦ/(1 − Φ0) = {strain0:.4%} at Φ0 = {phi0:g} ({strain:.4%} at Φ = {phi:g}); "
            f"{TEXT_U14_STRAIN:.3%} needs |ΔΦ| ≥ {(TEXT_U14_STRAIN - 0.0005e-2) * (1 - phi0):.3g}",
        ),
        Disagreement(
            ("U14",),
            "Table 1, footnote e",
            "'For simulation D14 Eq. 41 is used'",
            "there is no D14; U14 is the only run with an LP by Eq. 41",
        ),
    ]


def table1_matches(
    sigma_n: float, zeta: float, v_sh: float, k0: float, rel: float = 0.01
) -> list[str]:
    """The Table 1 runs whose printed σ_n [Pa], ζ [m], V_sh [m/s] and k0 [m²] (0 for the
    undrained runs) equal the given ones within ``rel`` (relative).

    Example:
        >>> table1_matches(2.4e6, 0.035, 0.76, 0.0)
        ['U13', 'U14']
    """

    def close(a: float, b: float) -> bool:
        return a == b or (b != 0 and math.isfinite(a) and abs(a - b) <= rel * abs(b))

    return [
        r.run
        for r in TABLE1_RUNS
        if close(sigma_n, r.sigma_n)
        and close(zeta, r.zeta)
        and close(v_sh, r.v_sh)
        and close(k0, r.k0_printed)
    ]
