"""Studies of optimal profiles on one move: the optimum beside every baseline, each verified by the full model
(:func:`optimize_case`), and the shortest motion time that meets a residual bound (:func:`minimum_time`)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from taperarm.core.errors import TaperarmError
from taperarm.core.limits import check_flag, check_positive, check_transient_size, finite_number
from taperarm.modal.analysis import first_natural_frequency
from taperarm.transient.converged import check_finest_run
from taperarm.transient.motions import JointMotion
from taperarm.transient.simulation import BACKENDS, TransientResult, simulate_motion
from .baselines import baseline_motions, default_limits, peak_jerk
from .problem import (Limits, OcpSettings, OcpSolution, check_arm, check_feasible, check_move, check_problem,
                      check_settings, rigid_min_time, solve_ocp)


#: baselines whose residual RMS are within this relative distance are tied in :meth:`CaseResult.best_baseline`:
#: far above the round-off of the verification (~1e-12 relative), far below its time-error target (1e-4)
BASELINE_TIE = 1e-9


@dataclass(eq=False)
class Candidate:
    """A profile and its full-model simulation."""

    name: str
    verified: TransientResult

    @property
    def rms_residual(self) -> float:
        return self.verified.rms_residual

    @property
    def peak_speed(self) -> np.ndarray:
        return np.abs(np.asarray(self.verified.peak_speeds, float))

    @property
    def peak_accel(self) -> np.ndarray:
        return np.asarray(self.verified.peak_accels, float)

    @property
    def peak_jerk(self) -> np.ndarray:
        """Peak |jerk| per joint (rad/s³; inf where the acceleration jumps): :func:`baselines.peak_jerk`."""
        return peak_jerk(self.verified.joint_motion)

    @property
    def t(self) -> np.ndarray:
        return self.verified.t

    @property
    def signal(self) -> np.ndarray:
        return self.verified.signal

    def as_dict(self) -> dict:
        return {"name": self.name, "rms_residual": self.rms_residual,
                "peak_speed": [float(x) for x in self.peak_speed], "peak_accel": [float(x) for x in self.peak_accel]}


@dataclass(eq=False)
class CaseResult:
    tm: float
    limits: Limits
    solution: OcpSolution
    candidates: list[Candidate] = field(default_factory=list)
    #: the baselines infeasible at tm, each with why (:func:`baseline_motions`'s ``dropped``)
    dropped: dict[str, str] = field(default_factory=dict)

    def candidate(self, name: str) -> Candidate:
        for c in self.candidates:
            if c.name == name:
                return c
        raise TaperarmError(f"no candidate {name!r} (this case has {', '.join(c.name for c in self.candidates)})")

    def best_baseline(self) -> Candidate:
        """The baseline of least residual RMS; baselines within :data:`BASELINE_TIE` relative of the least are
        tied, and the first of them in the candidates' order is the best (a choice between two equal baselines
        is not left to the round-off of their verification)."""
        baselines = [c for c in self.candidates if c.name != "optimal"]
        if not baselines:
            raise TaperarmError("no baseline in this case (the optimum was solved without them)")
        least = min(c.rms_residual for c in baselines)
        return next(c for c in baselines if c.rms_residual <= least * (1 + BASELINE_TIE))

    def as_dict(self) -> dict:
        return {"tm": self.tm, "solve_time_s": self.solution.solve_time_s, "solver_status": self.solution.status,
                "limits": {"speed": list(self.limits.speed), "accel": list(self.limits.accel)},
                "candidates": [c.as_dict() for c in self.candidates], "dropped": dict(self.dropped)}


def verification_options(settings: OcpSettings, stiffening: bool | None = None, backend: str | None = None) -> dict:
    """The full-model options of the verification: ``stiffening`` (default: the OCP's ``settings.stiffening``),
    ``backend`` (default "fast", the compiled step loop for any number of links, which has the stiffening
    too) and, when it is not the default, the OCP's ``settings.damping``; refused in one line when ``settings``
    are not an :class:`OcpSettings`, ``stiffening`` is not None, True or False, or ``backend`` is not None or one
    of :data:`taperarm.transient.simulation.BACKENDS`."""
    check_settings(settings)
    stiffening = settings.stiffening if stiffening is None else check_flag("stiffening", stiffening)
    if backend is not None and not (isinstance(backend, str) and backend in BACKENDS):
        raise TaperarmError(f"backend must be one of {', '.join(map(repr, BACKENDS))} (or None: 'fast'), "
                            f"got {backend!r}")
    out = {"backend": "fast" if backend is None else backend, "stiffening": stiffening}
    if settings.damping != "rayleigh":
        out["damping"] = settings.damping
    return out


def check_verification_size(arm, tm: float, tres: float, settings: OcpSettings = OcpSettings(),
                            baselines=()) -> None:
    """Refuse, before any solve, a verification the transient caps would refuse after it: the motion and
    residual window (:func:`taperarm.core.limits.check_transient_size`) and the finest run of the converged
    scheme (:func:`taperarm.transient.converged.converged_motion`'s ``LOAD_STEP_DOFS`` check, also on the
    finer steps a repeat may take) of the optimum — ``settings.intervals / settings.control_every`` equal
    constant-jerk pieces — and of every motion in ``baselines``."""
    check_settings(settings)
    baselines = list(baselines)
    if not all(isinstance(m, JointMotion) for m in baselines):
        raise TaperarmError("baselines must be JointMotions (the values of baseline_motions), got "
                            f"{', '.join(sorted({type(m).__name__ for m in baselines}))}")
    dt = check_arm(arm).system.dt
    check_transient_size(tm, tres, dt, arm.n_dofs)
    controls = settings.intervals // settings.control_every
    pieces = [np.full(controls, tm / controls)]
    pieces += [np.diff([0.0, *m.breakpoints, m.tm]) for m in baselines]
    for lengths in pieces:
        check_finest_run(lengths, dt, arm.n_dofs, f"steps of the verification's finest run at tm = {tm:g} s")


def optimize_case(arm, start, move, tm: float = 3.0, limits: Limits | None = None, tres: float = 5.0,
                  settings: OcpSettings = OcpSettings(), baselines: bool = True, backend: str | None = None,
                  stiffening: bool | None = None) -> CaseResult:
    """Optimal profile and baselines for one move, every candidate verified with the full model
    (:func:`verification_options`: with the geometric stiffening iff ``stiffening``, default the OCP's, on
    ``backend``, default the compiled step loop).  ``start`` and ``move``: (θ2, θ3 relative), or N joint angles
    (q1..qN, each relative to the previous link) of an arm of N links (rad).  The verification's size is
    checked before the solve (:func:`check_verification_size`), and so is a move the limits cannot make in ``tm``
    even on a rigid arm (:func:`taperarm.optimal.problem.check_feasible`); the baselines infeasible at ``tm`` are in
    the result's ``dropped``."""
    start, move = (tuple(float(x) for x in v) for v in check_move(arm, start, move))
    tm = check_positive("tm", tm)
    baselines = check_flag("baselines", baselines)
    if limits is not None:
        check_problem(limits, settings, None, len(move))
    verify = verification_options(settings, stiffening, backend)
    target = tuple(s + m for s, m in zip(start, move))
    f1 = first_natural_frequency(arm, target)
    dropped: dict[str, str] = {}
    base = baseline_motions(arm, start, move, tm, f1, dropped)
    if limits is None:
        limits = default_limits(base, tm)
    check_feasible(limits, move, tm)
    check_verification_size(arm, tm, tres, settings, base.values() if baselines else ())
    sol = solve_ocp(arm, start, move, tm, limits, settings)
    result = CaseResult(tm, limits, sol, dropped=dropped if baselines else {})
    todo = {"optimal": sol.motion, **(base if baselines else {})}
    for name, m in todo.items():
        result.candidates.append(Candidate(name, simulate_motion(arm, m, start, tres, **verify)))
    return result


def minimum_time(arm, start, move, rms_bound: float, limits: Limits, tm_high: float, tm_low: float | None = None,
                 tolerance: float = 0.02, tres: float = 5.0, settings: OcpSettings = OcpSettings(),
                 backend: str | None = None, stiffening: bool | None = None) -> tuple[float, CaseResult]:
    """The shortest tm (to ``tolerance`` s) whose optimal profile, verified with the full model, has a
    residual RMS <= ``rms_bound`` under ``limits`` (bisection; infeasible OCPs count as failures).

    The lower end defaults to the rigid-body bound: the time the largest move needs under the speed,
    acceleration and (if any) jerk limits (:func:`rigid_min_time`).  The verification is
    :func:`optimize_case`'s, on ``backend`` with ``stiffening`` (defaults: the compiled step loop, and
    ``settings.stiffening``).  A move the limits cannot make in ``tm_high`` even on a rigid arm is refused before
    any solve (:func:`taperarm.optimal.problem.check_feasible`)."""
    if not (finite_number(rms_bound) or 0) > 0:
        raise TaperarmError(f"RMS bound must be > 0 m/s^2, got {rms_bound!r}")
    if not (finite_number(tolerance) or 0) > 0:
        raise TaperarmError(f"minimum-time tolerance must be a finite number > 0 s, got {tolerance!r}")
    start, move = (tuple(float(x) for x in v) for v in check_move(arm, start, move))
    check_problem(limits, settings, None, len(move))
    tm_high = check_positive("tm", tm_high)
    # a bad input would make every solve fail and read as "no profile meets the bound": refused here instead
    check_feasible(limits, move, tm_high)
    verification_options(settings, stiffening, backend)
    check_verification_size(arm, tm_high, tres, settings)
    if tm_low is not None and not (finite_number(tm_low) is not None and 0 <= tm_low < tm_high):
        raise TaperarmError(f"tm_low must be a number from 0 to below tm_high = {tm_high:g} s, got {tm_low!r}")
    if tm_low is None:
        jerk = limits.jerk if limits.jerk is not None else (None,) * len(move)
        tm_low = max(rigid_min_time(m, s, a, j) for m, s, a, j in zip(move, limits.speed, limits.accel, jerk))

    def ok(tm):
        try:
            res = optimize_case(arm, start, move, tm, limits, tres, settings, baselines=False, backend=backend,
                                stiffening=stiffening)
        except TaperarmError:
            return None
        return res if res.candidate("optimal").rms_residual <= rms_bound else None

    best = ok(tm_high)
    if best is None:
        raise TaperarmError(f"no profile meets RMS <= {rms_bound:g} m/s^2 even at tm = {tm_high:g} s")
    lo, hi = tm_low, tm_high
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        res = ok(mid)
        if res is None:
            lo = mid
        else:
            hi, best = mid, res
    return hi, best
