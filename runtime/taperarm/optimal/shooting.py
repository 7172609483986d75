"""Condensed transcription of the optimal-profile problem: the joints' jerks are the only unknowns.

* **Joints.**  Each joint's jerk is constant on ``Nc = N / c`` control intervals [t_m, t_m+1).  The joint
  rotation, rate and acceleration at any time are then *linear* in the jerks and exact::

      α(t) = Σ_m j_m [(t - t_m)₊ - (t - t_m+1)₊],   ω(t) = Σ_m j_m [(t - t_m)₊² - (t - t_m+1)₊²] / 2,
      φ(t) = Σ_m j_m [(t - t_m)₊³ - (t - t_m+1)₊³] / 6                              (:func:`kinematic_map`)

  so rest to rest (φ(tm) = move, ω(tm) = α(tm) = 0) and the speed and acceleration limits at the grid
  points are linear constraints on the jerks.
* **Arm.**  The reduced elastic equation (:mod:`taperarm.model.reduced`), driven by those joint motions, is
  integrated from rest by Radau IIA collocation (degree ``d``, order 2d - 1, L-stable: the Ritz basis'
  stiffer coordinates, up to ~0.7 kHz for sy1, are damped instead of resolved) on ``N`` uniform intervals.
  The equation is linear in the elastic state, so one interval is one linear solve for the collocation
  values of η (the rates follow from the collocation derivative): :func:`interval_step`, an SX function
  chained over the intervals with ``mapaccum``.
* **NLP.**  E(tm)/E_ref + w J/J_ref over the 2 Nc jerks with linear constraints: a small dense problem
  (40 unknowns for the default grid) that IPOPT solves with a Gauss-Newton Hessian
  (:class:`taperarm.optimal.problem._JerkProblem`).  Putting the elastic states
  into the NLP as collocation unknowns instead (4000+ unknowns) made the KKT systems ill-conditioned
  through those stiff coordinates and IPOPT stalled.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from taperarm.model import reduced
from taperarm.transient.reduced_engine import radau


@dataclass(frozen=True)
class Grid:
    tm: float
    intervals: int  #: N collocation intervals
    control_every: int  #: c: intervals per constant-jerk control interval
    degree: int  #: d

    @property
    def h(self) -> float:
        return self.tm / self.intervals

    @property
    def controls(self) -> int:
        return self.intervals // self.control_every

    def nodes(self) -> np.ndarray:
        return np.linspace(0.0, self.tm, self.intervals + 1)

    def control_nodes(self) -> np.ndarray:
        return np.linspace(0.0, self.tm, self.controls + 1)

    def collocation_times(self) -> np.ndarray:
        """(N, d): t_k + h τ_j, j = 1..d."""
        tau = radau(self.degree)[0][1:]
        return self.nodes()[:-1, None] + self.h * tau[None, :]


def kinematic_map(grid: Grid, t: np.ndarray) -> np.ndarray:
    """(3, len(t), Nc): φ, ω, α of one joint at times t per unit jerk on each control interval (from rest)."""
    t = np.asarray(t, float).ravel()[:, None]
    tc = grid.control_nodes()
    lo = np.clip(t - tc[None, :-1], 0.0, None)
    hi = np.clip(t - tc[None, 1:], 0.0, None)
    return np.stack([(lo**3 - hi**3) / 6, (lo**2 - hi**2) / 2, lo - hi])


def interval_step(red: reduced.ReducedModel, grid: Grid) -> ca.Function:
    """(η0, η̇0) at t_k, joint values (φ, ω2, α2, ω3, α3) at the d collocation points (5 d, point after
    point; φ = θ3 relative, ω3 and α3 link 2's absolute rate and acceleration) -> (η, η̇) at t_k+1.

    Collocation: η̇_j = Σ_i C_ij η_i / h, η̈_j = Σ_i C_ij η̇_i / h (i = 0..d), reduced equation at every
    point j = 1..d; linear in η_1..d, solved in closed form (SX)."""
    r, d, h = red.size, grid.degree, grid.h
    _, C, D = radau(d)
    e0 = ca.SX.sym("e0", 2 * r)
    kin_in = ca.SX.sym("kin", 5 * d)
    kin = ca.reshape(kin_in, 5, d)
    eta = ca.SX.sym("eta", r, d)

    def collocation_rates(etas):
        return [e0[r:]] + [sum(C[i, j] * etas[i] for i in range(d + 1)) / h for j in range(1, d + 1)]

    etas = [e0[:r]] + [eta[:, j] for j in range(d)]
    rates = collocation_rates(etas)
    res = []
    for j in range(1, d + 1):
        acc = sum(C[i, j] * rates[i] for i in range(d + 1)) / h
        res.append(reduced.residual_force(red, *(kin[q, j - 1] for q in range(5)), etas[j], rates[j], acc, lib=ca))
    res = ca.vertcat(*res)
    x = ca.vec(eta)
    A = ca.jacobian(res, x)
    b = ca.substitute(res, x, ca.DM.zeros(x.shape[0]))
    sol = ca.reshape(ca.solve(A, -b), r, d)
    etas = [e0[:r]] + [sol[:, j] for j in range(d)]
    rates = collocation_rates(etas)
    end = ca.vertcat(sum(D[i] * etas[i] for i in range(d + 1)), sum(D[i] * rates[i] for i in range(d + 1)))
    return ca.Function("interval_step", [e0, kin_in], [end])


def elastic_end_state(red: reduced.ReducedModel, grid: Grid, start_theta3: float, jerks) -> tuple:
    """(η, η̇) at tm for the joint jerks (2, Nc) (casadi symbols or numbers), from rest at the relative angle
    ``start_theta3`` (θ3, rad)."""
    A = kinematic_map(grid, grid.collocation_times())  # (3, N d, Nc), rows time-major: k*d + j
    J2, J3 = jerks[0, :].T, jerks[1, :].T
    phi3 = ca.mtimes(ca.DM(A[0]), J3)  # motor 3's rotation: θ3 - start_theta3
    w2, w3r = ca.mtimes(ca.DM(A[1]), J2), ca.mtimes(ca.DM(A[1]), J3)
    a2, a3r = ca.mtimes(ca.DM(A[2]), J2), ca.mtimes(ca.DM(A[2]), J3)
    # the reduced model takes link 2's absolute rate and acceleration: joint 2's plus joint 3's (relative)
    kin = ca.horzcat(start_theta3 + phi3, w2, a2, w2 + w3r, a2 + a3r).T  # (5, N d)
    N, d = grid.intervals, grid.degree
    kin = ca.reshape(kin, 5 * d, N)  # column k: the d points of interval k, 5 values each
    e_all = interval_step(red, grid).mapaccum("simulate", N)(ca.DM.zeros(2 * red.size), kin)
    end = e_all[:, N - 1]
    return end[:red.size], end[red.size:]


def motion_end_state(red: reduced.ReducedModel, motion, start_theta3: float, rate: float = 100.0,
                     degree: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """(η, η̇) at the motion's tm for any :class:`~taperarm.transient.motions.JointMotion` (numbers; from rest at
    the relative angle ``start_theta3``): the same Radau collocation, on each smooth piece between the motion's
    breakpoints separately (uniform intervals, ``rate`` per second, at least one), each piece's formulas at its
    collocation points — so a trapezoid's acceleration jumps fall on interval ends (for checking the reduced
    model against the full one with profiles other than the OCP's)."""
    state = ca.DM.zeros(2 * red.size)
    for k, (a, b, _) in enumerate(motion.pieces()):
        if b <= a:
            continue
        n = max(1, int(np.ceil((b - a) * rate)))
        grid = Grid(b - a, n, 1, degree)
        t = (a + grid.collocation_times()).ravel()  # time-major: interval after interval, d points each
        phi, w, al = motion.evaluate_pieces(t, np.full(t.size, k))
        kin = np.vstack([start_theta3 + phi[1], w[0], al[0], w[0] + w[1], al[0] + al[1]])  # (5, n d)
        kin = kin.T.reshape(n, 5 * degree).T  # column k: the d points of interval k, 5 values each
        state = interval_step(red, grid).mapaccum("simulate", n)(state, ca.DM(kin))[:, n - 1]
    end = np.asarray(state).ravel()
    return end[:red.size], end[red.size:]
