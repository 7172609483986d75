"""Rigid-body motion of the two links and the accelerations of points along them (thesis §2.5, Eq. 2.17).

Angles (radians): ``theta2`` is the absolute angle of link 1 (member 2, O-A) and ``theta3`` the *absolute*
angle of link 2 (member 3, A-B), as in the appendix code (``th3 = th2 + fis3 + th``).  The motors follow
trapezoidal profiles (:mod:`taperarm.transient.profiles`)::

    theta2(t) = start2 + phi2(t)                  omega2 = phi2',   alpha2 = phi2''
    theta3(t) = theta2(t) + start3 + phi3(t)      omega3 = omega2 + phi3',  alpha3 = alpha2 + phi3''

Eq. 2.17 with complex numbers: a point at distance x from O on link 1 has acceleration
``(i alpha2 - omega2^2) x e^{i theta2}``; a point at distance x from A on link 2 has
``(i alpha2 - omega2^2) l2 e^{i theta2} + (i alpha3 - omega3^2) x e^{i theta3}``.  Both are linear in x along
a link, so the distributed inertia load of each element is exact with the consistent load of a linear
acceleration field (:mod:`taperarm.transient.loads`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np



@dataclass(frozen=True, eq=False)
class RigidMotion:
    """Sampled rigid motion; every array has the shape of ``t``.  Angles absolute (see module docstring)."""

    t: np.ndarray
    theta2: np.ndarray
    theta3: np.ndarray
    omega2: np.ndarray
    omega3: np.ndarray
    alpha2: np.ndarray
    alpha3: np.ndarray

    @property
    def relative_angle(self) -> np.ndarray:
        """theta3 - theta2: link 2's angle relative to link 1 (the model's pose argument)."""
        return self.theta3 - self.theta2

    FIELDS = ("t", "theta2", "theta3", "omega2", "omega3", "alpha2", "alpha3")

    def at(self, index) -> "RigidMotion":
        return RigidMotion(*(np.asarray(getattr(self, f))[index] for f in self.FIELDS))

    @classmethod
    def concatenate(cls, parts) -> "RigidMotion":
        """The samples of ``parts`` one after the other."""
        return cls(*(np.concatenate([getattr(p, f) for p in parts]) for f in cls.FIELDS))

    @classmethod
    def at_rest(cls, t, theta2: float, theta3: float) -> "RigidMotion":
        """The links at rest at the absolute angles (theta2, theta3) at the times ``t``."""
        t = np.asarray(t, float)
        zero = np.zeros_like(t)
        return cls(t, zero + theta2, zero + theta3, zero, zero, zero, zero)


def link1_point_acceleration(motion: RigidMotion, x) -> tuple[np.ndarray, np.ndarray]:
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


def link2_point_acceleration(motion: RigidMotion, l2: float, x) -> tuple[np.ndarray, np.ndarray]:
    """Global (ax, ay) of points at distance ``x`` from A on link 2 (Eq. 2.17, second form)."""
    x = np.asarray(x, float)
    ex, ey = elbow_acceleration(motion, l2)
    w3 = motion.omega3[..., None] ** 2
    al = motion.alpha3[..., None]
    c, s = np.cos(motion.theta3)[..., None], np.sin(motion.theta3)[..., None]
    return ex[..., None] - x * (w3 * c + al * s), ey[..., None] + x * (-w3 * s + al * c)


def to_local(ax, ay, phi) -> tuple[np.ndarray, np.ndarray]:
    """(axial, transverse) components in axes at angle ``phi`` (thesis Eq. 2.12: local = T global)."""
    c, s = np.cos(phi), np.sin(phi)
    return c * ax + s * ay, -s * ax + c * ay
