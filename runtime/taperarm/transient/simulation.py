"""Transient analysis of a move (thesis §2.5-2.9, §5): the residual vibration a joint motion leaves.

::

    from taperarm.transient.simulation import simulate, simulate_motion, residual_table
    r = simulate("sy1", model="exact", case="FF", k=2, thesis=True)      # tm = 3 s, tres = 5 s
    r.rms_residual, r.f1_target_hz, r.t1h, r.profile, r.peak_speeds, r.peak_accels, r.signal, r.t
    q = simulate_motion(arm, motion, start)      # any taperarm.transient.motions.JointMotion from start = (th2, th3) rad
    residual_table("sy1", model="stepped")        # {"FF": [rms k=1..4], "FS": ..., "FR": ..., "SR": ...}

:func:`simulate_motion` is the one simulation core: the rigid motion of the joint motion
(:func:`taperarm.transient.motions.rigid_motion_of`, Eq. 2.17 in :mod:`taperarm.transient.kinematics`), the inertia loads
(:mod:`taperarm.transient.loads`; ``thesis``: :func:`taperarm.thesis.quirks.appendix_loads`), the time integration with M, C, K at
the current pose, and the sensor signal with its RMS (:mod:`taperarm.transient.residual`).  :func:`simulate` is the thesis's
trapezoidal move: f1 at the target pose (:func:`target_f1`: modal analysis, cached per model and pose; ``--thesis``:
the value typed in the listing), the deceleration-time rule (:func:`taperarm.transient.profiles.deceleration_time_profile`),
the trapezoid as a joint motion (:func:`taperarm.transient.motions.trapezoid_motion`), then :func:`simulate_motion`.

Two time schemes (``scheme``):

* ``"converged"`` (default): the dt -> 0 answer of the model — the motion phase with steps landing on every
  switching instant, Richardson-extrapolated, with an error estimate (:mod:`taperarm.transient.converged`), the residual
  phase in closed form from the final pose's modes (:mod:`taperarm.transient.free_vibration`), the sensor at its stated
  distance; consistent initial acceleration ``M^-1 f(0)``; the residual window is sampled from tm on.
* ``"newmark"`` (always with ``thesis``): the thesis's scheme — Newmark with the system's gamma and dt on the grid
  t = i dt (:mod:`taperarm.transient.newmark`; fast compiled path by default, ``backend="reference"`` for the dense oracle),
  the samples' pieces of the motion by step index, the sensor at the nearest node.  With ``thesis`` the listings'
  loads from rest with zero acceleration and their window (one sample earlier); otherwise the consistent loads and
  initial acceleration and the window tm <= t <= tm + tres.

Models are immutable once built: f1, the Newmark plans and the load bases are kept per model
(:meth:`taperarm.model.arm.ArmModel.derived`).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from taperarm.core.errors import TaperarmError
from taperarm.core.limits import (check_angles, check_finite, check_flag, check_positive, check_residual_window,
                                  check_sample_rate, check_time_step, check_transient_size, is_real_number)
from taperarm.modal.analysis import check_link_rates, first_natural_frequency
from taperarm.model.arm import ArmModel, build_model, parse_element_counts
from taperarm.model.axes import link_axes_to_global, to_link_axes
from taperarm.core.grid_counts import floor_count
from taperarm.model.poses import CASE_NAMES, MotionCase, load_case, make_case, pose_name
from taperarm.model.system import check_parameter
from taperarm.model.system_edit import is_packaged
from taperarm.thesis.quirks import typed_f1, appendix_loads, thesis_residual_indices
from . import newmark_fast, residual, stiffening as geometric
from .converged import RELATIVE_TARGET, converged_motion, finer
from .free_vibration import free_responses, modal_basis, quasi_static
from .kinematics import RigidMotion
from .loads import link_axes_inertia_loads
from .motions import JointMotion, grid_rigid_motion, trapezoid_motion
from .newmark import NewmarkCoefficients, NewmarkHistory, integrate_reference
from .newmark_fast import integrate_fast
from .reduced_engine import check_engine, run_reduced
from .strain_rate import check_damping
from .profiles import TrapezoidalProfile, deceleration_time_profile, half_period

if TYPE_CHECKING:
    from taperarm.core.progress import Progress


BACKENDS = ("fast", "reference")
#: the deceleration multiple and the motion time (s) of :func:`simulate` when neither they nor a profile are given
DEFAULT_K = 1.0
DEFAULT_TM = 3.0


def target_f1(arm: ArmModel, case: MotionCase, thesis: bool = False) -> float:
    """f1 (Hz) at the target pose of ``case``: with ``thesis`` the value typed in the listing when it types
    one (:func:`taperarm.thesis.quirks.typed_f1`: sy1 and a named target pose), otherwise the modal analysis at the
    target, computed once per model and pose (the same arithmetic on the same inputs, so the cache does not
    change a digit)."""
    if thesis:

        name = pose_name(case.target_deg)
        # the typed values belong to the shipped sy1 only, not to a copy with a parameter changed
        typed = typed_f1(arm.model, name, arm.system.name) if name is not None and is_packaged(arm.system) else None
        if typed is not None:
            return typed
    pose = tuple(float(x) for x in case.target)
    return arm.derived(("target_f1", pose), lambda: first_natural_frequency(arm, pose))


@dataclass(frozen=True, eq=False)
class TransientResult:
    """One simulated move.  ``profile`` is the trapezoid when the move is one (else None); ``peak_speeds``
    are signed (the direction of the move: the trapezoid's w0 of Eqs. 2.18-2.19, else the sampled speed of
    largest magnitude), ``peak_accels`` magnitudes; joint 3 is the elbow motor (relative rotation).  The
    samples, the signal, the history and the error estimates are the time scheme's ``run``'s (the reduced
    engine computes them on first access: :class:`taperarm.transient.reduced_engine.ReducedRun`)."""

    rms_residual: float  #: RMS of ``signal`` over ``window`` (m/s^2)
    window: tuple[int, int]  #: first and last sample index of the residual window
    f1_target_hz: float
    t1h: float
    profile: TrapezoidalProfile | None
    peak_speeds: tuple[float, ...]  #: (motor 2, motor 3), or one per joint, peak speeds (rad/s), signed
    peak_accels: tuple[float, ...]  #: (motor 2, motor 3), or one per joint, peak |acceleration| (rad/s^2)
    case: MotionCase
    thesis: bool
    run: object = field(repr=False)  #: the time scheme's outputs (:class:`_Run` or the reduced engine's run)
    model: object = field(repr=False)
    joint_motion: JointMotion = field(repr=False, default=None)  #: the motor command that was simulated
    scheme: str = "converged"  #: the time scheme: "converged" (default) or "newmark" (the thesis scheme)
    stiffening: bool = False  #: with the geometric stiffening of the rigid motion's axial forces
    engine: str = "full"  #: "full" (the finite-element model) or "reduced" (:mod:`taperarm.transient.reduced_engine`)
    #: "rayleigh" (the thesis's C u̇) or "strain-rate" (:mod:`taperarm.transient.strain_rate`)
    damping: str = "rayleigh"

    @property
    def t(self) -> np.ndarray:
        """Sample times (s)."""
        return self.run.t

    @property
    def signal(self) -> np.ndarray:
        """Sensor acceleration normal to the last link's final direction (m/s^2)."""
        return self.run.signal

    @property
    def history(self) -> NewmarkHistory:
        """The recorded DOFs' (u, u', u'') at ``t``, global axes."""
        return self.run.history

    @property
    def motion(self) -> RigidMotion:
        """The sampled rigid motion (absolute link angles) at ``t``."""
        return self.run.rigid

    @property
    def time_error_estimate(self) -> float | None:
        """Converged scheme and reduced engine: estimated |error| of rms_residual from the time step (m/s^2)."""
        return self.run.time_error_estimate

    @property
    def step(self) -> float | None:
        """The time step of the reported motion-phase samples (s)."""
        return self.run.step

    @property
    def sample_rate(self) -> float | None:
        """Converged scheme and reduced engine: the residual window's sampling rate (Hz)."""
        return self.run.sample_rate

    @property
    def reduction_error_estimate(self) -> float | None:
        """Reduced engine: estimated |error| of rms_residual against the full model (m/s^2; basis and step
        halving)."""
        return self.run.reduction_error_estimate

    @property
    def basis_size(self) -> int | None:
        """Reduced engine: the number of Ritz vectors."""
        return self.run.basis_size

    @property
    def tm(self) -> float:
        """Motion time (s): the joints are at rest from tm on."""
        return self.joint_motion.tm

    def _global(self, dof: int) -> np.ndarray:
        return self.history.u[:, self.history.column(dof)]

    @property
    def tip_deflection(self) -> np.ndarray:
        """Tip displacement normal to the last link's current direction (m)."""
        tu, tv, _ = self.model.layout.tip
        angle = self.motion.angles[-1]
        return to_link_axes(self._global(tu), self._global(tv), np.cos(angle), np.sin(angle))[1]

    @property
    def joint_torques(self) -> tuple[np.ndarray, ...]:
        """The joints' spring torques, joint 1 (the shoulder) first (N m): k_1 u_shoulder, and at every
        further joint i, k_i (its link's root rotation - the previous link's end rotation); for two links
        (shoulder, elbow) = (kmot2 u_shoulder, kmot3 (theta_A,link2 - theta_A,link1))."""
        lay, links = self.model.layout, self.model.system.links
        out = [links[0].joint_stiffness * self._global(lay.shoulder_rotation)]
        for i in range(2, lay.n_links + 1):
            out.append(links[i - 1].joint_stiffness * (self._global(lay.joint_rotation(i))
                                                       - self._global(lay.link_end(i - 1)[2])))
        return tuple(out)

    def summary(self) -> dict:
        first, last = self.window
        times = self.profile.as_dict() if self.profile is not None else {"tm": self.tm}
        return {
            "system": self.model.system.name, "model": self.model.model, "thesis": self.thesis,
            "case": self.case.name, "motion": self.joint_motion.name,
            "start_deg": list(self.case.start_deg), "move_deg": list(self.case.move_deg),
            "rms_residual": self.rms_residual, "f1_target_hz": self.f1_target_hz, "t1h": self.t1h,
            **times,
            **({"peak_speed_2": self.peak_speeds[0], "peak_speed_3": self.peak_speeds[1],
                "peak_accel_2": self.peak_accels[0], "peak_accel_3": self.peak_accels[1]}
               if len(self.peak_speeds) == 2 else
               {"peak_speeds": list(self.peak_speeds), "peak_accels": list(self.peak_accels)}),
            "residual_window_s": [float(self.t[first]), float(self.t[last])],
            "scheme": self.scheme, "time_error_estimate": self.time_error_estimate,
            "dt": self.step, "sample_rate_hz": self.sample_rate, "n_samples": int(self.t.size),
            "stiffening": self.stiffening, "engine": self.engine, "damping": self.damping,
            "reduction_error_estimate": self.reduction_error_estimate, "basis_size": self.basis_size,
        }


@functools.lru_cache(maxsize=32)
def _recorded_dofs(layout, sensor_distance: float, link2_length: float) -> np.ndarray:
    su, sv = residual.sensor_dofs(layout, sensor_distance, link2_length)
    point = residual.sensor_point(layout, sensor_distance, link2_length)
    tu, tv, _ = layout.tip
    joints = [layout.joint_rotation(i) for i in range(1, layout.n_links + 1)]
    joints += [layout.link_end(i)[2] for i in range(1, layout.n_links)]
    out = np.array(sorted({su, sv, tu, tv, *joints, *point.dofs}))
    out.flags.writeable = False
    return out


def recorded_dofs(model: ArmModel) -> np.ndarray:
    """The DOFs every run records: the sensor node and the sensor point's element, the tip (u, v), and both
    rotations at every joint (for two links the shoulder and both elbow rotations)."""
    s = model.system
    return _recorded_dofs(model.layout, s.sensor_distance, s.links[-1].length)


SCHEMES = ("converged", "newmark")

#: in the converged scheme, the modes with w h > QUASI_STATIC_CUT (h = dt/4 with the system file's dt; for sy1
#: above 25 kHz: the axial modes of short elements) enter the residual phase with their quasi-static state at
#: tm (:func:`taperarm.transient.free_vibration.quasi_static`).  The cut is a property of the model, not of the run's step,
#: so that a run with smaller steps treats the same modes the same way.  Measured: with the cut at w h = pi
#: (800 Hz) the quasi-static approximation itself moves FS k = 1 by 1.3e-6 relative; without a cut the
#: round-off of the stiffest modes, times w^2, moves the k = 2 cells by 1.5e-9 under a 1e-12 s shift of the
#: switching times; at 100 neither shows (1e-10).
QUASI_STATIC_CUT = 100.0


def quasi_static_cut(system) -> float:
    """The angular frequency (rad/s) above which a mode enters the residual phase quasi-statically:
    :data:`QUASI_STATIC_CUT` over dt/4 of the system file's dt."""
    return QUASI_STATIC_CUT / (system.dt / 4)


def check_n_link_options(name: str, n_links: int, scheme: str) -> None:
    """On an arm of N != 2 links the transient analysis is the converged scheme, of the full engine on either
    backend (the compiled link-axes step loop, or the dense global-axes reference) or of the reduced engine,
    with or without the geometric stiffening: a one-line error names any other choice (the newmark scheme is
    built for two links; nothing falls back silently)."""
    arm = f"{name}: on an arm of {n_links} links"
    if scheme != "converged":
        raise TaperarmError(f"{arm} the {scheme!r} time scheme is not built yet; use the converged scheme")


def check_scheme(scheme: str | None, thesis: bool, names: tuple[str, str] = ("--thesis", "--scheme converged")) -> str:
    """The time scheme of a run: ``scheme`` (None: the default, "converged"; with ``thesis`` always "newmark",
    the thesis's scheme, and an explicit "converged" is refused rather than ignored; ``names``: how the refusal
    calls the two settings)."""
    if scheme is not None and scheme not in SCHEMES:
        raise TaperarmError(f"unknown time scheme {scheme!r} (choose from {', '.join(SCHEMES)})")
    if thesis:
        if scheme == "converged":
            raise TaperarmError(f"{names[0]} runs the thesis's Newmark scheme; it cannot be combined with {names[1]}")
        return "newmark"
    return scheme or "converged"


def _check_run_options(backend: str, tres: float, scheme: str = "converged") -> None:
    if backend not in BACKENDS:
        raise TaperarmError(f"unknown backend {backend!r} (choose from {', '.join(BACKENDS)})")
    if scheme not in SCHEMES:
        raise TaperarmError(f"unknown time scheme {scheme!r} (choose from {', '.join(SCHEMES)})")
    check_positive("tres", tres)


def _sampled_peaks(motion: JointMotion, t: np.ndarray) -> tuple[tuple[float, float], tuple[float, float]]:
    """(signed peak speeds, peak |accelerations|) per joint of ``motion`` on the samples t <= tm."""
    _, w, a = motion.sample(t[t <= motion.tm])
    iw = np.argmax(np.abs(w), axis=1)
    speeds = tuple(float(w[j, iw[j]]) for j in range(w.shape[0]))
    accels = tuple(float(x) for x in np.max(np.abs(a), axis=1))
    return speeds, accels


def _trapezoid_peaks(profile: TrapezoidalProfile, move) -> tuple[tuple[float, float], tuple[float, float]]:
    """(w0 per joint, Eqs. 2.18-2.19; |w0| / min(tacc, tdec) per joint)."""
    speeds = tuple(profile.peak_speed(m) for m in move)
    return speeds, tuple(abs(w) / min(profile.tacc, profile.tdec) for w in speeds)


@dataclass(frozen=True, eq=False)
class _Run:
    """What a time scheme returns: samples, the sensor signal, the residual window and history."""

    t: np.ndarray
    signal: np.ndarray
    window: tuple[int, int]
    history: NewmarkHistory
    rigid: RigidMotion
    time_error_estimate: float | None = None
    step: float | None = None
    sample_rate: float | None = None
    reduction_error_estimate: None = None  #: the full engine has no reduction
    basis_size: None = None


def _run_converged(arm, motion: JointMotion, start, tres: float, backend: str, dofs: np.ndarray,
                   final_link2_angle: float, dt: float, sample_rate: float, progress=None,
                   stiffening: bool = False, strain_rate: bool = False) -> _Run:
    """The default scheme: the time-converged motion phase (:func:`taperarm.transient.converged.converged_motion`:
    three runs of :func:`taperarm.transient.converged.schedule`, the state at tm extrapolated from the middle and fine
    ones, the one from the coarse and middle ones giving the error estimate; repeated on the
    :func:`~taperarm.transient.converged.finer` steps when the estimate exceeds
    :data:`~taperarm.transient.converged.RELATIVE_TARGET` of the RMS), then the residual phase in closed form (:mod:`taperarm.transient.free_vibration`) sampled at
    ``sample_rate`` from tm on, the modes far beyond the finest step starting from their quasi-static state
    (:data:`QUASI_STATIC_CUT`); the sensor at its stated distance
    (:func:`taperarm.transient.residual.point_signal`)."""

    sysm = arm.system
    point = residual.sensor_point(arm.layout, sysm.sensor_distance, sysm.links[-1].length)
    cols = np.searchsorted(dofs, point.dofs)
    s = np.arange(floor_count(tres * sample_rate) + 1) / sample_rate
    omega_cut = quasi_static_cut(sysm)  # the system's step, not the run's: the same modes at every dt

    def residual_phase(plan=None, bar=progress):
        """(run, (U, V, A), the sensor signal at rest, its RMS, the check state's RMS)."""
        run = converged_motion(arm, motion, start, dt, dofs, backend, bar, stiffening, strain_rate, plan)
        phase = run.fine
        last = phase.t.size - 1
        basis = modal_basis(arm, tuple(float(q) for q in phase.rigid.joint_angles[:, last]))
        at_rest = np.full(s.size, phase.rigid.angles[-1][last])
        states = [quasi_static(basis, basis.modal_state(u, v), phase.f_end, phase.f_rate, omega_cut)
                  for u, v in ((run.u_end, run.v_end), (run.u_check, run.v_check))]
        (U, V, A), (_, _, A_check) = free_responses(basis, states, s, dofs)
        signal = residual.point_signal(point, A[:, cols], at_rest, final_link2_angle)
        check = residual.point_signal(point, A_check[:, cols], at_rest, final_link2_angle)
        rms, rms_check = (float(np.sqrt(np.mean(x * x))) for x in (signal, check))
        return run, (U, V, A), signal, rms, rms_check

    run, (U, V, A), signal_rest, rms, rms_check = residual_phase()
    fine = finer(run.schedule, dt)
    if fine is not None and abs(rms - rms_check) > RELATIVE_TARGET * rms:
        run, (U, V, A), signal_rest, rms, rms_check = residual_phase(fine, None)
    phase = run.fine
    last = phase.t.size - 1
    moving = slice(0, last)  # the motion phase's samples before tm; tm itself is the residual's first sample
    signal_moving = residual.point_signal(point, phase.history.a[moving][:, cols], phase.rigid.angles[-1][moving],
                                          final_link2_angle)
    t = np.concatenate([phase.t[moving], phase.t[last] + s])
    hist = NewmarkHistory(dofs, *(np.concatenate([getattr(phase.history, f)[moving], X])
                                  for f, X in (("u", U), ("v", V), ("a", A))))
    rigid = RigidMotion.concatenate([phase.rigid.at(moving), RigidMotion.at_rest(
        phase.t[last] + s, *(float(x) for x in phase.rigid.angles[:, last]))])
    return _Run(t, np.concatenate([signal_moving, signal_rest]), (last, t.size - 1), hist, rigid,
                abs(rms - rms_check), run.schedule.step, sample_rate)


def _run_newmark(arm, motion: JointMotion, start, tres: float, thesis: bool, backend: str, dofs: np.ndarray,
                 final_link2_angle: float, dt: float, gamma: float, stiffening: bool = False) -> _Run:
    """The thesis scheme: Newmark with the amplitude-decay factor ``gamma`` on the fixed grid t = i dt, the
    samples' pieces of the motion by step index (:func:`taperarm.transient.motions.grid_rigid_motion`), the sensor at
    the nearest node.  Default loads with the consistent initial acceleration and the window
    tm <= t <= tm + tres; ``thesis``: the listings' loads from rest and their window."""
    sysm = arm.system
    coeffs = NewmarkCoefficients(gamma, dt)
    nt = residual.round_half_away((motion.tm + tres) / dt) + 1
    rigid, nload = grid_rigid_motion(motion, start, dt, nt)
    moving = rigid.at(slice(0, nload))
    link_axes = False
    if thesis:

        f = appendix_loads(arm, moving)
        window = thesis_residual_indices(motion.tm, tres, dt)
        a_init = None
    else:

        f = link_axes_inertia_loads(arm, moving)
        window = residual.residual_indices(motion.tm, tres, dt)
        f0 = link_axes_to_global(arm.layout, f[:1], moving.theta2[:1], moving.link2_angle[:1])[0]
        a_init = scipy.linalg.solveh_banded(arm.mass(rigid.theta2[0], rigid.relative_angle[0], "banded"), f0)
        if backend == "fast":
            link_axes = True
        else:
            f = link_axes_to_global(arm.layout, f, moving.theta2, moving.link2_angle)
    angles = (rigid.theta2, rigid.relative_angle)
    if backend == "reference":
        extra = geometric.stiffness_of(arm, rigid) if stiffening else None
        hist = integrate_reference(arm, angles, f, coeffs, a_init, dofs, extra_stiffness=extra)
    else:

        kg = geometric.step_stiffening(arm, newmark_fast.mass_plan(arm).pos, rigid) if stiffening else None
        hist = integrate_fast(arm, angles, f, coeffs, a_init, dofs, link_axes_loads=link_axes, stiffening=kg)
    su, sv = residual.sensor_dofs(arm.layout, sysm.sensor_distance, sysm.link2.length)
    sig = residual.sensor_signal(hist.a[:, hist.column(su)], hist.a[:, hist.column(sv)], final_link2_angle)
    return _Run(rigid.t, sig, window, hist, rigid, step=dt)


def simulate_motion(arm: ArmModel, motion: JointMotion, start: tuple[float, float], tres: float = 5.0,
                    thesis: bool = False, backend: str = "fast", full_history: bool = False,
                    f1: float | None = None, dt: float | None = None, gamma: float | None = None,
                    case: MotionCase | None = None, profile: TrapezoidalProfile | None = None,
                    scheme: str | None = None, sample_rate: float | None = None,
                    progress: Progress | None = None, stiffening: bool | None = None,
                    engine: str = "full", damping: str = "rayleigh") -> TransientResult:
    """Simulate the joint motion ``motion`` from the pose ``start`` = (theta2, theta3 relative; rad) with the
    model ``arm`` and measure the residual vibration after its stop (see the module docstring).

    ``scheme="converged"`` (the default, None, without ``thesis``; :func:`check_scheme`): the answer of the continuous problem — the motion
    phase with steps landing on every switching instant, Richardson-extrapolated (steps of at most dt and
    dt/2, the estimate from a third run: :func:`taperarm.transient.converged.schedule`; ``dt`` defaults to the
    system's), the residual phase in closed form sampled at
    ``sample_rate`` (default 1/dt of the system) from tm on, the sensor at its stated distance;
    ``time_error_estimate`` is reported.  ``scheme="newmark"`` (always with ``thesis``): the thesis scheme,
    Newmark (``gamma``, default the system's) on t = i dt, the sensor at the nearest node.

    ``f1`` (reported as ``f1_target_hz``/``t1h``) defaults to :func:`target_f1` at the final pose;
    ``case`` labels the run (default: built from ``start`` and the motion's rotation at tm; with ``thesis`` it
    also gives the final direction of link 2 for the sensor projection, otherwise the motion's end does); ``profile`` is the trapezoid ``motion`` samples,
    if it is one (then the peak speeds are its w0); ``progress`` (a :class:`taperarm.core.progress.Progress`)
    advances after each step size of the converged scheme.

    ``stiffening`` (default None: on, except with ``thesis``, whose formulation has none; ``False``: the
    thesis formulation's physics without ``thesis``; ``True`` with ``thesis`` is an error; either backend and
    scheme) adds to K(θ) the geometric stiffness of the axial forces the rigid motion induces at each step
    time (:mod:`taperarm.transient.stiffening`, :mod:`taperarm.model.geometric`).

    ``engine="reduced"`` runs the move on the Ritz-reduced arm (:mod:`taperarm.transient.reduced_engine`: the
    converged scheme's time treatment, its own step; not with ``thesis``, the newmark scheme, ``dt`` or
    ``gamma``) and reports ``reduction_error_estimate``; ``"full"`` (default) the finite-element model.

    ``damping``: ``"rayleigh"`` (default) the thesis's damping force C u̇; ``"strain-rate"`` its
    frame-indifferent form, βK acting on the strain rate (:mod:`taperarm.transient.strain_rate`; the full
    converged scheme, either backend, and the reduced engine; not with ``thesis``)."""
    if not isinstance(arm, ArmModel) or not isinstance(motion, JointMotion):
        raise TaperarmError(f"simulate_motion takes an ArmModel and a JointMotion, got {type(arm).__name__} and "
                            f"{type(motion).__name__}")
    check_engine(engine, thesis, backend)
    scheme = check_scheme(scheme, thesis)
    if engine == "reduced":
        for given, what in ((scheme != "converged", f"the {scheme!r} scheme"), (dt is not None, "dt"),
                            (gamma is not None, "gamma")):
            if given:
                raise TaperarmError(f"{what} belongs to the full engine; the reduced engine has the converged "
                                    f"scheme's time treatment with its own step")
    _check_run_options(backend, tres, scheme)
    n_links = arm.layout.n_links
    if n_links != 2:
        check_n_link_options(arm.system.name, n_links, scheme)
    stiffening = geometric.check_options(stiffening, thesis, backend)
    strain_rate = check_damping(damping, thesis, scheme)
    sysm = arm.system
    try:
        start = tuple(float(x) for x in start)
    except (TypeError, ValueError):
        raise TaperarmError(f"start pose must be {n_links} joint angles (rad), got {start!r}") from None
    if sample_rate is not None and scheme == "newmark":
        raise TaperarmError("sample_rate belongs to the converged scheme (the newmark scheme samples every dt)")
    if n_links == 2 and (len(start) != 2 or not all(np.isfinite(start))):
        raise TaperarmError(f"start pose must be two finite angles (theta2, theta3) in rad, got {start!r}")
    if len(start) != n_links or not all(np.isfinite(start)) or motion.joints != n_links:
        raise TaperarmError(f"start pose and motion must have {n_links} finite joint angles (rad), got the pose "
                            f"{start!r} and a motion of {motion.joints} joints")
    if case is None:
        move = motion.final_rotation
        case = MotionCase(motion.name, tuple(float(x) for x in np.rad2deg(start)),
                          tuple(float(x) for x in np.rad2deg(move)))
    check_angles("start pose (deg)", np.rad2deg(start))  # the caps of the command line, in radians here
    check_angles("the motion's joint rotations (deg)", np.rad2deg(motion.final_rotation))
    f1 = target_f1(arm, case, thesis) if f1 is None else check_positive("f1", f1)
    dt = check_positive("dt", sysm.dt if dt is None else dt)
    for key, value in (("dt", dt), ("gamma", gamma)):  # an override within the system file's range of it
        if value is not None:
            check_parameter("the run's override", "newmark", key, value, key)
    check_transient_size(motion.tm, tres, dt, arm.n_dofs)  # before any allocation, as at the command line
    check_residual_window(tres, 0.5 / float(f1))
    check_link_rates(float(f1), motion.peak_link_speeds(), "the move's peak link speeds")
    if scheme == "newmark":  # a fixed step must resolve the first mode (the converged scheme estimates its error)
        check_time_step(dt, 0.5 / float(f1), profile, scheme)
    dofs = np.arange(arm.n_dofs) if full_history else recorded_dofs(arm)
    if thesis:  # the listings project on the final direction of the case's typed angles
        final_link2_angle = case.target[0] + case.target[1]
    else:  # the direction the motion really ends in (a sampled profile's integral, not its pose column)
        final_link2_angle = 0.0  # the last link's absolute angle: every joint's start and rotation, in this order
        for x in (*start, *motion.final_rotation):
            final_link2_angle += x
    if engine == "reduced":
        rate = check_sample_rate(sample_rate, 1.0 / sysm.dt, tres, f1, arm.n_dofs)
        run = run_reduced(arm, motion, start, tres, dofs, final_link2_angle, rate, stiffening,
                          strain_rate=strain_rate)
        rms = run.rms
    else:
        if scheme == "converged":
            if gamma is not None:
                raise TaperarmError("gamma (numerical damping) belongs to the newmark scheme; the converged scheme "
                                    "has none")
            rate = check_sample_rate(sample_rate, 1.0 / sysm.dt, tres, f1, arm.n_dofs)
            run = _run_converged(arm, motion, start, tres, backend, dofs, final_link2_angle, dt, rate, progress,
                                 stiffening, strain_rate)
        else:
            run = _run_newmark(arm, motion, start, tres, thesis, backend, dofs, final_link2_angle, dt,
                               sysm.newmark_gamma if gamma is None else float(gamma), stiffening)
        rms = residual.residual_rms(run.signal, run.window)
    check_finite("the residual RMS", rms)  # a number that is not one is an error, never returned
    speeds, accels = _trapezoid_peaks(profile, case.move) if profile is not None else _sampled_peaks(motion, run.t)
    return TransientResult(rms, run.window, float(f1), 0.5 / float(f1), profile, speeds, accels, case, bool(thesis),
                           run, arm, motion, scheme=scheme, stiffening=stiffening, engine=engine, damping=damping)


def simulate(system, model: str | None = None, case: str | None = "FF", k: float | None = None,
             thesis: bool = False, tm: float | None = None, tres: float = 5.0, start=None, move=None, profile: TrapezoidalProfile | None = None,
             triangular: bool = False, f1: float | None = None, dt: float | None = None,
             gamma: float | None = None, elements=None, backend: str = "fast", full_history: bool = False,
             arm: ArmModel | None = None, scheme: str | None = None, sample_rate: float | None = None,
             progress: Progress | None = None, stiffening: bool | None = None,
             engine: str = "full", damping: str = "rayleigh") -> TransientResult:
    """Simulate one trapezoidal move and measure its residual vibration (see the module docstring).

    The profile follows the deceleration-time rule (§2.8: tcon = T1h, tdec = k T1h, T1h = 0.5/f1 at the
    target pose, :func:`target_f1`; ``k`` default :data:`DEFAULT_K`, ``tm`` default :data:`DEFAULT_TM` s);
    ``profile`` overrides it (explicit times; then ``tm`` is the profile's, and a ``k`` or ``tm`` given must agree
    with it); ``f1`` overrides the target-pose frequency; ``arm`` passes a prebuilt
    :class:`~taperarm.model.arm.ArmModel`, which must be the ``model`` (default: the arm's; "stepped" when built
    here), ``thesis`` and ``elements`` asked for (:func:`check_prebuilt`); ``stiffening``, ``engine``, ``damping``: see :func:`simulate_motion`.
    The run itself is :func:`simulate_motion`."""

    check_engine(engine, thesis, backend)
    resolved = check_scheme(scheme, thesis)
    _check_run_options(backend, tres, resolved)
    geometric.check_options(stiffening, thesis, backend)
    check_damping(damping, thesis, resolved)
    if arm is None:
        arm = build_model(system, model=model or "stepped", thesis=thesis, elements=elements)
    else:
        check_prebuilt(arm, model, thesis, elements)
    n_links = arm.layout.n_links
    if n_links != 2:
        check_n_link_options(arm.system.name, n_links, resolved)
    mcase = make_case(case, start, move, n_links)
    if f1 is None:
        f1 = target_f1(arm, mcase, thesis)
    profile = trapezoid_profile(profile, tm, f1, k, triangular)
    motion = trapezoid_motion(profile, mcase.move)
    return simulate_motion(arm, motion, mcase.start, tres, thesis, backend, full_history, f1=f1, dt=dt,
                           gamma=gamma, case=mcase, profile=profile, scheme=scheme, sample_rate=sample_rate,
                           progress=progress, stiffening=stiffening, engine=engine, damping=damping)


def trapezoid_profile(profile, tm, f1: float, k, triangular) -> TrapezoidalProfile:
    """The trapezoid of :func:`simulate`: the deceleration-time rule's (``tm``, ``k``, ``triangular``, T1h of
    ``f1``; None: :data:`DEFAULT_TM`, :data:`DEFAULT_K`), or the explicit ``profile``, against which the rule's
    options given are checked, not ignored: a ``k`` given must be the profile's (tdec = k T1h, within 1e-4: the
    thesis's typed f1 has five digits), ``triangular`` needs tcon = 0, and a ``tm`` given must be the profile's
    tacc + tcon + tdec.  ``k`` is a number > 0 either way."""
    if k is not None and not is_real_number(k):
        raise TaperarmError(f"deceleration multiple k must be a number > 0, got {k!r}")
    if profile is None:
        return deceleration_time_profile(DEFAULT_TM if tm is None else tm, f1, DEFAULT_K if k is None else k,
                                         triangular=triangular)
    if not isinstance(profile, TrapezoidalProfile):
        raise TaperarmError(f"profile must be a TrapezoidalProfile (explicit tacc, tcon, tdec), got "
                            f"{type(profile).__name__}: a joint motion or a saved profile runs with simulate_motion")
    check_flag("triangular", triangular)
    if k is not None:
        k = check_positive("k", k)
    if k is not None and not abs(profile.tdec - k * half_period(f1)) <= 1e-4 * profile.tdec:
        raise TaperarmError(f"k = {k:g} gives tdec = k T1h = {k * half_period(f1):.6g} s (T1h = {half_period(f1):.6g} "
                            f"s), not the explicit profile's tdec = {profile.tdec:.6g} s: the profile gives the "
                            "trapezoid itself")
    if triangular and profile.tcon != 0:
        raise TaperarmError(f"triangular has tcon = 0, not the explicit profile's tcon = {profile.tcon:.6g} s: the "
                            "profile gives the trapezoid itself")
    if tm is not None and (not is_real_number(tm) or not abs(tm - profile.tm) <= 1e-12):
        raise TaperarmError(f"tm = {tm!r} is not the explicit profile's motion time tacc + tcon + tdec = "
                            f"{profile.tm:.6g} s")
    return profile


def check_prebuilt(arm: ArmModel, model: str, thesis: bool, elements) -> None:
    """Refuse a prebuilt ``arm`` that is not the model asked for (``model``, ``thesis``, ``elements``): its numbers
    would be reported under the names asked for."""
    asked = None if elements is None else parse_element_counts(elements, arm.layout.n_links)
    for what, has, want in (("model", arm.model, model), ("thesis", bool(arm.thesis), bool(thesis)),
                            ("elements", tuple(arm.layout.counts), asked)):
        if want is not None and has != want:
            raise TaperarmError(f"the prebuilt arm has {what} = {has!r}, but {what} = {want!r} was asked for: "
                                "pass the arm built so, or leave it out")


def residual_results(system, model: str = "stepped", thesis: bool = False, tm: float = 3.0, tres: float = 5.0,
                     ks=(1, 2, 3, 4), cases=CASE_NAMES, backend: str = "fast", elements=None,
                     progress: Progress | None = None, arm: ArmModel | None = None,
                     **kw) -> dict:
    """Table 5.10-style grid of runs: {case: [TransientResult for k in ks]} (one model built, shared by all; ``arm``
    passes a prebuilt one); ``progress`` (a :class:`taperarm.core.progress.Progress`) advances after each run; ``kw``
    go to :func:`simulate` (e.g. ``stiffening=False``, ``engine="reduced"``, ``damping="strain-rate"``; by default
    the runs have the geometric stiffening, except with ``thesis``)."""

    for key in ("case", "start", "move"):
        if key in kw:
            raise TaperarmError(f"residual_table runs the cases {', '.join(cases)} themselves; {key} cannot be given")
    arm = arm if arm is not None else build_model(system, model=model, thesis=thesis, elements=elements)
    out = {}
    for name in cases:
        c = load_case(name)
        f1 = target_f1(arm, c, thesis)
        out[name] = []
        for k in ks:
            out[name].append(simulate(arm.system, model, name, k, thesis, tm, tres, f1=f1, backend=backend, arm=arm,
                                      **kw))
            if progress is not None:
                progress.advance(f"{name} k = {k:g}")
    return out


def residual_table(system, model: str = "stepped", thesis: bool = False, tm: float = 3.0, tres: float = 5.0,
                   ks=(1, 2, 3, 4), cases=CASE_NAMES, backend: str = "fast", elements=None, **kw) -> dict:
    """Table 5.10-style grid: {case: [rms for k in ks]} (see :func:`residual_results`)."""
    runs = residual_results(system, model, thesis, tm, tres, ks, cases, backend, elements, **kw)
    return {name: [r.rms_residual for r in row] for name, row in runs.items()}
