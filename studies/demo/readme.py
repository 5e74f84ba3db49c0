"""The demo's numbers in README.md and docs/output.md, written from the demo run's summary.

    make demo                                                 # the demo into runs/demo/
    .venv/bin/python studies/demo/readme.py runs/demo --figures
    .venv/bin/python studies/demo/readme.py --check           # exit 1 if a block is stale

Given a run folder, the script keeps what the text quotes from its ``summary.json`` (the
configuration's fingerprint, the seed, σ_n, the steady part's statistics of P̄, μ_a and the
porosity) in ``studies/demo/summary.json``, which is committed; with ``--figures`` it also
copies the run's time series and middle snapshot to ``studies/demo/figures/demo_timeseries.png``
and ``demo_snapshot.png``. Then it rewrites the lines between :data:`BEGIN` and :data:`END`
in each of :data:`PAGES` from that summary (without a run folder: from the committed one).
``tests/test_demo_numbers.py`` checks the blocks against the committed summary and, with
``make slow``, against a fresh run of the demo configuration.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
SUMMARY = HERE / "summary.json"
PAGES = (ROOT / "README.md", ROOT / "docs" / "output.md")
FIGURES = HERE / "figures"

BEGIN = "<!-- demo numbers: begin (written by studies/demo/readme.py) -->"
END = "<!-- demo numbers: end -->"

#: the steady-part statistics kept of each headline quantity
STATS = ("mean", "std", "min", "max")

#: width of the written lines (the README's)
WIDTH = 92


def keep(summary: Mapping[str, Any]) -> dict[str, Any]:
    """The fields of a run's ``summary.json`` that the text quotes (SI units: Pa, s)."""
    headline = summary["headline"]
    return {
        "poregrain_version": summary.get("poregrain_version"),
        "config_fingerprint": summary["config_fingerprint"],
        "seed": summary["seed"],
        "duration": summary["duration"],
        "normal_stress": summary["config"]["walls"]["normal_stress"],
        "steady_from": summary["steady_from"],
        "initial_porosity": summary["initial_porosity"],
        "headline": {
            name: {k: headline[name][k] for k in STATS}
            for name in ("pressure_mean", "friction", "porosity")
        },
    }


def demo_fingerprint() -> str:
    """The fingerprint of the demo configuration (``poregrain run`` with no preset)."""
    from poregrain.config import load_config
    from poregrain.run_folder import config_fingerprint

    return config_fingerprint(load_config(preset="demo"))


def _f(value: float, spec: str) -> str:
    """``value`` formatted with ``spec``, with a typographic minus sign."""
    return format(value, spec).replace("-", "−")


def lines(record: Mapping[str, Any]) -> list[str]:
    """The block's text for a kept summary (:func:`keep`)."""
    sigma = record["normal_stress"]
    p, mu, phi = (record["headline"][k] for k in ("pressure_mean", "friction", "porosity"))
    text = (
        f"Over the second half (t ≥ {_f(record['steady_from'] * 1e3, '.0f')} ms; packing seed "
        f"{record['seed']}): P̄ = {_f(p['mean'] / 1e6, '.2f')} MPa, P̄/σ_n = "
        f"{_f(p['mean'] / sigma, '.2f')} (from {_f(p['min'] / sigma, '.2f')} to "
        f"{_f(p['max'] / sigma, '+.2f')}); μ_a = {_f(mu['mean'], '.2f')} ± "
        f"{_f(mu['std'], '.2f')} (mean ± standard deviation; from {_f(mu['min'], '.2f')} to "
        f"{_f(mu['max'], '.2f')}); porosity {_f(phi['mean'], '.3f')} ± "
        f"{_f(phi['std'], '.3f')} ({_f(record['initial_porosity'], '.3f')} before the shear)."
    )
    glued = text.replace(" ± ", "\0±\0")  # (a value and its spread on one line)
    return [row.replace("\0", " ") for row in textwrap.wrap(glued, WIDTH, break_on_hyphens=False)]


def _markers(text: str, where: str) -> tuple[list[str], int, int]:
    """(lines, index of BEGIN, index of END) of ``text``; ValueError unless each marker is
    there once, BEGIN first."""
    rows = text.splitlines()
    if rows.count(BEGIN) != 1 or rows.count(END) != 1 or rows.index(BEGIN) > rows.index(END):
        raise ValueError(f"{where}: needs the lines {BEGIN!r} and {END!r}, once each, in order")
    return rows, rows.index(BEGIN), rows.index(END)


def block_of(text: str, where: str = "text") -> list[str]:
    """The lines between the markers of ``text``."""
    rows, begin, end = _markers(text, where)
    return rows[begin + 1 : end]


def fill(text: str, block: Sequence[str], where: str = "text") -> str:
    """``text`` with the lines between its markers replaced by ``block``."""
    rows, begin, end = _markers(text, where)
    new = rows[: begin + 1] + list(block) + rows[end:]
    return "\n".join(new) + ("\n" if text.endswith("\n") else "")


def copy_figures(run: Path, dest: Path = FIGURES) -> list[Path]:
    """Copy the run's ``figures/timeseries.png`` and its middle snapshot into ``dest``."""
    snapshots = sorted((run / "figures").glob("snapshot_*.png"))
    if not snapshots or not (run / "figures" / "timeseries.png").exists():
        raise FileNotFoundError(f"{run}/figures holds no timeseries.png and snapshots")
    pairs = [
        (run / "figures" / "timeseries.png", dest / "demo_timeseries.png"),
        (snapshots[len(snapshots) // 2], dest / "demo_snapshot.png"),
    ]
    for source, target in pairs:
        shutil.copyfile(source, target)
    return [target for _, target in pairs]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", nargs="?", help="the demo's run folder (e.g. runs/demo)")
    parser.add_argument("--figures", action="store_true", help="also copy its figures")
    parser.add_argument("--check", action="store_true", help="change nothing; 1 if stale")
    args = parser.parse_args(argv)
    if args.run:
        record = keep(json.loads((Path(args.run) / "summary.json").read_text()))
        if record["config_fingerprint"] != demo_fingerprint():
            print(f"{args.run} is not a run of the demo configuration", file=sys.stderr)
            return 2
        if not args.check:
            SUMMARY.write_text(json.dumps(record, indent=2) + "\n")
            if args.figures:
                for path in copy_figures(Path(args.run)):
                    print(f"figure: {path.relative_to(ROOT)}")
    else:
        record = json.loads(SUMMARY.read_text())
    block = lines(record)
    stale = []
    for page in PAGES:
        text = page.read_text()
        new = fill(text, block, str(page))
        if new != text:
            stale.append(page.relative_to(ROOT))
            if not args.check:
                page.write_text(new)
    print("\n".join(block))
    verb = "stale" if args.check else "rewritten"
    print(f"{verb}: {', '.join(map(str, stale))}" if stale else "up to date")
    return 1 if args.check and stale else 0


if __name__ == "__main__":
    sys.exit(main())
