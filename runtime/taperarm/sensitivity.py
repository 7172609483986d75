"""Exact sensitivities of the natural frequencies to the physical parameters (system_edit names).

For a distinct eigenvalue of K phi = lambda M phi with phi^T M phi = 1 (Fox & Kapoor 1968; Nelson 1976):

    d lambda / dp = phi^T (dK/dp - lambda dM/dp) phi,        d f / dp = (d lambda / dp) / (8 pi^2 f)

with f = sqrt(lambda) / (2 pi).  The matrix derivatives are exact, never finite differences of eigenvalues:

* joint stiffnesses (kmot2, kmot3), point masses and inertias (m2, ig2, m3, ig3), E and rho enter M and K
  affinely, so dX/dp = (X(p0 + d) - X(p0)) / d for any d: the same floating-point assembly runs twice and
  every entry that does not depend on p cancels exactly;
* a joint-to-joint length l (l2, l3) scales every element length of its link by the same factor while the
  sections, the per-element taper ratio and the element count stay (the heights are linear in x/l, Fig. 3.1),
  so by dimensional homogeneity of the element matrices in element axes (Eq. 3.35 and the flexibility
  stiffness of §3.2): k_ij ~ L^(r_i + r_j - 3) for bending, L^-1 axially; m_ij ~ L^(1 + r_i + r_j) for bending,
  L axially (r = 1 for a rotation, 0 for a translation), hence dk/dl = (P o k) / l entry-wise.  The
  rotation to global axes does not involve the lengths.  ``tests/test_calibration.py`` checks these powers on
  the element kernels and the derivatives against central differences of the eigenvalues.
"""
from __future__ import annotations

import numpy as np

from .assembly import BandedAssembler, banded_to_sparse
from .errors import TaperarmError
from .modal import natural_modes
from .model import ArmModel, build_model
from .system_edit import PARAMETERS, parameter_value, with_parameters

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


def matrix_derivatives(model: ArmModel, name: str, theta2: float, theta3: float):
    """(dM/dp, dK/dp) at the pose as scipy.sparse matrices."""
    _check(name)
    angles = model.link_angles(theta2, theta3)
    if name in LENGTHS:
        link = LENGTHS[name]
        on = (model.elements.link == link)[:, None, None]
        length = (model.system.link1 if link == 1 else model.system.link2).length
        dk = np.where(on, model.k_local * STIFFNESS_POWER / length, 0.0)
        dm = np.where(on, model.m_local * MASS_POWER / length, 0.0)
        asm = BandedAssembler(model.layout, model.elements.link)
        return banded_to_sparse(asm.banded(dm, angles)), banded_to_sparse(asm.banded(dk, angles))
    p0 = parameter_value(model.system, name)
    step = p0 if p0 != 0 else 1.0
    other = build_model(with_parameters(model.system, {name: p0 + step}), model.model, model.thesis,
                        (model.layout.ne2, model.layout.ne3))
    Ma, Ka = model.banded_mk(theta2, theta3)
    Mb, Kb = other.banded_mk(theta2, theta3)
    return banded_to_sparse((Mb - Ma) / step), banded_to_sparse((Kb - Ka) / step)


def frequency_sensitivities(model: ArmModel, names, poses_rad, modes=None):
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
            dlam = phi @ (dK @ phi) - lam * (phi @ (dM @ phi))
            J[i, j] = dlam / (8 * np.pi**2 * f[i])
    return f, J
