"""The grain time step: the stable step at a working stress (:func:`time_step`) and how a
step fares at another stress (:func:`effective_safety`, the runner's watch of the stress the
contacts carry)."""

from __future__ import annotations

import math

from ..state import Box, GrainState
from .hertz_mindlin import HertzMindlin


def time_step(
    contact: HertzMindlin, state: GrainState, box: Box, stress: float, safety: float = 0.1
) -> dict:
    """Stable time step from the contact stiffness at the working stress.

    The contact force scale is ``F = σ d̄ h`` (the load on one grain column of width d̄);
    the Hertz overlap it causes between the two smallest grains gives the secant stiffnesses
    ``k̃_n, k̃_s`` of Eqs. 5 and 7. The fastest modes are the normal one,
    ``ω_n² = 1.5 k̃_n / m_red`` (1.5: tangent stiffness of ξ^{3/2}), and the tangential one
    coupled to spin, ``ω_t² = 3.5 k̃_s / m_red`` (solid spheres: 1/m + R²/I = 3.5/m).
    ``dt = safety · 2π / max(ω_n, ω_t)``.

    Returns a dict with ``dt`` [s], ``period`` (2π/ω_max) [s], ``contact_time`` (Hertz
    normal half period π/ω_n at that stress) [s], ``overlap`` [m] and ``safety``.
    """
    nf = state.n_free
    r = state.radius[:nf] if nf else state.radius
    rmin = float(r.min())
    m_min = float(state.density * 4.0 / 3.0 * math.pi * rmin**3)
    m_red = 0.5 * m_min
    r_ij = rmin
    stress = max(float(stress), 1.0)
    force = stress * 2.0 * float(r.mean()) * box.thickness
    kn_pre = contact.normal_prefactor * math.sqrt(r_ij)
    overlap = (force / kn_pre) ** (2.0 / 3.0)
    root = math.sqrt(r_ij * overlap)
    kn = contact.normal_prefactor * root
    ks = contact.tangential_prefactor * root
    w_n = math.sqrt(1.5 * kn / m_red)
    w_t = math.sqrt(3.5 * ks / m_red)
    period = 2.0 * math.pi / max(w_n, w_t)
    return {
        "dt": safety * period,
        "period": period,
        "contact_time": math.pi / w_n,
        "overlap": overlap,
        "safety": safety,
        "stress": stress,
    }


#: A run whose contacts carry so much more than the stress its time step was set for that
#: the step exceeds this multiple of its safety (at the contacts' 99th-percentile stress)
#: is warned about: D9 at 1.0x is converged on mu_a, U13 at ~1.55x is not (docs/physics.md,
#: "Time step").
SAFETY_GROWTH_WARN = 1.25


def effective_safety(dt: float, step: dict, stress: float) -> float:
    """``dt`` [s] as a fraction of the fastest contact period at ``stress`` [Pa] instead of
    the stress the :func:`time_step` result ``step`` was computed for. The Hertz stiffness
    grows as F^{1/3}, so the period shrinks as (stress / step["stress"])^{-1/6}: a layer whose
    contacts carry 10x the stress (an undrained layer hardening by dilatancy) runs at 1.47x
    the safety it asked for.

    Example:
        >>> step = {"period": 1.0e-6, "stress": 2.4e6}
        >>> round(effective_safety(1.0e-7, step, 2.4e7), 3)
        0.147
    """
    return dt / step["period"] * (max(float(stress), 1.0) / step["stress"]) ** (1.0 / 6.0)
