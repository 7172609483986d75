"""Exact sensitivities of the natural frequencies to the physical parameters (:mod:`taperarm.model.system_edit`
names, on an arm of any number of links).

For a distinct eigenvalue of K phi = lambda M phi with phi^T M phi = 1 (Fox & Kapoor 1968; Nelson 1976):

    d lambda / dp = phi^T (dK/dp - lambda dM/dp) phi,        d f / dp = (d lambda / dp) / (8 pi^2 f)

with f = sqrt(lambda) / (2 pi).  The matrix derivatives are exact, never finite differences of eigenvalues:

* joint stiffnesses (``links[i].joint_stiffness``; kmot2, kmot3) and point masses and inertias (the motors
  ``links[i].motor_mass``, ``motor_inertia``, m2, ig2, and the payload ``tip.mass``, ``tip.inertia``, m3, ig3)
  enter K or M linearly (thesis §2.7, appendix ``ks(1,1) = ks(1,1) + kmot2`` ...): dK/dk_i is the joint-spring
  pattern with unit stiffness, dM/dm the point-mass pattern with unit mass; the element stiffness is
  proportional to E and the element mass to rho, so dK/dE = (assembled element stiffness) / E and dM/drho =
  (assembled element mass) / rho;
* a joint-to-joint length (``links[i].length``; l2, l3) scales every element length of its link by the same
  factor while the sections, the per-element taper ratios (height and width) and the element count stay (the
  sections are linear in x/l, Fig. 3.1), so by dimensional homogeneity of the element matrices in element axes
  (Eq. 3.35 and the flexibility stiffness of §3.2): k_ij ~ L^(r_i + r_j - 3) for bending, L^-1 axially; m_ij ~
  L^(1 + r_i + r_j) for bending, L axially (r = 1 for a rotation, 0 for a translation), hence dk/dl = (P o k) / l
  entry-wise.  The rotation to global axes does not involve the lengths.  ``tests/test_calibration.py`` checks
  these powers on the element kernels and the derivatives against central differences of the eigenvalues (two
  links, and three with a link tapering in width).

The section heights and widths change the taper ratio of every element of their link, on which the element
matrices depend nonlinearly: they have no exact derivative here, and :func:`supported_parameters` leaves them
out.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
from dataclasses import replace

from taperarm.core.errors import TaperarmError
from taperarm.model.arm import ArmModel
from taperarm.model.assembly import joint_springs, point_masses
from taperarm.model.system import PointMass, System
from taperarm.model.system_edit import TWO_LINK_NAMES, Parameter, resolve
from .analysis import natural_modes


#: the keys with an exact derivative: of a link (its joint's spring and motor, its length) and of the tables
LINK_KEYS = ("joint_stiffness", "motor_mass", "motor_inertia", "length")
TABLE_KEYS = ("tip.mass", "tip.inertia", "material.E", "material.rho")

_R = np.array([0, 0, 1, 0, 0, 1])  # rotation DOFs of (u1, v1, th1, u2, v2, th2)
_AXIAL = np.array([1, 0, 0, 1, 0, 0], bool)
#: exponent of the element length in each entry of the local stiffness / mass
STIFFNESS_POWER = np.where(_AXIAL[:, None] & _AXIAL[None, :], -1, _R[:, None] + _R[None, :] - 3)
MASS_POWER = np.where(_AXIAL[:, None] & _AXIAL[None, :], 1, _R[:, None] + _R[None, :] + 1)


def supported_parameters(system: System | None = None) -> tuple[str, ...]:
    """The names with an exact sensitivity: on a two-link arm (and without ``system``) the appendix names kmot2,
    kmot3, m2, ig2, m3, ig3, l2, l3, E, rho (their per-link names are accepted too); on an arm of N links the
    per-link names, link by link."""
    if system is None or system.n_links == 2:
        return (*TWO_LINK_NAMES, "E", "rho")
    names = []
    for i in range(1, system.n_links + 1):
        names += [f"links[{i}].{k}" for k in LINK_KEYS if i > 1 or not k.startswith("motor")]
    return (*names, "tip.mass", "tip.inertia", "E", "rho")


def sensitivity_parameter(system: System, name) -> Parameter:
    """The :class:`~taperarm.model.system_edit.Parameter` ``name`` addresses in ``system``, if it has an exact
    sensitivity (else a one-line error naming the supported ones)."""
    p = resolve(system, name)
    if (p.key if p.table == "links" else p.path) not in (*LINK_KEYS, *TABLE_KEYS):
        raise TaperarmError(f"no exact sensitivity for parameter {p.name!r} (supported: "
                            f"{', '.join(supported_parameters(system))})")
    return p


def matrix_derivatives(model: ArmModel, name, theta2, theta3=None) -> tuple[np.ndarray, np.ndarray]:
    """(dM/dp, dK/dp) at the pose in upper banded storage (as ``model.banded_mk``); the pose is (theta2,
    theta3) or one sequence of N joint angles."""
    p = name if isinstance(name, Parameter) else sensitivity_parameter(model.system, name)
    angles = model.link_angles(theta2, theta3)
    asm = model.assembler
    if p.table == "links" and p.key == "length":
        on = (model.elements.link == p.link)[:, None, None]
        length = model.system.links[p.link - 1].length
        dk = np.where(on, model.k_local * STIFFNESS_POWER / length, 0.0)
        dm = np.where(on, model.m_local * MASS_POWER / length, 0.0)
        return (asm.banded(dm, angles)), (asm.banded(dk, angles))
    zero = np.zeros((asm.kd + 1, asm.n))
    if p.path == "material.E":  # K = E * (element stiffness at E = 1) + joint springs
        return (zero), (asm.banded(model.k_local, angles) / model.system.E)
    if p.path == "material.rho":  # M = rho * (element mass at rho = 1) + point masses
        return (asm.banded(model.m_local, angles) / model.system.rho), (zero)
    unit = _unit_system(model.system, p)
    if p.key == "joint_stiffness":
        return (zero), (asm.entries_banded(joint_springs(model.layout, unit)))
    return (asm.entries_banded(point_masses(model.layout, unit))), (zero)


def banded_quadratic(ab: np.ndarray, x: np.ndarray) -> float:
    """x^T A x for symmetric A in upper banded storage ab[kd + i - j, j] = A[i, j]."""
    kd = ab.shape[0] - 1
    q = float(ab[kd] @ (x * x))
    for d in range(1, kd + 1):
        q += 2.0 * float(ab[kd - d, d:] @ (x[:-d] * x[d:]))
    return q


def _unit_system(system: System, p: Parameter) -> System:
    """The system with the joint or point value ``p`` = 1 and every other joint spring, motor and payload value
    0: its joint-spring or point-mass entries are d(K or M)/dp."""
    links = [replace(link, joint_stiffness=0.0, motor_mass=0.0, motor_inertia=0.0) for link in system.links]
    tip = PointMass(0.0, 0.0)
    if p.table == "links":
        links[p.link - 1] = replace(links[p.link - 1], **{p.key: 1.0})
    else:
        tip = PointMass(1.0, 0.0) if p.key == "mass" else PointMass(0.0, 1.0)
    return replace(system, links=tuple(links), tip=tip)


def frequency_sensitivities(model: ArmModel, names: Sequence[str], poses_rad: Sequence[Sequence[float]],
                            modes: Sequence[int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """f (Hz, one per pose) and df/dp (Hz per SI unit), shape (n_poses, n_params).

    Each pose is the arm's joint angles (rad; (theta2, theta3) for two links); ``modes`` gives the 1-based mode
    number per pose (default: 1, the first natural frequency)."""
    params = [sensitivity_parameter(model.system, n) for n in names]
    modes = [1] * len(poses_rad) if modes is None else list(modes)
    f = np.empty(len(poses_rad))
    J = np.empty((len(poses_rad), len(params)))
    for i, (pose, mode) in enumerate(zip(poses_rad, modes)):
        pose = tuple(pose)
        res = natural_modes(model, pose, n_modes=mode + 1, shapes=True)
        lam = (2 * np.pi * res.frequencies_hz[mode - 1]) ** 2
        if abs(res.frequencies_hz[mode] / res.frequencies_hz[mode - 1] - 1) < 1e-6:
            raise TaperarmError(f"mode {mode} is (nearly) repeated at the pose: no sensitivity of a single mode")
        phi = res.shapes[:, mode - 1]
        f[i] = res.frequencies_hz[mode - 1]
        for j, p in enumerate(params):
            dM, dK = matrix_derivatives(model, p, pose)
            dlam = banded_quadratic(dK, phi) - lam * banded_quadratic(dM, phi)
            J[i, j] = dlam / (8 * np.pi**2 * f[i])
    return f, J
