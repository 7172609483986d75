"""Newmark integration of M(t) u'' + C(t) u' + K(t) u = f(t) with pose-dependent matrices (thesis §2.9).

Parameters from the amplitude-decay factor gamma (§2.9): ``alpha = (1+gamma)^2/4``, ``delta = 1/2 + gamma``;
the constants of the listings::

    a0 = 1/(alpha dt^2)   a1 = delta/(alpha dt)   a2 = 1/(alpha dt)   a3 = 1/(2 alpha) - 1
    a4 = delta/alpha - 1  a5 = dt/2 (delta/alpha - 2)   a6 = dt (1 - delta)   a7 = delta dt

One step (the matrices and the load at t(n+1), as the listings rebuild ``ms``, ``cs``, ``ks``, ``fs``)::

    (a0 M + a1 C + K) u[n+1] = f[n+1] + M (a0 u + a2 u' + a3 u'') + C (a1 u + a4 u' + a5 u'')
    u''[n+1] = a0 (u[n+1] - u) - a2 u' - a3 u''
    u'[n+1]  = u' + a6 u'' + a7 u''[n+1]

:func:`integrate_reference` is that: dense matrices rebuilt from the model and a dense solve at every
step — the oracle of the tests (in the algebraically identical acceleration form by default, see there).  The fast path (:mod:`taperarm.transient.newmark_fast`) computes the same
recurrence in the links' own axes with a compiled step loop.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np

from taperarm.core.errors import TaperarmError
from taperarm.core.limits import check_positive

if TYPE_CHECKING:
    from numpy.typing import ArrayLike
    from taperarm.model.arm import ArmModel


@dataclass(frozen=True)
class NewmarkCoefficients:
    """alpha, delta and a0..a7 of §2.9 for the amplitude-decay factor ``gamma`` and step ``dt``."""

    gamma: float
    dt: float

    def __post_init__(self):
        check_positive("dt", self.dt)
        if not (np.isfinite(self.gamma) and self.gamma >= 0):
            raise TaperarmError(f"Newmark amplitude-decay factor gamma must be >= 0, got {self.gamma!r}")

    @property
    def alpha(self) -> float:
        return 0.25 * (1.0 + self.gamma) ** 2

    @property
    def delta(self) -> float:
        return 0.5 + self.gamma

    @property
    def a(self) -> tuple[float, ...]:
        """(a0, ..., a7)."""
        al, de, dt = self.alpha, self.delta, self.dt
        return (1.0 / (al * dt**2), de / (al * dt), 1.0 / (al * dt), 1.0 / (2.0 * al) - 1.0,
                de / al - 1.0, (dt / 2.0) * (de / al - 2.0), dt * (1.0 - de), de * dt)


@dataclass(frozen=True, eq=False)
class NewmarkHistory:
    """Displacement, velocity and acceleration histories of the recorded DOFs, (n_times, n_recorded),
    global axes.  ``dofs`` are the recorded global DOF indices."""

    dofs: np.ndarray
    u: np.ndarray
    v: np.ndarray
    a: np.ndarray

    def column(self, dof: int) -> int:
        hits = np.flatnonzero(self.dofs == dof)
        if hits.size == 0:
            raise KeyError(f"DOF {dof} was not recorded")
        return int(hits[0])


def integrate_reference(model: ArmModel, relative_angles: tuple[np.ndarray, np.ndarray], loads: np.ndarray,
                        coeffs: NewmarkCoefficients, a_initial: np.ndarray | None = None,
                        dofs: ArrayLike | None = None, form: str = "acceleration", u_initial: np.ndarray | None = None,
                        v_initial: np.ndarray | None = None,
                        extra_stiffness: Callable[[int], np.ndarray | None] | None = None) -> NewmarkHistory:
    """The dense reference: rebuild M, K, C at every step from ``model.matrices`` and solve densely.

    ``relative_angles`` = (theta2, theta3 relative to link 1) per sample, or (q1, ..., qN) of an N-link arm; ``loads`` (n_times, n_dofs);
    initial displacement, velocity and acceleration ``u_initial``, ``v_initial``, ``a_initial`` (default 0).  ``loads`` may
    have fewer rows than there are samples: the rest is zero.

    ``form="acceleration"`` (default) solves ``(M + delta dt C + alpha dt^2 K) u''[n+1] = f - C v~ - K u~``
    with the predictors ``u~ = u + dt u' + (1/2 - alpha) dt^2 u''``, ``v~ = u' + (1 - delta) dt u''`` —
    algebraically the listings' recurrence; ``form="displacement"`` is the listings' arithmetic literally.
    The displacement form recovers u'' as ``a0 (u[n+1] - u)`` with a0 = 1/(alpha dt^2) ~ 6e5, which
    amplifies the solve's rounding: against an 80-bit extended-precision run (sy1 exact --thesis FF k=1)
    its sensor signal is off by 1.5e-8 of the signal's peak, the acceleration form by 0.8e-8.

    ``extra_stiffness(i)`` (optional) is a stiffness added to K(θ) at sample i (dense, global axes; None:
    nothing): the geometric stiffening of :mod:`taperarm.transient.stiffening`.
    """
    if form not in ("acceleration", "displacement"):
        raise ValueError(f"unknown Newmark form {form!r}")
    joints = [np.asarray(x, float) for x in relative_angles]
    theta2 = joints[0]
    nt = theta2.size
    n = loads.shape[1]
    dofs = np.arange(n) if dofs is None else np.asarray(dofs, int)
    a0, a1, a2, a3, a4, a5, a6, a7 = coeffs.a
    u, v, a = (np.zeros(n) if x is None else np.array(x, float) for x in (u_initial, v_initial, a_initial))
    U, V, A = (np.zeros((nt, dofs.size)) for _ in range(3))
    U[0], V[0], A[0] = u[dofs], v[dofs], a[dofs]
    al, de, dt = coeffs.alpha, coeffs.delta, coeffs.dt
    zero = np.zeros(n)
    for i in range(1, nt):
        M, K, C = (model.matrices(theta2[i], joints[1][i]) if len(joints) == 2
                   else model.matrices(tuple(q[i] for q in joints)))
        if extra_stiffness is not None:
            Kg = extra_stiffness(i)
            if Kg is not None:
                K = K + Kg
        f = loads[i] if i < loads.shape[0] else zero
        if form == "displacement":
            rhs = f + M @ (a0 * u + a2 * v + a3 * a) + C @ (a1 * u + a4 * v + a5 * a)
            un = np.linalg.solve(a0 * M + a1 * C + K, rhs)
            an = a0 * (un - u) - a2 * v - a3 * a
            v = v + a6 * a + a7 * an
            u, a = un, an
        else:
            S = M + de * dt * C + al * dt * dt * K
            u, v, a = acceleration_step(lambda rhs: np.linalg.solve(S, rhs), C, K, f, u, v, a, coeffs)
        U[i], V[i], A[i] = u[dofs], v[dofs], a[dofs]
    return NewmarkHistory(dofs, U, V, A)


def acceleration_step(solve: Callable[[np.ndarray], np.ndarray], C: np.ndarray, K: np.ndarray, f: np.ndarray,
                      u: np.ndarray, v: np.ndarray, a: np.ndarray, coeffs: NewmarkCoefficients):
    """One step of the acceleration form (:func:`integrate_reference`): the predictors
    ``u~ = u + dt u' + (1/2 - alpha) dt^2 u''``, ``v~ = u' + (1 - delta) dt u''``, the solve
    ``solve(f - C v~ - K u~)`` of ``(M + delta dt C + alpha dt^2 K) u''[n+1]`` and the correctors; returns
    (u, u', u'') at the step's end."""
    al, de, dt = coeffs.alpha, coeffs.delta, coeffs.dt
    ut = u + dt * v + (0.5 - al) * dt * dt * a
    vt = v + (1.0 - de) * dt * a
    a = solve(f - C @ vt - K @ ut)
    return ut + al * dt * dt * a, vt + de * dt * a, a
