"""The residual energy and the residual RMS of the sensor signal of the reduced model, and their gradients in
the motion parameters.

Two measures of the reduced state x = (η, η̇) at tm of the reduced model integrated by the Radau collocation of
:mod:`taperarm.optimal.shooting`:

* the energy E = ½ η̇ᵀ Mr η̇ + ½ ηᵀ Kr η (:func:`taperarm.model.reduced.terminal_energy`: the elastic energy the
  residual vibration starts with; :func:`jerk_energy_gradient`, :func:`trapezoid_energy_gradient`);
* the RMS of the sensor signal over the residual window, ρ = sqrt(xᵀ Q x / N) with Q the closed-form sum of
  the N squared samples at the target pose (:func:`taperarm.transient.reduced_engine.sensor_power_matrix`:
  geometric series of the sampled damped modes), so ∂ρ/∂x = Q x / (N ρ) (:func:`jerk_rms_gradient`,
  :func:`trapezoid_rms_gradient`) — what ``engine="reduced"`` reports, with the OCP's discretisation;

each as a function of

* the jerk knots of a piecewise-constant-jerk profile on the OCP's grid (:func:`jerk_energy_gradient`: the
  joint values at the collocation points are linear in the jerks, :func:`shooting.point_kinematics`), or
* the phase times (tacc, tcon, tdec) of a trapezoid moving both joints by ``move`` (:func:`trapezoid_energy_gradient`;
  the peak speed follows from the move, Table 2.2).

The chain rule in two parts: the collocation pass's adjoint, started from the measure's slope ∂J/∂x at tm,
gives ∂J/∂(joint values at every collocation point, interval length of every piece) (:func:`shooting.simulate`),
and CasADi differentiates the map from the motion parameters to those (the points move with the phase times).
The gradient is that of the discretised measure with the number of intervals of each piece held: ``rate`` sets
those counts at the given parameters.  The two measures share the pass and its adjoint; only the terminal
slope differs.
"""
from __future__ import annotations

import reprlib

import casadi as ca
import numpy as np

from taperarm.core.errors import TaperarmError
from taperarm.core.limits import check_cap, check_integer, check_positive, check_sample_rate
from taperarm.model import reduced
from taperarm.model.arm import ArmModel
from taperarm.core.grid_counts import floor_count
from taperarm.transient.profiles import TrapezoidalProfile
from taperarm.transient.reduced_engine import sensor_power_matrix, target_modes
from . import shooting
from .problem import check_arm, check_reduced, joint_angles, real_array


def _energy_and_slope(red: reduced.ReducedModel, end: np.ndarray) -> tuple[float, np.ndarray]:
    """(E, ∂E/∂(η, η̇)) of the end state."""
    r = red.size
    eta, rate = end[:r], end[r:]
    return float(reduced.terminal_energy(red, eta, rate)), np.concatenate([red.stiffness @ eta, red.target_mass @ rate])


def sensor_rms_measure(arm: ArmModel, red: reduced.ReducedModel, tres: float = 5.0,
                       sample_rate: float | None = None):
    """The terminal measure end -> (ρ, ∂ρ/∂(η, η̇)) of the residual RMS of the sensor signal: the samples
    tm + n / ``sample_rate`` (default the system's 1 / dt), n = 0 … floor(tres · rate) (the window of
    :func:`taperarm.transient.simulation.simulate`; a rate given at least twice the reduced model's f1 there,
    :func:`taperarm.core.limits.check_sample_rate`), the arm at rest at ``red``'s target pose.  The signal is the
    acceleration normal to link 2's final direction, so Q does not depend on link 1's angle (tested): it is
    built at θ2 = 0."""
    check_reduced(red)
    check_arm(arm).system.require_two_links("the gradient of the sensor RMS (the reduced engine's closed form)")
    check_positive("tres", tres)
    f1 = float(np.min(target_modes(arm, red)[0])) / (2 * np.pi)
    rate = check_sample_rate(sample_rate, 1.0 / arm.system.dt, tres, f1, arm.n_dofs)
    count = floor_count(tres * rate) + 1
    Q = sensor_power_matrix(arm, red, 0.0, rate, count)

    def measure(end: np.ndarray) -> tuple[float, np.ndarray]:
        power = float(end @ Q @ end)
        if not power > 0.0:
            raise TaperarmError("the residual RMS is 0 (the motion leaves no vibration): it has no gradient there")
        rms = np.sqrt(power / count)
        return float(rms), (Q @ end) / (count * rms)

    return measure


def jerk_energy_gradient(red: reduced.ReducedModel, tm: float, jerks, start_relative=0.0,
                         intervals_per_control: int = 4, degree: int = 3) -> tuple[float, np.ndarray]:
    """(E, ∂E/∂jerks (J, Nc)) of the piecewise-constant-jerk motion from rest with ``jerks`` (J, Nc), one row per
    joint (two links: joint 2, joint 3 relative; rad/s³) on Nc equal control intervals of [0, tm], each
    ``intervals_per_control`` Radau intervals (the OCP's grid, :class:`shooting.Grid`), from the relative angles
    ``start_relative`` (θ3 of a two-link arm, or q2..qJ; rad)."""
    return _jerk_gradient(red, tm, jerks, start_relative, intervals_per_control, degree,
                          lambda end: _energy_and_slope(red, end))


def jerk_rms_gradient(arm: ArmModel, red: reduced.ReducedModel, tm: float, jerks, start_theta3: float = 0.0,
                      tres: float = 5.0, sample_rate: float | None = None, intervals_per_control: int = 4,
                      degree: int = 3) -> tuple[float, np.ndarray]:
    """(ρ, ∂ρ/∂jerks (2, Nc)): :func:`jerk_energy_gradient` for the residual RMS of the sensor signal
    (:func:`sensor_rms_measure`, m/s²; ``arm`` the two-link model ``red`` reduces)."""
    return _jerk_gradient(red, tm, jerks, start_theta3, intervals_per_control, degree,
                          sensor_rms_measure(arm, red, tres, sample_rate))


def _start_angles(start_relative, joints: int):
    """The relative start angles: θ3 of a two-link arm (a number), or q2..qJ (one number for all, or J - 1)."""
    start = real_array(start_relative)
    try:
        start = None if start is None else start * np.ones(joints - 1)
    except ValueError:  # a count that does not broadcast
        start = None
    if start is None or start.shape != (joints - 1,) or not np.all(np.isfinite(start)):
        raise TaperarmError(f"start_relative must be {joints - 1} finite relative angle(s) (rad), "
                            f"got {start_relative!r}")
    return float(start[0]) if joints == 2 else start


def _jerk_gradient(red, tm, jerks, start_relative, intervals_per_control, degree, measure):
    check_positive("tm", tm)
    check_reduced(red)
    check_integer("intervals_per_control", intervals_per_control)
    joints = red.links
    values = real_array(jerks)
    if values is None:
        raise TaperarmError(f"jerks must be a finite ({joints}, Nc) array of real numbers (not bools or texts), got "
                            f"{reprlib.repr(jerks)}")
    jerks = values
    if jerks.ndim != 2 or jerks.shape[0] != joints or not np.all(np.isfinite(jerks)):
        raise TaperarmError(f"jerks must be a finite ({joints}, Nc) array, got shape {jerks.shape}")
    Nc = jerks.shape[1]
    grid = shooting.Grid(float(tm), Nc * intervals_per_control, intervals_per_control, degree)
    start = _start_angles(start_relative, joints)
    end, D = shooting.JerkEndState(red, grid, start)(jerks.ravel(), jacobian=True)
    value, slope = measure(end)
    return value, (slope @ D).reshape(joints, Nc)


def trapezoid_intervals(profile: TrapezoidalProfile, rate: float = 100.0) -> tuple[int, ...]:
    """The Radau interval counts of the trapezoid's phases (the constant-speed one only if tcon > 0) at ``rate``
    per second (:func:`shooting.piece_intervals`)."""
    _check_profile(profile)
    check_positive("rate", rate)
    return tuple(shooting.piece_intervals(T, rate) for T in (profile.tacc, profile.tcon, profile.tdec) if T > 0)


def _trapezoid_kinematics(profile: TrapezoidalProfile, move, start_theta3: float, intervals, degree: int):
    """CasADi function θ = (tacc, tcon, tdec) -> per piece (joint values (5, n d) at its collocation points,
    interval length h), the pieces fixed at ``profile``, their interval counts n at ``intervals``: both joints on the unit
    trapezoid of Table 2.2 (acceleration w0/tacc, 0, -w0/tdec with w0 = 1 / (tacc/2 + tcon + tdec/2)), as
    constant-acceleration pieces integrated in closed form."""
    theta = ca.SX.sym("theta", 3)
    tacc, tcon, tdec = theta[0], theta[1], theta[2]
    w0 = 1 / (tacc / 2 + tcon + tdec / 2)
    pieces = [(tacc, w0 / tacc, profile.tacc), (tcon, 0, profile.tcon), (tdec, -w0 / tdec, profile.tdec)]
    tau = shooting.radau(degree)[0][1:]
    m2, m3 = (float(v) for v in move)
    phi, omega = 0, 0  # the unit profile at the start of the piece
    outputs = []
    pieces = [p for p in pieces if p[2] > 0]  # no constant-speed phase if tcon = 0
    if len(intervals) != len(pieces) or min(intervals) < 1:
        raise TaperarmError(f"need one interval count >= 1 per phase ({len(pieces)}), got {tuple(intervals)!r}")
    for (T, accel, _), n in zip(pieces, intervals):
        n = int(n)
        s = T * (np.arange(n)[:, None] + tau[None, :]).ravel() / n  # time-major local times of the points
        p, w, a = phi + omega * s + accel * s**2 / 2, omega + accel * s, accel + 0 * s
        outputs += [ca.vertcat((start_theta3 + m3 * p).T, (m2 * w).T, (m2 * a).T, ((m2 + m3) * w).T,
                               ((m2 + m3) * a).T), T / n]
        phi, omega = phi + omega * T + accel * T**2 / 2, omega + accel * T
    jac = [ca.jacobian(ca.vec(o), theta) for o in outputs]
    return ca.Function("trapezoid_points", [theta], outputs + jac), len(outputs) // 2


def trapezoid_energy_gradient(red: reduced.ReducedModel, profile: TrapezoidalProfile, move,
                              start_theta3: float = 0.0, rate: float = 100.0, intervals=None,
                              degree: int = 3) -> tuple[float, np.ndarray]:
    """(E, ∂E/∂(tacc, tcon, tdec)) of the trapezoid ``profile`` moving joint 2 and joint 3 (relative) by
    ``move`` (rad), from rest at the relative angle ``start_theta3``: Radau collocation on each phase
    separately, ``intervals`` per phase (default :func:`trapezoid_intervals` at ``rate``, as
    :func:`shooting.motion_end_state` does) — hold them to compare with neighbouring profiles.  Without a
    constant-speed phase (tcon = 0) the tcon component is NaN (a one-sided derivative only)."""
    return _trapezoid_gradient(red, profile, move, start_theta3, rate, intervals, degree,
                               lambda end: _energy_and_slope(red, end))


def trapezoid_rms_gradient(arm: ArmModel, red: reduced.ReducedModel, profile: TrapezoidalProfile, move,
                           start_theta3: float = 0.0, tres: float = 5.0, sample_rate: float | None = None,
                           rate: float = 100.0, intervals=None, degree: int = 3) -> tuple[float, np.ndarray]:
    """(ρ, ∂ρ/∂(tacc, tcon, tdec)): :func:`trapezoid_energy_gradient` for the residual RMS of the sensor signal
    (:func:`sensor_rms_measure`, m/s²; ``arm`` the model ``red`` reduces).  With ``degree`` 6 and ``rate`` 15 it is
    the discretisation of ``engine="reduced"`` (:mod:`taperarm.transient.reduced_engine`), so ρ is that engine's
    RMS for the same reduced model (tested)."""
    return _trapezoid_gradient(red, profile, move, start_theta3, rate, intervals, degree,
                               sensor_rms_measure(arm, red, tres, sample_rate))


def _check_profile(profile) -> None:
    if not isinstance(profile, TrapezoidalProfile):
        raise TaperarmError(f"profile must be a TrapezoidalProfile, got {type(profile).__name__}")


def _trapezoid_gradient(red, profile, move, start_theta3, rate, intervals, degree, measure):
    check_reduced(red)
    _check_profile(profile)
    intervals = trapezoid_intervals(profile, rate) if intervals is None else tuple(intervals)
    for n in intervals:
        check_integer("interval count of a phase", n)
    check_cap("STEPS", sum(intervals), "collocation intervals of the trapezoid")
    shooting.Grid(profile.tm, 1, 1, degree)  # refuses a degree outside Radau collocation's range
    start_theta3 = _start_angles(start_theta3, 2)
    move = joint_angles("move", move, 2)
    fn, count = _trapezoid_kinematics(profile, move, float(start_theta3), intervals, degree)
    out = fn([profile.tacc, profile.tcon, profile.tdec])
    values, jacobians = out[:2 * count], out[2 * count:]
    state, passes = np.zeros(2 * red.size), []
    for i in range(count):
        kin, h = np.asarray(values[2 * i]), float(values[2 * i + 1])
        state, sens = shooting.simulate(red, kin, h, degree, state, sensitivity=True)
        passes.append(sens)
    value, adjoint = measure(state)
    grad = np.zeros(3)
    for i in range(count - 1, -1, -1):  # backwards through the pieces: adjoint = ∂E/∂(state at the piece's start)
        sens = passes[i]
        d_kin, d_h = np.asarray(jacobians[2 * i]), np.asarray(jacobians[2 * i + 1])  # (5 P, 3) column-major, (1, 3)
        kin_slope = np.einsum("e,eqp->qp", adjoint, sens.kinematics)  # (5, P)
        grad += kin_slope.ravel(order="F") @ d_kin + (adjoint @ sens.step) * d_h.ravel()
        adjoint = adjoint @ sens.start
    if profile.tcon == 0:  # no constant-speed phase: its time has no two-sided derivative here
        grad[1] = np.nan
    return value, grad
