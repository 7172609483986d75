"""Optimal rest-to-rest motion profiles: a CasADi optimal-control problem that leaves (almost) no
residual vibration, verified with the full model, against trapezoids, a 7th-order polynomial and input
shapers.

Problem (per move: start pose, joint rotations, motion time tm, joint speed/acceleration limits)::

    minimise   E(tm) / E_ref + w ∫ (j2² + j3²) dt / J_ref
    subject to the arm's equations of motion (reduced, :mod:`taperarm.reduced`) driven by the joints,
               θ̈⃛_i = j_i (piecewise-constant jerk),  rest to rest: θ(0) = start, θ(tm) = target,
               θ̇ = θ̈ = 0 at both ends, zero elastic state at t = 0,
               |θ̇_i| <= speed_i, |θ̈_i| <= accel_i (optionally |j_i| <= jerk_i) at every grid point,

with E(tm) = ½ η̇ᵀ Mr η̇ + ½ ηᵀ Kr η the elastic energy left when the motors stop — the energy of the
residual vibration.  Transcription: Radau collocation (degree 3) on ``intervals`` uniform intervals,
implicit dynamics (no matrix is inverted), IPOPT.  The reduced model (Ritz basis in link axes,
7 vectors for sy1) is the full model's equation projected, not a different model; every profile is judged by
simulating it with the full model (:func:`taperarm.transient.simulate_motion`).

Stages: the minimum-jerk joint profile and the arm's (linear) response to it fix the scales E_ref, J_ref
and warm start the energy-optimal solve.  ``w`` = 1e-3: the smoothness term regularises the otherwise
degenerate optimum (many profiles leave almost no energy) and keeps the jerk from chattering on the grid.

Diagnostics: ``TAPERARM_IPOPT_PRINT=5`` prints IPOPT's log; ``TAPERARM_OCP_DEBUG=1`` one line per solve.
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import scipy.sparse.linalg as spla

from . import motions, reduced
from .errors import TaperarmError
from .modal import first_natural_frequency
from .motions import JointMotion
from .profiles import deceleration_time_profile
from .transient import TransientResult, simulate_motion

CANDIDATES = ("optimal", "trapezoid_k1", "trapezoid_k2", "trapezoid_k3", "trapezoid_k4", "poly7", "zv", "zvd", "ei")
LIMIT_MARGIN = 0.999  #: the OCP keeps 0.1% inside the limits: the speed between grid points may peak slightly higher


@dataclass(frozen=True)
class Limits:
    """Per-joint limits (joint 2, joint 3): speed (rad/s), acceleration (rad/s²), jerk (rad/s³) or None."""

    speed: tuple[float, float]
    accel: tuple[float, float]
    jerk: tuple[float, float] | None = None

    def __post_init__(self):
        for name in ("speed", "accel", "jerk"):
            v = getattr(self, name)
            if v is None:
                continue
            if len(v) != 2 or not all(np.isfinite(x) and x >= 0 for x in v):
                raise TaperarmError(f"joint {name} limits must be two finite values >= 0, got {v!r}")


@dataclass(frozen=True)
class OcpSettings:
    intervals: int = 60  #: collocation intervals (the state grid)
    control_every: int = 3  #: collocation intervals per constant-jerk control interval
    degree: int = 3
    modes: int = 3  #: natural modes per sampled pose in the Ritz basis
    smooth_weight: float = 1e-3
    max_iter: int = 3000
    tol: float = 1e-6


@dataclass(eq=False)
class OcpSolution:
    motion: JointMotion
    status: str
    solve_time_s: float
    predicted_energy: float  #: E(tm) of the reduced model (J)
    reference_energy: float  #: E(tm) of the minimum-jerk profile (J)
    iterations: int


# ---------------------------------------------------------------------------------------------- transcription
def _residual_function(red: reduced.ReducedModel) -> ca.Function:
    r = red.size
    sx = [ca.SX.sym(n) for n in ("phi", "w2", "a2", "w3", "a3")]
    eta, etad, etadd = (ca.SX.sym(n, r) for n in ("eta", "etad", "etadd"))
    res = reduced.residual_force(red, *sx, eta, etad, etadd, lib=ca)
    return ca.Function("reduced_residual", [*sx, eta, etad, etadd], [res])


def _eta_scaling(red: reduced.ReducedModel) -> np.ndarray:
    """Scale s_i of the reduced coordinates in the NLP, η_i = s_i ξ_i with s_i = 1/ω_i² (ω_i the target
    modal frequencies): the stiffness term of every row becomes O(1) × ξ_i, so that the stiff
    (quasi-static) Ritz coordinates do not ruin the conditioning of the KKT system."""
    B = reduced.trig(red.phi_target)
    w2 = np.diag(reduced.combine(red.Kr, B)) / np.diag(reduced.combine(red.Mr, B))
    return 1.0 / w2


def _radau(d: int):
    tau = np.append(0.0, ca.collocation_points(d, "radau"))
    C = np.zeros((d + 1, d + 1))
    D = np.zeros(d + 1)
    for j in range(d + 1):
        p = np.poly1d([1.0])
        for r in range(d + 1):
            if r != j:
                p *= np.poly1d([1.0, -tau[r]]) / (tau[j] - tau[r])
        D[j] = p(1.0)
        dp = np.polyder(p)
        for r in range(d + 1):
            C[j, r] = dp(tau[r])
    return tau, C, D


class _NLP:
    """Decision variables with bounds and initial values, and constraints with bounds (SX, nlpsol)."""

    def __init__(self):
        self.w, self.names, self.lbw, self.ubw, self.w0 = [], [], [], [], []
        self.g, self.lbg, self.ubg = [], [], []

    def var(self, name, n, lb=-np.inf, ub=np.inf, init=0.0):
        x = ca.SX.sym(name, n)
        self.w.append(x)
        self.names.append(name)
        for lst, v in ((self.lbw, lb), (self.ubw, ub), (self.w0, init)):
            lst.append(np.broadcast_to(np.asarray(v, float), (n,)).copy())
        return x

    def eq(self, expr):
        self.g.append(expr)
        n = expr.shape[0]
        self.lbg.append(np.zeros(n))
        self.ubg.append(np.zeros(n))

    def flat(self, parts):
        return np.concatenate(parts) if parts else np.zeros(0)


def _kinematic_states(nlp, name, speed, accel):
    """(phi2, phi3, w2, w3, a2, a3): relative joint rotations, speeds, accelerations."""
    inf = np.inf
    lb = [-inf, -inf, -speed[0], -speed[1], -accel[0], -accel[1]]
    ub = [inf, inf, speed[0], speed[1], accel[0], accel[1]]
    return nlp.var(name, 6, lb, ub)


def _transcribe(red, start, move, tm, limits, settings, elastic: bool):
    """Radau collocation of the joint chain (and, if ``elastic``, the reduced arm) as an SX NLP."""
    r = red.size if elastic else 0
    N, d = settings.intervals, settings.degree
    h = tm / N
    tau, C, D = _radau(d)
    speed = LIMIT_MARGIN * np.asarray(limits.speed)
    accel = LIMIT_MARGIN * np.asarray(limits.accel)
    jerk = limits.jerk if limits.jerk is not None else (np.inf, np.inf)
    res_fn = _residual_function(red) if elastic else None
    s = ca.DM(_eta_scaling(red)) if elastic else None
    nlp = _NLP()
    # rest to rest: the end states are fixed through their bounds, so they hold exactly
    X = [nlp.var("X0", 6, 0.0, 0.0)]
    E = [nlp.var("E0", 2 * r, 0.0, 0.0)] if elastic else []
    if N % settings.control_every:
        raise TaperarmError(f"OCP intervals ({N}) must be a multiple of control_every ({settings.control_every})")
    Js = [nlp.var(f"J{c}", 2, -np.asarray(jerk), np.asarray(jerk)) for c in range(N // settings.control_every)]
    for k in range(N):
        Jk = Js[k // settings.control_every]
        Xc = [_kinematic_states(nlp, f"X{k}_{j}", speed, accel) for j in range(1, d + 1)]
        Ec = [nlp.var(f"E{k}_{j}", 2 * r) for j in range(1, d + 1)] if elastic else []
        Xall = [X[k]] + Xc
        Eall = ([E[k]] + Ec) if elastic else []
        for j in range(1, d + 1):
            xp = sum(C[i, j] * Xall[i] for i in range(d + 1)) / h
            x = Xall[j]
            nlp.eq(xp[0:4] - x[2:6])
            nlp.eq(xp[4:6] - Jk)
            if elastic:
                ep = sum(C[i, j] * Eall[i] for i in range(d + 1)) / h
                e = Eall[j]
                xi, xid = e[:r], e[r:]
                nlp.eq(ep[:r] - xid)
                w2, w3 = x[2], x[2] + x[3]
                a2, a3 = x[4], x[4] + x[5]
                nlp.eq(res_fn(start[1] + x[1], w2, a2, w3, a3, s * xi, s * xid, s * ep[r:]))
        if k + 1 < N:
            X.append(_kinematic_states(nlp, f"X{k + 1}", speed, accel))
        else:
            end = np.array([*move, 0, 0, 0, 0], float)
            X.append(nlp.var(f"X{N}", 6, end, end, end))
        nlp.eq(X[k + 1] - sum(D[i] * Xall[i] for i in range(d + 1)))
        if elastic:
            E.append(nlp.var(f"E{k + 1}", 2 * r))
            nlp.eq(E[k + 1] - sum(D[i] * Eall[i] for i in range(d + 1)))
    jerk_cost = h * settings.control_every * ca.sumsqr(ca.vertcat(*Js))
    energy = reduced.terminal_energy(red, s * E[N][:r], s * E[N][r:], lib=ca) if elastic else 0
    return nlp, X, Js, jerk_cost, energy, tau, h


def _solver(nlp, objective, params, settings, name):
    prob = {"x": ca.vertcat(*nlp.w), "f": objective, "g": ca.vertcat(*nlp.g), "p": params}
    opts = {"print_time": False, "ipopt.print_level": int(os.environ.get("TAPERARM_IPOPT_PRINT", "0")),
            "ipopt.sb": "yes", "ipopt.max_iter": settings.max_iter, "ipopt.tol": settings.tol,
            "ipopt.bound_relax_factor": 0.0}
    return ca.nlpsol(name, "ipopt", prob, opts)


def _run(solver, nlp, x0, lbx, ubx, p):
    sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=nlp.flat(nlp.lbg), ubg=nlp.flat(nlp.ubg), p=p)
    stats = solver.stats()
    if os.environ.get("TAPERARM_OCP_DEBUG"):
        print("ipopt", stats["return_status"], stats["iter_count"], {k: round(v, 3) for k, v in stats.items()
                                                                 if k.startswith("t_wall") and v > 0.01})
    if not stats["success"]:
        raise TaperarmError(f"IPOPT failed: {stats['return_status']}")
    return sol, stats


def _index_of(nlp, sym_list):
    """Positions of the given variable blocks inside the flat decision vector."""
    offsets = np.cumsum([0] + [w.shape[0] for w in nlp.w])
    where = {id(w): (offsets[i], offsets[i + 1]) for i, w in enumerate(nlp.w)}
    return [np.arange(*where[id(s)]) for s in sym_list]


def solve_ocp(arm, start, move, tm: float, limits: Limits, settings: OcpSettings = OcpSettings(),
              red: reduced.ReducedModel | None = None) -> OcpSolution:
    """Energy-optimal profile for the move ``start`` (θ2, θ3 rel; rad) + ``move`` in ``tm`` seconds.

    Stage 1a: minimum-jerk joint profile (joint chain only).  Stage 1b: the arm's reduced response to
    it (joints fixed; a linear solve), which gives E_ref.  Stage 2: joints free, minimise E/E_ref + w J/J_ref."""
    if not (np.isfinite(tm) and tm > 0):
        raise TaperarmError(f"motion time tm must be > 0 s, got {tm!r}")
    start = np.asarray(start, float)
    move = np.asarray(move, float)
    if red is None:
        red = reduced.reduce(arm, start[1], start[1] + move[1], settings.modes)
    t0 = time.perf_counter()
    N = settings.intervals
    t_nodes = np.linspace(0.0, tm, N + 1)

    # stage 1a: minimum jerk
    kin, Xk, Jk, jerk_cost, _, tau, h = _transcribe(red, start, move, tm, limits, settings, elastic=False)
    guess = motions.poly7_motion(tm, move)
    x0 = _initial_guess(kin, Xk, guess, t_nodes, tau, h)
    s1 = _solver(kin, jerk_cost, ca.SX.sym("p", 0), settings, "min_jerk")
    sol1, st1 = _run(s1, kin, x0, kin.flat(kin.lbw), kin.flat(kin.ubw), [])
    w_kin = np.asarray(sol1["x"]).ravel()
    J_ref = max(float(sol1["f"]), 1e-300)

    # stage 1b/2: the full problem; p = (energy weight, jerk weight)
    nlp, X, Js, jerk_cost2, energy, _, _ = _transcribe(red, start, move, tm, limits, settings, elastic=True)
    p = ca.SX.sym("p", 2)
    solver = _solver(nlp, p[0] * energy + p[1] * jerk_cost2, p, settings, "min_energy")
    kin_idx_full = np.concatenate(_index_of(nlp, [w for w, nm in zip(nlp.w, nlp.names) if nm[0] in "XJ"]))
    kin_idx_small = np.concatenate(_index_of(kin, kin.w))
    lbx, ubx, x0 = nlp.flat(nlp.lbw), nlp.flat(nlp.ubw), nlp.flat(nlp.w0)
    x0[kin_idx_full] = w_kin[kin_idx_small]
    x0 = _elastic_response(nlp, x0, kin_idx_full)
    E_fn = ca.Function("energy", [ca.vertcat(*nlp.w)], [energy])
    E_ref = max(float(E_fn(x0)), 1e-300)
    sol2, st2 = _run(solver, nlp, x0, lbx, ubx, [1.0 / E_ref, settings.smooth_weight / J_ref])
    elapsed = time.perf_counter() - t0

    w = np.asarray(sol2["x"]).ravel()
    Xv = np.column_stack([w[i] for i in _index_of(nlp, X)])
    Jv = np.repeat(np.column_stack([w[i] for i in _index_of(nlp, Js)]), settings.control_every, axis=1)
    motion = motions.piecewise_jerk_motion(t_nodes, Xv[0:2], Xv[2:4], Xv[4:6], Jv, name="optimal")
    iters = sum(int(s["iter_count"]) for s in (st1, st2))
    return OcpSolution(motion, st2["return_status"], elapsed, float(E_fn(sol2["x"])), E_ref, iters)


def _elastic_response(nlp, x0: np.ndarray, kin_idx: np.ndarray) -> np.ndarray:
    """Stage 1b: the reduced arm's response to the fixed joint motion in ``x0``.  With the joints fixed
    the collocation equations are linear and square in the elastic unknowns: one sparse LU solve."""
    x = ca.vertcat(*nlp.w)
    g = ca.vertcat(*nlp.g)
    fixed = np.flatnonzero(nlp.flat(nlp.lbw) == nlp.flat(nlp.ubw))  # the rest states: held by their bounds
    el = np.setdiff1d(np.arange(x.shape[0]), np.union1d(kin_idx, fixed))
    G = ca.Function("collocation", [x], [g, ca.jacobian(g, x)])
    g0, Jac = G(x0)
    Jac = Jac.sparse()  # scipy CSC
    Je = Jac[:, el].tocsr()
    rows = np.flatnonzero(np.diff(Je.indptr))  # the equations that involve the elastic unknowns
    A = Je[rows]
    if A.shape[0] != A.shape[1]:
        raise TaperarmError(f"internal: elastic collocation system is {A.shape[0]}x{A.shape[1]}, not square")
    out = np.array(x0, float)
    out[el] -= spla.spsolve(A.tocsc(), np.asarray(g0).ravel()[rows])
    return out


def _initial_guess(nlp, X, guess, t_nodes, tau, h):
    x0 = nlp.flat(nlp.w0)
    offsets = np.cumsum([0] + [w.shape[0] for w in nlp.w])
    for i, name in enumerate(nlp.names):
        if not name.startswith("X"):
            continue
        if "_" in name:
            k, j = (int(v) for v in name[1:].split("_"))
            tt = t_nodes[k] + h * tau[j]
        else:
            tt = t_nodes[int(name[1:])]
        p_, w_, a_ = guess.sample(np.array([tt]))
        x0[offsets[i]:offsets[i + 1]] = np.concatenate([p_[:, 0], w_[:, 0], a_[:, 0]])
    return x0


# ---------------------------------------------------------------------------------------------- baselines
@dataclass(eq=False)
class Candidate:
    """A profile and its full-model simulation."""

    name: str
    verified: TransientResult

    @property
    def rms_residual(self) -> float:
        return self.verified.rms_residual

    @property
    def peak_speed(self) -> np.ndarray:
        return np.abs(np.asarray(self.verified.peak_speeds, float))

    @property
    def peak_accel(self) -> np.ndarray:
        return np.asarray(self.verified.peak_accels, float)

    @property
    def t(self) -> np.ndarray:
        return self.verified.t

    @property
    def signal(self) -> np.ndarray:
        return self.verified.signal

    def as_dict(self) -> dict:
        return {"name": self.name, "rms_residual": self.rms_residual,
                "peak_speed": [float(x) for x in self.peak_speed], "peak_accel": [float(x) for x in self.peak_accel]}


def mode1_damping_ratio(arm, f1_hz: float) -> float:
    """ζ1 of Rayleigh damping C = a M + b K at ω1: a/(2ω1) + b ω1/2."""
    w = 2 * np.pi * f1_hz
    return arm.system.rayleigh_alpha / (2 * w) + arm.system.rayleigh_beta * w / 2


def baseline_motions(arm, start, move, tm: float, f1_hz: float) -> dict[str, JointMotion]:
    """Trapezoids k = 1..4 (the deceleration-time rule, where feasible), the 7th-order polynomial, and
    ZV/ZVD/EI-shaped trapezoids (k = 1 rule on tm shortened by the shaper's duration)."""
    out: dict[str, JointMotion] = {}
    for k in (1, 2, 3, 4):
        try:
            prof = deceleration_time_profile(tm, f1_hz, k)
        except TaperarmError:
            continue
        out[f"trapezoid_k{k}"] = motions.trapezoid_motion(prof, move, f"trapezoid_k{k}")
    out["poly7"] = motions.poly7_motion(tm, move)
    zeta = mode1_damping_ratio(arm, f1_hz)
    for kind in ("zv", "zvd", "ei"):
        amps, times = motions.shaper_impulses(kind, f1_hz, zeta)
        try:
            prof = deceleration_time_profile(tm - times[-1], f1_hz, 1)
        except TaperarmError:
            continue
        base = motions.trapezoid_motion(prof, move, f"{kind}_base")
        out[kind] = motions.shaped_motion(base, amps, times, kind)
    return out


def default_limits(baselines: dict[str, JointMotion]) -> Limits:
    """The largest peak speed and acceleration among the trapezoids, per joint."""
    traps = [m for n, m in baselines.items() if n.startswith("trapezoid")]
    if not traps:
        raise TaperarmError("no feasible trapezoid at this motion time: give --limits explicitly")
    peaks = [m.peaks(1e-4) for m in traps]
    speed = np.max([p[0] for p in peaks], axis=0)
    accel = np.max([p[1] for p in peaks], axis=0)
    return Limits(tuple(speed), tuple(accel))


@dataclass(eq=False)
class CaseResult:
    tm: float
    limits: Limits
    solution: OcpSolution
    candidates: list[Candidate] = field(default_factory=list)

    def candidate(self, name: str) -> Candidate:
        return next(c for c in self.candidates if c.name == name)

    def best_baseline(self) -> Candidate:
        return min((c for c in self.candidates if c.name != "optimal"), key=lambda c: c.rms_residual)

    def as_dict(self) -> dict:
        return {"tm": self.tm, "solve_time_s": self.solution.solve_time_s, "solver_status": self.solution.status,
                "limits": {"speed": list(self.limits.speed), "accel": list(self.limits.accel)},
                "candidates": [c.as_dict() for c in self.candidates]}


def optimize_case(arm, start, move, tm: float = 3.0, limits: Limits | None = None, tres: float = 5.0,
                  settings: OcpSettings = OcpSettings(), baselines: bool = True, backend: str = "fast") -> CaseResult:
    """Optimal profile and baselines for one move, every candidate verified with the full model."""
    start = tuple(float(x) for x in start)
    move = tuple(float(x) for x in move)
    target = (start[0] + move[0], start[1] + move[1])
    f1 = first_natural_frequency(arm, *target)
    base = baseline_motions(arm, start, move, tm, f1)
    if limits is None:
        limits = default_limits(base)
    sol = solve_ocp(arm, start, move, tm, limits, settings)
    result = CaseResult(tm, limits, sol)
    todo = {"optimal": sol.motion, **(base if baselines else {})}
    for name, m in todo.items():
        result.candidates.append(Candidate(name, simulate_motion(arm, m, start, tres, backend=backend)))
    return result


def minimum_time(arm, start, move, rms_bound: float, limits: Limits, tm_high: float, tm_low: float | None = None,
                 tolerance: float = 0.02, tres: float = 5.0, settings: OcpSettings = OcpSettings()) -> tuple[float, CaseResult]:
    """The shortest tm (to ``tolerance`` s) whose optimal profile, verified with the full model, has a
    residual RMS <= ``rms_bound`` under ``limits`` (bisection; infeasible OCPs count as failures).

    The lower end defaults to the rigid-body bound: the time a bang-bang acceleration profile needs for the
    largest move under the speed and acceleration limits."""
    if not (np.isfinite(rms_bound) and rms_bound > 0):
        raise TaperarmError(f"RMS bound must be > 0 m/s^2, got {rms_bound!r}")
    if tm_low is None:
        tm_low = max(_rigid_min_time(abs(m), s, a) for m, s, a in zip(move, limits.speed, limits.accel))

    def ok(tm):
        try:
            res = optimize_case(arm, start, move, tm, limits, tres, settings, baselines=False)
        except TaperarmError:
            return None
        return res if res.candidate("optimal").rms_residual <= rms_bound else None

    best = ok(tm_high)
    if best is None:
        raise TaperarmError(f"no profile meets RMS <= {rms_bound:g} m/s^2 even at tm = {tm_high:g} s")
    lo, hi = tm_low, tm_high
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        res = ok(mid)
        if res is None:
            lo = mid
        else:
            hi, best = mid, res
    return hi, best


def _rigid_min_time(move: float, speed: float, accel: float) -> float:
    if move == 0:
        return 0.0
    if speed <= 0 or accel <= 0:
        raise TaperarmError("a joint that must move has a zero speed or acceleration limit")
    t_acc = speed / accel
    if accel * t_acc**2 >= move:  # never reaches the speed limit
        return 2 * np.sqrt(move / accel)
    return 2 * t_acc + (move - accel * t_acc**2) / speed
