"""An independent, geometrically nonlinear reference model of taperarm's two-link arm, in Exudyn.

What it is (docs: validation/README.md)
---------------------------------------
The same physical arm as taperarm's model (thesis Fig. 2.3; ``taperarm.model.dofs``, ``taperarm.model.assembly``),
but built from Exudyn's *geometrically exact* planar beams (``ObjectBeamGeometricallyExact2D``, Simo–Reissner:
large rotations, axial–bending coupling, centrifugal and Coriolis effects, geometric stiffening all included by
the formulation, none added by hand):

* **links**: each link a chain of 2-node beams, each element uniform with the section at its mid-length
  (A = h w, I = h w^3/12, the linear height law of ``taperarm.model.system.Link``); E A, E I, rho A, rho I from the
  system.  The shear stiffness is ``shear_factor * E A`` (default 10: taperarm is Euler–Bernoulli, the limit
  GA -> infinity; the 1-point reduced integration of the element keeps it free of shear locking).
  Link 2 has a node exactly at the sensor (``sensor_distance`` inboard of the tip), so the sensor is a node;
* **flexible joints**: the motor angles are prescribed (rigid motor rotors).  Joint 2: link 1's root node is
  pinned to ground (its x, y fixed by coordinate constraints) and its rotation q is tied to the motor by the
  rotational spring-damper ``kmot2 (q - phi2(t)) + beta kmot2 (q' - omega2(t))``.  Joint 3: link 2's root node
  shares the position of link 1's end node (two coordinate constraints, a revolute joint) and the relative
  rotation q_{2,root} - q_{1,end} is tied to the elbow motor angle (relative, as taperarm's theta3) by
  ``kmot3 (dq - phi3(t)) + beta kmot3 (dq' - omega3(t))``;
* **point masses**: the elbow motor m2 / ig2 as a rigid body on link 1's end node (so ig2 turns with link 1's
  end rotation, and m2 moves with the shared elbow point — taperarm: m2 on the elbow (u, v), ig2 on link 1's
  elbow rotation), the payload m3 / ig3 on the tip node;
* **damping**: taperarm's C = alpha M + beta K with K including the joint springs.  beta K is the strain-rate
  damping of the beams (axial beta E A, shear beta G A, bending beta E I: the frame-indifferent form of beta K)
  and beta kmot on the joint springs (on the elastic rates: the prescribed motor speed is subtracted, as
  taperarm's C acts on the elastic DOFs).  alpha M (zero for every packaged system) is not available in this
  form and is refused if nonzero;
* no gravity (taperarm has none: the arm is horizontal);
* **sensor**: the sensor node's absolute acceleration projected on the normal to link 2's *final* rigid
  direction (theta2 + theta3 at the end of the move) — taperarm's definition
  (``taperarm.transient.residual.point_signal``): after tm the rigid motion is at rest, so taperarm's elastic
  acceleration is the absolute one.  ``signal_tangent`` also gives the projection on the normal of the link's
  *current* tangent at the sensor node (the difference is reported in validation/README.md);
* **time integration**: Exudyn's implicit generalized-alpha (fixed step ``dt``; ``spectral_radius``, default 1:
  no numerical damping), sampled at ``sample_rate`` (default taperarm's 400 Hz) on [tm, tm + tres].

The motion: any joint motion as knots with piecewise-constant joint accelerations (speeds linear between the
knots, angles their exact integral) — the trapezoid exactly (its phase boundaries are the knots), a sampled or
optimised profile as taperarm replays it (``taperarm.transient.motions.sampled_motion``).

Entry points::

    arm = build(load_system("sy1"), elements_per_link=(32, 40), start=(0.0, 0.0))
    frequencies(arm)                                         # Hz, linearised at rest
    r = simulate(load_system("sy1"), start, move, tm=3.0, k=1, tres=5.0)   # trapezoid, taperarm's rule
    r = simulate_profile(system, t, phi, omega, start)       # any sampled motion (rad, rad/s; phi from 0)
    r = simulate_joint_motion(system, joint_motion, start)   # any taperarm JointMotion (sampled finely)
    r.rms, r.t, r.signal
"""
from __future__ import annotations

import bisect
import math
import os
import time
from dataclasses import dataclass, field

import numpy as np

import exudyn as exu
from exudyn.itemInterface import (
    MarkerNodeCoordinate, NodePointGround, NodeRigidBody2D, ObjectBeamGeometricallyExact2D,
    ObjectConnectorCoordinate, ObjectConnectorCoordinateSpringDamper, ObjectRigidBody2D, SensorNode,
)

DEFAULT_ELEMENTS = (32, 40)  #: (link 1, link 2) elements: the base of the README's Richardson extrapolation
DEFAULT_DT = 6.25e-4  #: s, the base step of the README's extrapolation (second order; FF k = 2 within 6e-4)
DEFAULT_SHEAR_FACTOR = 10.0  #: GA = shear_factor * EA (the Euler-Bernoulli limit within 1e-6 in f1; README)


# ------------------------------------------------------------------------------------------------ the motion
@dataclass(frozen=True)
class PiecewiseMotion:
    """Joint rotations from the start pose (joint 2 absolute, joint 3 relative; for an N-link arm joint 1
    absolute, the others relative), piecewise-constant acceleration between ``knots``: ``phi`` and ``omega``
    (joints, K+1) at the knots; at rest after the last."""

    knots: np.ndarray
    phi: np.ndarray
    omega: np.ndarray

    @property
    def tm(self) -> float:
        return float(self.knots[-1])

    @property
    def final(self) -> np.ndarray:
        return self.phi[:, -1]

    def __post_init__(self):
        t = np.asarray(self.knots, float)
        if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0) or abs(t[0]) > 1e-12:
            raise ValueError("knots must start at 0 and increase strictly")
        object.__setattr__(self, "_t", [float(x) for x in t])
        object.__setattr__(self, "_alpha", np.diff(self.omega, axis=1) / np.diff(t))
        object.__setattr__(self, "_p", [tuple(float(x) for x in col) for col in
                                        np.vstack([self.phi, self.omega, np.pad(self._alpha, ((0, 0), (0, 1)))]).T])

    @classmethod
    def from_samples(cls, t, phi, omega) -> "PiecewiseMotion":
        """Speeds linear between the samples, angles their exact integral from phi[:, 0] (taperarm's
        ``sampled_motion``)."""
        t = np.asarray(t, float)
        omega = np.asarray(omega, float)
        phi0 = np.asarray(phi, float)[:, :1]
        steps = np.cumsum(0.5 * np.diff(t) * (omega[:, 1:] + omega[:, :-1]), axis=1)
        return cls(t, phi0 + np.concatenate([np.zeros((omega.shape[0], 1)), steps], axis=1), omega)

    @classmethod
    def trapezoid(cls, tacc: float, tcon: float, tdec: float, move) -> "PiecewiseMotion":
        """Every joint on one trapezoidal speed profile (thesis Table 2.2): w0 = move / (tacc/2 + tcon + tdec/2)."""
        move = np.asarray(move, float)
        w0 = move / (0.5 * tacc + tcon + 0.5 * tdec)
        t = np.array([0.0, tacc, tacc + tcon, tacc + tcon + tdec])
        rest = np.zeros(move.size)
        omega = np.stack([rest, w0, w0, rest], axis=1)
        return cls.from_samples(t, np.zeros((move.size, 4)), omega)

    def __call__(self, t: float) -> tuple[float, float, float, float]:
        """(phi2, phi3, omega2, omega3) at the time t (scalar, fast: the spring user functions call it)."""
        tk = self._t
        if t >= tk[-1]:
            p = self._p[-1]
            return p[0], p[1], 0.0, 0.0
        if t <= 0.0:
            return 0.0, 0.0, 0.0, 0.0
        k = bisect.bisect_right(tk, t) - 1
        p2, p3, w2, w3, a2, a3 = self._p[k]
        tau = t - tk[k]
        return (p2 + tau * (w2 + 0.5 * a2 * tau), p3 + tau * (w3 + 0.5 * a3 * tau), w2 + a2 * tau, w3 + a3 * tau)

    def joint(self, t: float, i: int) -> tuple[float, float]:
        """(phi, omega) of joint ``i`` (0-based) at the time t (scalar, for the spring user functions)."""
        tk = self._t
        if t >= tk[-1]:
            return self._p[-1][i], 0.0
        if t <= 0.0:
            return 0.0, 0.0
        k = bisect.bisect_right(tk, t) - 1
        p, n = self._p[k], self.phi.shape[0]
        w, a = p[n + i], p[2 * n + i]
        tau = t - tk[k]
        return p[i] + tau * (w + 0.5 * a * tau), w + a * tau

    def scaled(self, factor: float) -> "PiecewiseMotion":
        return PiecewiseMotion(self.knots, self.phi * factor, self.omega * factor)


def motion_from_joint_motion(motion, sample_dt: float = 1e-4) -> PiecewiseMotion:
    """A taperarm :class:`~taperarm.transient.motions.JointMotion` sampled on a grid of step ``sample_dt`` plus its
    breakpoints (a trapezoid is then exact; a smoother motion's speed is linear between the samples)."""
    tm = float(motion.tm)
    n = max(int(math.ceil(tm / sample_dt)), 1)
    t = np.unique(np.concatenate([np.linspace(0.0, tm, n + 1), np.asarray(motion.breakpoints, float)]))
    t = t[np.concatenate([[True], np.diff(t) > 1e-12])]
    phi, omega, _ = motion.sample(t)
    return PiecewiseMotion.from_samples(t, phi, omega)


# ------------------------------------------------------------------------------------------------ the model
@dataclass
class ExudynArm:
    """A built Exudyn model of the arm (see :func:`build`)."""

    system: object
    SC: object
    mbs: object
    start: tuple[float, float]
    elements: tuple[int, int, int]  #: (link 1, link 2 root-to-sensor, link 2 sensor-to-tip)
    sensor_node: int
    tip_node: int
    motion: PiecewiseMotion | None
    nodes1: list = field(default_factory=list)
    nodes2: list = field(default_factory=list)
    sensors: dict = field(default_factory=dict)


def _section(link, x: float) -> tuple[float, float]:
    """(A, I) at the distance x from the link's root."""
    return float(link.area(x)), float(link.second_moment(x))


def build(system, elements_per_link=DEFAULT_ELEMENTS, start=(0.0, 0.0), motion: PiecewiseMotion | None = None,
          shear_factor: float = DEFAULT_SHEAR_FACTOR, damping: bool = True, record_tangent: bool = False,
          rotary_inertia: float = 1.0) -> ExudynArm:
    """The Exudyn model of ``system`` (a :class:`taperarm.model.system.System`) at the pose ``start`` =
    (theta2, theta3 relative; rad), driven by ``motion`` (None: the motors at rest).

    ``elements_per_link`` = (n1, n2): link 1 has n1 equal elements; link 2 about n2, split at the sensor node
    (round(n2 d / L2) >= 1 elements between the sensor and the tip, the rest inboard, each part equal).
    ``rotary_inertia`` scales the sections' rotary inertia rho I (taperarm's Euler-Bernoulli mass has none; 1:
    the physical beam, a check only)."""
    s = system
    if s.rayleigh_alpha != 0.0:
        raise ValueError("the Exudyn reference models beta K damping only (rayleigh_alpha must be 0)")
    beta = s.rayleigh_beta if damping else 0.0
    n1, n2 = (int(x) for x in elements_per_link)
    L1, L2, d = s.link1.length, s.link2.length, s.sensor_distance
    n2b = max(1, int(round(n2 * d / L2))) if d > 0 else 0
    n2a = n2 - n2b
    if n1 < 1 or n2a < 1:
        raise ValueError(f"too few elements: {elements_per_link}")
    xs = L2 - d
    x2 = list(np.linspace(0.0, xs, n2a + 1)) + (list(np.linspace(xs, L2, n2b + 1)[1:]) if n2b else [])
    x1 = list(np.linspace(0.0, L1, n1 + 1))
    th2 = float(start[0])
    th3 = float(start[0] + start[1])
    e1 = np.array([math.cos(th2), math.sin(th2)])
    e3 = np.array([math.cos(th3), math.sin(th3)])
    elbow = L1 * e1

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    nodes1 = [mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[*(x * e1), th2])) for x in x1]
    nodes2 = [mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[*(elbow + x * e3), th3])) for x in x2]

    def add_beams(link, nodes, xs_):
        for a, b, na, nb in zip(xs_[:-1], xs_[1:], nodes[:-1], nodes[1:]):
            A, I = _section(link, 0.5 * (a + b))
            EA, EI = s.E * A, s.E * I
            GA = shear_factor * EA
            mbs.AddObject(ObjectBeamGeometricallyExact2D(
                nodeNumbers=[na, nb], length=float(b - a), massPerLength=s.rho * A, crossSectionInertia=rotary_inertia * s.rho * I,
                bendingStiffness=EI, axialStiffness=EA, shearStiffness=GA,
                bendingDamping=beta * EI, axialDamping=beta * EA, shearDamping=beta * GA))

    add_beams(s.link1, nodes1, x1)
    add_beams(s.link2, nodes2, x2)

    ground = mbs.AddNode(NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    mg = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))

    def coord(node, i):
        return mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=i))

    # shoulder pinned; elbow: the two links' end nodes share the position (a revolute joint)
    for i in (0, 1):
        mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[mg, coord(nodes1[0], i)]))
        mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[coord(nodes1[-1], i), coord(nodes2[0], i)]))

    # the flexible joints on the prescribed motor angles (phi from the start pose: the markers give the change
    # of the node rotation, without the reference rotation)
    mot = motion

    def uf_shoulder(mbs_, t, item, u, v, k, dmp, offset):
        if mot is None:
            return k * u + dmp * v
        p2, _, w2, _ = mot(t)
        return k * (u - p2) + dmp * (v - w2)

    def uf_elbow(mbs_, t, item, u, v, k, dmp, offset):
        if mot is None:
            return k * u + dmp * v
        _, p3, _, w3 = mot(t)
        return k * (u - p3) + dmp * (v - w3)

    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(
        markerNumbers=[mg, coord(nodes1[0], 2)], stiffness=s.kmot2, damping=beta * s.kmot2,
        springForceUserFunction=uf_shoulder))
    mbs.AddObject(ObjectConnectorCoordinateSpringDamper(
        markerNumbers=[coord(nodes1[-1], 2), coord(nodes2[0], 2)], stiffness=s.kmot3, damping=beta * s.kmot3,
        springForceUserFunction=uf_elbow))

    # point masses: the elbow motor on link 1's end node, the payload on the tip
    mbs.AddObject(ObjectRigidBody2D(nodeNumber=nodes1[-1], mass=s.elbow.mass, inertia=s.elbow.inertia))
    mbs.AddObject(ObjectRigidBody2D(nodeNumber=nodes2[-1], mass=s.tip.mass, inertia=s.tip.inertia))

    sensor_node = nodes2[n2a] if n2b else nodes2[-1]
    arm = ExudynArm(system, SC, mbs, (float(start[0]), float(start[1])), (n1, n2a, n2b), sensor_node, nodes2[-1],
                    motion, nodes1, nodes2)
    arm.sensors["acc"] = mbs.AddSensor(SensorNode(nodeNumber=sensor_node, storeInternal=True,
                                                  outputVariableType=exu.OutputVariableType.Acceleration))
    if record_tangent:
        arm.sensors["rot"] = mbs.AddSensor(SensorNode(nodeNumber=sensor_node, storeInternal=True,
                                                      outputVariableType=exu.OutputVariableType.Rotation))
    mbs.Assemble()
    return arm


# ------------------------------------------------------------------------------------------------ modal
def frequencies(arm: ExudynArm, n: int = 3) -> np.ndarray:
    """The first ``n`` natural frequencies (Hz) of the undamped arm linearised at its (rest) build pose, the
    motors locked: Exudyn's M and K (``ComputeLinearizedSystem``) projected into the null space of the
    constraint Jacobian, then the inverse pencil M x = mu K x (mu = 1/w^2) so that the lowest modes keep full
    accuracy against the stiff axial/shear modes (a direct K x = w^2 M x solve loses them to round-off)."""
    import scipy.linalg
    from exudyn.solver import ComputeLinearizedSystem
    settings = exu.SimulationSettings()
    settings.linearSolver.solverType = exu.LinearSolverType.EigenDense
    M, K, _ = ComputeLinearizedSystem(arm.mbs, settings, projectIntoConstraintNullspace=True)[:3]
    M, K = np.asarray(M, float), np.asarray(K, float)
    M, K = 0.5 * (M + M.T), 0.5 * (K + K.T)
    m = M.shape[0]
    mu = scipy.linalg.eigh(M, K, eigvals_only=True, subset_by_index=[m - n, m - 1])
    return np.sort(1.0 / np.sqrt(mu))[:n] / (2 * np.pi)


# ------------------------------------------------------------------------------------------------ transient
@dataclass
class ReferenceResult:
    t: np.ndarray  #: sample times of the residual window (s)
    signal: np.ndarray  #: sensor acceleration normal to link 2's final direction (m/s^2)
    rms: float  #: RMS of ``signal`` (m/s^2)
    signal_tangent: np.ndarray | None  #: ... normal to link 2's current tangent at the sensor (m/s^2)
    rms_tangent: float | None
    elements: tuple
    dt: float
    seconds: float  #: wall time of the time integration
    motion: PiecewiseMotion = field(repr=False)


def integrate(arm, tres: float, dt: float, sample_rate: float, spectral_radius: float,
              newton_tol: float, newton_abs: float) -> ReferenceResult:
    """Integrate the built ``arm`` (its ``mbs``, ``motion``, ``start``, ``sensors``; this module's two-link arm or
    ``exudyn_nlink``'s N-link one) over [0, tm + tres] at the fixed step ``dt`` and sample the sensor normal to the
    last link's final direction on [tm, tm + tres] at ``sample_rate``."""
    mot = arm.motion
    tm = mot.tm
    t_end = tm + tres
    nsteps = int(round(t_end / dt))
    if abs(nsteps * dt - t_end) > 1e-9 * t_end:
        raise ValueError(f"tm + tres = {t_end!r} s is not a multiple of dt = {dt!r} s")
    st = exu.SimulationSettings()
    ti = st.timeIntegration
    ti.numberOfSteps = nsteps
    ti.endTime = t_end
    ti.verboseMode = int(os.environ.get("EXUVERBOSE", "0"))  # Exudyn's solver log, for debugging
    ti.adaptiveStep = False
    ti.generalizedAlpha.spectralRadius = spectral_radius
    ti.generalizedAlpha.computeInitialAccelerations = True
    ti.newton.relativeTolerance = newton_tol
    ti.newton.absoluteTolerance = newton_abs  # N: above the round-off floor of the residual (README)
    ti.newton.useModifiedNewton = True
    st.solution.file.write = False
    st.solution.sensors.writePeriod = dt
    st.show.computationTime = False
    st.show.statistics = False
    st.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    t0 = time.perf_counter()
    ok = arm.mbs.SolveDynamic(st)
    seconds = time.perf_counter() - t0
    if not ok:
        raise RuntimeError("Exudyn time integration failed")
    data = np.asarray(arm.mbs.GetSensorStoredData(arm.sensors["acc"]))
    ts = data[:, 0]
    n_win = int(math.floor(tres * sample_rate + 1e-9)) + 1
    tw = tm + np.arange(n_win) / sample_rate
    idx = np.searchsorted(ts, tw - 1e-9 * max(1.0, t_end))
    if np.any(idx >= ts.size) or np.max(np.abs(ts[np.minimum(idx, ts.size - 1)] - tw)) > 1e-7:
        ax = np.interp(tw, ts, data[:, 1])  # window not on the step grid: linear interpolation
        ay = np.interp(tw, ts, data[:, 2])
    else:
        ax, ay = data[idx, 1], data[idx, 2]
    # the last link's final rigid direction: the start pose plus the move (the first joint absolute, the
    # others relative)
    fi = sum(arm.start) + float(sum(mot.final)) + math.pi / 2
    sig = ax * math.cos(fi) + ay * math.sin(fi)
    sig_t = rms_t = None
    if "rot" in arm.sensors:
        rot = np.asarray(arm.mbs.GetSensorStoredData(arm.sensors["rot"]))
        phi = np.interp(tw, rot[:, 0], rot[:, 3])  # the node's total rotation (reference = link 2's start angle)
        # the element's tangent: the cross-section rotation (shear ~ 0 in the Euler-Bernoulli limit)
        fi_t = phi + math.pi / 2
        sig_t = ax * np.cos(fi_t) + ay * np.sin(fi_t)
        rms_t = float(np.sqrt(np.mean(sig_t**2)))
    return ReferenceResult(tw, sig, float(np.sqrt(np.mean(sig**2))), sig_t, rms_t, arm.elements, dt, seconds, mot)


def simulate_motion(system, motion: PiecewiseMotion, start, tres: float = 5.0, elements=DEFAULT_ELEMENTS,
                    dt: float = DEFAULT_DT, sample_rate: float | None = None, spectral_radius: float = 1.0,
                    shear_factor: float = DEFAULT_SHEAR_FACTOR, newton_tol: float = 1e-8,
                    newton_abs: float = 1e-4, record_tangent: bool = False) -> ReferenceResult:
    """Run the move ``motion`` (a :class:`PiecewiseMotion`) from ``start`` (rad) and measure the sensor over
    [tm, tm + tres] at ``sample_rate`` (default 1 / system.dt, taperarm's)."""
    rate = 1.0 / system.dt if sample_rate is None else float(sample_rate)
    arm = build(system, elements, start, motion, shear_factor=shear_factor, record_tangent=record_tangent)
    return integrate(arm, tres, dt, rate, spectral_radius, newton_tol, newton_abs)


def simulate_profile(system, t, phi, omega, start, **kw) -> ReferenceResult:
    """A sampled motion: times ``t`` (from 0), joint rotations ``phi`` (2, N) from the start pose and speeds
    ``omega`` (2, N) (rad, rad/s; joint 3 relative), replayed with the speed linear between the samples."""
    return simulate_motion(system, PiecewiseMotion.from_samples(t, phi, omega), start, **kw)


def simulate_joint_motion(system, joint_motion, start, sample_dt: float = 1e-4, **kw) -> ReferenceResult:
    """Any taperarm JointMotion (trapezoid, polynomial, shaped, optimal, saved profile), sampled at
    ``sample_dt`` plus its breakpoints."""
    return simulate_motion(system, motion_from_joint_motion(joint_motion, sample_dt), start, **kw)


def trapezoid(tm: float, k: float, f1: float, move) -> PiecewiseMotion:
    """taperarm's deceleration-time rule (thesis §2.8): T1h = 0.5/f1, tcon = T1h, tdec = k T1h,
    tacc = tm - tcon - tdec."""
    t1h = 0.5 / f1
    return PiecewiseMotion.trapezoid(tm - t1h - k * t1h, t1h, k * t1h, move)


def simulate(system, start, move, tm: float = 3.0, k: float = 1.0, tres: float = 5.0, f1: float | None = None,
             **kw) -> ReferenceResult:
    """The thesis's trapezoidal move (start, move in rad; joint 3 relative) with the deceleration-time rule;
    ``f1`` (Hz, the first natural frequency at the target pose) defaults to taperarm's exact model's, so that
    both codes run the same motor command."""
    if f1 is None:
        f1 = taperarm_target_f1(system, start, move)
    return simulate_motion(system, trapezoid(tm, k, f1, move), start, tres=tres, **kw)


def taperarm_target_f1(system, start, move) -> float:
    """f1 (Hz) of taperarm's exact model at the target pose (the deceleration-time rule's input)."""
    from taperarm.model.arm import build_model
    from taperarm.modal.analysis import first_natural_frequency
    arm = build_model(system, model="exact")
    return float(first_natural_frequency(arm, float(start[0] + move[0]), float(start[1] + move[1])))
