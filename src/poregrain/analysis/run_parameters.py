"""What the paper's predictions need to know about a run: its parameters, from its config.

:func:`run_parameters` turns the resolved configuration and the time series into σ_n, V_sh,
the fluid's η, β, the permeabilities k_i (Eq. 24 at Φ = 0.2) and k0 (Eqs. 27–28), ζ and De
(Eq. 32); :func:`shearing` marks the rows after the initial state.

Example:
    >>> import numpy as np
    >>> shearing({"time": np.array([0.0, 1e-4, 2e-4])})
    array([False,  True,  True])
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from poregrain.analysis.dimensionless import (
    TABLE1_POROSITY,
    carman_kozeny,
    deborah,
    permeability_scale,
)
from poregrain.config import boundary_table
from poregrain.write.readers import read_metadata

__all__ = ["run_config", "run_parameters", "shearing"]


def run_config(directory: Path) -> dict[str, Any]:
    """The resolved configuration of a run folder: from ``output.h5``, else ``config.toml``."""
    try:
        config = read_metadata(directory)["config"]
        if config:
            return config
    except (OSError, KeyError, ValueError):
        pass
    from poregrain.config import load_config

    return load_config(directory / "config.toml").to_dict()


def run_parameters(config: Mapping[str, Any], ts: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """The quantities the paper's predictions need, from the resolved config and the run.

    Returns a dict with: ``sigma_n`` [Pa], ``v_sh`` [m/s], ``fluid`` (bool), ``drained`` /
    ``undrained`` (both walls), ``eta`` [Pa s], ``beta`` [1/Pa], ``k_c`` [m²], ``k_internal``
    = Eq. 24 at Φ = 0.2 [m²] (Table 1, footnote c), ``k0`` [m²] (Eq. 28: k_i drained, 0
    undrained, Eq. 27 for a partially drained wall), ``zeta`` = max wall height / 2 [m]
    (Table 1, footnote b), ``zeta_mean`` [m], ``phi_initial``, ``phi_mean`` (porosity at the
    first row and its mean), ``duration`` [s], ``de`` (Eq. 32, Φ = 0.2; None if undefined).
    """
    fluid = dict(config.get("fluid", {}))
    walls = dict(config.get("walls", {}))
    has_fluid = bool(fluid.get("enabled", False))
    walls_bc = {side: boundary_table(fluid, side) for side in ("bottom", "top")}
    sides = tuple(bc["kind"] for bc in walls_bc.values())
    height = np.asarray(ts.get("wall_height", np.full(1, math.nan)), dtype=float)
    phi = np.asarray(ts.get("porosity", np.full(1, math.nan)), dtype=float)
    zeta = float(np.nanmax(height)) / 2.0 if np.isfinite(height).any() else math.nan
    k_c = float(fluid.get("permeability_prefactor", math.nan))
    k_i = carman_kozeny(TABLE1_POROSITY, k_c) if has_fluid and k_c > 0 else math.nan
    if not has_fluid:
        k0 = math.nan
    elif all(s == "drained" for s in sides):
        k0 = k_i
    elif all(s == "undrained" for s in sides):
        k0 = 0.0
    else:  # Eq. 27 with the least permeable partially drained wall
        k0 = k_i
        for side, kind in zip(("bottom", "top"), sides, strict=True):
            if kind == "undrained":
                k0 = 0.0
            elif kind != "drained":
                k_b = float(walls_bc[side].get("permeability", math.inf))
                delta = float(walls_bc[side].get("thickness", 0.0)) or None
                try:
                    k0 = min(k0, permeability_scale(zeta, k_i, k_b, delta))
                except ValueError:
                    k0 = math.nan
    v_sh = float(walls.get("shear_velocity", math.nan))
    beta = float(fluid.get("compressibility", math.nan))
    eta = float(fluid.get("viscosity", math.nan))
    try:
        de = deborah(zeta, v_sh, k0, k_i=k_i, beta=beta, eta=eta) if has_fluid else None
    except (ValueError, TypeError):
        de = None
    return {
        "sigma_n": float(walls.get("normal_stress", math.nan)),
        "v_sh": v_sh,
        "fluid": has_fluid,
        "boundaries": list(sides) if has_fluid else None,
        "drained": has_fluid and all(s == "drained" for s in sides),
        "undrained": has_fluid and all(s == "undrained" for s in sides),
        "eta": eta,
        "beta": beta,
        "k_c": k_c,
        "k_internal": k_i,
        "k0": k0,
        "zeta": zeta,
        "zeta_mean": float(np.nanmean(height)) / 2.0 if np.isfinite(height).any() else math.nan,
        "phi_initial": float(phi[0]) if phi.size and np.isfinite(phi[0]) else math.nan,
        "phi_mean": float(np.nanmean(phi)) if np.isfinite(phi).any() else math.nan,
        "duration": float(config.get("run", {}).get("duration", math.nan)),
        "de": de,
    }


def shearing(ts: Mapping[str, np.ndarray]) -> np.ndarray:
    """Rows after the initial state (t > first time): μ_a and rates are undefined at t0."""
    time = np.asarray(ts["time"], dtype=float)
    mask = np.zeros(time.shape, dtype=bool)
    if time.size:
        mask = time > time[0]
    return mask
