"""Joint motions beyond the trapezoid: rest-to-rest polynomials, input-shaped commands, piecewise-jerk
profiles (from the optimiser) and sampled profiles read from a file — and their simulation.

A *joint motion* gives, for each joint, the motor rotation φ_i(t) from the start pose, its rate and its
acceleration, for t ≥ 0 (constant after the move).  Joint 3 is the elbow motor, i.e. link 2's angle
*relative* to link 1, as in the thesis (θ3_abs = θ2 + start3 + φ3).  :func:`rigid_motion_of` turns it
into the :class:`~taperarm.kinematics.RigidMotion` the transient analysis uses.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .errors import TaperarmError
from .kinematics import RigidMotion
from .profiles import TrapezoidalProfile, profile_state

#: t -> (phi, omega, alpha), each of shape (2, *t.shape): joint 2 and joint 3 (relative)
JointSampler = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class JointMotion:
    name: str
    tm: float  #: motion time: the joints are at rest from tm on
    sample: JointSampler = None  # type: ignore[assignment]

    def peaks(self, dt: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
        """(peak |speed|, peak |acceleration|) per joint on a grid of step ``dt`` (rad/s, rad/s²)."""
        t = np.linspace(0.0, self.tm, max(int(np.ceil(self.tm / dt)), 2) + 1)
        _, w, a = self.sample(t)
        return np.max(np.abs(w), axis=1), np.max(np.abs(a), axis=1)


def rigid_motion_of(motion: JointMotion, start: tuple[float, float], t) -> RigidMotion:
    """RigidMotion (absolute link angles) of ``motion`` from the pose ``start`` = (θ2, θ3 relative)."""
    t = np.asarray(t, float)
    p, w, a = motion.sample(t)
    theta2 = start[0] + p[0]
    return RigidMotion(t, theta2, theta2 + start[1] + p[1], w[0], w[0] + w[1], a[0], a[0] + a[1])


# ------------------------------------------------------------------------------------------------ shapes
def trapezoid_motion(profile: TrapezoidalProfile, move, name: str = "trapezoid") -> JointMotion:
    """Both joints on one trapezoidal profile (Table 2.2)."""
    move = np.asarray(move, float)

    def sample(t):
        t = np.asarray(t, float)
        states = [profile_state(profile, m, t) for m in move]
        return tuple(np.stack([s[i] for s in states]) for i in range(3))

    return JointMotion(name, profile.tm, sample)


def poly7_motion(tm: float, move, name: str = "poly7") -> JointMotion:
    """Rest-to-rest 7th-order polynomial s(τ) = 35τ⁴ - 84τ⁵ + 70τ⁶ - 20τ⁷: zero speed, acceleration and
    jerk at both ends."""
    _check_time(tm)
    move = np.asarray(move, float)[:, None]

    def sample(t):
        tau = np.clip(np.asarray(t, float) / tm, 0.0, 1.0)
        s = tau**4 * (35 - 84 * tau + 70 * tau**2 - 20 * tau**3)
        ds = 140 * tau**3 * (1 - tau) ** 3 / tm
        dds = 420 * tau**2 * (1 - tau) ** 2 * (1 - 2 * tau) / tm**2
        return move * s, move * ds, move * dds

    return JointMotion(name, tm, sample)


def shaped_motion(base: JointMotion, amplitudes, times, name: str) -> JointMotion:
    """The command ``base`` convolved with the impulse train (amplitudes, times) of an input shaper."""
    amplitudes = np.asarray(amplitudes, float)
    times = np.asarray(times, float)

    def sample(t):
        t = np.asarray(t, float)
        out = [np.zeros((2, *t.shape)) for _ in range(3)]
        for A, ti in zip(amplitudes, times):
            tt = t - ti
            parts = base.sample(np.maximum(tt, 0.0))
            before = tt < 0
            for o, part in zip(out, parts):
                part = np.where(before, 0.0, part)
                o += A * part
        return tuple(out)

    return JointMotion(name, base.tm + float(times[-1]), sample)


def piecewise_jerk_motion(t_nodes, phi, omega, alpha, jerk, name: str = "optimal") -> JointMotion:
    """Exact motion of a piecewise-constant jerk: on [t_k, t_k+1) with τ = t - t_k,
    α = α_k + j τ, ω = ω_k + α_k τ + j τ²/2, φ = φ_k + ω_k τ + α_k τ²/2 + j τ³/6.
    ``phi``, ``omega``, ``alpha`` (2, N+1) at the nodes; ``jerk`` (2, N)."""
    t_nodes = np.asarray(t_nodes, float)
    phi, omega, alpha, jerk = (np.asarray(x, float) for x in (phi, omega, alpha, jerk))
    tm = float(t_nodes[-1])

    def sample(t):
        t = np.asarray(t, float)
        k = np.clip(np.searchsorted(t_nodes, t, side="right") - 1, 0, t_nodes.size - 2)
        tau = np.clip(t - t_nodes[k], 0.0, None)
        after = t >= tm
        a = alpha[:, k] + jerk[:, k] * tau
        w = omega[:, k] + alpha[:, k] * tau + jerk[:, k] * tau**2 / 2
        p = phi[:, k] + omega[:, k] * tau + alpha[:, k] * tau**2 / 2 + jerk[:, k] * tau**3 / 6
        return (np.where(after, phi[:, -1:], p), np.where(after, 0.0, w), np.where(after, 0.0, a))

    return JointMotion(name, tm, sample)


def sampled_motion(t, phi, omega, name: str = "profile") -> JointMotion:
    """A motion given by samples of φ and ω (e.g. a saved profile): linear interpolation of ω, its
    derivative as the acceleration, φ from the samples."""
    t = np.asarray(t, float)
    phi = np.asarray(phi, float)
    omega = np.asarray(omega, float)
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
        raise TaperarmError("profile times must be strictly increasing (at least two samples)")
    if abs(t[0]) > 1e-12:
        raise TaperarmError(f"profile must start at t = 0, got t = {t[0]!r}")
    alpha = np.gradient(omega, t, axis=1)

    def sample(tq):
        tq = np.asarray(tq, float)
        return (np.stack([np.interp(tq, t, p) for p in phi]),
                np.stack([np.interp(tq, t, w, right=0.0) for w in omega]),
                np.stack([np.interp(tq, t, a, right=0.0) for a in alpha]))

    return JointMotion(name, float(t[-1]), sample)


def _check_time(tm: float) -> None:
    if not (np.isfinite(tm) and tm > 0):
        raise TaperarmError(f"motion time tm must be > 0 s, got {tm!r}")


# ------------------------------------------------------------------------------------------------ input shapers
def shaper_impulses(kind: str, f_hz: float, zeta: float, v_tol: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """(amplitudes, times) of a ZV, ZVD or EI shaper designed at f (Hz) and damping ratio ζ
    (Singer & Seering 1990; EI with the damped curve fit of Singhose et al. for V_tol)."""
    if not (np.isfinite(f_hz) and f_hz > 0):
        raise TaperarmError(f"shaper frequency must be > 0 Hz, got {f_hz!r}")
    if not (0 <= zeta < 1):
        raise TaperarmError(f"shaper damping ratio must be in [0, 1), got {zeta!r}")
    wd = 2 * np.pi * f_hz * np.sqrt(1 - zeta**2)
    Td = 2 * np.pi / wd
    K = np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2))
    if kind == "zv":
        return np.array([1, K]) / (1 + K), np.array([0, Td / 2])
    if kind == "zvd":
        return np.array([1, 2 * K, K**2]) / (1 + K) ** 2, np.array([0, Td / 2, Td])
    if kind == "ei":
        V = v_tol
        a1 = 0.24968 + 0.24961 * V + (0.80008 + 1.23328 * V) * zeta + (0.49599 + 3.17316 * V) * zeta**2
        a3 = 0.25149 + 0.21474 * V + (-0.83249 + 1.41498 * V) * zeta + (0.85181 - 4.90094 * V) * zeta**2
        t2 = (0.4999 + 0.46159 * V * zeta + 8.57843 * V**2 * zeta + 4.26169 * V * zeta**2
              - 108.644 * V**2 * zeta**2 + 1.75601 * V * zeta**3 + 336.989 * V**2 * zeta**3) * Td
        return np.array([a1, 1 - a1 - a3, a3]), np.array([0, t2, Td])
    raise TaperarmError(f"unknown input shaper {kind!r} (choose from zv, zvd, ei)")
