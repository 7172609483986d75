"""Rigid-body motion of the two links and the accelerations of points along them (thesis §2.5, Eq. 2.17).

Angles (radians): ``theta2`` is the absolute angle of link 1 (member 2, O-A); θ3 (``theta3``) is, as
everywhere in taperarm, the joint angle of link 2 *relative* to link 1 (:attr:`RigidMotion.relative_angle`);
``link2_angle`` = θ2 + θ3 is the *absolute* angle of link 2 (member 3, A-B; the appendix code's
``th3 = th2 + fis3 + th``), ``link2_omega`` and ``link2_alpha`` its absolute rate and acceleration.  The motors
follow trapezoidal profiles (:mod:`taperarm.transient.profiles`)::

    theta2(t) = start2 + phi2(t)                       omega2 = phi2',   alpha2 = phi2''
    link2_angle(t) = theta2(t) + start3 + phi3(t)      link2_omega = omega2 + phi3',  link2_alpha = alpha2 + phi3''

Eq. 2.17 with complex numbers, ψ = link2_angle, ω, α its rates: a point at distance x from O on link 1 has
acceleration ``(i alpha2 - omega2^2) x e^{i theta2}``; a point at distance x from A on link 2 has
``(i alpha2 - omega2^2) l2 e^{i theta2} + (i α - ω^2) x e^{i ψ}``.  Both are linear in x along a link, so the
distributed inertia load of each element is exact with the consistent load of a linear acceleration field
(:mod:`taperarm.transient.loads`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import ArrayLike


@dataclass(frozen=True, eq=False)
class RigidMotion:
    """Sampled rigid motion; every array has the shape of ``t``.  The angles, rates and accelerations of both
    links are absolute (see the module docstring); θ3 is :attr:`relative_angle`."""

    t: np.ndarray
    theta2: np.ndarray  #: link 1's angle θ2 (rad)
    link2_angle: np.ndarray  #: link 2's absolute angle θ2 + θ3 (rad)
    omega2: np.ndarray  #: link 1's rate (rad/s)
    link2_omega: np.ndarray  #: link 2's absolute rate (rad/s)
    alpha2: np.ndarray  #: link 1's acceleration (rad/s²)
    link2_alpha: np.ndarray  #: link 2's absolute acceleration (rad/s²)

    @property
    def relative_angle(self) -> np.ndarray:
        """θ3 = link2_angle - theta2: link 2's joint angle relative to link 1 (the model's pose argument)."""
        return self.link2_angle - self.theta2

    FIELDS = ("t", "theta2", "link2_angle", "omega2", "link2_omega", "alpha2", "link2_alpha")

    def at(self, index) -> "RigidMotion":
        return RigidMotion(*(np.asarray(getattr(self, f))[index] for f in self.FIELDS))

    @classmethod
    def concatenate(cls, parts) -> "RigidMotion":
        """The samples of ``parts`` one after the other."""
        return cls(*(np.concatenate([getattr(p, f) for p in parts]) for f in cls.FIELDS))

    @classmethod
    def at_rest(cls, t: ArrayLike, theta2: float, link2_angle: float) -> "RigidMotion":
        """The links at rest at the absolute angles (theta2, link2_angle) at the times ``t``."""
        t = np.asarray(t, float)
        zero = np.zeros_like(t)
        return cls(t, zero + theta2, zero + link2_angle, zero, zero, zero, zero)


def link1_point_acceleration(motion: RigidMotion, x: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Global (ax, ay) of points at distance ``x`` from O on link 1 (Eq. 2.17); shape broadcast(t, x)."""
    x = np.asarray(x, float)
    w2 = motion.omega2[..., None] ** 2
    al = motion.alpha2[..., None]
    c, s = np.cos(motion.theta2)[..., None], np.sin(motion.theta2)[..., None]
    ax = -x * (w2 * c + al * s)
    ay = x * (-w2 * s + al * c)
    return ax, ay


def elbow_acceleration(motion: RigidMotion, l2: float) -> tuple[np.ndarray, np.ndarray]:
    """Global (ax, ay) of the elbow A (link 1 at x = l2)."""
    ax, ay = link1_point_acceleration(motion, np.array([l2]))
    return ax[..., 0], ay[..., 0]


def link2_point_acceleration(motion: RigidMotion, l2: float, x: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Global (ax, ay) of points at distance ``x`` from A on link 2 (Eq. 2.17, second form)."""
    x = np.asarray(x, float)
    ex, ey = elbow_acceleration(motion, l2)
    w3 = motion.link2_omega[..., None] ** 2
    al = motion.link2_alpha[..., None]
    c, s = np.cos(motion.link2_angle)[..., None], np.sin(motion.link2_angle)[..., None]
    return ex[..., None] - x * (w3 * c + al * s), ey[..., None] + x * (-w3 * s + al * c)
