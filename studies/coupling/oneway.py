"""One-way against two-way: the Fig. 18 slope and the transfer gain of D9–D12 replayed with
the fluid acting back on nothing, beside the two-way runs of the same packings, read by the
rule in docs/physics.md ("One-way against two-way: the reading, fixed before its runs").

    python studies/coupling/oneway.py --oneway studies/coupling/oneway/D11 ... \\
        --twoway <published Table 1 part> ... [--out studies/coupling/results]

Each folder is a published campaign part (``poregrain campaign table1 --publish DIR``): it
holds ``analyses/<preset>_r<i>.json``. Writes ``oneway.json`` and ``oneway.md`` into
``--out`` and prints the table.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from poregrain.paper.claim_thresholds import mean_se

#: the reading's thresholds (docs/physics.md), fixed before the replays
SLOPE_LOW = 0.5  # a Fig. 18 slope below this is "below 1×"
GAIN_BAND = 0.25  # the one-way transfer gain within this of 1: the one-way chain holds
SE_FACTOR = 2.0  # the one-way minus two-way slope must exceed this many s.e.
READ_PRESETS = ("D10", "D11", "D12")  # D9 (two-way 0.84×) is the reference


def _measures(path: Path) -> dict[str, float]:
    a = json.loads(path.read_text())["analysis"]
    return {
        "slope": a["extremum_slope"]["ratio_eq36"],
        "gain": a["transfer_function"]["low_band"]["gain_ratio_median"],
    }


def collect(folders: list[Path]) -> dict[str, dict[str, dict[str, float]]]:
    """{preset: {realisation: measures}} over the published parts' analyses."""
    out: dict[str, dict[str, dict[str, float]]] = {}
    for folder in folders:
        for path in sorted((folder / "analyses").glob("*_r*.json")):
            preset, real = path.stem.rsplit("_", 1)
            out.setdefault(preset, {})[real] = _measures(path)
    return out


def reading(s1: tuple, s2: tuple, diff: tuple, g1: tuple) -> str:
    """The rule's verdict for one preset from (mean, s.e., n) of the one-way slope, the
    two-way slope, their paired difference and the one-way gain."""
    if not (s1[2] and s2[2]):
        return "not measured"
    if s1[0] < SLOPE_LOW:
        verdict = "something else"
    elif s2[0] < SLOPE_LOW and diff[2] >= 2 and diff[0] > SE_FACTOR * diff[1]:
        verdict = "the feedback"
    else:
        verdict = "undecided"
    if g1[2] and abs(g1[0] - 1.0) > GAIN_BAND:
        verdict += f" (one-way gain {g1[0]:.2f}: outside 1 ± {GAIN_BAND})"
    return verdict


def table(oneway: dict, twoway: dict) -> list[dict]:
    rows = []
    for preset in sorted(set(oneway) | set(twoway), key=lambda p: int(p[1:])):
        one, two = oneway.get(preset, {}), twoway.get(preset, {})
        paired = sorted(set(one) & set(two))
        s1 = mean_se([m["slope"] for m in one.values()])
        s2 = mean_se([m["slope"] for m in two.values()])
        g1 = mean_se([m["gain"] for m in one.values()])
        g2 = mean_se([m["gain"] for m in two.values()])
        diff = mean_se([one[r]["slope"] - two[r]["slope"] for r in paired])
        rows.append({
            "preset": preset,
            "slope_oneway": s1, "slope_twoway": s2, "slope_difference": diff,
            "gain_oneway": g1, "gain_twoway": g2,
            "paired": paired,
            "reading": reading(s1, s2, diff, g1) if preset in READ_PRESETS else "reference",
        })  # fmt: skip
    return rows


def _pm(v: tuple) -> str:
    m, se, n = v
    if n == 0:
        return "—"
    return f"{m:.2f} ± {se:.2f} ({n})" if math.isfinite(se) else f"{m:.2f} ({n})"


def markdown(rows: list[dict]) -> str:
    lines = [
        "| preset | slope one-way S₁ | slope two-way S₂ | S₁ − S₂ (paired) | gain one-way G₁ "
        "| gain two-way G₂ | reading |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['preset']} | {_pm(r['slope_oneway'])} | {_pm(r['slope_twoway'])} | "
            f"{_pm(r['slope_difference'])} | {_pm(r['gain_oneway'])} | "
            f"{_pm(r['gain_twoway'])} | {r['reading']} |"
        )
    lines += [
        "",
        "Slopes: the P extremum on −dΦ̄/dt over ηζ²/(2k0) (Fig. 18); gains: the median over "
        "the low band of |P̄| over the exact drained response to the measured dΦ̄/dt. Mean ± "
        's.e. (packings). Reading: docs/physics.md, "One-way against two-way".',
    ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--oneway", type=Path, nargs="+", required=True)
    parser.add_argument("--twoway", type=Path, nargs="+", required=True)
    parser.add_argument("--out", type=Path, default=Path(__file__).with_name("results"))
    args = parser.parse_args(argv)
    rows = table(collect(args.oneway), collect(args.twoway))
    args.out.mkdir(parents=True, exist_ok=True)
    sources = {"oneway": [str(p) for p in args.oneway], "twoway": [str(p) for p in args.twoway]}
    (args.out / "oneway.json").write_text(json.dumps({"sources": sources, "rows": rows}, indent=1))
    text = markdown(rows)
    (args.out / "oneway.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
