"""An independent, geometrically nonlinear reference model of a planar N-link arm, in Exudyn.

What it is (docs: validation/README.md, section "The N-link reference")
------------------------------------------------------------------------
The two-link reference of ``validation/exudyn_arm.py`` generalised to any number of links N >= 1, built directly
from a system file in the per-link form (``[[links]]``, docs/guide/formats.md), which this module parses itself:
it imports nothing of taperarm.  The physics is exudyn_arm's, link by link:

* **links**: link i is a chain of Exudyn's geometrically exact 2-D beams (``ObjectBeamGeometricallyExact2D``,
  Simo-Reissner), each element uniform with the section at its mid-length: the height and the width linear
  along the link, A = h w, I = h w^3 / 12 (the bending is across the width), E A, E I, rho A, rho I; the shear
  stiffness ``shear_factor * E A`` (the Euler-Bernoulli limit GA -> infinity).  The last link has a node at the
  sensor (``sensor.distance`` inboard of the tip);
* **flexible joints** on prescribed motor angles (rigid rotors): link 1's root node is pinned to the ground (x, y
  fixed) and its rotation q is tied to motor 1 by ``k1 (q - phi1(t)) + beta k1 (q' - omega1(t))``.  At joint i
  >= 2 link i's root node shares the position of link i-1's end node (a revolute joint by two coordinate
  constraints) and their relative rotation is tied to motor i's relative angle phi_i by
  ``k_i (dq - phi_i(t)) + beta k_i (dq' - omega_i(t))``; k_i is link i's ``joint_stiffness``;
* **point masses**: motor i (``motor_mass``, ``motor_inertia`` of link i, i >= 2) as a rigid body on link i-1's
  end node (it moves with the joint and turns with link i-1's end); the payload (``[tip]``) on the last node;
* **damping**: C = beta K as the beams' strain-rate damping (beta E A, beta G A, beta E I) and beta k_i on the
  joint springs, on the elastic rates (the motor speed subtracted).  A nonzero ``rayleigh_alpha`` is refused;
* **sensor**: the sensor node's absolute acceleration normal to the last link's *final* rigid direction (the
  start pose plus the move: joint 1 absolute, the others relative), sampled at 1 / ``newmark.dt`` on
  [tm, tm + tres];
* **time integration**: exudyn_arm's (implicit generalized-alpha, no numerical damping, fixed step, from rest).

The motion is exudyn_arm's :class:`~validation.exudyn_arm.PiecewiseMotion` with one row per joint: the trapezoid
on every joint by the thesis's deceleration-time rule (T1h = 0.5 / f1, tcon = T1h, tdec = k T1h,
tacc = tm - tcon - tdec; f1 from the caller), or any sampled motion (speed linear between the samples).

Entry points::

    arm = load_arm("runtime/taperarm/data/systems/arm3.toml")
    frequencies(arm, (30, 60, -45), elements=(20, 20, 20))        # Hz, linearised at rest, pose in degrees
    extrapolated_frequencies(arm, (30, 60, -45), (20, 20, 20))    # Richardson from E and 2E (and 4E: its error)
    extrapolated(lambda ne, h: simulate(..., elements=ne, dt=h).rms, (20, 20, 20), 6.25e-4)   # mesh and dt
    r = simulate(arm, start_deg, move_deg, tm=3.0, k=1, f1=f1)    # the trapezoid on every joint
    r = simulate_profile(arm, t, phi, omega, start_deg)           # any sampled motion (rad, rad/s from 0)
    r.rms, r.t, r.signal                                          # validation.exudyn_arm.ReferenceResult
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import exudyn as exu
from exudyn.itemInterface import (
    MarkerNodeCoordinate, NodePointGround, NodeRigidBody2D, ObjectBeamGeometricallyExact2D,
    ObjectConnectorCoordinate, ObjectConnectorCoordinateSpringDamper, ObjectRigidBody2D, SensorNode,
)

from .exudyn_arm import DEFAULT_DT, DEFAULT_SHEAR_FACTOR, PiecewiseMotion, ReferenceResult, integrate
from .exudyn_arm import frequencies as _linearised_frequencies
from .exudyn_arm import trapezoid as _trapezoid


# ------------------------------------------------------------------------------------------------ the system
@dataclass(frozen=True)
class Link:
    """One link, root to tip: linear height and width, its root joint's spring and motor."""

    length: float  #: m, joint to joint
    height_root: float  #: m, section height in the plane of motion
    height_tip: float
    width_root: float  #: m, the thickness across which it bends
    width_tip: float
    elements: int  #: the file's element count (the reference chooses its own mesh)
    joint_stiffness: float  #: N m/rad, the joint at this link's root
    motor_mass: float = 0.0  #: kg, this joint's motor, carried on the previous link's end
    motor_inertia: float = 0.0  #: kg m^2

    def height(self, x: float) -> float:
        return self.height_root + (self.height_tip - self.height_root) * (x / self.length)

    def width(self, x: float) -> float:
        if self.width_tip == self.width_root:
            return self.width_root
        return self.width_root + (self.width_tip - self.width_root) * (x / self.length)

    def area(self, x: float) -> float:
        """A(x) = h(x) w(x)."""
        return self.height(x) * self.width(x)

    def second_moment(self, x: float) -> float:
        """I(x) = h(x) w(x)^3 / 12 (bending across the width)."""
        return self.height(x) * self.width(x) ** 3 / 12.0


@dataclass(frozen=True)
class ArmFile:
    """The numbers of a ``[[links]]`` system file (SI)."""

    name: str
    E: float
    rho: float
    links: tuple[Link, ...]
    tip_mass: float
    tip_inertia: float
    sensor_distance: float
    rayleigh_alpha: float
    rayleigh_beta: float
    dt: float  #: s, the sample interval of the residual window

    @property
    def n_links(self) -> int:
        return len(self.links)


def _number(table: dict, key: str, where: str, positive: bool = True, default: float | None = None) -> float:
    if key not in table:
        if default is not None:
            return default
        raise ValueError(f"{where}{key} is missing")
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError(f"{where}{key} must be a finite number, got {v!r}")
    v = float(v)
    if positive and not v > 0:
        raise ValueError(f"{where}{key} must be > 0, got {v!r}")
    if not positive and v < 0:
        raise ValueError(f"{where}{key} must be >= 0, got {v!r}")
    return v


def _link(entry: dict, i: int) -> Link:
    where = f"links[{i}]."
    if "width" in entry and ("width_root" in entry or "width_tip" in entry):
        raise ValueError(f"links[{i}]: give width, or width_root and width_tip, not both")
    if "width" in entry:
        w0 = w1 = _number(entry, "width", where)
    elif "width_root" in entry and "width_tip" in entry:
        w0, w1 = _number(entry, "width_root", where), _number(entry, "width_tip", where)
    else:
        raise ValueError(f"links[{i}]: give width, or width_root and width_tip")
    ne = entry.get("elements", 1)
    if isinstance(ne, bool) or not isinstance(ne, int) or ne < 1:
        raise ValueError(f"links[{i}].elements must be an integer >= 1, got {ne!r}")
    if i == 1 and (entry.get("motor_mass", 0) or entry.get("motor_inertia", 0)):
        raise ValueError("links[1]: a motor on the first link would sit on the ground (motor_mass, motor_inertia)")
    return Link(_number(entry, "length", where), _number(entry, "height_root", where),
                _number(entry, "height_tip", where), w0, w1, ne, _number(entry, "joint_stiffness", where),
                _number(entry, "motor_mass", where, positive=False, default=0.0),
                _number(entry, "motor_inertia", where, positive=False, default=0.0))


def load_arm(path) -> ArmFile:
    """Parse a ``[[links]]`` system file.  Bad input: a ValueError of one line naming the key."""
    path = Path(path)
    with path.open("rb") as fh:
        doc = tomllib.load(fh)
    entries = doc.get("links")
    if not isinstance(entries, list) or not entries:
        raise ValueError(f"{path.name}: no [[links]] entries")
    links = tuple(_link(e, i + 1) for i, e in enumerate(entries))
    mat, tip, sensor = doc.get("material", {}), doc.get("tip", {}), doc.get("sensor", {})
    damping, newmark = doc.get("damping", {}), doc.get("newmark", {})
    d = _number(sensor, "distance", "sensor.", positive=False, default=0.0)
    if not d < links[-1].length:
        raise ValueError(f"sensor.distance must be < the last link's length {links[-1].length!r}, got {d!r}")
    return ArmFile(str(doc.get("name", path.stem)), _number(mat, "E", "material."), _number(mat, "rho", "material."),
                   links, _number(tip, "mass", "tip.", positive=False, default=0.0),
                   _number(tip, "inertia", "tip.", positive=False, default=0.0), d,
                   _number(damping, "rayleigh_alpha", "damping.", positive=False, default=0.0),
                   _number(damping, "rayleigh_beta", "damping.", positive=False, default=0.0),
                   _number(newmark, "dt", "newmark."))


def _as_arm(arm) -> ArmFile:
    return arm if isinstance(arm, ArmFile) else load_arm(arm)


# ------------------------------------------------------------------------------------------------ the model
@dataclass
class NLinkModel:
    """A built Exudyn model of the arm (see :func:`build`); ``integrate`` reads its mbs, motion, start, sensors."""

    arm: ArmFile
    SC: object
    mbs: object
    start: tuple[float, ...]  #: rad, joint 1 absolute, the others relative
    elements: tuple[int, ...]  #: per link; the last link as (root-to-sensor, sensor-to-tip)
    sensor_node: int
    motion: PiecewiseMotion | None
    nodes: list = field(default_factory=list)  #: per link, its node numbers root to tip
    sensors: dict = field(default_factory=dict)


def _mesh(arm: ArmFile, elements) -> tuple[list[list[float]], tuple[int, ...]]:
    """The node abscissae of every link: n_i equal elements; the last link about n_N, split at the sensor
    (round(n_N d / L_N) >= 1 elements outboard of it, the rest inboard, each part equal)."""
    ne = [int(elements)] * arm.n_links if np.isscalar(elements) else [int(x) for x in elements]
    if len(ne) != arm.n_links:
        raise ValueError(f"elements: {arm.n_links} counts expected (one per link), got {elements!r}")
    if min(ne) < 1:
        raise ValueError(f"elements must be >= 1 per link, got {elements!r}")
    xs = [list(np.linspace(0.0, link.length, n + 1)) for link, n in zip(arm.links[:-1], ne[:-1])]
    L, d, n = arm.links[-1].length, arm.sensor_distance, ne[-1]
    nb = max(1, int(round(n * d / L))) if d > 0 else 0
    na = n - nb
    if na < 1:
        raise ValueError(f"elements: too few on the last link to place the sensor, got {elements!r}")
    xsen = L - d
    xs.append(list(np.linspace(0.0, xsen, na + 1)) + (list(np.linspace(xsen, L, nb + 1)[1:]) if nb else []))
    return xs, tuple(ne[:-1]) + ((na, nb),)


def build(arm, elements, start=None, motion: PiecewiseMotion | None = None,
          shear_factor: float = DEFAULT_SHEAR_FACTOR, damping: bool = True,
          rotary_inertia: float = 1.0) -> NLinkModel:
    """The Exudyn model of ``arm`` (an :class:`ArmFile` or a path) with ``elements`` per link (a count or one per
    link) at the pose ``start`` (rad; joint 1 absolute, the others relative; default all zero), driven by
    ``motion`` (None: the motors at rest).  ``rotary_inertia`` scales the sections' rho I (1: the physical beam)."""
    a = _as_arm(arm)
    if a.rayleigh_alpha != 0.0:
        raise ValueError(f"damping.rayleigh_alpha must be 0 in the Exudyn reference (beta K only), "
                         f"got {a.rayleigh_alpha!r}")
    if not (shear_factor > 0 and rotary_inertia >= 0):
        raise ValueError(f"shear_factor must be > 0 and rotary_inertia >= 0, got {shear_factor!r}, {rotary_inertia!r}")
    start = tuple(float(q) for q in (np.zeros(a.n_links) if start is None else start))
    if len(start) != a.n_links:
        raise ValueError(f"start: {a.n_links} joint angles expected, got {len(start)}")
    if motion is not None and motion.phi.shape[0] != a.n_links:
        raise ValueError(f"motion: {a.n_links} joints expected, got {motion.phi.shape[0]}")
    beta = a.rayleigh_beta if damping else 0.0
    xs, counts = _mesh(a, elements)

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    nodes, root, angle = [], np.zeros(2), 0.0
    for link, x in zip(a.links, xs):
        angle = angle + start[len(nodes)]
        e = np.array([math.cos(angle), math.sin(angle)])
        nodes.append([mbs.AddNode(NodeRigidBody2D(referenceCoordinates=[*(root + xi * e), angle])) for xi in x])
        root = root + link.length * e

    for link, x, nd in zip(a.links, xs, nodes):
        for x0, x1, n0, n1 in zip(x[:-1], x[1:], nd[:-1], nd[1:]):
            xm = 0.5 * (x0 + x1)
            A, I = float(link.area(xm)), float(link.second_moment(xm))
            EA, EI = a.E * A, a.E * I
            GA = shear_factor * EA
            mbs.AddObject(ObjectBeamGeometricallyExact2D(
                nodeNumbers=[n0, n1], length=float(x1 - x0), massPerLength=a.rho * A,
                crossSectionInertia=rotary_inertia * a.rho * I, bendingStiffness=EI, axialStiffness=EA,
                shearStiffness=GA, bendingDamping=beta * EI, axialDamping=beta * EA, shearDamping=beta * GA))

    ground = mbs.AddNode(NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    mg = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground, coordinate=0))

    def coord(node, i):
        return mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=i))

    # link 1's root pinned; at every further joint the two links' end nodes share the position
    for i in (0, 1):
        mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[mg, coord(nodes[0][0], i)]))
        for j in range(1, a.n_links):
            mbs.AddObject(ObjectConnectorCoordinate(markerNumbers=[coord(nodes[j - 1][-1], i), coord(nodes[j][0], i)]))

    # the joint springs on the prescribed motor angles (the markers give the change of the node rotations from
    # the build pose, so phi counts from the start pose)
    def spring_on(j):
        def uf(mbs_, t, item, u, v, k, dmp, offset):
            if motion is None:
                return k * u + dmp * v
            phi, omega = motion.joint(t, j)
            return k * (u - phi) + dmp * (v - omega)
        return uf

    for j, link in enumerate(a.links):
        m0 = mg if j == 0 else coord(nodes[j - 1][-1], 2)
        mbs.AddObject(ObjectConnectorCoordinateSpringDamper(
            markerNumbers=[m0, coord(nodes[j][0], 2)], stiffness=link.joint_stiffness,
            damping=beta * link.joint_stiffness, springForceUserFunction=spring_on(j)))

    # motor j on link j-1's end node, the payload on the tip
    for j in range(1, a.n_links):
        link = a.links[j]
        if link.motor_mass > 0 or link.motor_inertia > 0:
            mbs.AddObject(ObjectRigidBody2D(nodeNumber=nodes[j - 1][-1], mass=link.motor_mass,
                                            inertia=link.motor_inertia))
    if a.tip_mass > 0 or a.tip_inertia > 0:
        mbs.AddObject(ObjectRigidBody2D(nodeNumber=nodes[-1][-1], mass=a.tip_mass, inertia=a.tip_inertia))

    na, nb = counts[-1]
    sensor_node = nodes[-1][na] if nb else nodes[-1][-1]
    model = NLinkModel(a, SC, mbs, start, counts, sensor_node, motion, nodes)
    model.sensors["acc"] = mbs.AddSensor(SensorNode(nodeNumber=sensor_node, storeInternal=True,
                                                    outputVariableType=exu.OutputVariableType.Acceleration))
    mbs.Assemble()
    return model


# ------------------------------------------------------------------------------------------------ modal
def frequencies(arm, pose_deg, elements, n: int = 3, **build_kw) -> np.ndarray:
    """The first ``n`` natural frequencies (Hz) of the undamped arm linearised at rest at ``pose_deg`` (degrees;
    joint 1 absolute, the others relative), the motors locked (exudyn_arm.frequencies: the constraint null space,
    the inverse pencil)."""
    model = build(arm, elements, np.deg2rad(np.asarray(pose_deg, float)), damping=False, **build_kw)
    return _linearised_frequencies(model, n)


def richardson(coarse, fine, order: float = 2.0):
    """The Richardson extrapolation of a quantity computed with h and h/2, error O(h^order)."""
    coarse, fine = np.asarray(coarse, float), np.asarray(fine, float)
    return fine + (fine - coarse) / (2.0**order - 1.0)


def extrapolated_frequencies(arm, pose_deg, elements, n: int = 3, **build_kw) -> dict:
    """f1..fn from the meshes E, 2E and 4E (``elements`` = E per link): the extrapolation from (2E, 4E), and its
    estimated error, the change from the extrapolation from (E, 2E) — an upper bound of it, as the error of an
    O(h^2) extrapolation falls at least fourfold from one pair to the next.  ``order`` is the observed order."""
    E = np.asarray(elements if not np.isscalar(elements) else [elements] * _as_arm(arm).n_links, int)
    f = [frequencies(arm, pose_deg, tuple(m * E), n, **build_kw) for m in (1, 2, 4)]
    r0, r1 = richardson(f[0], f[1]), richardson(f[1], f[2])
    with np.errstate(divide="ignore", invalid="ignore"):
        order = np.log2(np.abs((f[0] - f[1]) / (f[1] - f[2])))
    return {"elements": [int(x) for x in E], "raw": [list(map(float, x)) for x in f],
            "extrapolated": list(map(float, r1)), "error": list(map(float, np.abs(r1 - r0))),
            "rel_error": list(map(float, np.abs(r1 - r0) / r1)), "order": list(map(float, order))}


def extrapolated(run, elements, dt: float) -> dict:
    """Richardson in the mesh and the time step of ``run(elements, dt) -> value`` (both errors O(h^2), measured
    in validation/README.md): A = (E, dt), B = (2E, dt), C = (E, dt/2), R = A + 4/3 (B - A) + 4/3 (C - A)."""
    fine = tuple(2 * n for n in elements)
    A = run(elements, dt)
    B = run(fine, dt)
    C = run(elements, dt / 2)
    R = A + 4.0 / 3.0 * (B - A) + 4.0 / 3.0 * (C - A)
    return {"rms": R, "A": A, "B_fine_mesh": B, "C_fine_dt": C,
            "mesh_correction": -4.0 / 3.0 * (A - B), "dt_correction": -4.0 / 3.0 * (A - C)}


# ------------------------------------------------------------------------------------------------ transient
def simulate_motion(arm, motion: PiecewiseMotion, start_deg, tres: float = 5.0, elements=20,
                    dt: float = DEFAULT_DT, sample_rate: float | None = None, spectral_radius: float = 1.0,
                    shear_factor: float = DEFAULT_SHEAR_FACTOR, newton_tol: float = 1e-8,
                    newton_abs: float = 1e-4) -> ReferenceResult:
    """Run ``motion`` (one row per joint, rad from the start pose) from ``start_deg`` (degrees) and measure the
    sensor over [tm, tm + tres] at ``sample_rate`` (default 1 / newmark.dt of the file)."""
    a = _as_arm(arm)
    rate = 1.0 / a.dt if sample_rate is None else float(sample_rate)
    model = build(a, elements, np.deg2rad(np.asarray(start_deg, float)), motion, shear_factor=shear_factor)
    return integrate(model, tres, dt, rate, spectral_radius, newton_tol, newton_abs)


def simulate_profile(arm, t, phi, omega, start_deg, **kw) -> ReferenceResult:
    """A sampled motion: times ``t`` from 0, joint rotations ``phi`` (N, K) from the start pose and speeds
    ``omega`` (N, K) (rad, rad/s; joint 1 absolute, the others relative), speed linear between the samples."""
    return simulate_motion(arm, PiecewiseMotion.from_samples(t, phi, omega), start_deg, **kw)


def simulate(arm, start_deg, move_deg, tm: float = 3.0, k: float = 1.0, tres: float = 5.0, *, f1: float,
             **kw) -> ReferenceResult:
    """The trapezoid on every joint (``move_deg`` from ``start_deg``, degrees) by the deceleration-time rule
    (T1h = 0.5 / f1, tcon = T1h, tdec = k T1h, tacc = tm - tcon - tdec); ``f1`` (Hz) is the caller's, the first
    natural frequency at the target pose of the model being compared, so that both run the same command."""
    if not (f1 > 0 and math.isfinite(f1)):
        raise ValueError(f"f1 must be a positive frequency in Hz, got {f1!r}")
    if not (k > 0 and tm - (1.0 + k) * 0.5 / f1 > 0):
        raise ValueError(f"tm = {tm!r} s, k = {k!r}: tacc = tm - (1 + k) / (2 f1) must be > 0 at f1 = {f1!r} Hz")
    motion = _trapezoid(tm, k, f1, np.deg2rad(np.asarray(move_deg, float)))
    return simulate_motion(arm, motion, start_deg, tres=tres, **kw)
