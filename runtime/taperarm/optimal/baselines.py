"""The baselines an optimal profile is judged against (thesis §5; input shapers after Singer & Seering): the
trapezoids k = 1..4 of the deceleration-time rule, the 7th-order rest-to-rest polynomial and the ZV/ZVD/EI-shaped
trapezoids, the default joint limits they define (the largest trapezoid peaks), and a profile's peak jerk."""
from __future__ import annotations

import numpy as np

from taperarm.core.errors import TaperarmError
from taperarm.core.limits import check_positive
from taperarm.transient import motions
from taperarm.transient.motions import JointMotion
from taperarm.transient.profiles import deceleration_time_profile
from .problem import Limits, check_arm, check_move


def mode1_damping_ratio(arm, f1_hz: float) -> float:
    """ζ1 of Rayleigh damping C = a M + b K at ω1 = 2π ``f1_hz``: a/(2ω1) + b ω1/2 (``f1_hz`` finite and > 0)."""
    system = check_arm(arm).system
    w = 2 * np.pi * check_positive("f1", f1_hz)
    return system.rayleigh_alpha / (2 * w) + system.rayleigh_beta * w / 2


def baseline_motions(arm, start, move, tm: float, f1_hz: float,
                     dropped: dict[str, str] | None = None) -> dict[str, JointMotion]:
    """Trapezoids k = 1..4 (the deceleration-time rule, where feasible), the 7th-order polynomial, and
    ZV/ZVD/EI-shaped trapezoids (k = 1 rule on tm shortened by the shaper's duration).

    A baseline infeasible at ``tm`` is left out; ``dropped`` (a dict, if given) receives its name and why, so
    that a caller can report it rather than lose it silently."""
    check_move(arm, start, move)
    f1_hz = check_positive("f1", f1_hz)
    if dropped is not None and not isinstance(dropped, dict):
        raise TaperarmError(f"dropped must be a dict (or None), got {type(dropped).__name__}")
    out: dict[str, JointMotion] = {}
    why = {} if dropped is None else dropped
    for k in (1, 2, 3, 4):
        try:
            prof = deceleration_time_profile(tm, f1_hz, k)
        except TaperarmError as exc:
            why[f"trapezoid_k{k}"] = _reason(exc)
            continue
        out[f"trapezoid_k{k}"] = motions.trapezoid_motion(prof, move, f"trapezoid_k{k}")
    out["poly7"] = motions.poly7_motion(tm, move)
    zeta = mode1_damping_ratio(arm, f1_hz)
    for kind in ("zv", "zvd", "ei"):
        try:
            amps, times = motions.shaper_impulses(kind, f1_hz, zeta)
        except TaperarmError as exc:  # a first mode damped beyond the EI shaper's curve fit
            why[kind] = _reason(exc)
            continue
        try:
            prof = deceleration_time_profile(tm - times[-1], f1_hz, 1)
        except TaperarmError as exc:
            why[kind] = f"the shaper takes {times[-1]:.4g} s of tm = {tm:g} s, leaving its k = 1 trapezoid: " \
                        + _reason(exc)
            continue
        base = motions.trapezoid_motion(prof, move, f"{kind}_base")
        out[kind] = motions.shaped_motion(base, amps, times, kind)
    return out


def _reason(exc: TaperarmError) -> str:
    """The profile rule's refusal without its advice (the baseline is reported as dropped, not refused)."""
    return str(exc).split(";")[0]


def default_limits(baselines: dict[str, JointMotion], tm: float | None = None) -> Limits:
    """The largest peak speed and acceleration among the trapezoids, per joint (``tm``: the motion time the
    baselines are of, named in the refusal when none is feasible; None or finite and > 0)."""
    tm = None if tm is None else check_positive("tm", tm)
    if not isinstance(baselines, dict) or not all(isinstance(m, JointMotion) for m in baselines.values()):
        raise TaperarmError("default_limits takes the dict {name: JointMotion} of baseline_motions, got "
                            f"{type(baselines).__name__}")
    traps = [m for n, m in baselines.items() if str(n).startswith("trapezoid")]
    if len({m.joints for m in traps}) > 1:
        raise TaperarmError(f"the trapezoids move different joint counts: {sorted({m.joints for m in traps})}")
    if not traps:
        at = "this motion time" if tm is None else f"tm = {tm:g} s"
        raise TaperarmError(f"no feasible trapezoid at {at} (the deceleration-time rule needs tm > tcon + tdec): "
                            "give --limits explicitly or a longer --tm")
    peaks = [m.peaks(1e-4) for m in traps]
    speed = np.max([p[0] for p in peaks], axis=0)
    accel = np.max([p[1] for p in peaks], axis=0)
    return Limits(tuple(speed), tuple(accel))


#: an acceleration step larger than this fraction of the motion's peak |acceleration| (at a breakpoint, or from
#: rest at 0 and tm) is a jump: unbounded jerk.  The optimum's acceleration is continuous to round-off and meets
#: α(tm) = 0 to ~1e-15 of its peak
JUMP_TOLERANCE = 1e-6
#: samples of the jerk (a centred difference of the acceleration) over a motion, spread over its smooth pieces
JERK_SAMPLES = 4000


def peak_jerk(motion: JointMotion) -> np.ndarray:
    """Peak |jerk| per joint (rad/s³): inf for a joint whose acceleration jumps (a trapezoid's, at every phase
    change, and so the shaped trapezoids'), else the largest centred difference of the acceleration inside the
    smooth pieces (exact for the optimum's constant jerks; ~1e-7 relative for the 7th-order polynomial)."""
    if not isinstance(motion, JointMotion):
        raise TaperarmError(f"peak_jerk takes a JointMotion, got {type(motion).__name__}")
    edges = np.array([0.0, *motion.breakpoints, motion.tm])
    n = edges.size - 1
    k = np.arange(n)
    left = motion.evaluate_pieces(edges[1:], k)[2]  # α at each piece's end, from inside it
    right = motion.evaluate_pieces(edges[:-1], k)[2]  # α at each piece's start
    jumps = np.abs(np.concatenate([right[:, :1], right[:, 1:] - left[:, :-1], left[:, -1:]], axis=1))
    per = max(8, int(np.ceil(JERK_SAMPLES / n)))
    out = np.zeros(motion.joints)
    peak_alpha = np.zeros(motion.joints)
    for p in range(n):
        a, b = edges[p], edges[p + 1]
        t = np.linspace(a, b, per + 1)
        alpha = motion.evaluate_pieces(t, np.full(t.size, p))[2]
        peak_alpha = np.maximum(peak_alpha, np.max(np.abs(alpha), axis=1))
        if b > a:
            out = np.maximum(out, np.max(np.abs(np.gradient(alpha, t, axis=1, edge_order=2)), axis=1))
    jumped = np.max(jumps, axis=1) > JUMP_TOLERANCE * peak_alpha
    out[jumped] = np.inf
    if np.isnan(out).any():  # a motion whose acceleration is not a number (e.g. a tm whose square underflows)
        raise TaperarmError(f"peak jerk of the motion {motion.name!r} (tm = {motion.tm:g} s) is not a number")
    return out
