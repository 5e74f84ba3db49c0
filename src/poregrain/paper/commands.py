"""CLI subcommands of the dimensionless analysis: ``poregrain table1`` and ``poregrain assess``.

The CLI owner calls :func:`register` with the ``subparsers`` object of the main parser; each
subcommand sets ``func`` (a handler taking the parsed namespace and returning an exit code).

Bad input gives one line ``poregrain <cmd>: error: ...`` on stderr and exit status 2. To keep
that to one line, numeric options are parsed by the handlers rather than by argparse (whose
own errors print a usage block first); an option missing altogether is reported the same way.

JSON output is strict JSON: non-finite floats are written as the strings ``"inf"``,
``"-inf"`` and ``"nan"``.

Example:
    >>> import argparse, contextlib, io, json
    >>> parser = argparse.ArgumentParser(prog="poregrain")
    >>> register(parser.add_subparsers(dest="command"))
    >>> args = parser.parse_args(["assess", "--sigma-n", "24e6", "--zeta", "0.035",
    ...                           "--k0", "1.97225e-14", "--v-sh", "7.6", "--json"])
    >>> out = io.StringIO()
    >>> with contextlib.redirect_stdout(out):
    ...     code = args.func(args)
    >>> code, json.loads(out.getvalue())["regime"]
    (0, 'mixed')
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from typing import Any

from poregrain.analysis.dimensionless import (
    DEFAULT_LAMBDA,
    GRAIN_DIAMETER,
    TABLE1_POROSITY,
    WATER_COMPRESSIBILITY,
    WATER_VISCOSITY,
    Assessment,
    assess,
)
from poregrain.json_data import plain
from poregrain.paper.paper_numbers import disagreements, table1_matches
from poregrain.paper.table1 import TABLE1_RUNS, Table1Row, evaluate_table1

EXIT_USAGE = 2

#: Python argument name → CLI flag, to name flags in error messages.
_FLAGS: dict[str, str] = {
    "sigma_n": "--sigma-n",
    "zeta": "--zeta",
    "v_sh": "--v-sh",
    "k0": "--k0",
    "k_internal": "--k-internal",
    "k_boundary": "--k-boundary",
    "delta": "--delta",
    "porosity": "--porosity",
    "beta": "--beta",
    "viscosity": "--viscosity",
    "diameter": "--diameter",
    "delta_porosity": "--delta-porosity",
    "lam": "--lambda",
}


class _UsageError(ValueError):
    """Bad command-line input (reported on one line, exit status 2)."""


def _dump(value: Any) -> str:
    return json.dumps(plain(value, nonfinite="text"), indent=2, allow_nan=False, ensure_ascii=False)


def _error(command: str, message: str) -> int:
    text = " ".join(str(message).split())
    print(f"poregrain {command}: error: {text}", file=sys.stderr)
    return EXIT_USAGE


def _number(flag: str, text: str | None) -> float | None:
    """Parse an optional numeric option; ``inf`` is accepted (the physics checks ranges)."""
    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        raise _UsageError(f"{flag} must be a number; got {text!r}") from None


def _flag_message(err: ValueError) -> str:
    """Prefix a physics ValueError with the CLI flag of the argument it names."""
    msg = str(err)
    name = msg.split(" ", 1)[0]
    flag = _FLAGS.get(name)
    return f"{flag}: {msg}" if flag else msg


def _fmt(value: float | None, spec: str = ".3g") -> str:
    if value is None:
        return "–"
    if math.isinf(value):
        return "INF" if value > 0 else "-INF"
    return format(value, spec)


# ---------------------------------------------------------------- table1


def _run_values(pairs: list[str], flag: str) -> dict[str, float]:
    out: dict[str, float] = {}
    for item in pairs:
        name, sep, text = item.partition("=")
        if not sep or not name.strip():
            raise _UsageError(f"{flag} wants RUN=VALUE (e.g. D12=0.01848); got {item!r}")
        value = _number(flag, text.strip())
        assert value is not None
        out[name.strip().upper()] = value
    return out


def _match_text(match: bool | None) -> str:
    return {True: "yes", False: "NO", None: "n/a"}[match]


def _table1_text(rows: list[Table1Row]) -> str:
    head = (
        f"{'run':<4} {'sigma_n[MPa]':>12} {'zeta[m]':>8} {'k0[m2]':>11} {'V_sh[m/s]':>9} "
        f"{'D_i/u0[m]':>10} {'l[m]':>8} {'De':>9} {'regime':<9} {'LP':>8} {'(formula)':<9} "
        f"{'paper De':>9} {'paper LP':>8} {'match De/LP':<11}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        k0 = "0" if r.k0 == 0.0 else f"{r.k0:.4e}"
        if not r.drained:
            k0 = f"0 ({r.k_internal:.3g})"
        lines.append(
            f"{r.run:<4} {r.sigma_n / 1e6:>12.3g} {r.zeta:>8.4g} {k0:>11} {r.v_sh:>9.3g} "
            f"{r.diffusion_length:>10.4g} {r.length:>8.4g} {_fmt(r.deborah):>9} "
            f"{r.regime:<9} {_fmt(r.lp):>8} {'(' + r.lp_formula + ')':<9} "
            f"{r.paper_de:>9} {r.paper_lp:>8} "
            f"{_match_text(r.de_match) + '/' + _match_text(r.lp_match):<11}"
        )
    lines.append("")
    lines.append(
        "Phi = 0.2, u0 = V_sh, beta = 4.5e-10 1/Pa, eta = 1e-3 Pa s, d = 1e-3 m, lambda = 0.01; "
        "k0 = Eq. 24 at Phi = 0.2 = 4.2875 k_c."
    )
    for r in rows:
        if r.note:
            lines.append(f"{r.run}: {r.note}")
    lines += ["", "Where the paper's own numbers disagree with its equations:"]
    lines += [f"- {d.text()}" for d in disagreements()]
    return "\n".join(lines)


def table1_command(args: argparse.Namespace) -> int:
    """Handler of ``poregrain table1``: recompute Table 1's De and LP; returns the exit code."""
    try:
        zetas = _run_values(args.zeta or [], "--zeta")
        dphis = _run_values(args.delta_porosity or [], "--delta-porosity")
        rows = evaluate_table1(zetas, dphis)
    except ValueError as err:
        return _error("table1", _flag_message(err))
    if args.json:
        print(_dump([r.to_dict() for r in rows]))
    else:
        print(_table1_text(rows))
    return 0


# ---------------------------------------------------------------- assess


def _assessment_text(a: Assessment) -> str:
    beh = a.behaviour
    lines = [
        f"k0                 = {_fmt(a.k0, '.4e')} m^2  [{a.k0_source}]",
        f"k_i                = {_fmt(a.k_internal, '.4e')} m^2",
        f"D_i = k_i/(b eta Phi) = {_fmt(a.diffusivity, '.4g')} m^2/s",
        f"D_i/u0             = {_fmt(a.diffusion_length, '.4g')} m",
        f"l = min(zeta, D_i/u0) = {_fmt(a.length, '.4g')} m  ({a.length_branch})",
        f"De (Eq. 32)        = {_fmt(a.deborah, '.4g')}",
        f"regime (Fig. 20)   = {a.regime} ({beh}-like)",
    ]
    p = _fmt(None if a.pressure_estimate is None else a.pressure_estimate / 1e6, ".4g")
    lines.append(f"pressure ({a.pressure_formula})  = {p} MPa")
    lines.append(f"LP ({a.lp_formula})        = {_fmt(a.liquefaction_potential, '.3g')}")
    if a.critical_v_sh is not None:
        lines.append(
            f"critical V_sh (LP = 1) = {_fmt(a.critical_v_sh, '.4g')} m/s "
            f"(De there = {_fmt(a.critical_v_sh_deborah, '.3g')})"
        )
    lines.append(f"critical dPhi (LP_u = 1, Eq. 41) = {_fmt(a.critical_delta_porosity, '.4g')}")
    if a.liquefaction_potential is None:
        lines.append("(LP_u needs --delta-porosity)")
    return "\n".join(lines + _table1_lines(a))


def _table1_lines(a: Assessment) -> list[str]:
    """The Table 1 runs the assessed layer is, with what the paper prints for them and
    where its numbers disagree with its equations."""
    names = table1_matches(a.sigma_n, a.zeta, a.v_sh, a.k0)
    if not names:
        return []
    printed = {r.run: r for r in TABLE1_RUNS}
    lines = [
        "",
        "Table 1 run(s) with these parameters: "
        + ", ".join(
            f"{n} (printed De {printed[n].paper_de}, LP {printed[n].paper_lp})" for n in names
        ),
    ]
    found = [d for d in disagreements() if set(d.runs) & set(names)]
    if found:
        lines.append("Where the paper's own numbers for them disagree with its equations:")
        lines += [f"- {d.text()}" for d in found]
    return lines


def assess_command(args: argparse.Namespace) -> int:
    """Handler of ``poregrain assess``: Fig. 20's decision path; returns the exit code."""
    try:
        values = {name: _number(flag, getattr(args, name)) for name, flag in _FLAGS.items()}
        missing = [_FLAGS[n] for n in ("sigma_n", "zeta", "v_sh") if values[n] is None]
        if missing:
            raise _UsageError(f"missing required option(s): {', '.join(missing)}")
        if values["k0"] is None and values["k_internal"] is None:
            raise _UsageError("give --k0, or --k-internal (with optional --k-boundary --delta)")
        a = assess(
            values["sigma_n"],
            values["zeta"],
            values["v_sh"],
            values["k0"],
            k_internal=values["k_internal"],
            k_boundary=values["k_boundary"],
            delta=values["delta"],
            porosity=_or(values["porosity"], TABLE1_POROSITY),
            beta=_or(values["beta"], WATER_COMPRESSIBILITY),
            viscosity=_or(values["viscosity"], WATER_VISCOSITY),
            diameter=_or(values["diameter"], GRAIN_DIAMETER),
            delta_porosity=values["delta_porosity"],
            lam=_or(values["lam"], DEFAULT_LAMBDA),
        )
    except _UsageError as err:
        return _error("assess", str(err))
    except ValueError as err:
        return _error("assess", _flag_message(err))
    if args.json:
        print(_dump(a.to_dict()))
    else:
        print(_assessment_text(a))
    return 0


def _or(value: float | None, default: float) -> float:
    return default if value is None else value


# ---------------------------------------------------------------- registration


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``table1`` and ``assess`` subcommands to ``subparsers``.

    Each sets ``func`` to its handler (``args.func(args)`` returns the exit code).
    """
    p = subparsers.add_parser(
        "table1",
        help="recompute De and LP of Goren et al. (2011) Table 1",
        description=(
            "Recompute De (Eq. 32) and LP (Eqs. 40/43/41, chosen by Fig. 20) for the 14 runs "
            "of Table 1 and compare with the printed values to the printed digits."
        ),
    )
    p.add_argument("--json", action="store_true", help="print a JSON list of dicts")
    p.add_argument(
        "--zeta",
        action="append",
        metavar="RUN=M",
        help="use this half thickness for a run (repeatable), e.g. D12=0.01848",
    )
    p.add_argument(
        "--delta-porosity",
        action="append",
        metavar="RUN=X",
        help="porosity change for Eq. 41 (repeatable), e.g. U14=-2e-4",
    )
    p.set_defaults(func=table1_command)

    a = subparsers.add_parser(
        "assess",
        help="Deborah number, regime and liquefaction potential of a layer",
        description=(
            "Fig. 20 of Goren et al. (2011): k0 (Eqs. 27-28), De (Eq. 32), regime "
            "(drained De < 0.316, mixed, undrained De > 3.16), pressure estimate "
            "(Eq. 38/42/34), LP (Eq. 40/43/41) and the critical V_sh (or dPhi) at LP = 1. SI."
        ),
    )
    opt = a.add_argument
    opt("--sigma-n", dest="sigma_n", metavar="PA", help="normal stress [Pa] (required)")
    opt("--zeta", metavar="M", help="half thickness [m] (required)")
    opt("--v-sh", dest="v_sh", metavar="M_PER_S", help="shear velocity [m/s] (required)")
    opt("--k0", metavar="M2", help="permeability scale factor k0 [m^2]")
    opt("--k-internal", dest="k_internal", metavar="M2", help="internal permeability [m^2]")
    opt("--k-boundary", dest="k_boundary", metavar="M2", help="boundary permeability [m^2]")
    opt("--delta", metavar="M", help="boundary-layer thickness [m] (with --k-boundary)")
    opt("--porosity", metavar="X", help="porosity (default 0.2)")
    opt("--beta", metavar="PER_PA", help="fluid compressibility [1/Pa] (default 4.5e-10)")
    opt("--viscosity", metavar="PA_S", help="fluid viscosity [Pa s] (default 1e-3)")
    opt("--diameter", metavar="M", help="grain diameter [m] (default 1e-3)")
    opt("--delta-porosity", dest="delta_porosity", metavar="X", help="porosity change (Eq. 41)")
    opt("--lambda", dest="lam", metavar="X", help="statistical factor lambda (default 0.01)")
    opt("--json", action="store_true", help="print JSON")
    a.set_defaults(func=assess_command)
    _accept_negative_exponents(a)


def _accept_negative_exponents(parser: argparse.ArgumentParser) -> None:
    """Let ``--delta-porosity -2e-4`` parse (``--delta-porosity=-2e-4`` always works).

    argparse (3.11) only recognises ``-2`` and ``-.2`` as negative numbers, so ``-2e-4`` would
    be taken for an option. This widens the parser's (private) matcher when it exists.
    """
    if hasattr(parser, "_negative_number_matcher"):
        parser._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-inf$")
