"""The baselines an optimal profile is judged against (thesis §5; input shapers after Singer & Seering): the
trapezoids k = 1..4 of the deceleration-time rule, the 7th-order rest-to-rest polynomial and the ZV/ZVD/EI-shaped
trapezoids, and the default joint limits they define (the largest trapezoid peaks)."""
from __future__ import annotations

import numpy as np

from taperarm.core.errors import TaperarmError
from taperarm.transient import motions
from taperarm.transient.motions import JointMotion
from taperarm.transient.profiles import deceleration_time_profile
from .problem import Limits


def mode1_damping_ratio(arm, f1_hz: float) -> float:
    """ζ1 of Rayleigh damping C = a M + b K at ω1: a/(2ω1) + b ω1/2."""
    w = 2 * np.pi * f1_hz
    return arm.system.rayleigh_alpha / (2 * w) + arm.system.rayleigh_beta * w / 2


def baseline_motions(arm, start, move, tm: float, f1_hz: float) -> dict[str, JointMotion]:
    """Trapezoids k = 1..4 (the deceleration-time rule, where feasible), the 7th-order polynomial, and
    ZV/ZVD/EI-shaped trapezoids (k = 1 rule on tm shortened by the shaper's duration)."""
    out: dict[str, JointMotion] = {}
    for k in (1, 2, 3, 4):
        try:
            prof = deceleration_time_profile(tm, f1_hz, k)
        except TaperarmError:
            continue
        out[f"trapezoid_k{k}"] = motions.trapezoid_motion(prof, move, f"trapezoid_k{k}")
    out["poly7"] = motions.poly7_motion(tm, move)
    zeta = mode1_damping_ratio(arm, f1_hz)
    for kind in ("zv", "zvd", "ei"):
        amps, times = motions.shaper_impulses(kind, f1_hz, zeta)
        try:
            prof = deceleration_time_profile(tm - times[-1], f1_hz, 1)
        except TaperarmError:
            continue
        base = motions.trapezoid_motion(prof, move, f"{kind}_base")
        out[kind] = motions.shaped_motion(base, amps, times, kind)
    return out


def default_limits(baselines: dict[str, JointMotion]) -> Limits:
    """The largest peak speed and acceleration among the trapezoids, per joint."""
    traps = [m for n, m in baselines.items() if n.startswith("trapezoid")]
    if not traps:
        raise TaperarmError("no feasible trapezoid at this motion time: give --limits explicitly")
    peaks = [m.peaks(1e-4) for m in traps]
    speed = np.max([p[0] for p in peaks], axis=0)
    accel = np.max([p[1] for p in peaks], axis=0)
    return Limits(tuple(speed), tuple(accel))
