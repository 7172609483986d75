"""The geometric (centrifugal) stiffening in a transient run (opt-in, ``stiffening=True``).

With it the equation of motion of :mod:`taperarm.transient.newmark` becomes

    M(θ) ü + C(θ) u̇ + (K(θ) + K_G(t)) u = f(t),

K_G(t) the geometric stiffness of the axial forces the rigid motion induces at each step time
(:mod:`taperarm.model.geometric`: the quasi-static axial force of the distributed centrifugal and tangential
inertia of the outboard part of each link and of the outboard point masses), in global axes.  After the stop
(t >= tm) the arm is at rest and K_G = 0, so the residual phase is unchanged.  At a switching instant the
joint accelerations jump and so does K_G: with u and u̇ continuous, ü jumps by M⁻¹ (Δf - ΔK_G u).

Only the dense reference step (``backend="reference"``) takes a time-varying stiffness so far (the compiled
loop of :mod:`taperarm.transient.newmark_fast` factors its step matrix once): :func:`check_options` says so.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Callable

import numpy as np

from taperarm.core.errors import TaperarmError
from taperarm.model.geometric import geometric_stiffness
from .kinematics import RigidMotion

if TYPE_CHECKING:
    from taperarm.model.arm import ArmModel


def check_options(stiffening: bool, thesis: bool, backend: str) -> bool:
    """``stiffening`` as a bool, refused with ``thesis`` (the thesis formulation has none) and without the
    reference backend (the compiled step loop has no time-varying stiffness yet)."""
    if not stiffening:
        return False
    if thesis:
        raise TaperarmError("the geometric stiffening is not part of the thesis formulation "
                            "(stiffening cannot be combined with thesis)")
    if backend != "reference":
        raise TaperarmError("the geometric stiffening runs on the dense reference step only "
                            "(backend='reference', --backend reference); the compiled step loop has no "
                            "time-varying stiffness yet")
    return True


def at_rest(rigid: RigidMotion, i: int) -> bool:
    return not (rigid.omega2[i] or rigid.alpha2[i] or rigid.link2_omega[i] or rigid.link2_alpha[i])


def sample_stiffness(model: ArmModel, rigid: RigidMotion, i: int) -> np.ndarray | None:
    """K_G (dense, global axes) of the rigid motion's sample ``i``; None at rest (K_G = 0)."""
    if at_rest(rigid, i):
        return None
    return geometric_stiffness(model, float(rigid.theta2[i]), float(rigid.relative_angle[i]),
                               float(rigid.omega2[i]), float(rigid.alpha2[i]), float(rigid.link2_omega[i]),
                               float(rigid.link2_alpha[i]))


def stiffness_of(model: ArmModel, rigid: RigidMotion) -> Callable[[int], np.ndarray | None]:
    """i -> K_G of sample i of ``rigid`` (None at rest): the ``extra_stiffness`` of
    :func:`taperarm.transient.newmark.integrate_reference`."""
    return lambda i: sample_stiffness(model, rigid, i)


def jump(before: np.ndarray | None, after: np.ndarray | None, u: np.ndarray) -> np.ndarray:
    """-(K_G after - K_G before) u: the stiffness part of the load jump at a switching instant."""
    out = np.zeros_like(u)
    if after is not None:
        out -= after @ u
    if before is not None:
        out += before @ u
    return out
