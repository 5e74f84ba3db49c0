"""CLI subcommand ``poregrain analyze DIR [--json] [--no-figures] [--rate model|derivative]``.

Analyses a finished (or partial) run folder with
:func:`poregrain.analysis.run_analysis.write_analysis`: writes ``DIR/analysis.json`` and
``DIR/figures/analysis_*.png`` and prints a short summary (or the JSON with ``--json``).
Errors give one line ``poregrain analyze: error: ...`` on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

EXIT_USAGE = 2


def _fmt(value: Any, spec: str = ".3g") -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return format(value, spec)


def summary_text(result: dict[str, Any]) -> str:
    """A few lines: correlations, Fig. 18 slope vs Eq. 36, Eq. 34, liquefaction, late state."""
    p = result["parameters"]
    c = result["correlations"]
    s = result["extremum_slope"]
    u = result["undrained"]
    liq = result["liquefaction"]
    st = result["steady"]
    kind = "drained" if p["drained"] else "undrained" if p["undrained"] else "other"
    lines = [
        f"run {result['run']}: sigma_n = {_fmt(p['sigma_n'])} Pa, V_sh = {_fmt(p['v_sh'])} m/s, "
        f"zeta = {_fmt(p['zeta'])} m, k0 = {_fmt(p['k0'])} m2 ({kind}), De = {_fmt(p['de'])}",
    ]
    if p["fluid"]:
        lines.append(
            f"r(P, dPhi/dt) = {_fmt(c['r_rate'], '.3f')}, r(P, Phi) = "
            f"{_fmt(c['r_porosity'], '.3f')} (dPhi/dt from {c['rate_source']})"
        )
        lines.append(
            f"P extremum vs -dPhi/dt: slope {_fmt(s.get('slope'))} Pa s; Eq. 36 "
            f"eta zeta^2/(2 k0) = {_fmt(s.get('predicted_eq36'))} (ratio "
            f"{_fmt(s.get('ratio_eq36'))}), with 1/(1-Phi) = {_fmt(s.get('predicted_model'))} "
            f"(ratio {_fmt(s.get('ratio_model'))})"
        )
        if math.isfinite(s.get("slope_upper") or math.nan):
            lines.append(
                f"  ratio {_fmt(s.get('ratio_eq36'))} +- {_fmt(s.get('ratio_eq36_stderr'))}"
                f" (s.e.), regression-dilution bracket up to {_fmt(s.get('ratio_eq36_upper'))}"
                f"; P mean slope ratio to eta zeta^2/(3 k0): {_fmt(s.get('mean_ratio_eq36'))}"
            )
        tf = result.get("transfer_function") or {}
        band = tf.get("low_band") or {}
        if band.get("n_bins"):
            lines.append(
                f"transfer P <- -dPhi/dt below {_fmt(band['max_frequency'])} Hz: gain "
                f"{_fmt(band['gain_ratio_median'])}x the drained-layer theory, coherence "
                f"{_fmt(band['coherence_mean'], '.2f')} ({band['n_bins']} bins)"
            )
        if "slope" in u:
            lines.append(
                f"dP vs -dPhi: slope {_fmt(u['slope'])} Pa; Eq. 34 1/(beta Phi0 (1-Phi0)) = "
                f"{_fmt(u['predicted'])} (ratio {_fmt(u['ratio'])})"
            )
    crit = liq.get("criterion") or {}
    raw = liq.get("raw") or {}
    lines.append(
        f"liquefaction events (mu_a <= {_fmt(crit.get('friction', 0.0))} over "
        f">= {_fmt(crit.get('duration'))} s, contacts <= {_fmt(crit.get('contact_share'))} "
        f"sigma_n): {liq['count']}, {_fmt(liq['total_duration'])} s in all; raw mu_a <= 0 "
        f"dips: {raw.get('count', 'n/a')}; min mu_a = {_fmt(liq['friction_min'])}"
    )
    for ev in liq["events"][:5]:
        lines.append(
            f"  t = {_fmt(ev['start'], '.4g')} s for {_fmt(ev['duration'])} s: P = "
            f"{_fmt(ev['pressure_mean'])} Pa ({_fmt(ev['pressure_over_sigma_n'])} sigma_n), "
            f"contacts carry {_fmt(ev['contact_share_mean'])} of sigma_n"
        )
    if st:
        lines.append(
            f"last {100 * (1 - st['t_from'] / p['duration']) if p['duration'] else 0:.0f} %: "
            f"P = {_fmt(st['pressure_mean'])} Pa ({_fmt(st['pressure_over_sigma_n'])} sigma_n), "
            f"mu_a = {_fmt(st['friction'])}"
        )
    return "\n".join(lines)


def analyze_command(args: argparse.Namespace) -> int:
    """Handler of ``poregrain analyze``; returns the exit code."""
    from poregrain.analysis.run_analysis import analyze_run, jsonable, save_analysis

    try:
        result = analyze_run(args.dir, rate_source=args.rate, figures=not args.no_figures)
        path = save_analysis(result)
    except (OSError, ValueError, KeyError, IndexError) as err:
        print(f"poregrain analyze: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    if args.json:
        print(json.dumps(jsonable(result), indent=1))
    else:
        print(summary_text(result))
        print(f"written: {path}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``analyze`` to the main parser's subcommands."""
    p = subparsers.add_parser(
        "analyze",
        help="analyse a run folder (correlations, Fig. 18 slope, Eq. 34/36, liquefaction)",
        description=__doc__.splitlines()[0],
    )
    p.add_argument("dir", help="run folder holding output.h5")
    p.add_argument("--json", action="store_true", help="print analysis.json")
    p.add_argument("--no-figures", action="store_true", help="skip figures/analysis_*.png")
    p.add_argument(
        "--rate",
        choices=("auto", "model", "derivative"),
        default="auto",
        help="dPhi/dt source: the model's porosity_rate or the smoothed derivative of Phi",
    )
    p.set_defaults(func=analyze_command)
