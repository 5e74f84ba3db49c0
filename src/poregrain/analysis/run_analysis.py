"""Post-processing of a run folder: the measurements of Goren et al. (2011), sections 5–6.

Every function returns plain data (floats, lists, dicts: JSON-ready). The measurements live in
:mod:`poregrain.analysis.measures`, the run's parameters in
:mod:`poregrain.analysis.run_parameters` (both re-exported here); the figures in
:mod:`poregrain.plot.analysis` (matplotlib is imported only under ``poregrain.plot``).

Measurements (all SI: Pa, s, m; "rate" is dΦ/dt [1/s]):

* :func:`correlations` — Pearson r of the mean excess pore pressure P̄ with dΦ/dt and with
  Φ̄ (Figs. 9, 10, 15a–b). Eq. 36 (De ≪ 1) predicts P̄ ∝ −dΦ/dt, i.e. r(P̄, dΦ/dt) → −1;
  Eq. 34 (undrained) predicts ΔP̄ ∝ −ΔΦ, i.e. r(P̄, Φ̄) → −1.
* :func:`extremum_slope` — the linear regression of the global extremum of P over the grid
  (per output time) on −dΦ/dt (Fig. 18), against Eq. 36 at the layer centre z = 0,
  ηζ²/(2k0), and against our model's own steady drained solution, which keeps the factor
  1/(1−Φ) of Eq. 47 that the printed Eq. 51 drops: ηζ²/(2k0(1−Φ)).
* :func:`undrained_response` — ΔP̄ against −ΔΦ with the fitted slope against Eq. 34,
  1/(βΦ0(1−Φ0)) with the initial porosity Φ0 (Figs. 15d, 16c).
* :func:`pressure_profiles` — horizontally averaged P(y) of each snapshot against Eq. 36,
  P(z) = −(η/2k0)(dΦ/dt)(ζ² − z²), and the 1/(1−Φ)-corrected form (Fig. 19).
* :func:`liquefaction_events` — intervals with μ_a ≤ 0 (section 5.1): start, duration, P̄
  during them, the share of σ_n carried by contacts (contact normal stress on the top
  wall / σ_n).
* :func:`steady_state` — late-time means (U13 hardening, U14 steady liquefaction).
* :func:`poregrain.analysis.peaks.pressure_peaks` — the P̄ peak, trough and halves and μ_a's
  peak from block means (Fig. 8, section 5.1); :func:`poregrain.analysis.peaks.overpressure`
  — the largest node pressure and when, the rows and snapshot nodes above σ_n (sections
  5.1, 6.3).
* :func:`poregrain.plot.analysis.plot_analysis` — ``figures/analysis_*.png``: correlation
  panels, Fig. 18-style scatter, Fig. 15d/16c-style scatter, Fig. 19-style profiles, μ_a
  with events shaded
  (Figs. 11, 13), and snapshots before/during/after an event (Figs. 12, 14, 17).

:func:`analyze_run` gathers all of it; :func:`write_analysis` stores ``DIR/analysis.json``.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from poregrain.analysis.drained import (
    drainage_time,
    sustained_events,
    transfer_function,
    window_scan,
)
from poregrain.analysis.measures import (
    correlations,
    extremum_slope,
    liquefaction_events,
    porosity_rate,
    pressure_profiles,
    steady_state,
    undrained_response,
)
from poregrain.analysis.peaks import overpressure, pressure_peaks
from poregrain.analysis.protocols import analyze_protocol
from poregrain.analysis.run_parameters import run_config, run_parameters
from poregrain.analysis.series import linear_fit, pearson, pressure_extremum
from poregrain.json_data import plain as jsonable
from poregrain.json_data import write_json
from poregrain.write.readers import find_output, read_timeseries

__all__ = [
    "ANALYSIS_FILE",
    "analyze_run",
    "correlations",
    "extremum_slope",
    "jsonable",
    "linear_fit",
    "liquefaction_events",
    "pearson",
    "porosity_rate",
    "pressure_extremum",
    "pressure_profiles",
    "run_parameters",
    "save_analysis",
    "steady_state",
    "undrained_response",
    "write_analysis",
]

ANALYSIS_FILE = "analysis.json"


def analyze_run(
    directory: str | os.PathLike,
    rate_source: str = "auto",
    figures: bool = False,
) -> dict[str, Any]:
    """Every measurement of a run folder (or ``output.h5``) as plain data.

    Args:
        directory: run folder holding ``output.h5``.
        rate_source: where dΦ/dt comes from (:func:`porosity_rate`).
        figures: also draw ``figures/analysis_*.png`` with
            :func:`poregrain.plot.analysis.plot_analysis` (paths under ``"figures"``).

    Returns:
        ``{"run", "directory", "parameters", "correlations", "extremum_slope",
        "window_scan", "transfer_function", "undrained", "profiles", "liquefaction",
        "steady", "pressure_peaks", "overpressure", "figures"}`` (and ``"protocol"``, the
        measures of a loading protocol,
        :func:`poregrain.analysis.protocols.analyze_protocol`); ``liquefaction`` holds the
        events by the sustained criterion
        (:func:`poregrain.analysis.drained.sustained_events`) and, under ``raw``, every
        μ_a ≤ 0 dip (:func:`liquefaction_events`).

    Raises:
        FileNotFoundError: no ``output.h5`` in ``directory``.
    """
    if not Path(directory).exists():
        raise FileNotFoundError(f"{directory} does not exist")
    path = find_output(directory)
    root = path.parent
    ts = read_timeseries(path)
    if "time" not in ts or ts["time"].size == 0:
        raise ValueError(f"{path} holds no time-series rows")
    params = run_parameters(run_config(root), ts)
    params["tau1"] = drainage_time(params)
    liquefaction = sustained_events(ts, params)
    liquefaction["raw"] = liquefaction_events(ts, params)
    result: dict[str, Any] = {
        "run": root.name,
        "directory": str(root),
        "parameters": params,
        "correlations": correlations(ts, rate_source, params=params),
        "extremum_slope": extremum_slope(ts, params, rate_source, directory=root),
        "window_scan": window_scan(ts, params),
        "transfer_function": transfer_function(ts, params),
        "undrained": undrained_response(ts, params),
        "profiles": pressure_profiles(root, ts, params, rate_source),
        "liquefaction": liquefaction,
        "steady": steady_state(ts, params),
        "pressure_peaks": pressure_peaks(ts, params),
        "overpressure": overpressure(ts, params, root),
        "figures": [],
    }
    config = run_config(root)
    loading = (config or {}).get("loading", {})
    if loading.get("kind", "velocity") != "velocity":  # the loading protocol's own measures
        result["protocol"] = analyze_protocol(ts, loading, params["sigma_n"])
    if figures:
        from poregrain.plot.analysis import plot_analysis  # matplotlib only when drawing

        result["figures"] = [str(p) for p in plot_analysis(root, result, ts)]
    return result


def write_analysis(
    directory: str | os.PathLike, figures: bool = True, rate_source: str = "auto"
) -> Path:
    """Analyse a run and write ``DIR/analysis.json`` (and ``DIR/figures/analysis_*.png``).

    Returns:
        The path of ``analysis.json`` (written atomically; NaN/inf become ``null``).
    """
    return save_analysis(analyze_run(directory, rate_source=rate_source, figures=figures))


def save_analysis(result: Mapping[str, Any]) -> Path:
    """Write an :func:`analyze_run` result to ``<its directory>/analysis.json`` (atomically;
    NaN/inf become ``null``); returns the path."""
    return write_json(Path(result["directory"]) / ANALYSIS_FILE, result)
