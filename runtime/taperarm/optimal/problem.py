"""Optimal rest-to-rest motion profiles: a CasADi optimal-control problem that leaves (almost) no
residual vibration, verified with the full model, against trapezoids, a 7th-order polynomial and input
shapers.

Problem (per move: start pose, joint rotations, motion time tm, joint speed/acceleration limits)::

    minimise   E(tm) / E_ref + w ∫ Σ_i j_i² dt / J_ref      (two links: j2² + j3²)
    subject to the arm's equations of motion (reduced, :mod:`taperarm.model.reduced`) driven by the joints,
               θ̈⃛_i = j_i (piecewise-constant jerk),  rest to rest: θ(0) = start, θ(tm) = target,
               θ̇ = θ̈ = 0 at both ends, zero elastic state at t = 0,
               |θ̇_i| <= speed_i, |θ̈_i| <= accel_i (optionally |j_i| <= jerk_i) at every grid point,

with E(tm) = ½ η̇ᵀ Mr η̇ + ½ ηᵀ Kr η the elastic energy left when the motors stop — the energy of the
residual vibration.  Transcription (:mod:`taperarm.optimal.shooting`): the N x intervals/control_every jerks are
the only unknowns, the joint motion is exact and linear in them (so limits and end conditions are linear
constraints: the acceleration, linear between control nodes, is bounded everywhere; the speed, quadratic
between the grid points, only at the nodes and collocation points, 0.1 % inside the limit — it may peak slightly
higher between them, by up to ~0.1 % on coarse grids, which the verification flags), and the reduced arm (:mod:`taperarm.model.reduced`: Ritz basis of 3 modes at the start, middle
and target pose in relative link coordinates, 6 vectors for sy1) is integrated from rest by Radau IIA
collocation (degree 3, 80 intervals); IPOPT with a Gauss-Newton Hessian.  The reduced model is the full
model's equation projected, not a different model; every profile is judged by simulating it with the
full model (:func:`taperarm.transient.simulation.simulate_motion`).

``OcpSettings(stiffening=True)`` (the default, as the full model's; ``False``: without): the reduced model has the
projected geometric stiffening of the rigid motion (:mod:`taperarm.model.reduced`), and
:func:`taperarm.optimal.studies.optimize_case` verifies with the stiffened full model.  Likewise
``OcpSettings(damping="strain-rate")`` (default "rayleigh", the thesis's C u̇): the reduced model has the
projected K_D of the frame-indifferent damping (:mod:`taperarm.transient.strain_rate`), and the verification
simulates with it.

Scaling: a move of amplitude (its largest joint rotation) below 1 rad is solved as one of amplitude 1 — the NLP's
unknowns are the jerks divided by the amplitude, its constraints divided by it: IPOPT's tolerances are absolute,
and a move of 1e-6 deg (2e-8 rad) would otherwise meet them at zero jerk, a profile that does not move.  A larger
move is solved unscaled, as it always was.  The optimum must then end at rest
at the target to :data:`REST_TOLERANCE` of the move (:func:`check_rest_to_rest`), or the solve is refused.

Stages: the minimum-jerk joint profile fixes the scales E_ref, J_ref and starts the energy-optimal solve.
``w`` = 1e-3: the smoothness term regularises the otherwise degenerate optimum (many profiles leave almost
no energy) and keeps the jerk from chattering on the grid.

Diagnostics: ``TAPERARM_IPOPT_PRINT=5`` prints IPOPT's log; ``TAPERARM_OCP_DEBUG=1`` one line per solve.
"""
from __future__ import annotations

import contextlib
import io
import os
import sys
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from taperarm.core.errors import TaperarmError, counted
from taperarm.core.limits import (check_angles, check_cap, check_flag, check_integer, check_positive, check_real,
                                  finite_number, is_real_number)
from taperarm.model.arm import ArmModel
from taperarm.model.joint_names import joint_numbers
from taperarm.transient import motions
from taperarm.transient.motions import JointMotion
from taperarm.transient.strain_rate import DAMPINGS, check_damping
from taperarm.model import reduced
from . import shooting


CANDIDATES = ("optimal", "trapezoid_k1", "trapezoid_k2", "trapezoid_k3", "trapezoid_k4", "poly7", "zv", "zvd", "ei")
LIMIT_MARGIN = 0.999  #: the OCP keeps 0.1% inside the limits: the speed between grid points may peak slightly higher
#: the optimum's end state (rotation, speed, acceleration at tm) must match rest at the target to this fraction of
#: the move's amplitude (over 1, tm, tm² for the three): IPOPT meets the linear end conditions to ~1e-15 of it
REST_TOLERANCE = 1e-6
#: the fewest OCP intervals accepted (:func:`check_intervals`): 16 (4 jerks per joint) leaves every one of the 16
#: acceptance cases (sy1 exact and stepped, FF / FS / FR / SR, tm = 3 and 1.5 s, the default limits)
#: Infeasible_Problem_Detected, fewer also Not_Enough_Degrees_Of_Freedom; 20 solves them all
MIN_INTERVALS = 20
MAX_DEGREE = shooting.MAX_DEGREE  #: the highest Radau degree (CasADi's collocation points go up to 9)
#: the most IPOPT iterations (IPOPT's option is a 32-bit integer)
MAX_ITER = 2**31 - 1
#: slack of :meth:`Limits.admit`, relative and absolute (rad/s, rad/s²): IPOPT meets bounds to ~1e-8, which matters
#: for a zero limit (a joint that does not move), and the trapezoids that define the default limits meet them exactly
WITHIN_SLACK = 1e-6
#: the largest smoothness weight w of the objective E / E_ref + w J / J_ref: at w = 1 the jerk term weighs as
#: much as the residual energy at the minimum-jerk start; beyond, the optimum tends to the minimum-jerk profile
#: itself (measured on sy1 FR at tm = 1 s: w = 10 leaves 1/128 of E_ref, w = 1e6 all of it, w = 1e300 fails)
MAX_SMOOTH_WEIGHT = 1.0
#: IPOPT's Hessian options of :class:`OcpSettings` and its barrier-parameter updates
HESSIANS = ("gauss-newton", "limited-memory")
MU_STRATEGIES = ("adaptive", "monotone")


def real_array(value) -> np.ndarray | None:
    """``value`` (a number or a nested sequence of them) as a float array when every entry is a real number
    (:func:`taperarm.core.limits.is_real_number`: not a bool, a text or None), else None."""
    if isinstance(value, (str, bytes)):
        return None
    try:
        entries = np.asarray(value, dtype=object)
    except (TypeError, ValueError):
        return None
    return entries.astype(float) if all(is_real_number(x) for x in entries.ravel()) else None


def joint_number(q: int, joints: int) -> int:
    """The number a message gives joint ``q`` (0-based) of an arm of ``joints`` joints: the thesis's 2 and 3 for
    two links (θ2, θ3), 1..N otherwise (q1..qN)."""
    return joint_numbers(joints)[q]


@dataclass(frozen=True)
class Limits:
    """Per-joint limits, one value per joint (two links: joint 2, joint 3): speed (rad/s), acceleration
    (rad/s²), jerk (rad/s³) or None."""

    speed: tuple[float, ...]
    accel: tuple[float, ...]
    jerk: tuple[float, ...] | None = None

    def __post_init__(self):
        def values(v):  # the per-joint values as floats, or None when they are not a sequence of real numbers
            try:
                return None if isinstance(v, str) or not all(is_real_number(x) for x in v) else \
                    tuple(float(x) for x in v)
            except TypeError:
                return None

        speed = values(self.speed)
        joints = len(speed) if speed else 2
        for name in ("speed", "accel", "jerk"):
            v = getattr(self, name)
            if v is None and name == "jerk":
                continue
            got = values(v)
            if got is None or len(got) != joints or not all(np.isfinite(x) and x >= 0 for x in got):
                count = "two" if joints == 2 else f"{joints}"
                raise TaperarmError(f"joint {name} limits must be {count} finite values >= 0 (one per joint, rad), "
                                    f"got {v!r}")
            object.__setattr__(self, name, got)  # a copy of floats: the caller's array changed later changes nothing

    @property
    def joints(self) -> int:
        return len(self.speed)

    def admit(self, peak_speed, peak_accel, peak_jerk=None) -> bool:
        """Whether per-joint peak |speed|, |acceleration| and, where a jerk limit is set, |jerk| respect the
        limits (to :data:`WITHIN_SLACK`).  With a jerk limit, ``peak_jerk`` must be given (inf where the
        acceleration jumps, as a trapezoid's does): a profile whose jerk is unknown is not admitted.  A peak
        that is not one real number per joint (or is NaN) is refused in one line, not read as a verdict."""
        def ok(what, peak, limit):
            values = real_array(peak)
            if values is None or values.shape != (self.joints,) or np.isnan(values).any():
                raise TaperarmError(f"peak {what} must be {self.joints} real numbers (one per joint), got {peak!r}")
            return bool(np.all(values <= np.asarray(limit, float) * (1 + WITHIN_SLACK) + WITHIN_SLACK))

        speed_ok, accel_ok = ok("speed", peak_speed, self.speed), ok("acceleration", peak_accel, self.accel)
        if self.jerk is not None and (peak_jerk is None or not ok("jerk", peak_jerk, self.jerk)):
            return False
        return speed_ok and accel_ok


@dataclass(frozen=True)
class OcpSettings:
    """The transcription's grid, the objective's weights and IPOPT's options of :func:`solve_ocp`, each refused in
    one line naming the field where the settings are made (:meth:`__post_init__`)."""

    intervals: int = 80  #: Radau intervals of the reduced simulation
    control_every: int = 4  #: Radau intervals per constant-jerk control interval (20 jerks per joint)
    degree: int = 3
    modes: int = 3  #: natural modes per sampled pose in the Ritz basis
    smooth_weight: float = 1e-3  #: w of the objective, in (0, :data:`MAX_SMOOTH_WEIGHT`]
    robust: float = 0.0  #: δ > 0: minimise the mean residual energy of models with all frequencies x (1-δ, 1, 1+δ)
    #: δa > 0 (the default 0.03): the mean also takes the move scaled by 1 - δa and 1 + δa (each energy divided
    #: by the amplitude squared) — a profile whose residual is stationary in the move's amplitude.  What the
    #: linear model leaves out at these moves is of second order in the amplitude, and such a profile leaves
    #: less of it on a nonlinear arm (docs/validation.md, "The optimal profiles on a nonlinear arm"); 0: the
    #: nominal move alone
    robust_amplitude: float = 0.03
    #: "gauss-newton" (the default) or "limited-memory" (IPOPT's L-BFGS: the benchmark's reference)
    hessian: str = "gauss-newton"
    #: IPOPT's barrier update: "adaptive" (the default: 12-20 iterations on the 16 acceptance cases) or
    #: "monotone" (IPOPT's own default: 19-45 iterations to the same optimum, docs/performance.md)
    mu_strategy: str = "adaptive"
    #: the reduced model with the geometric stiffening of the rigid motion (:mod:`taperarm.model.reduced`; the
    #: default, as the full model's); :func:`taperarm.optimal.studies.optimize_case` verifies with the full model
    #: stiffened or not alike (``False``: both without)
    stiffening: bool = True
    #: the damping form (:data:`taperarm.transient.strain_rate.DAMPINGS`): "rayleigh" (the default, the thesis's
    #: C u̇) or "strain-rate" (its frame-indifferent form, projected into the reduced model,
    #: :mod:`taperarm.model.reduced`); :func:`taperarm.optimal.studies.optimize_case` verifies with the same
    damping: str = "rayleigh"

    def __post_init__(self):
        for name, allowed in (("damping", DAMPINGS), ("hessian", HESSIANS), ("mu_strategy", MU_STRATEGIES)):
            value = getattr(self, name)
            # a damping name is checked by check_damping (its own message); any other text here
            if not (isinstance(value, str) and (name == "damping" or value in allowed)):
                raise TaperarmError(f"OCP {name} must be one of {', '.join(map(repr, allowed))}, got {value!r}")
        check_damping(self.damping)
        for name in ("intervals", "control_every", "degree", "modes", "max_iter"):
            check_integer(f"OCP {name}", getattr(self, name))
        check_cap("INTERVALS", self.intervals, "OCP intervals")  # the NLP grows with them (the CLI's cap)
        if self.degree > MAX_DEGREE:
            raise TaperarmError(f"OCP degree must be at most {MAX_DEGREE} (Radau collocation), got {self.degree!r}")
        if self.max_iter > MAX_ITER:
            raise TaperarmError(f"OCP max_iter must be at most {MAX_ITER} (IPOPT's integer), got {self.max_iter!r}")
        weight = finite_number(self.smooth_weight)
        if weight is None or not 0 < weight <= MAX_SMOOTH_WEIGHT:
            raise TaperarmError(f"OCP smooth_weight must be a finite number > 0 and at most {MAX_SMOOTH_WEIGHT:g} "
                                f"(the jerk term would outweigh the residual energy), got {self.smooth_weight!r}")
        tol = finite_number(self.tol)
        if tol is None or not 0 < tol < 1:
            raise TaperarmError(f"OCP tol must be a finite number in (0, 1) (IPOPT's relative convergence "
                                f"tolerance), got {self.tol!r}")
        check_flag("OCP stiffening", self.stiffening)
        for name in ("robust", "robust_amplitude"):
            check_real(f"OCP {name}", getattr(self, name))
        if self.intervals % self.control_every:
            raise TaperarmError(f"OCP intervals ({self.intervals}) must be a multiple of control_every "
                                f"({self.control_every})")
        if not (0.0 <= self.robust < 0.5):
            raise TaperarmError(f"robust frequency error must be in [0, 0.5), got {self.robust!r}")
        if not (0.0 <= self.robust_amplitude < 0.5):
            raise TaperarmError(f"robust amplitude must be in [0, 0.5), got {self.robust_amplitude!r}")
    max_iter: int = 3000  #: IPOPT's iteration limit per stage, from 1 to :data:`MAX_ITER`
    tol: float = 1e-6  #: IPOPT's relative convergence tolerance, in (0, 1)


@dataclass(eq=False)
class OcpSolution:
    motion: JointMotion
    status: str
    solve_time_s: float
    predicted_energy: float  #: E(tm) of the reduced model on the move (J; the robustness scenarios aside)
    reference_energy: float  #: E(tm) of the minimum-jerk profile (J)
    iterations: int


# ---------------------------------------------------------------------------------------------- transcription
#: IPOPT's "acceptable" termination (a point meeting 1e-5 for 5 iterations while the objective changes by
#: < 1e-6 relative); the profile is judged by the full-model simulation either way.
_ACCEPTABLE = {"ipopt.acceptable_tol": 1e-5, "ipopt.acceptable_iter": 5, "ipopt.acceptable_obj_change_tol": 1e-6}


class _NumpyFunction(ca.Callback):
    """A CasADi function of x (n) evaluated by numpy: ``fn(x)`` returns arrays of the ``shapes``."""

    def __init__(self, name: str, n: int, shapes, fn):
        ca.Callback.__init__(self)
        self._n, self._shapes, self._fn = n, list(shapes), fn
        self.construct(name, {"enable_fd": False})

    def get_n_in(self):
        return 1

    def get_n_out(self):
        return len(self._shapes)

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self._n, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(*self._shapes[i])

    def eval(self, arg):
        return [ca.DM(np.reshape(v, shape)) for v, shape in zip(self._fn(np.asarray(arg[0]).ravel()), self._shapes)]


def scenarios(red, grid: shooting.Grid, start_relative, settings: OcpSettings) -> "_TerminalEnergy":
    """The end-state maps whose mean terminal energy the OCP minimises: the reduced model on the move (the
    nominal one); with ``robust`` = δ the models with every frequency x 1 ± δ beside it; with
    ``robust_amplitude`` = δa the move scaled by 1 ± δa (:class:`shooting.JerkEndState`'s ``amplitude``)."""
    delta, amp = settings.robust, settings.robust_amplitude
    models = [red] if delta == 0 else [reduced.with_frequencies_scaled(red, f) for f in (1 - delta, 1.0, 1 + delta)]
    maps = [shooting.JerkEndState(m, grid, start_relative) for m in models]
    nominal = len(maps) // 2
    if amp:
        maps += [shooting.JerkEndState(red, grid, start_relative, amplitude=a) for a in (1 - amp, 1 + amp)]
    return _TerminalEnergy(maps, nominal)


@dataclass(eq=False)
class _TerminalEnergy:
    """E(x): the reduced models' mean terminal energy ½ η̇ᵀ Mr η̇ + ½ ηᵀ Kr η (:func:`reduced.terminal_energy`)
    of the jerks x, its gradient and its Gauss-Newton Hessian Σ (Dηᵀ Kr Dη + Dη̇ᵀ Mr Dη̇) / models, from
    the end state's Jacobian D (:class:`shooting.JerkEndState`); the last point's derivatives are kept, since
    IPOPT asks for the gradient and the Hessian at the same point."""

    models: list  #: [shooting.JerkEndState]
    nominal: int = 0  #: the index of the reduced model on the move itself
    _last: tuple = (None, None)

    def value(self, x) -> float:
        return float(np.mean([reduced.terminal_energy(m.red, *np.split(m(x), 2)) for m in self.models]))

    def nominal_value(self, x) -> float:
        """E(tm) of the reduced model on the move itself (without the robustness scenarios)."""
        m = self.models[self.nominal]
        return float(reduced.terminal_energy(m.red, *np.split(m(x), 2)))

    def derivatives(self, x) -> tuple[float, np.ndarray, np.ndarray]:
        x = np.asarray(x, float)
        if self._last[0] is not None and np.array_equal(self._last[0], x):
            return self._last[1]
        E, grad, H = 0.0, 0.0, 0.0
        for m in self.models:
            r = m.red.size
            end, D = m(x, jacobian=True)
            Mt, Kr = m.red.target_mass, m.red.stiffness
            E += reduced.terminal_energy(m.red, end[:r], end[r:])
            grad = grad + D[:r].T @ (Kr @ end[:r]) + D[r:].T @ (Mt @ end[r:])
            H = H + D[:r].T @ Kr @ D[:r] + D[r:].T @ Mt @ D[r:]
        n = len(self.models)
        self._last = (x.copy(), (E / n, grad / n, H / n))
        return self._last[1]


@dataclass(eq=False)
class _JerkProblem:
    """The condensed problem of :mod:`taperarm.optimal.shooting`: unknowns x = (jerks of each joint, joint 1's
    first; two links: of joint 2, of joint 3),
    linear constraints g = G x (speeds and accelerations at every node and collocation point, the end
    state), objective p0 E(x) + p1 J(x) with E the reduced model's terminal energy (with ``robust`` = δ > 0:
    the mean over the models with every frequency x 1-δ, 1, 1+δ — the optimal-control analogue of ZVD/EI
    shapers) and J = h c Σ x² the jerk integral.

    E, its gradient and its Hessian are evaluated by numpy (:class:`_TerminalEnergy`: one batched
    collocation pass, its adjoint for the end state's Jacobian) and handed to IPOPT as CasADi callbacks.

    Hessian: Gauss-Newton.  E = ½ η̇ᵀ Mr η̇ + ½ ηᵀ Kr η is a sum of squares of the end state, so
    p0 (Dηᵀ Kr Dη + Dη̇ᵀ Mr Dη̇) + 2 p1 h c I (D: the end state's Jacobian in x) is positive semidefinite
    and exact where the end state is linear in the jerks; the constraints are linear."""

    grid: shooting.Grid
    G: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray
    energy: _TerminalEnergy
    scale: float = 1.0  #: the move's amplitude (rad), at most 1: the NLP's unknowns are x / scale (module docstring)

    @classmethod
    def build(cls, red, start, move, tm, limits: Limits, settings: OcpSettings) -> "_JerkProblem":
        N, c = settings.intervals, settings.control_every
        grid = shooting.Grid(tm, N, c, settings.degree)
        Nc = grid.controls
        t = np.concatenate([grid.nodes(), grid.collocation_times().ravel()])
        K = shooting.kinematic_map(grid, t)
        Kend = shooting.kinematic_map(grid, [tm])[:, 0, :]  # (3, Nc)
        # the acceleration is linear between control nodes: bounded there, it is bounded everywhere
        Kacc = shooting.kinematic_map(grid, grid.control_nodes())[2]
        joints = len(move)
        jerk = np.asarray(limits.jerk if limits.jerk is not None else (np.inf,) * joints, float)
        lbx = np.concatenate([np.full(Nc, -jerk[q]) for q in range(joints)])
        rows, lo, hi = [], [], []
        for q in range(joints):  # each joint's rotation, relative to the previous link (two links: joint 2, 3)
            speed, accel = LIMIT_MARGIN * limits.speed[q], LIMIT_MARGIN * limits.accel[q]
            if speed == 0 or accel == 0:  # a joint held still (one that must move is refused by check_feasible)
                lbx[q * Nc:(q + 1) * Nc] = 0.0
                continue
            for A, bound in ((K[1], speed), (Kacc, accel)):
                rows.append(_on_joint(A, q, joints))
                lo.append(np.full(A.shape[0], -bound))
                hi.append(np.full(A.shape[0], bound))
            rows.append(_on_joint(Kend, q, joints))  # rest to rest: φ(tm) = move, ω(tm) = α(tm) = 0
            lo.append(np.array([move[q], 0.0, 0.0]))
            hi.append(lo[-1])
        energy = scenarios(red, grid, relative_start(start), settings)
        return cls(grid, np.vstack(rows), np.concatenate(lo), np.concatenate(hi), lbx, np.abs(lbx), energy,
                   min(1.0, float(np.max(np.abs(move)))))

    def jerk_cost(self, xv) -> float:
        return self.grid.h * self.grid.control_every * float(np.sum(np.square(xv)))

    def solve(self, weights, x0, settings: OcpSettings, name: str):
        """Minimise weights[0] E + weights[1] J from x0 (weights[0] = 0: J alone, a QP).

        The NLP's unknowns are y = x / :attr:`scale` and its constraints are divided by it: a move of amplitude at
        least 1 for IPOPT's absolute tolerances; J is written in y as well (J / scale²), the weights scaling it back.
        CasADi's warnings (e.g. an overconstrained NLP) are kept off stderr, the failure being reported as one
        line; ``TAPERARM_OCP_DEBUG`` prints them."""
        a = self.scale
        n = self.G.shape[1]
        y, p = ca.MX.sym("jerk", n), ca.MX.sym("p", 2)
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", self.G.shape[0])
        hc = self.grid.h * self.grid.control_every  # J(y) = hc |y|^2 = J(x) / a^2
        f = f_at_grad = p[1] * hc * ca.sumsqr(y)
        grad, H = p[1] * 2 * hc * y, p[1] * 2 * hc * ca.DM.eye(n)
        callbacks = []  # alive until the solve returns
        if weights[0]:
            value = _NumpyFunction(f"{name}_energy", n, [(1, 1)], lambda yv: [self.energy.value(a * yv)])

            def derivatives(yv):
                E, gE, HE = self.energy.derivatives(a * yv)
                return E, a * gE, (a * a) * HE

            derivs = _NumpyFunction(f"{name}_energy_derivatives", n, [(1, 1), (n, 1), (n, n)], derivatives)
            callbacks += [value, derivs]
            E, gE, HE = derivs(y)
            f, f_at_grad = f + p[0] * value(y), f_at_grad + p[0] * E
            grad, H = grad + p[0] * gE, H + p[0] * HE
        opts = {"print_time": False, "ipopt.print_level": int(os.environ.get("TAPERARM_IPOPT_PRINT", "0")),
                "ipopt.sb": "yes", "ipopt.max_iter": settings.max_iter, "ipopt.tol": settings.tol,
                "ipopt.bound_relax_factor": 0.0, "ipopt.mu_strategy": settings.mu_strategy, **_ACCEPTABLE,
                "no_nlp_grad": True, "calc_lam_p": False,  # CasADi does not differentiate the callbacks
                "grad_f": ca.Function("grad_f", [y, p], [f_at_grad, grad]),
                "hess_lag": ca.Function("hess_lag", [y, p, lam_f, lam_g], [ca.triu(lam_f * H)])}
        if settings.hessian == "limited-memory" and weights[0]:
            opts["ipopt.hessian_approximation"] = "limited-memory"
            del opts["hess_lag"]
        prob = {"x": y, "f": f, "g": ca.mtimes(ca.DM(self.G), y), "p": p}
        warnings = io.StringIO()
        with contextlib.redirect_stderr(warnings):
            solver = ca.nlpsol(name, "ipopt", prob, opts)
            sol = solver(x0=np.asarray(x0, float) / a, lbx=self.lbx / a, ubx=self.ubx / a, lbg=self.lbg / a,
                         ubg=self.ubg / a, p=list(weights))
        stats = solver.stats()
        if os.environ.get("TAPERARM_OCP_DEBUG"):
            sys.stderr.write(warnings.getvalue())
            print("ipopt", name, stats["return_status"], stats["iter_count"],
                  {k: round(v, 3) for k, v in stats.items() if k.startswith("t_wall") and v > 0.01})
        if not stats["success"]:
            raise TaperarmError(f"IPOPT failed ({name}): {stats['return_status']}")
        return a * np.asarray(sol["x"]).ravel(), stats

    def minimum_jerk(self, settings: OcpSettings):
        """Stage 1: the minimum-jerk rest-to-rest profile within the limits (a convex QP)."""
        return self.solve((0.0, 1.0), np.zeros(self.G.shape[1]), settings, "min_jerk")

    def motion(self, xv: np.ndarray) -> JointMotion:
        grid, Nc = self.grid, self.grid.controls
        J = xv.reshape(-1, Nc)
        K = shooting.kinematic_map(grid, grid.control_nodes())  # (3, Nc+1, Nc)
        phi, omega, alpha = (np.stack([K[i] @ j for j in J]) for i in range(3))
        return motions.piecewise_jerk_motion(grid.control_nodes(), phi, omega, alpha, J, name="optimal")


def check_intervals(intervals: int, control_every: int = 4, what: str = "OCP intervals") -> None:
    """Refuse a grid IPOPT cannot solve: ``intervals`` not a positive multiple of ``control_every``, or fewer
    than :data:`MIN_INTERVALS` (too few jerks for the rest-to-rest conditions under the limits)."""
    if intervals < control_every or intervals % control_every:
        raise TaperarmError(f"{what} must be a positive multiple of {control_every}, got {intervals}")
    if intervals < MIN_INTERVALS:
        raise TaperarmError(f"{what} must be at least {MIN_INTERVALS}, got {intervals}: fewer leave too few jerks "
                            "(one per joint per control interval) for a rest-to-rest move within the limits")


def check_rest_to_rest(motion: JointMotion, move, tm: float) -> None:
    """Refuse an optimum that does not end at rest at the target: its rotation at tm must equal ``move`` (rad)
    and its speed and acceleration there be zero, each to :data:`REST_TOLERANCE` of the move's amplitude (over
    1, tm, tm²).  The verification of the optimum; a solver that stops short (e.g. at tolerances the move
    meets without moving) would otherwise hand back a profile that does not make the move."""
    if not isinstance(motion, JointMotion):
        raise TaperarmError(f"check_rest_to_rest takes a JointMotion, got {type(motion).__name__}")
    tm = check_positive("tm", tm)
    if abs(tm - motion.tm) > 1e-12 * motion.tm:
        raise TaperarmError(f"tm = {tm:g} s is not the motion's tm = {motion.tm:g} s")
    move = joint_angles("move", move, motion.joints)
    amp = float(np.max(np.abs(move)))
    phi, omega, alpha = (x[:, 0] for x in motion.evaluate_pieces(np.array([tm]),
                                                                 np.array([len(motion.breakpoints)])))
    for what, got, want, scale, unit in (("rotation", phi, move, amp, "deg"), ("speed", omega, 0 * move, amp / tm,
                                                                              "deg/s"),
                                         ("acceleration", alpha, 0 * move, amp / tm**2, "deg/s^2")):
        err = np.abs(got - want)
        if not np.all(err <= REST_TOLERANCE * scale):
            q = int(np.argmax(err))
            target = f"{np.rad2deg(want[q]):g} {unit}"
            raise TaperarmError(f"the optimal profile does not end at rest at the target: joint "
                                f"{joint_number(q, move.size)}'s {what} at tm = {tm:g} s is "
                                f"{np.rad2deg(got[q]):.6g} {unit}, not {target} (IPOPT stopped at "
                                f"{np.rad2deg(err[q]):.3g} {unit} off, more than {REST_TOLERANCE:g} of the move's "
                                f"{np.rad2deg(amp):g} deg)")


def joint_angles(what: str, values, joints: int) -> np.ndarray:
    """``values`` as ``joints`` finite angles (rad) within the angle cap of the command line (ten turns), refused in
    one line naming ``what`` ("start pose", "move") otherwise."""
    try:
        ok = not isinstance(values, str) and len(values) == joints and all(is_real_number(x) for x in values)
    except TypeError:
        ok = False
    if not ok or not np.all(np.isfinite(np.asarray(values, float))):
        raise TaperarmError(f"{what} must be {counted(joints, 'finite joint angle')} (rad), got {values!r}")
    out = np.array(values, float)
    check_angles(f"{what} (deg)", np.rad2deg(out))
    return out


def check_arm(arm) -> ArmModel:
    """``arm``, refused in one line unless it is an :class:`~taperarm.model.arm.ArmModel`."""
    if not isinstance(arm, ArmModel):
        raise TaperarmError(f"the arm must be an ArmModel (taperarm.build_model), got {type(arm).__name__}")
    return arm


def check_settings(settings) -> OcpSettings:
    """``settings``, refused in one line unless they are an :class:`OcpSettings`."""
    if not isinstance(settings, OcpSettings):
        raise TaperarmError(f"settings must be an OcpSettings, got {type(settings).__name__}")
    return settings


def check_reduced(red) -> reduced.ReducedModel:
    """``red``, refused in one line unless it is a :class:`~taperarm.model.reduced.ReducedModel`."""
    if not isinstance(red, reduced.ReducedModel):
        raise TaperarmError(f"red must be a reduced model (taperarm.model.reduced.reduce), got {type(red).__name__}")
    return red


def move_angles(joints: int, start, move) -> tuple[np.ndarray, np.ndarray]:
    """(start, move) of a move of ``joints`` joints (rad): each one finite angle per joint within the angle cap,
    the move turning at least one joint (a move of 0 has no profile: its residual energy is 0 whatever the
    jerks), refused in one line otherwise."""
    start, move = joint_angles("start pose", start, joints), joint_angles("move", move, joints)
    if not np.any(move):
        raise TaperarmError(f"move must turn at least one joint, got {tuple(float(x) for x in move)!r}")
    return start, move


def check_move(arm, start, move) -> tuple[np.ndarray, np.ndarray]:
    """(start, move) of a move of ``arm`` (rad): ``arm`` an :class:`~taperarm.model.arm.ArmModel`
    (:func:`check_arm`), the angles one per link (:func:`move_angles`)."""
    return move_angles(check_arm(arm).layout.n_links, start, move)


def rigid_min_time(move: float, speed: float, accel: float, jerk: float | None = None) -> float:
    """Shortest time a rigid joint needs for ``move`` rad under speed/acceleration limits (bang-coast-bang)
    and, if ``jerk`` is given, a jerk limit (the 7-segment profile; the jerk alone needs 32 |move| / T³ <= jerk).

    >>> rigid_min_time(1.0, speed=2.0, accel=1.0)      # never reaches the speed: 2 sqrt(move/accel)
    2.0
    >>> rigid_min_time(4.0, speed=1.0, accel=1.0)      # 1 s up, 3 s at speed, 1 s down
    5.0
    >>> round(rigid_min_time(4.0, speed=1e9, accel=1e9, jerk=1.0), 12) == round((32 * 4.0) ** (1 / 3), 12)
    True
    """
    for what, value in (("move", move), ("speed limit", speed), ("acceleration limit", accel),
                        ("jerk limit", 0.0 if jerk is None else jerk)):
        if finite_number(value) is None:
            raise TaperarmError(f"rigid_min_time: the {what} must be a finite number, got {value!r}")
    move = abs(move)
    if move == 0:
        return 0.0
    for what, value in (("speed limit", speed), ("acceleration limit", accel), ("jerk limit", jerk)):
        if value is not None and not value > 0:
            raise TaperarmError(f"rigid_min_time: the {what} of a joint that must move must be > 0, got {value!r}")
    if jerk is None:
        t_acc = speed / accel
        if accel * t_acc**2 >= move:  # never reaches the speed limit
            return float(2 * np.sqrt(move / accel))
        return float(2 * t_acc + (move - accel * t_acc**2) / speed)

    def ramp(v):  # the time from rest to the speed v at the fastest (jerk, then acceleration limited)
        return v / accel + accel / jerk if v * jerk >= accel * accel else 2 * np.sqrt(v / jerk)

    # with the peak speed v the move takes ramp(v) + move / v (up, coast, down), decreasing in v while the
    # ramps fit (v ramp(v) <= move): v is the speed limit or the largest v whose ramps fill the move
    v = speed
    if v * ramp(v) > move:
        lo, hi = 0.0, v
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if mid * ramp(mid) <= move else (lo, mid)
        v = lo
    return float(ramp(v) + move / v)


def check_feasible(limits, move, tm: float) -> None:
    """Refuse a ``move`` (rad, one rotation per joint) that ``limits`` cannot make in ``tm`` seconds even on a rigid
    arm: a joint that must move with a zero speed, acceleration or jerk limit, or one whose rigid minimum time
    under its limits (:func:`rigid_min_time`; the jerk alone needs 32 |move| / tm³) exceeds ``tm``.  Checked
    before any solve, which IPOPT would only fail slowly (Infeasible_Problem_Detected)."""
    if not isinstance(limits, Limits):
        raise TaperarmError(f"limits must be a taperarm.optimal.Limits, got {type(limits).__name__}")
    move = joint_angles("move", move, limits.joints)
    tm = check_positive("tm", tm)
    joints = move.size
    jerks = limits.jerk if limits.jerk is not None else (None,) * joints
    for q, (m, s, a, j) in enumerate(zip(move, limits.speed, limits.accel, jerks)):
        if m == 0:
            continue
        name = joint_number(q, joints)
        zero = next((what for what, v in (("speed", s), ("acceleration", a), ("jerk", j)) if v == 0), None)
        if zero is not None:
            raise TaperarmError(f"joint {name} must move {np.rad2deg(m):g} deg but its {zero} limit is 0")
        t_min = rigid_min_time(m, s, a, j)
        if t_min > tm:
            jerk = "" if j is None else f", jerk {np.rad2deg(j):g} deg/s^3"
            raise TaperarmError(f"joint {name} cannot move {abs(np.rad2deg(m)):g} deg in tm = {tm:g} s under speed "
                                f"{np.rad2deg(s):g} deg/s, accel {np.rad2deg(a):g} deg/s^2{jerk} (a rigid arm needs "
                                f"{t_min:.4g} s)")


def relative_start(start):
    """The relative angles the reduced model takes from a start pose (rad): θ3 of a two-link arm, a number, or
    (q2, ..., qN) — q1 enters no matrix in link axes."""
    start = np.asarray(start, float)
    return float(start[1]) if start.size == 2 else start[1:]


def _on_joint(A: np.ndarray, q: int, joints: int = 2) -> np.ndarray:
    """Rows acting on joint q's jerks (columns q Nc .. (q+1) Nc of x)."""
    out = np.zeros((A.shape[0], joints * A.shape[1]))
    out[:, q * A.shape[1]:(q + 1) * A.shape[1]] = A
    return out


def reduced_model(arm, start, move, settings: OcpSettings = OcpSettings()) -> reduced.ReducedModel:
    """The reduced model of the OCP of the move ``start`` + ``move`` (rad): :func:`taperarm.model.reduced.reduce`
    with ``settings.modes`` and the physics of ``settings`` (``stiffening``, ``damping``)."""
    start, move = check_move(arm, start, move)
    check_settings(settings)
    if settings.modes > arm.n_dofs:
        raise TaperarmError(f"OCP modes = {settings.modes} exceeds the arm's {arm.n_dofs} DOFs")
    rel = relative_start(start)
    return reduced.reduce(arm, rel, rel + relative_start(np.asarray(move, float)), settings.modes,
                          stiffening=settings.stiffening, strain_rate=settings.damping == "strain-rate")


def check_problem(limits, settings, red, joints: int) -> None:
    """Refuse, in one line, ``limits`` that are not a :class:`Limits` of ``joints`` joints, ``settings`` that are not
    an :class:`OcpSettings`, and a ``red`` that is neither None nor a reduced model of ``joints`` links."""
    if not isinstance(limits, Limits):
        raise TaperarmError(f"limits must be a taperarm.optimal.Limits, got {type(limits).__name__}")
    if limits.joints != joints:
        raise TaperarmError(f"the limits are for {counted(limits.joints, 'joint')}, the move has {joints}")
    check_settings(settings)
    if red is not None and (not isinstance(red, reduced.ReducedModel) or red.links != joints):
        what = f"one of {counted(red.links, 'link')}" if isinstance(red, reduced.ReducedModel) else type(red).__name__
        raise TaperarmError(f"red must be the reduced model of the move's arm ({counted(joints, 'link')}), got {what}")


def solve_ocp(arm, start, move, tm: float, limits: Limits, settings: OcpSettings = OcpSettings(),
              red: reduced.ReducedModel | None = None) -> OcpSolution:
    """Energy-optimal profile for the move ``start`` (θ2, θ3 rel; or q1..qN of an arm of N links; rad) + ``move``
    in ``tm`` seconds.

    Stage 1: the minimum-jerk joint profile, whose residual energy E_ref and jerk integral J_ref scale
    stage 2: minimise E/E_ref + w J/J_ref from there.  ``red`` (default: :func:`taperarm.model.reduced.reduce`
    of the move, with ``settings.stiffening`` and ``settings.damping``: :func:`reduced_model`) is used as given.
    A move the limits cannot make in ``tm`` even on a rigid arm is refused before any work (:func:`check_feasible`)."""
    tm = check_positive("tm", tm)
    start, move = check_move(arm, start, move)
    check_problem(limits, settings, red, move.size)
    check_feasible(limits, move, tm)
    if red is None:
        red = reduced_model(arm, start, move, settings)
    t0 = time.perf_counter()
    prob = _JerkProblem.build(red, start, move, tm, limits, settings)
    x_mj, st1 = prob.minimum_jerk(settings)
    J_ref = max(prob.jerk_cost(x_mj / prob.scale), 1e-300)  # in the NLP's unknowns (_JerkProblem.solve)
    E_ref = max(prob.energy.value(x_mj), 1e-300)
    xv, st2 = prob.solve((1.0 / E_ref, settings.smooth_weight / J_ref), x_mj, settings, "min_energy")
    elapsed = time.perf_counter() - t0
    iters = sum(int(s["iter_count"]) for s in (st1, st2))
    motion = prob.motion(xv)
    check_rest_to_rest(motion, move, tm)
    return OcpSolution(motion, st2["return_status"], elapsed, prob.energy.nominal_value(xv),
                       prob.energy.nominal_value(x_mj), iters)


def reduced_energy_of(red, start, move, tm, limits, settings: OcpSettings = OcpSettings()):
    """(minimum-jerk motion, E(tm) of the reduced model for it): stage 1 alone (for tests), its arguments checked
    as :func:`solve_ocp`'s."""
    tm = check_positive("tm", tm)
    start, move = move_angles(check_reduced(red).links, start, move)
    check_problem(limits, settings, red, move.size)
    check_feasible(limits, move, tm)
    prob = _JerkProblem.build(red, start, move, tm, limits, settings)
    x_mj, _ = prob.minimum_jerk(settings)
    return prob.motion(x_mj), prob.energy.nominal_value(x_mj)
