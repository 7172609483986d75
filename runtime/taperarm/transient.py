"""Transient analysis of a move (thesis §2.5-2.9, §5): residual vibration after a trapezoidal move.

::

    from taperarm.transient import simulate, residual_table
    r = simulate("sy1", model="exact", case="FF", k=2, thesis=True)      # tm = 3 s, tres = 5 s
    r.rms_residual, r.f1_target_hz, r.t1h, r.profile, r.peak_speeds, r.signal, r.t
    residual_table("sy1", model="stepped")        # {"FF": [rms k=1..4], "FS": ..., "FR": ..., "SR": ...}

Steps: f1 at the target pose (modal analysis; ``--thesis``: the value typed in the listing), the
deceleration-time rule (:func:`taperarm.profiles.deceleration_time_profile`), the rigid motion
(:mod:`taperarm.kinematics`), the inertia loads (:mod:`taperarm.loads`; ``--thesis``:
:func:`taperarm.thesis.appendix_loads`), Newmark with M, C, K at the current pose
(:mod:`taperarm.newmark`, fast compiled path by default, ``backend="reference"`` for the dense oracle), and
the sensor signal with its RMS (:mod:`taperarm.residual`).

Default vs ``thesis``: besides the model quirks (:mod:`taperarm.thesis`), the default mode starts from the
consistent initial acceleration ``M^-1 f(0)`` and uses the window tm <= t <= tm + tres; the thesis mode
starts from rest with zero acceleration and uses the listings' window (one sample earlier).
"""
from __future__ import annotations

import functools
import tomllib
from dataclasses import dataclass, field
from importlib import resources

import numpy as np
import scipy.linalg

from . import residual
from .errors import TaperarmError
from .kinematics import RigidMotion, rigid_motion
from .newmark import NewmarkCoefficients, NewmarkHistory, integrate_reference
from .profiles import TrapezoidalProfile, deceleration_time_profile

BACKENDS = ("fast", "reference")
CASE_NAMES = ("FF", "FS", "FR", "SR")


@dataclass(frozen=True)
class MotionCase:
    """A move: start pose and motor rotations, degrees (pose = [theta2, theta3 relative])."""

    name: str
    start_deg: tuple[float, float]
    move_deg: tuple[float, float]

    @property
    def target_deg(self) -> tuple[float, float]:
        return (self.start_deg[0] + self.move_deg[0], self.start_deg[1] + self.move_deg[1])

    @property
    def start(self) -> tuple[float, float]:
        return tuple(np.deg2rad(self.start_deg))

    @property
    def move(self) -> tuple[float, float]:
        return tuple(np.deg2rad(self.move_deg))

    @property
    def target(self) -> tuple[float, float]:
        return tuple(np.deg2rad(self.target_deg))


@functools.lru_cache(maxsize=1)
def _case_file() -> dict:
    return tomllib.loads(resources.files("taperarm").joinpath("cases.toml").read_text())


def poses() -> dict[str, tuple[float, float]]:
    """Named poses of the thesis, degrees."""
    return {k: tuple(v) for k, v in _case_file()["poses"].items()}


def load_case(name: str) -> MotionCase:
    """A thesis case (FF, FS, FR, SR) from ``cases.toml``."""
    cases = _case_file()["cases"]
    if name not in cases:
        raise TaperarmError(f"unknown case {name!r} (choose from {', '.join(cases)})")
    c = cases[name]
    return MotionCase(name, tuple(c["start"]), tuple(c["move"]))


def pose_name(pose_deg: tuple[float, float]) -> str | None:
    """The named pose with the same relative angle theta3 (f1 depends only on it), or None."""
    for name, (_, th3) in poses().items():
        if np.isclose((pose_deg[1] - th3 + 180.0) % 360.0 - 180.0, 0.0, atol=1e-9):
            return name
    return None


def _parse_pair(text, what: str) -> tuple[float, float]:
    if isinstance(text, str):
        try:
            vals = tuple(float(x) for x in text.split(","))
        except ValueError:
            raise TaperarmError(f"{what} must be two numbers 'a,b' in degrees, got {text!r}") from None
    else:
        vals = tuple(float(x) for x in text)
    if len(vals) != 2 or not all(np.isfinite(vals)):
        raise TaperarmError(f"{what} must be two finite numbers (degrees), got {text!r}")
    return vals


def make_case(case: str | None = None, start=None, move=None) -> MotionCase:
    """A named case, or a custom move from ``start``/``move`` (degrees, pairs or 'a,b' strings)."""
    if case is not None and (start is None and move is None):
        return load_case(case)
    base = load_case(case) if case is not None else None
    s = _parse_pair(start, "start pose") if start is not None else (base.start_deg if base else (0.0, 0.0))
    if move is None:
        if base is None:
            raise TaperarmError("a custom move needs --move (degrees, 'phi2,phi3')")
        m = base.move_deg
    else:
        m = _parse_pair(move, "move")
    return MotionCase(case or "custom", s, m)


def first_natural_frequency(model, theta2: float, theta3: float) -> float:
    """f1 (Hz) of ``model`` at the pose (theta3 relative), from the modal analysis."""
    from . import modal

    return float(modal.first_natural_frequency(model, theta2, theta3))


@dataclass(frozen=True, eq=False)
class TransientResult:
    t: np.ndarray  #: sample times (s)
    signal: np.ndarray  #: sensor acceleration normal to link 2's final direction (m/s^2)
    rms_residual: float  #: RMS of ``signal`` over ``window`` (m/s^2)
    window: tuple[int, int]  #: first and last sample index of the residual window
    f1_target_hz: float
    t1h: float
    profile: TrapezoidalProfile
    peak_speeds: tuple[float, float]  #: (motor 2, motor 3) peak speeds (rad/s)
    case: MotionCase
    thesis: bool
    history: NewmarkHistory = field(repr=False)
    motion: RigidMotion = field(repr=False)
    model: object = field(repr=False)

    def _global(self, dof: int) -> np.ndarray:
        return self.history.u[:, self.history.column(dof)]

    @property
    def tip_deflection(self) -> np.ndarray:
        """Tip displacement normal to link 2's current direction (m)."""
        tu, tv, _ = self.model.layout.tip
        th = self.motion.theta3
        return -np.sin(th) * self._global(tu) + np.cos(th) * self._global(tv)

    @property
    def joint_torques(self) -> tuple[np.ndarray, np.ndarray]:
        """(shoulder, elbow) spring torques: kmot2 u_shoulder, kmot3 (theta_A,link2 - theta_A,link1) (N m)."""
        lay, s = self.model.layout, self.model.system
        shoulder = s.kmot2 * self._global(lay.shoulder_rotation)
        elbow = s.kmot3 * (self._global(lay.elbow_rotation_link2) - self._global(lay.elbow_rotation_link1))
        return shoulder, elbow

    def summary(self) -> dict:
        first, last = self.window
        return {
            "system": self.model.system.name, "model": self.model.model, "thesis": self.thesis,
            "case": self.case.name, "start_deg": list(self.case.start_deg), "move_deg": list(self.case.move_deg),
            "rms_residual": self.rms_residual, "f1_target_hz": self.f1_target_hz, "t1h": self.t1h,
            **self.profile.as_dict(),
            "peak_speed_2": self.peak_speeds[0], "peak_speed_3": self.peak_speeds[1],
            "residual_window_s": [float(self.t[first]), float(self.t[last])],
            "dt": float(self.t[1] - self.t[0]), "n_steps": int(self.t.size - 1),
        }


def recorded_dofs(model) -> np.ndarray:
    """The DOFs every run records: sensor and tip (u, v), shoulder and both elbow rotations."""
    lay, s = model.layout, model.system
    su, sv = residual.sensor_dofs(lay, s.sensor_distance, s.link2.length)
    tu, tv, _ = lay.tip
    return np.array(sorted({su, sv, tu, tv, lay.shoulder_rotation, lay.elbow_rotation_link1,
                            lay.elbow_rotation_link2}))


def simulate(system, model: str = "stepped", case: str | None = "FF", k: float = 1.0, thesis: bool = False,
             tm: float = 3.0, tres: float = 5.0, start=None, move=None, profile: TrapezoidalProfile | None = None,
             triangular: bool = False, f1: float | None = None, dt: float | None = None,
             gamma: float | None = None, elements=None, backend: str = "fast", full_history: bool = False,
             arm=None) -> TransientResult:
    """Simulate one move and measure its residual vibration (see the module docstring).

    ``profile`` overrides the deceleration-time rule (explicit times; then ``tm`` is the profile's);
    ``f1`` overrides the target-pose frequency; ``arm`` passes a prebuilt :class:`~taperarm.model.ArmModel`.
    """
    from .model import build_model

    if backend not in BACKENDS:
        raise TaperarmError(f"unknown backend {backend!r} (choose from {', '.join(BACKENDS)})")
    if not (np.isfinite(tres) and tres > 0):
        raise TaperarmError(f"residual window tres must be > 0 s, got {tres!r}")
    arm = arm if arm is not None else build_model(system, model=model, thesis=thesis, elements=elements)
    mcase = make_case(case, start, move)
    target = mcase.target
    if f1 is None and thesis and pose_name(mcase.target_deg) is not None:
        from .thesis import typed_f1

        f1 = typed_f1(arm.model, pose_name(mcase.target_deg), arm.system.name)
    if f1 is None:
        f1 = first_natural_frequency(arm, *target)
    if profile is None:
        profile = deceleration_time_profile(tm, f1, k, triangular=triangular)
    tm = profile.tm
    dt = arm.system.dt if dt is None else float(dt)
    coeffs = NewmarkCoefficients(arm.system.newmark_gamma if gamma is None else float(gamma), dt)
    nt = residual.round_half_away((tm + tres) / dt) + 1
    t = np.arange(nt) * dt
    motion = rigid_motion(profile, mcase.start, mcase.move, t)
    nload = int(np.count_nonzero(t < tm))  # at rest from tm on: no inertia load
    moving = motion.at(slice(0, nload))
    link_axes = False
    if thesis:
        from .thesis import appendix_loads, thesis_residual_indices

        f = appendix_loads(arm, moving)
        window = thesis_residual_indices(tm, tres, dt)
        a_init = None
    else:
        from .loads import link_axes_inertia_loads, link_axes_to_global

        f = link_axes_inertia_loads(arm, moving)
        window = residual.residual_indices(tm, tres, dt)
        f0 = link_axes_to_global(arm, f[:1], moving.theta2[:1], moving.theta3[:1])[0]
        a_init = scipy.linalg.solveh_banded(arm.mass(motion.theta2[0], motion.relative_angle[0], "banded"), f0)
        if backend == "fast":
            link_axes = True
        else:
            f = link_axes_to_global(arm, f, moving.theta2, moving.theta3)
    dofs = np.arange(arm.n_dofs) if full_history else recorded_dofs(arm)
    angles = (motion.theta2, motion.relative_angle)
    if backend == "reference":
        hist = integrate_reference(arm, angles, f, coeffs, a_init, dofs)
    else:
        from .newmark_fast import integrate_fast

        hist = integrate_fast(arm, angles, f, coeffs, a_init, dofs, link_axes_loads=link_axes)
    su, sv = residual.sensor_dofs(arm.layout, arm.system.sensor_distance, arm.system.link2.length)
    theta3_final = target[0] + target[1]
    sig = residual.sensor_signal(hist.a[:, hist.column(su)], hist.a[:, hist.column(sv)], theta3_final)
    rms = residual.residual_rms(sig, window)
    speeds = (profile.peak_speed(mcase.move[0]), profile.peak_speed(mcase.move[1]))
    return TransientResult(t, sig, rms, window, float(f1), 0.5 / float(f1), profile, speeds, mcase,
                           bool(thesis), hist, motion, arm)


def residual_table(system, model: str = "stepped", thesis: bool = False, tm: float = 3.0, tres: float = 5.0,
                   ks=(1, 2, 3, 4), cases=CASE_NAMES, backend: str = "fast", elements=None, **kw) -> dict:
    """Table 5.10-style grid: {case: [rms for k in ks]} (one model built, shared by all runs)."""
    from .model import build_model

    arm = build_model(system, model=model, thesis=thesis, elements=elements)
    f1_cache: dict = {}
    out = {}
    for name in cases:
        c = load_case(name)
        row = []
        for k in ks:
            key = c.target_deg[1]
            f1 = None
            if thesis and pose_name(c.target_deg) is not None:
                from .thesis import typed_f1

                f1 = typed_f1(arm.model, pose_name(c.target_deg), arm.system.name)
            if f1 is None:
                if key not in f1_cache:
                    f1_cache[key] = first_natural_frequency(arm, *c.target)
                f1 = f1_cache[key]
            r = simulate(arm.system, model, name, k, thesis, tm, tres, f1=f1, backend=backend, arm=arm, **kw)
            row.append(r.rms_residual)
        out[name] = row
    return out
