"""The width study (studies/width/README.md): measures per run, the rule per preset, figures.

Measure the finished runs of a sweep folder while they exist; the small per-run results
are what gets committed (``studies/width/results/<study>/<run>.json``)::

    python studies/width/width.py measure runs/width/d12 --study d12_width
    python studies/width/width.py measure runs/width/d11 --study d11_width
    python studies/width/width.py measure runs/width/stress --study d11_stress_ramp

Assemble the report from what is committed (no run folder needed)::

    python studies/width/width.py report --doc docs/width.md

which writes ``studies/width/results/width.{json,md}`` and the figures in
``studies/width/figures/``, and refills the results block of docs/width.md. The measures,
the rule and its thresholds are those of the study's README, fixed before the runs; this
script only applies them.

Per run (t ≥ 0.02 s): the convergence study's measures (``studies/convergence/table.py``:
sustained events and raw μ_a ≤ 0 dips per second, the μ_a 1st percentile, the node-P
99.9 % quantile, P̄'s mean and standard deviation, the Fig. 18 slope), the sustained events
per second per metre of layer width, each sustained event's P̄/σ_n and contact share, P̄'s
power per decade of frequency (Welch, Hann windows of 0.05 s, 50 % overlap), the
correlation length ξ of P along x, and the snapshot of the highest P̄ (its pressure field,
for the figures). Stress-ramp runs get the runaway threshold instead
(:func:`poregrain.analysis.protocols.runaway`). SI units, except where a name says MPa.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"
FIGURES = HERE / "figures"
T_FROM = 0.02  # s, after the initial dilation
SEGMENT = 0.05  # s, Welch segment
# log10 of the decades' lower edges [Hz]; the output interval 1e-5 s puts Nyquist at 50 kHz
DECADES = (1, 2, 3, 4)
# the rule's thresholds (README, "The rule"; not to be moved)
RATE_FACTOR = 4.0  # r_96 < r_24 / 4
LIMIT_SE = 2.0
SLOPE_MAX = -0.25  # s = d ln std(P̄) / d ln W
ONE_PER_RUN = 2.0  # events per second below which the raw dips are read as well (0.5 s)
WIDTH_STUDIES = ("d12_width", "d11_width")
#: the lines of docs/width.md between which ``report --doc`` writes the results
BEGIN, END = (
    "<!-- width study: begin (studies/width/width.py report --doc) -->",
    ("<!-- width study: end -->"),
)
STRESS_STUDY = "d11_stress_ramp"


def _convergence():
    """The convergence study's table script, whose per-run measures this study extends."""
    spec = importlib.util.spec_from_file_location(
        "study_convergence_table", HERE.parent / "convergence" / "table.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# ----------------------------------------------------------------------------------------
# measures of one run


def correlation_length(fields: Sequence[np.ndarray], dx: float) -> dict[str, Any]:
    """The correlation length ξ [m] of P along x (periodic), from pressure fields (ny, nx).

    Per grid row the row mean is removed; the rows' periodic autocovariances are summed
    over rows and fields and normalised by their sum at lag 0, C(0) = 1. ξ is the first lag
    where C falls to 1/e, linear between nodes. Where C stays above 1/e up to half the
    period, ξ is that half (``bounded`` false: the zones span the strip). Rows without
    variance (the drained walls' nodes) carry no weight.

    Example:
        >>> x = np.arange(64)
        >>> rows = [np.cos(2 * np.pi * x / 64)]  # C(lag) = cos(2π lag / 64)
        >>> r = correlation_length([np.array(rows)], 1.0)  # exact: 64 arccos(1/e) / 2π = 12.16
        >>> round(r["xi"], 2), r["bounded"]  # linear between nodes 12 and 13
        (12.16, True)
    """
    acov = None
    for field in fields:
        f = np.asarray(field, dtype=float)
        f = f[np.all(np.isfinite(f), axis=1)]
        if f.size == 0:
            continue
        f = f - f.mean(axis=1, keepdims=True)
        spec = np.fft.rfft(f, axis=1)
        c = np.fft.irfft((spec * spec.conj()).real, n=f.shape[1], axis=1).sum(axis=0)
        acov = c if acov is None else acov + c
    if acov is None or not acov[0] > 0:
        return {"xi": math.nan, "bounded": False, "half_period": math.nan, "c": []}
    nx = acov.size
    c = acov / acov[0]
    half = nx // 2
    target = math.exp(-1.0)
    xi, bounded = half * dx, False
    for k in range(1, half + 1):
        if c[k] <= target:
            frac = (c[k - 1] - target) / (c[k - 1] - c[k])
            xi, bounded = (k - 1 + frac) * dx, True
            break
    return {"xi": float(xi), "bounded": bounded, "half_period": half * dx,
            "c": [round(float(v), 4) for v in c[: half + 1]]}  # fmt: skip


def decade_power(values: np.ndarray, step: float, segment: float = SEGMENT) -> dict[str, Any]:
    """P̄'s variance per decade of frequency [Pa²]: the one-sided Welch PSD (Hann windows
    of ``segment`` seconds, 50 % overlap, each segment's mean removed) summed over
    [10^k, 10^(k+1)) Hz for k in :data:`DECADES`; the total approximates the variance.

    Example:
        >>> t = np.arange(0, 1, 1e-4)
        >>> p = decade_power(np.sin(2 * np.pi * 500 * t), 1e-4)
        >>> round(p["power"][1] / 0.5, 2), round(p["power"][0], 3)
        (1.0, 0.0)
    """
    from poregrain.analysis.drained import welch_transfer

    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    n = int(round(segment / step))
    if v.size < n or n < 4:
        return {"edges_hz": [10.0**k for k in DECADES], "power": [math.nan] * len(DECADES)}
    est = welch_transfer(v, v, 1.0 / step, n)
    count = float(est["segments"])
    window = np.hanning(n)
    psd = 2.0 * est["sxx"] * step / (float((window**2).sum()) * count)
    df = 1.0 / (n * step)
    freq = est["frequency"]
    power = [float(psd[(freq >= 10.0**k) & (freq < 10.0 ** (k + 1))].sum() * df) for k in DECADES]
    return {"edges_hz": [10.0**k for k in DECADES], "power": power}


def _event_rows(events: list[dict]) -> list[dict[str, float]]:
    keys = ("start", "duration", "pressure_over_sigma_n", "contact_share_mean", "friction_min")
    return [{k: round(float(e[k]), 6) for k in keys} for e in events]


def measure_run(run: Path, t_from: float = T_FROM) -> dict[str, Any]:
    """The study's measures of one finished run folder over t ≥ ``t_from`` [s] (see the
    module docstring)."""
    from poregrain.analysis.drained import sustained_events
    from poregrain.analysis.protocols import runaway
    from poregrain.analysis.run_parameters import run_config, run_parameters
    from poregrain.write.hdf5 import read_snapshot, read_timeseries, snapshot_indices

    config = run_config(run)
    ts = read_timeseries(run)
    params = run_parameters(config, ts)
    sigma = float(params["sigma_n"])
    layer = config["layer"]
    out: dict[str, Any] = {
        "run": run.name,
        "seed": int(config["run"]["seed"]),
        "columns": int(layer["columns"]),
        "rows": int(layer["rows"]),
        "fluid": bool(config["fluid"]["enabled"]),
        "loading": config["loading"]["kind"],
        "sigma_n": sigma,
        "scheme": {k: config["fluid"][k] for k in ("grain_force", "substeps", "grid_spacing")},
    }
    summary = json.loads((run / "summary.json").read_text())
    out["stop_reason"] = summary.get("stop_reason")
    prov = summary.get("provenance") or {}
    out["code"] = {"version": summary.get("poregrain_version"), "git": prov.get("git_describe")}
    if out["loading"] == "stress":
        out["runaway"] = ra = runaway(ts, sigma)
        # beside the verdict, not in it: P̄ at the runaway and τ over the mean effective stress
        time = np.asarray(ts["time"], dtype=float)
        pm = np.asarray(ts.get("pressure_mean", np.zeros_like(time)), dtype=float)
        if ra["runaway"]:
            i = int(np.searchsorted(time, ra["time"]))
            ra["pressure_mean"] = float(pm[i])
            ra["effective_ratio"] = ra["threshold_ratio"] * sigma / (sigma - float(pm[i]))
        return out

    time = np.asarray(ts["time"], dtype=float)
    late = time >= t_from
    sub = {k: np.asarray(v)[late] for k, v in ts.items() if np.ndim(v) and len(v) == time.size}
    out.update({k: v for k, v in _convergence().measure(run, t_from).items() if k != "seed"})
    snaps = [read_snapshot(run, i) for i in snapshot_indices(run)]
    snaps = [s for s in snaps if float(s["time"]) >= t_from]
    width = float(np.median([float(s["box_length"]) for s in snaps]))
    out["width_m"] = width
    out["events_per_s_per_m"] = out["events_per_s"] / width
    sustained = sustained_events(sub, params)
    out["events"] = _event_rows(sustained["events"])
    out["span_s"] = float(sub["time"][-1] - sub["time"][0])
    step = float(np.median(np.diff(sub["time"])))
    out["spectrum"] = decade_power(np.asarray(sub["pressure_mean"], dtype=float), step)
    fields = [np.asarray(s["pressure"], dtype=float) for s in snaps]
    dx = width / fields[0].shape[1]
    out["correlation"] = correlation_length(fields, dx)
    out["correlation"]["snapshots"] = len(fields)
    means = [float(np.mean(f)) for f in fields]
    k = int(np.argmax(means))
    t_k = float(snaps[k]["time"])
    i_k = int(np.argmin(np.abs(sub["time"] - t_k)))
    out["peak_snapshot"] = {
        "time": t_k,
        "pressure_mean": means[k],
        "friction": float(sub["friction"][i_k]),
        "grid_x": [round(float(v), 7) for v in snaps[k]["grid_x"]],
        "grid_y": [round(float(v), 7) for v in snaps[k]["grid_y"]],
        "pressure": [[float(f"{v:.4g}") for v in row] for row in fields[k]],
    }
    return out


def measure(sweep: Path, study: str, dest: Path = RESULTS) -> list[Path]:
    """Measure every finished run of ``sweep`` (stopped at its end time, or, under stress
    control, by the runaway criterion) into ``dest/study/<run>.json``; returns the files."""
    folder = dest / study
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for run in sorted(p for p in sweep.iterdir() if (p / "summary.json").exists()):
        summary = json.loads((run / "summary.json").read_text())
        reason = summary.get("stop_reason")
        runaway = reason == "criterion" and "runaway" in str(summary.get("stop_detail"))
        if reason != "stop_time" and not runaway:
            print(f"skip {run.name}: stopped by {reason!r}", file=sys.stderr)
            continue
        rec = measure_run(run)
        path = folder / f"{run.name}.json"
        path.write_text(json.dumps(rec, indent=1, allow_nan=True) + "\n")
        written.append(path)
        print(f"measured {run.name} -> {path}", file=sys.stderr)
    return written


def event_frames(run: Path, study: str, out: Path, dest: Path = RESULTS) -> Path:
    """Run ``run`` again up to just after its longest sustained event with snapshots every
    1e-4 s across it (a burst), check that the rerun follows the original (μ_a and P̄ equal
    up to the event's end), and keep the frame of the event's highest P̄ with the grains'
    positions, radii and the pressure field: ``dest/study/events/<run>.json``."""
    import subprocess

    from poregrain.write.hdf5 import read_snapshot, read_timeseries, snapshot_indices

    rec = json.loads((dest / study / f"{run.name}.json").read_text())
    if not rec["events"]:
        raise SystemExit(f"{run.name}: no sustained event to show")
    ev = max(rec["events"], key=lambda e: e["duration"])
    start, end = ev["start"] - 5e-4, ev["start"] + ev["duration"] + 5e-4
    cmd = [sys.executable, "-m", "poregrain.cli", "run", str(run / "config.toml"),
           "--out", str(out), "--overwrite", "--no-progress", "--no-figures",
           "--set", f"run.duration={end + 1e-4:.6g}",
           "--set", f"run.snapshot_burst_start={start:.6g}",
           "--set", f"run.snapshot_burst_end={end:.6g}",
           "--set", "run.snapshot_burst_interval=1e-4"]  # fmt: skip
    subprocess.run(cmd, check=True)
    a, b = read_timeseries(run), read_timeseries(out)
    n = int(np.searchsorted(np.asarray(b["time"]), end))
    same = all(
        np.array_equal(np.asarray(a[k])[:n], np.asarray(b[k])[:n], equal_nan=True)
        for k in ("time", "friction", "pressure_mean")
    )
    frames = [read_snapshot(out, i) for i in snapshot_indices(out)]
    frames = [f for f in frames if start <= float(f["time"]) <= end]
    k = int(np.argmax([float(np.mean(f["pressure"])) for f in frames]))
    f = frames[k]
    t = np.asarray(b["time"])
    i = int(np.argmin(np.abs(t - float(f["time"]))))
    keep = {
        "run": run.name, "columns": rec["columns"], "seed": rec["seed"],
        "sigma_n": rec["sigma_n"], "event": ev, "rerun_identical": bool(same),
        "rows_compared": n, "time": float(f["time"]), "frames": len(frames),
        "pressure_mean": float(np.mean(f["pressure"])),
        "friction": float(np.asarray(b["friction"])[i]),
        "box_length": float(f["box_length"]),
        "grid_x": [round(float(v), 7) for v in f["grid_x"]],
        "grid_y": [round(float(v), 7) for v in f["grid_y"]],
        "pressure": [[float(f"{v:.4g}") for v in row] for row in np.asarray(f["pressure"])],
        "position": [[round(float(v), 7) for v in p] for p in np.asarray(f["position"])],
        "radius": [round(float(v), 8) for v in np.asarray(f["radius"])],
    }  # fmt: skip
    path = dest / study / "events" / f"{run.name}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(keep) + "\n")
    print(f"{run.name}: rerun identical to t = {end:.4g} s: {same}; frame t = {keep['time']:.5g} s",
          file=sys.stderr)  # fmt: skip
    return path


# ----------------------------------------------------------------------------------------
# the rule


def mean_se(values: Sequence[float]) -> tuple[float, float, int]:
    """Mean, its standard error (NaN for one value) and the count of the finite values."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return math.nan, math.nan, 0
    se = float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else math.nan
    return float(v.mean()), se, int(v.size)


def log_slope(widths: Sequence[float], values: Sequence[float]) -> tuple[float, float]:
    """Least-squares slope of ln(value) against ln(width), and its standard error."""
    x = np.log(np.asarray(widths, dtype=float))
    y = np.log(np.asarray(values, dtype=float))
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size < 3 or np.ptp(x) == 0:
        return math.nan, math.nan
    xm = x - x.mean()
    s = float((xm * (y - y.mean())).sum() / (xm**2).sum())
    resid = y - y.mean() - s * xm
    se = float(math.sqrt((resid**2).sum() / (x.size - 2) / (xm**2).sum()))
    return s, se


def verdict(runs: list[dict], measure_name: str = "events_per_s") -> dict[str, Any]:
    """The README's rule for one preset's runs (every width), on ``measure_name``."""
    by_w: dict[int, list[dict]] = {}
    for r in runs:
        by_w.setdefault(r["columns"], []).append(r)
    widths = sorted(by_w)
    out: dict[str, Any] = {"measure": measure_name, "widths": widths}
    if not widths or widths[0] != 24 or widths[-1] != 96:
        out["verdict"] = "incomplete"
        out["why"] = f"widths run: {widths}; the rule needs 24 and 96 columns"
        return out
    r24, se24, n24 = mean_se([r[measure_name] for r in by_w[24]])
    r96, se96, n96 = mean_se([r[measure_name] for r in by_w[96]])
    se_diff = math.sqrt(np.nan_to_num(se24) ** 2 + np.nan_to_num(se96) ** 2)
    s, s_se = log_slope([r["columns"] for r in runs], [r["pmean_std"] for r in runs])
    drop = r96 < r24 / RATE_FACTOR and (r24 - r96) > LIMIT_SE * se_diff
    averages = s <= SLOPE_MAX and s < -LIMIT_SE * s_se
    survives = r96 > 0 and r96 / 96 >= r24 / 48  # none at either width: nothing survives
    out.update(
        r24=r24, r24_se=se24, n24=n24, r96=r96, r96_se=se96, n96=n96, diff_se=se_diff,
        slope=s, slope_se=s_se, rate_drop=bool(drop), self_averaging=bool(averages),
        survives=bool(survives),
    )  # fmt: skip
    if min(n24, n96) < 5:
        out["verdict"] = "incomplete"
        out["why"] = f"{n24} packings at 24 columns and {n96} at 96; the rule needs 5 each"
    elif drop and averages:
        out["verdict"] = "finite-size effect"
    elif survives:
        out["verdict"] = "survives the width"
    else:
        out["verdict"] = "undecided"
        if r24 == 0 and r96 == 0:
            out["why"] = f"no {measure_name} at 24 nor at 96 columns: the measure cannot tell"
    return out


def stress_verdict(runs: list[dict]) -> dict[str, Any]:
    """Dry against drained runaway thresholds, paired by packing seed (README)."""
    arms = {True: {}, False: {}}
    for r in runs:
        arms[r["fluid"]][r["seed"]] = r["runaway"]

    def ratio(ra: dict) -> float:
        return float(ra["threshold_ratio"]) if ra.get("runaway") else math.nan

    out: dict[str, Any] = {}
    for name, fluid in (("dry", False), ("drained", True)):
        values = [ratio(ra) for ra in arms[fluid].values()]
        m, se, n = mean_se(values)
        finite = [v for v in values if math.isfinite(v)]
        out[name] = {
            "threshold_mean": m, "threshold_se": se, "n": n, "runs": len(values),
            "no_runaway": len(values) - n,
            "scatter_sd": float(np.std(finite, ddof=1)) if len(finite) > 1 else math.nan,
            "creep_velocity": mean_se([ra["creep_velocity"] for ra in arms[fluid].values()])[0],
            "pressure_mean": mean_se([ra.get("pressure_mean", math.nan)
                                      for ra in arms[fluid].values()]),
            "effective_ratio": mean_se([ra.get("effective_ratio", math.nan)
                                        for ra in arms[fluid].values()]),
        }  # fmt: skip
    seeds = sorted(set(arms[True]) & set(arms[False]))
    diffs = [ratio(arms[True][s]) - ratio(arms[False][s]) for s in seeds]
    d, dse, dn = mean_se(diffs)
    out["paired"] = {"diff_mean": d, "diff_se": dse, "n": dn}
    if dn < 3:
        out["verdict"] = "incomplete"
    elif d < -LIMIT_SE * dse:
        out["verdict"] = "the pore pressure brings the runaway forward"
    elif d > LIMIT_SE * dse:
        out["verdict"] = "it delays the runaway (dilatancy hardening)"
    else:
        out["verdict"] = "no measurable effect"
    return out


# ----------------------------------------------------------------------------------------
# the report


def load(study: str, dest: Path = RESULTS) -> list[dict]:
    """The committed per-run results of one study."""
    folder = dest / study
    if not folder.is_dir():
        return []
    return [json.loads(p.read_text()) for p in sorted(folder.glob("*.json"))]


ROWS = (
    ("events_per_s", "sustained events [1/s]", 1.0),
    ("events_per_s_per_m", "sustained events per metre of width [1/(s m)]", 1.0),
    ("dips_per_s", "raw μ_a ≤ 0 dips [1/s]", 1.0),
    ("event_p", "event P̄/σ_n", 1.0),
    ("event_share", "event contact share", 1.0),
    ("pmean_std", "P̄ std [MPa]", 1.0),
    ("slope_ratio", "Fig. 18 slope / ηζ²/2k0", 1.0),
    ("pmax_q999", "node P max, 99.9 % quantile [MPa]", 1.0),
    ("friction_p01", "μ_a 1st percentile", 1.0),
    ("xi", "correlation length ξ [mm]", 1e3),
    ("xi_over_w", "ξ / W", 1.0),
)


def _derived(r: dict) -> dict[str, float]:
    ev = r.get("events") or []
    return {
        "event_p": float(np.mean([e["pressure_over_sigma_n"] for e in ev])) if ev else math.nan,
        "event_share": float(np.mean([e["contact_share_mean"] for e in ev])) if ev else math.nan,
        "xi": r["correlation"]["xi"],
        "xi_over_w": r["correlation"]["xi"] / r["width_m"],
    }


def _fmt(m: float, se: float, n: int) -> str:
    if not n:
        return "–"
    return f"{m:.3g}" + (f" ± {se:.2g}" if math.isfinite(se) else "") + f" ({n})"


def width_table(runs: list[dict]) -> tuple[list[int], dict[str, dict[int, tuple]]]:
    """Per measure and width: (mean, s.e., n) over the packings."""
    rows = [dict(r, **_derived(r)) for r in runs]
    widths = sorted({r["columns"] for r in rows})
    table = {}
    for key, _, scale in ROWS:
        table[key] = {}
        for w in widths:
            m, se, n = mean_se([r[key] for r in rows if r["columns"] == w])
            table[key][w] = (m * scale, se * scale, n)
    return widths, table


def _spectrum_rows(runs: list[dict], widths: list[int]) -> list[str]:
    lines = []
    for i, k in enumerate(DECADES):
        cells = []
        for w in widths:
            vals = [r["spectrum"]["power"][i] * 1e-12 for r in runs if r["columns"] == w]
            cells.append(_fmt(*mean_se(vals)))
        band = f"{10**k:g}–{min(10 ** (k + 1), 5e4):g} Hz"
        lines.append(f"| P̄ power, {band} [MPa²] | " + " | ".join(cells) + " |")
    return lines


def markdown(report: dict) -> list[str]:
    lines = ["# The width study: results", ""]
    lines.append("Generated by `python studies/width/width.py report` from the committed per-run "
                 "results under `studies/width/results/`; the measures and the rule are in the "
                 "study's README. Mean ± s.e. (packings).")  # fmt: skip
    for study in WIDTH_STUDIES:
        data = report.get(study)
        lines += ["", f"## {study.split('_')[0].upper()}", ""]
        if not data or not data["runs"]:
            lines.append("No runs measured yet.")
            continue
        widths = data["widths"]
        lines.append("| measure | " + " | ".join(f"{w} columns (n)" for w in widths) + " |")
        lines.append("|---" * (len(widths) + 1) + "|")
        for key, label, _ in ROWS:
            cells = [_fmt(*data["table"][key][str(w)]) for w in widths]
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        lines += _spectrum_rows(data["runs"], widths)
        for v in data["verdicts"]:
            lines += ["", f"**The rule on {v['measure']}: {v['verdict']}.**"]
            if "r24" in v:
                lines.append(
                    f"r_24 = {v['r24']:.3g} ± {v['r24_se']:.2g}, r_96 = {v['r96']:.3g} ± "
                    f"{v['r96_se']:.2g} per second (drop by > 4 and > 2 s.e.: "
                    f"{'yes' if v['rate_drop'] else 'no'}); slope of ln std(P̄) against ln W "
                    f"s = {v['slope']:.3f} ± {v['slope_se']:.3f} (≤ −0.25 and > 2 s.e. below 0: "
                    f"{'yes' if v['self_averaging'] else 'no'}); rate per width at 96 ≥ half "
                    f"that at 24: {'yes' if v['survives'] else 'no'}."
                )
            if v.get("why"):
                lines.append(v["why"] + ".")
        for f in data.get("event_frames") or []:
            lines += ["", f"Event frames: {f['run']} run again across its longest event "
                      f"({f['frames']} frames at 1e-4 s); the rerun follows the original "
                      f"bit for bit over {f['rows_compared']} rows: "
                      f"{'yes' if f['rerun_identical'] else '**no**'}."]  # fmt: skip
    data = report.get(STRESS_STUDY)
    lines += ["", "## Stress control (D11's σ_n, k0, ζ; τ ramp)", ""]
    if not data or not data["runs"]:
        lines.append("No runs measured yet.")
    else:
        v = data["verdict"]
        lines.append(
            "| arm | runaway τ/σ_n | scatter (s.d.) | no runaway below 0.8 "
            "| creep velocity [m/s] | P̄ at the runaway [MPa] | τ/(σ_n − P̄) at the runaway |"
        )
        lines.append("|---|---|---|---|---|---|---|")
        for arm in ("dry", "drained"):
            a = v[arm]
            pm, pse, pn = a["pressure_mean"]
            lines.append(f"| {arm} | {_fmt(a['threshold_mean'], a['threshold_se'], a['n'])} | "
                         f"{a['scatter_sd']:.3g} | {a['no_runaway']} of {a['runs']} | "
                         f"{a['creep_velocity']:.3g} | {_fmt(pm * 1e-6, pse * 1e-6, pn)} | "
                         f"{_fmt(*a['effective_ratio'])} |")  # fmt: skip
        p = v["paired"]
        diff = _fmt(p["diff_mean"], p["diff_se"], p["n"])
        said = v["verdict"][0].upper() + v["verdict"][1:]
        lines += ["", f"Paired difference (drained − dry): {diff}. **{said}.**"]
    return lines


def figures(report: dict, folder: Path = FIGURES) -> list[Path]:
    """Event rate and P̄ std against width; the highest-P̄ snapshot at 24 and the widest."""
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    for study, marker in zip(WIDTH_STUDIES, ("o", "s"), strict=True):
        data = report.get(study)
        if not data or not data["runs"]:
            continue
        name = study.split("_")[0].upper()
        w = np.asarray(data["widths"], dtype=float)
        for ax, key, label in (
            (axes[0], "events_per_s", f"{name} sustained"),
            (axes[0], "dips_per_s", f"{name} raw dips"),
            (axes[1], "pmean_std", name),
            (axes[2], "xi", name),
        ):
            m = np.array([data["table"][key][str(int(x))][0] for x in w])
            se = np.array([data["table"][key][str(int(x))][1] for x in w])
            ls = "--" if key == "dips_per_s" else "-"
            ax.errorbar(w, m, yerr=np.nan_to_num(se), marker=marker, ls=ls, capsize=3, label=label)
    axes[0].set(xscale="log", xlabel="columns", ylabel="events per second")
    axes[0].set_yscale("symlog", linthresh=1.0)
    axes[1].set(xscale="log", yscale="log", xlabel="columns", ylabel="std of P̄ [MPa]")
    axes[2].set(xscale="log", yscale="log", xlabel="columns", ylabel="ξ [mm]")
    cols = np.array([18.0, 128.0])
    axes[2].plot(cols, cols * 0.5, "k:", lw=0.8, label="W/2 (d = 1 mm)")
    axes[0].set_ylim(bottom=0.0)
    for ax in axes:
        ax.set_xlim(*cols)
        ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
        ax.set_xticks([24, 48, 96], labels=["24", "48", "96"])
        ax.legend(fontsize=8)
    fig.tight_layout()
    path = folder / "width_rates.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    paths.append(path)

    for study in WIDTH_STUDIES:
        data = report.get(study)
        if not data or not data["runs"]:
            continue
        panels = []
        for w in sorted({data["widths"][0], data["widths"][-1]}):
            run = max((r for r in data["runs"] if r["columns"] == w),
                      key=lambda r: r["peak_snapshot"]["pressure_mean"])  # fmt: skip
            snap = dict(run["peak_snapshot"], sigma_n=run["sigma_n"], box_length=run["width_m"])
            snap["title"] = (f"{w} columns, packing {run['seed']}, t = {snap['time']:.3f} s\n"
                             f"P̄/σ_n = {snap['pressure_mean'] / run['sigma_n']:.2f}, "
                             f"μ_a = {snap['friction']:.2f}")  # fmt: skip
            panels.append(snap)
        name = study.split("_")[0].upper()
        path = folder / f"{study}_snapshots.png"
        paths.append(_fields(panels, f"{name}: the snapshot of the highest P̄", path))
        frames = sorted(data.get("event_frames") or [], key=lambda f: f["columns"])
        for f in frames:
            ev = f["event"]
            f["title"] = (f"{f['columns']} columns, packing {f['seed']}: event at "
                          f"{ev['start']:.4f} s ({ev['duration'] * 1e3:.2f} ms)\nframe "
                          f"t = {f['time']:.4f} s, P̄/σ_n = "
                          f"{f['pressure_mean'] / f['sigma_n']:.2f}, "
                          f"μ_a = {f['friction']:.2f}")  # fmt: skip
        if frames:
            title = f"{name}: P/σ_n during a sustained liquefaction event"
            paths.append(_fields(frames, title, folder / f"{study}_event.png"))
    return paths


def _fields(panels: list[dict], title: str, path: Path) -> Path:
    """Pressure fields P/σ_n side by side at one scale (grains drawn where given)."""
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection

    lengths = [p["box_length"] * 1e3 for p in panels]
    height = max(float(np.max(p["grid_y"])) for p in panels) * 1e3
    fig = plt.figure(figsize=(min(16.0, 2.5 + 0.11 * sum(lengths)), 1.8 + 0.11 * height))
    grid = fig.add_gridspec(1, len(panels) + 1, width_ratios=[*lengths, 0.03 * sum(lengths)])
    im = None
    for k, p in enumerate(panels):
        ax = fig.add_subplot(grid[0, k])
        x = np.asarray(p["grid_x"]) * 1e3
        y = np.asarray(p["grid_y"]) * 1e3
        im = ax.pcolormesh(x, y, np.asarray(p["pressure"]) / p["sigma_n"], shading="nearest",
                           cmap="RdBu_r", vmin=-1.5, vmax=1.5)  # fmt: skip
        if "position" in p:
            pos = np.asarray(p["position"]) * 1e3
            pos[:, 0] %= lengths[k]
            d = 2e3 * np.asarray(p["radius"])
            grains = EllipseCollection(d, d, np.zeros_like(d), units="xy", offsets=pos,
                                       offset_transform=ax.transData, facecolors="none",
                                       edgecolors="k", linewidths=0.2, alpha=0.5)  # fmt: skip
            ax.add_collection(grains)
        ax.set_aspect("equal")
        ax.set_xlim(x[0] - 0.5 * (x[1] - x[0]), lengths[k] + x[0] - 0.5 * (x[1] - x[0]))
        ax.set_ylim(y[0], y[-1])
        ax.set_title(p["title"], fontsize=8)
        ax.set_xlabel("x [mm]")
        if k == 0:
            ax.set_ylabel("y [mm]")
    fig.colorbar(im, cax=fig.add_subplot(grid[0, -1]), label="P / σ_n")
    fig.suptitle(title, fontsize=10)
    fig.savefig(path, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return path


def report(dest: Path = RESULTS, figure_folder: Path | None = FIGURES) -> dict:
    """Assemble the report from the committed results; writes width.json and width.md."""
    out: dict[str, Any] = {}
    for study in WIDTH_STUDIES:
        runs = load(study, dest)
        widths, table = width_table(runs) if runs else ([], {})
        verdicts = [verdict(runs)] if runs else []
        r24 = verdicts[0].get("r24", math.nan) if verdicts else math.nan
        if math.isfinite(r24) and r24 < ONE_PER_RUN:
            verdicts.append(verdict(runs, "dips_per_s"))
        schemes = {json.dumps(r["scheme"], sort_keys=True) for r in runs}
        if len(schemes) > 1:
            raise ValueError(f"{study}: runs of different schemes are not combined: {schemes}")
        out[study] = {
            "runs": runs,
            "widths": widths,
            "table": {k: {str(w): v for w, v in cells.items()} for k, cells in table.items()},
            "verdicts": verdicts,
            "event_frames": [
                json.loads(p.read_text()) for p in sorted((dest / study / "events").glob("*.json"))
            ],
        }
    stress = load(STRESS_STUDY, dest)
    out[STRESS_STUDY] = {"runs": stress, "verdict": stress_verdict(stress) if stress else None}
    slim = {
        s: {k: v for k, v in d.items() if k not in ("runs", "event_frames")}
        | {"n_runs": len(d["runs"])}
        for s, d in out.items()
    }
    (dest / "width.json").write_text(json.dumps(slim, indent=1, allow_nan=True) + "\n")
    (dest / "width.md").write_text("\n".join(markdown(out)) + "\n")
    if figure_folder is not None:
        figures(out, figure_folder)
    return out


def fill_doc(doc: Path, md: str) -> None:
    """Replace the text between ``doc``'s marker lines with the report (its title dropped,
    its headings one level down)."""
    text = doc.read_text()
    if BEGIN not in text or END not in text:
        raise SystemExit(f"{doc}: no marker lines {BEGIN!r} … {END!r}")
    body = ["#" + line if line.startswith("## ") else line for line in md.splitlines()[2:]]
    head, rest = text.split(BEGIN, 1)
    tail = rest.split(END, 1)[1]
    doc.write_text(head + BEGIN + "\n" + "\n".join(body).strip() + "\n" + END + tail)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    m = sub.add_parser("measure", help="measure a sweep folder's finished runs")
    m.add_argument("sweep", type=Path)
    m.add_argument("--study", required=True, choices=(*WIDTH_STUDIES, STRESS_STUDY))
    e = sub.add_parser("event", help="rerun a run across its longest event (snapshot burst)")
    e.add_argument("run", type=Path)
    e.add_argument("--study", required=True, choices=WIDTH_STUDIES)
    e.add_argument("--out", type=Path, required=True, help="the rerun's folder")
    r = sub.add_parser("report", help="assemble the report from the committed results")
    r.add_argument("--doc", type=Path, help="also refill this page's marker block")
    args = ap.parse_args(argv)
    if args.command == "measure":
        if not (args.sweep / "sweep.toml").exists():
            ap.error(f"{args.sweep} is not a sweep folder (no sweep.toml)")
        measure(args.sweep, args.study)
    elif args.command == "event":
        event_frames(args.run, args.study, args.out)
    else:
        report()
        md = (RESULTS / "width.md").read_text()
        if args.doc is not None:
            fill_doc(args.doc, md)
        print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
