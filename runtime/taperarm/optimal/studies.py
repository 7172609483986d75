"""Studies of optimal profiles on one move: the optimum beside every baseline, each verified by the full model
(:func:`optimize_case`), and the shortest motion time that meets a residual bound (:func:`minimum_time`)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from taperarm.core.errors import TaperarmError
from taperarm.modal.analysis import first_natural_frequency
from taperarm.transient.simulation import TransientResult, simulate_motion
from .baselines import baseline_motions, default_limits
from .problem import Limits, OcpSettings, OcpSolution, solve_ocp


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

    def candidate(self, name: str) -> Candidate:
        return next(c for c in self.candidates if c.name == name)

    def best_baseline(self) -> Candidate:
        return min((c for c in self.candidates if c.name != "optimal"), key=lambda c: c.rms_residual)

    def as_dict(self) -> dict:
        return {"tm": self.tm, "solve_time_s": self.solution.solve_time_s, "solver_status": self.solution.status,
                "limits": {"speed": list(self.limits.speed), "accel": list(self.limits.accel)},
                "candidates": [c.as_dict() for c in self.candidates]}


def verification_options(settings: OcpSettings, stiffening: bool | None = None, backend: str | None = None) -> dict:
    """The full-model options of the verification: ``stiffening`` (default: the OCP's ``settings.stiffening``),
    ``backend`` (default "fast", the compiled step loop for any number of links, which has the stiffening
    too) and, when it is not the default, the OCP's ``settings.damping``."""
    stiffening = settings.stiffening if stiffening is None else bool(stiffening)
    out = {"backend": "fast" if backend is None else backend, "stiffening": stiffening}
    if settings.damping != "rayleigh":
        out["damping"] = settings.damping
    return out


def optimize_case(arm, start, move, tm: float = 3.0, limits: Limits | None = None, tres: float = 5.0,
                  settings: OcpSettings = OcpSettings(), baselines: bool = True, backend: str | None = None,
                  stiffening: bool | None = None) -> CaseResult:
    """Optimal profile and baselines for one move, every candidate verified with the full model
    (:func:`verification_options`: with the geometric stiffening iff ``stiffening``, default the OCP's, on
    ``backend``, default the compiled step loop).  ``start`` and ``move``: (θ2, θ3 relative), or N joint angles
    (q1..qN, each relative to the previous link) of an arm of N links (rad)."""
    start = tuple(float(x) for x in start)
    move = tuple(float(x) for x in move)
    target = tuple(s + m for s, m in zip(start, move))
    f1 = first_natural_frequency(arm, target)
    base = baseline_motions(arm, start, move, tm, f1)
    if limits is None:
        limits = default_limits(base)
    sol = solve_ocp(arm, start, move, tm, limits, settings)
    result = CaseResult(tm, limits, sol)
    todo = {"optimal": sol.motion, **(base if baselines else {})}
    verify = verification_options(settings, stiffening, backend)
    for name, m in todo.items():
        result.candidates.append(Candidate(name, simulate_motion(arm, m, start, tres, **verify)))
    return result


def minimum_time(arm, start, move, rms_bound: float, limits: Limits, tm_high: float, tm_low: float | None = None,
                 tolerance: float = 0.02, tres: float = 5.0, settings: OcpSettings = OcpSettings()) -> tuple[float, CaseResult]:
    """The shortest tm (to ``tolerance`` s) whose optimal profile, verified with the full model, has a
    residual RMS <= ``rms_bound`` under ``limits`` (bisection; infeasible OCPs count as failures).

    The lower end defaults to the rigid-body bound: the time a bang-bang acceleration profile needs for the
    largest move under the speed and acceleration limits.  The verification is :func:`optimize_case`'s default
    (with ``settings.stiffening``: the stiffened full model)."""
    if not (np.isfinite(rms_bound) and rms_bound > 0):
        raise TaperarmError(f"RMS bound must be > 0 m/s^2, got {rms_bound!r}")
    if tm_low is None:
        tm_low = max(rigid_min_time(m, s, a) for m, s, a in zip(move, limits.speed, limits.accel))

    def ok(tm):
        try:
            res = optimize_case(arm, start, move, tm, limits, tres, settings, baselines=False)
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


def rigid_min_time(move: float, speed: float, accel: float) -> float:
    """Shortest time a rigid joint needs for ``move`` rad under speed/acceleration limits (bang-coast-bang).

    >>> rigid_min_time(1.0, speed=2.0, accel=1.0)      # never reaches the speed: 2 sqrt(move/accel)
    2.0
    >>> rigid_min_time(4.0, speed=1.0, accel=1.0)      # 1 s up, 3 s at speed, 1 s down
    5.0
    """
    move = abs(move)
    if move == 0:
        return 0.0
    if speed <= 0 or accel <= 0:
        raise TaperarmError("a joint that must move has a zero speed or acceleration limit")
    t_acc = speed / accel
    if accel * t_acc**2 >= move:  # never reaches the speed limit
        return float(2 * np.sqrt(move / accel))
    return float(2 * t_acc + (move - accel * t_acc**2) / speed)
