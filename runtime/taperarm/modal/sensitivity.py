"""Exact sensitivities of the natural frequencies to the physical parameters (system_edit names).

For a distinct eigenvalue of K phi = lambda M phi with phi^T M phi = 1 (Fox & Kapoor 1968; Nelson 1976):

    d lambda / dp = phi^T (dK/dp - lambda dM/dp) phi,        d f / dp = (d lambda / dp) / (8 pi^2 f)

with f = sqrt(lambda) / (2 pi).  The matrix derivatives are exact, never finite differences of eigenvalues:

* joint stiffnesses (kmot2, kmot3) and point masses and inertias (m2, ig2, m3, ig3) enter K or M linearly
  (thesis §2.7, appendix ``ks(1,1) = ks(1,1) + kmot2`` ...): dK/dkmot2 is the joint-spring pattern with unit
  stiffness, dM/dm2 the point-mass pattern with unit mass; the element stiffness is proportional to E and the
  element mass to rho, so dK/dE = (assembled element stiffness) / E and dM/drho = (assembled element mass) / rho;
* a joint-to-joint length l (l2, l3) scales every element length of its link by the same factor while the
  sections, the per-element taper ratio and the element count stay (the heights are linear in x/l, Fig. 3.1),
  so by dimensional homogeneity of the element matrices in element axes (Eq. 3.35 and the flexibility
  stiffness of §3.2): k_ij ~ L^(r_i + r_j - 3) for bending, L^-1 axially; m_ij ~ L^(1 + r_i + r_j) for bending,
  L axially (r = 1 for a rotation, 0 for a translation), hence dk/dl = (P o k) / l entry-wise.  The
  rotation to global axes does not involve the lengths.  ``tests/test_calibration.py`` checks these powers on
  the element kernels and the derivatives against central differences of the eigenvalues.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
from dataclasses import replace

from taperarm.core.errors import TaperarmError
from taperarm.model.arm import ArmModel
from taperarm.model.assembly import BandedAssembler, joint_springs, point_masses
from taperarm.model.system import PointMass
from taperarm.model.system_edit import PARAMETERS
from .analysis import natural_modes


AFFINE = ("kmot2", "kmot3", "m2", "ig2", "m3", "ig3", "E", "rho")
LENGTHS = {"l2": 1, "l3": 2}  #: length parameter -> link number

_R = np.array([0, 0, 1, 0, 0, 1])  # rotation DOFs of (u1, v1, th1, u2, v2, th2)
_AXIAL = np.array([1, 0, 0, 1, 0, 0], bool)
#: exponent of the element length in each entry of the local stiffness / mass
STIFFNESS_POWER = np.where(_AXIAL[:, None] & _AXIAL[None, :], -1, _R[:, None] + _R[None, :] - 3)
MASS_POWER = np.where(_AXIAL[:, None] & _AXIAL[None, :], 1, _R[:, None] + _R[None, :] + 1)


def supported_parameters() -> tuple[str, ...]:
    return tuple(p for p in PARAMETERS if p in AFFINE or p in LENGTHS)


def _check(name: str) -> None:
    if name not in AFFINE and name not in LENGTHS:
        raise TaperarmError(f"no exact sensitivity for parameter {name!r} (supported: "
                            f"{', '.join(supported_parameters())})")


def matrix_derivatives(model: ArmModel, name: str, theta2: float, theta3: float) -> tuple[np.ndarray, np.ndarray]:
    """(dM/dp, dK/dp) at the pose in upper banded storage (as ``model.banded_mk``)."""
    _check(name)
    angles = model.link_angles(theta2, theta3)
    if name in LENGTHS:
        link = LENGTHS[name]
        on = (model.elements.link == link)[:, None, None]
        length = (model.system.link1 if link == 1 else model.system.link2).length
        dk = np.where(on, model.k_local * STIFFNESS_POWER / length, 0.0)
        dm = np.where(on, model.m_local * MASS_POWER / length, 0.0)
        asm = _assembler(model)
        return (asm.banded(dm, angles)), (asm.banded(dk, angles))
    asm = _assembler(model)
    zero = np.zeros((asm.kd + 1, asm.n))
    if name == "E":  # K = E * (element stiffness at E = 1) + joint springs
        return (zero), (asm.banded(model.k_local, angles) / model.system.E)
    if name == "rho":  # M = rho * (element mass at rho = 1) + point masses
        return (asm.banded(model.m_local, angles) / model.system.rho), (zero)
    unit = _unit_system(model.system, name)
    if name.startswith("kmot"):
        return (zero), (asm.entries_banded(joint_springs(model.layout, unit)))
    return (asm.entries_banded(point_masses(model.layout, unit))), (zero)


def banded_quadratic(ab: np.ndarray, x: np.ndarray) -> float:
    """x^T A x for symmetric A in upper banded storage ab[kd + i - j, j] = A[i, j]."""
    kd = ab.shape[0] - 1
    q = float(ab[kd] @ (x * x))
    for d in range(1, kd + 1):
        q += 2.0 * float(ab[kd - d, d:] @ (x[:-d] * x[d:]))
    return q


def _assembler(model: ArmModel) -> BandedAssembler:
    """One banded assembler per model (its scatter tables cost more than an assembly)."""
    return model.derived("sensitivity_assembler", lambda: BandedAssembler(model.layout, model.elements.link))


def _unit_system(system, name: str):
    """The system with parameter ``name`` = 1 and the other joint/point values 0: its joint-spring or point-mass
    entries are d(K or M)/d(name)."""


    values = {n: 0.0 for n in ("kmot2", "kmot3", "m2", "ig2", "m3", "ig3")}
    values[name] = 1.0
    return replace(system, kmot2=values["kmot2"], kmot3=values["kmot3"],
                   elbow=PointMass(values["m2"], values["ig2"]), tip=PointMass(values["m3"], values["ig3"]))


def frequency_sensitivities(model: ArmModel, names: Sequence[str], poses_rad: Sequence[tuple[float, float]],
                            modes: Sequence[int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """f (Hz, one per pose) and df/dp (Hz per SI unit), shape (n_poses, n_params).

    ``modes`` gives the 1-based mode number per pose (default: 1, the first natural frequency)."""
    names = list(names)
    for n in names:
        _check(n)
    modes = [1] * len(poses_rad) if modes is None else list(modes)
    f = np.empty(len(poses_rad))
    J = np.empty((len(poses_rad), len(names)))
    for i, ((t2, t3), mode) in enumerate(zip(poses_rad, modes)):
        res = natural_modes(model, t2, t3, n_modes=mode + 1, shapes=True)
        lam = (2 * np.pi * res.frequencies_hz[mode - 1]) ** 2
        if abs(res.frequencies_hz[mode] / res.frequencies_hz[mode - 1] - 1) < 1e-6:
            raise TaperarmError(f"mode {mode} is (nearly) repeated at the pose: no sensitivity of a single mode")
        phi = res.shapes[:, mode - 1]
        f[i] = res.frequencies_hz[mode - 1]
        for j, name in enumerate(names):
            dM, dK = matrix_derivatives(model, name, t2, t3)
            dlam = banded_quadratic(dK, phi) - lam * banded_quadratic(dM, phi)
            J[i, j] = dlam / (8 * np.pi**2 * f[i])
    return f, J
