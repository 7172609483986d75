"""The reduced-order transient engine (``engine="reduced"``): a move on the Ritz-reduced arm of
:mod:`taperarm.model.reduced`, with the time treatment of the converged scheme.

* **Model.**  The reduced equation of :mod:`taperarm.model.reduced`, valid over the whole move::

      Mr(φ) η̈ + Σ_m m D_m(φ) η̇ + Σ_m m S_m(φ) η = Σ_m m F_m(φ),     z = X η,   q = T(φ) z,   u = Pᵀ q,

  its matrices exact trigonometric polynomials in the joint angle φ = θ3 times the monomials m of the link
  rates, the geometric stiffening (default) and, with ``damping="strain-rate"``, the projected K_D of the
  strain-rate damping (:mod:`taperarm.transient.strain_rate`) in S_m.  The reported basis (:data:`BASIS`) is 5 natural modes at
  the start, middle and target φ plus the static responses to the rigid loads at those angles
  (:func:`taperarm.model.reduced.static_responses`): 7 to 10 vectors for sy1's moves.
* **Motion phase.**  Each smooth piece of the joint motion (:meth:`taperarm.transient.motions.JointMotion.pieces`)
  gets ``ceil(T · rate)`` equal steps, so no step straddles a switching instant, and the loads and matrices are
  evaluated with the piece's own formulas at the collocation points (inside the piece).  A step is Radau IIA
  collocation of degree 6 (order 11, L-stable: the stiff Ritz directions, up to ~1.6 kHz, are damped to their
  quasi-static response instead of resolved; Hairer & Wanner, *Solving ODEs II*, §IV.5): the equation is linear
  in η, so a step is one dense solve of 6r unknowns.  The kinematics of every collocation point come from the
  pieces' formulas in one call; the matrices there (assembled from the Fourier coefficients) and the steps
  are one call of ``reduced_step.c`` (compiled through :mod:`taperarm.core.jit`; without a compiler the same
  algorithm in numpy).
* **Residual phase** in closed form: at the target pose Mr = I and Kr = diag(ω²) (the basis is M-orthonormal
  modes of the reduced problem there), the damping is Xᵀ Tᵀ (a M + b K) T X = a I + b Kr, so the modes
  decouple with ζ_j = a / (2 ω_j) + b ω_j / 2 and :mod:`taperarm.transient.free_vibration` gives the response.
  The RMS of its samples is a quadratic form of the state at tm
  (:func:`taperarm.transient.free_vibration.sampled_power_matrix`: geometric series of the sampled damped
  exponentials, the matrix kept per pose and sampling); the samples themselves, and the recorded DOFs, are
  computed when first read (:class:`ReducedRun`).
* **Sensor.**  The full engine's signal is the elastic acceleration ü (global axes, relative to the rigid
  motion) of the sensor point at its stated distance, projected on link 2's final normal
  (:func:`taperarm.transient.residual.point_signal`); its RMS is over tm <= t <= tm + tres, where the arm is
  at rest and ü = Pᵀ T X η̈.  In the motion phase ü = Pᵀ (q̈ + 2 Ω q̇ + (Ω̇ + Ω²) q) with
  q̇ = T ż + φ̇ T' z, q̈ = T z̈ + 2 φ̇ T' ż + (φ̈ T' + φ̇² T'') z (:mod:`taperarm.model.link_axes`).

**Error estimate** (``reduction_error_estimate``, m/s²): the reported RMS is the :data:`BASIS` model's at the
step 1/rate (:data:`RATE`, more steps for an arm stiffer than those it was measured on: :func:`step_rate`); the
estimate is ``|RMS - RMS(2 rate)|`` (step halving: the time part, also reported
as ``time_error_estimate``; at order 11 the halved run's error is ~2⁻¹¹ of the reported one's, so this is the
reported run's own time error) plus ``|RMS - RMS_check|`` with :data:`CHECK_BASIS` (the optimal-control
problem's basis, 3 modes at 3 poses) at the same steps (the basis part: the error of the coarser basis, a
conservative bound when the error falls with the basis).  The two extra runs are made when the
estimate is first read (:class:`ReducedRun`; ``summary()`` and the CLI read it).  When not to trust it: it measures
how much the answer moves between two bases of the same kind, so it misses what neither basis holds —
physics outside the low modes of the poses (a load exciting the higher modes directly, a move whose pose
leaves the start-to-target arc, a sensor far from where the modes are accurate), a residual far below the
large responses that cancel in it (then the absolute estimate, not the relative, is what counts); compare
with ``engine="full"`` there.
"""
from __future__ import annotations

import ctypes
import functools
from dataclasses import dataclass

import numpy as np

from taperarm.core.errors import TaperarmError
from taperarm.core.jit import load_library
from taperarm.core.limits import check_cap
from taperarm.model import reduced
from taperarm.model.arm import ArmModel
from taperarm.model.axes import link_axes_matrix, link_axes_to_global, spin
from taperarm.core.grid_counts import ceil_count, floor_count
from . import residual
from .free_vibration import ModalBasis, free_responses, sampled_power_matrix
from .kinematics import RigidMotion
from .motions import JointMotion, rigid_motion_from
from .newmark import NewmarkHistory

ENGINES = ("full", "reduced")
#: the reported reduced basis: natural modes per pose, poses from the start to the target, static responses
BASIS = (5, 3, True)
#: the basis of the check run (the optimal-control problem's): the basis part of the estimate
CHECK_BASIS = (3, 3, False)
#: steps per second of the reported run (the time estimate's run has twice as many), and the collocation
#: degree: the cheapest pair measured within 1e-4 relative + 1e-5 m/s² of the step -> 0 limit on the 40 cells of
#: Tables 5.10 / 5.11 (docs/performance.md, the reduced engine)
RATE = 15.0
DEGREE = 6
#: the first two natural frequencies (Hz) at the target pose up to which :data:`RATE` holds: those of the arms it
#: was measured on (sy1-sy3 and arm3: f1 up to 4.35 Hz, f2 up to 11.5 Hz).  A stiffer arm gets as many more
#: steps per second as its modes are faster (:func:`step_rate`)
RATE_FREQUENCIES = (4.5, 12.0)

C_SOURCE = "reduced_step.c"
CFLAGS = ["-O3", "-fPIC", "-shared", "-fno-fast-math", "-ffp-contract=off"]


def check_engine(engine: str, thesis: bool = False, backend: str = "fast") -> str:
    """``engine`` if it is one of :data:`ENGINES`; the reduced engine has no thesis scheme and its own compiled
    steps (no ``backend`` other than the default "fast")."""
    if engine not in ENGINES:
        raise TaperarmError(f"unknown engine {engine!r} (choose from {', '.join(ENGINES)})")
    if engine == "reduced" and thesis:
        raise TaperarmError("--thesis runs the thesis's full-order Newmark scheme; it cannot be combined with "
                            "--engine reduced")
    if engine == "reduced" and backend != "fast":
        raise TaperarmError(f"--backend {backend} selects the full engine's step loop; the reduced engine has its "
                            f"own (it cannot be combined with --engine reduced)")
    return engine


# ------------------------------------------------------------------------------------------------ collocation
@functools.lru_cache(maxsize=8)
def radau(d: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Radau IIA collocation of degree ``d``: points τ (τ0 = 0, then the d Radau points, the last 1), the
    derivative matrix C (C[i, j] = l_i'(τ_j), l_i the Lagrange polynomials on the points) and the end-point
    weights D (l_i(1))."""
    import casadi as ca  # the Radau points; imported here (the numbers are cached)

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
    for a in (tau, C, D):
        a.flags.writeable = False
    return tau, C, D


#: the monomials of :func:`taperarm.model.reduced.monomials` in the order ``reduced_step.c`` computes them
MONOMIALS = ("1", "w2", "w3", "a2", "a3", "w2w2", "w3w3", "w2w3")


@dataclass(frozen=True, eq=False)
class _Coefficients:
    """The reduced model's Fourier coefficients stacked for batch evaluation: per group (mass, velocity,
    position, load) the (monomial, harmonic) features with a nonzero component and their coefficient rows;
    ``tables`` the same as the compiled loop reads them (per group: (features, 2) int32 of (monomial index in
    :data:`MONOMIALS`, trig index), coefficients)."""

    red: reduced.ReducedModel
    groups: tuple  #: per group: (features [(monomial, harmonic index)], coefficients (F, r*r or r))
    tables: tuple  #: per group: (int32 (F, 2), float64 (F, r*r or r)); and the feature counts (int32 (4,))

    def evaluate(self, phi, w2, a2, w3, a3) -> list[np.ndarray]:
        """[Mr (N, r, r), D, S, F (N, r)] at N points."""
        B = reduced.trig(phi)
        mono = reduced.monomials(w2, a2, w3, a3)
        r = self.red.size
        out = []
        for features, coef in self.groups:
            W = np.empty((np.size(phi), len(features)))
            for f, (m, b) in enumerate(features):
                W[:, f] = mono[m] * B[b]
            A = W @ coef
            out.append(A.reshape(-1, r, r) if coef.shape[1] == r * r else A)
        return out


def _coefficients(red: reduced.ReducedModel) -> _Coefficients:
    """The :class:`_Coefficients` of ``red``: a component is dropped as round-off when it is <= 1e-13 of the
    largest of its whole group (mass, velocity, position or load), so a monomial whose every component is
    round-off is dropped whole (:func:`taperarm.model.reduced.combine` and ``terms_at`` compare with the
    largest component of the same monomial instead)."""
    groups, tables = [], []
    for terms in ({"1": red.mass}, red.velocity, red.position, red.load):
        scale = max(np.abs(A).max() for A in terms.values())
        features, rows = [], []
        for m, A in terms.items():
            for b, Ab in enumerate(A):
                if np.abs(Ab).max() > 1e-13 * scale:
                    features.append((m, b))
                    rows.append(Ab.ravel())
        coef = np.ascontiguousarray(np.array(rows))
        groups.append((tuple(features), coef))
        tables.append((np.array([(MONOMIALS.index(m), b) for m, b in features], np.int32).reshape(-1, 2), coef))
    counts = np.array([len(f) for f, _ in groups], np.int32)
    return _Coefficients(red, tuple(groups), (*tables, counts))


@dataclass(frozen=True, eq=False)
class ReducedArm:
    """A reduced model of one move (start and target relative angle) with its batch coefficients and the
    closed-form data of the target pose."""

    red: reduced.ReducedModel
    coefficients: _Coefficients | None  #: two links; None for N links (:func:`taperarm.model.reduced.terms_at_joints`)
    omega: np.ndarray  #: (r,) natural frequencies at the target (rad/s)
    zeta: np.ndarray  #: (r,) Rayleigh damping ratios
    #: its key in the model's cache (:func:`reduced_arm`): the data derived from it are keyed by it, not by id(),
    #: which a later object may reuse
    key: tuple = ()


def reduced_arm(arm: ArmModel, phi_start: float, phi_target: float, basis=BASIS,
                stiffening: bool = True, strain_rate: bool = False) -> ReducedArm:
    """The :class:`ReducedArm` of a move, built once per model, move, basis and physics (``stiffening``,
    ``strain_rate``: the options of :func:`taperarm.model.reduced.reduce`).

    A one-link arm has no relative angle, so its poses from the start to the target are one: there the basis
    takes modes x poses modes of that pose, as many vectors as the poses would give, and the check basis alike.
    With 5 modes (6 vectors against the check's 3) the residual of a cancelling move of a tapered one-link arm is
    3e-5 relative off the full model, three times its estimate (the modes 6 to 15 are missing from both bases);
    with 15 and 9 the error is within 0.4 of the estimate."""
    modes, poses, static = basis
    if arm.layout.n_links == 1:
        modes, poses = modes * poses, 1
        basis = (modes, poses, static)
    key = ("reduced_arm", _angles_key(phi_start), _angles_key(phi_target), int(modes), int(poses), bool(static),
           bool(stiffening), bool(strain_rate))
    return arm.derived(key, lambda: _build(arm, phi_start, phi_target, basis, stiffening, strain_rate, key))


def _angles_key(phi):
    """A relative angle (two links) or the tuple q2..qN, as a cache key."""
    return float(phi) if np.ndim(phi) == 0 else tuple(float(q) for q in phi)


def _build(arm, phi_start, phi_target, basis, stiffening, strain_rate, key) -> ReducedArm:
    modes, poses, static = basis
    red = reduced.reduce(arm, phi_start, phi_target, modes, poses, stiffening=stiffening, static=static,
                         strain_rate=strain_rate)
    # the compiled loop's tables are the two-link monomials (MONOMIALS); N links evaluate the model in numpy
    return ReducedArm(red, _coefficients(red) if red.links == 2 else None, *target_modes(arm, red), key=key)


def target_modes(arm: ArmModel, red: reduced.ReducedModel) -> tuple[np.ndarray, np.ndarray]:
    """(ω, ζ) of the reduced modes at the target pose: the basis is M-orthonormal modes there, so Mr = I and
    Kr = diag(ω²), and the Rayleigh damping a M + b K projects to a I + b Kr, ζ = a / (2 ω) + b ω / 2."""
    omega = np.sqrt(np.diag(red.stiffness))
    a, b = arm.system.rayleigh_alpha, arm.system.rayleigh_beta
    return omega, a / (2 * omega) + b * omega / 2


# ------------------------------------------------------------------------------------------------ stepping
def step_rate(rarm: ReducedArm, rate: float = RATE) -> float:
    """The steps per second of a move of ``rarm``: ``rate`` times the integer c >= 1 that is the largest
    f_j / :data:`RATE_FREQUENCIES` [j] rounded up, for the first two natural frequencies f1, f2 of the reduced arm
    at the target pose.  An integer factor: a rate continuous in the frequencies would move a piece's step count
    ceil(T rate) across an integer wherever T rate crosses one, so that the RMS of a parameter sweep would jump
    (by the engine's time error) at a dense set of values; with c it can only at f_j = c x the reference.

    A step is one collocation interval; an interval of more than a period of a mode does not resolve it (the
    L-stable scheme damps it to its quasi-static response).  :data:`RATE` was measured on arms whose f1 and f2
    stay below these references; an arm whose modes are c times faster makes the same move c times faster
    (the same move is then the same problem in time c t), so it needs c times the steps.  At the fixed rate, a
    one-link arm of f1 = 16.7 Hz, f2 = 82 Hz is 3.7e-3 m/s² off the full model with an estimate of 7.9e-4: both
    runs of the step-halving estimate damp its second mode out."""
    f = np.sort(rarm.omega)[:len(RATE_FREQUENCIES)] / (2.0 * np.pi)
    return float(rate) * max(1, *(ceil_count(fj / ref) for fj, ref in zip(f, RATE_FREQUENCIES)))


@dataclass(frozen=True, eq=False)
class _Steps:
    """The step grid of one run: step ends t (N+1), step lengths, piece of each step, collocation times."""

    t: np.ndarray
    h: np.ndarray
    piece: np.ndarray
    points: np.ndarray  #: (N, d)


def _steps(motion: JointMotion, rate: float, d: int) -> _Steps:
    tau = radau(d)[0][1:]
    ends, hs, pieces = [np.zeros(1)], [], []
    for k, (a, b, _) in enumerate(motion.pieces()):
        n = piece_intervals(b - a, rate)
        h = (b - a) / n
        ends.append(a + h * np.arange(1, n + 1))
        ends[-1][-1] = b
        hs.append(np.full(n, h))
        pieces.append(np.full(n, k))
    t = np.concatenate(ends)
    h = np.concatenate(hs)
    return _Steps(t, h, np.concatenate(pieces), t[:-1, None] + h[:, None] * tau[None, :])


def joint_values(motion: JointMotion, start_relative, t: np.ndarray, piece: np.ndarray) -> np.ndarray:
    """(K, len(t)): the joint values of the reduced equation (:func:`taperarm.model.reduced.kinematics_names`)
    of the pieces ``piece`` of ``motion`` at the times ``t``, from the relative angles ``start_relative``
    (q2..qN; θ3 of two links): each relative angle its start plus its joint's rotation, then each link's
    absolute rate and acceleration, the sums over joints 1..i (two links: φ, ω2, α2, ω3, α3)."""
    p, w, a = motion.evaluate_pieces(t, piece)
    start = np.atleast_1d(np.asarray(start_relative, float))
    w_links, a_links = np.cumsum(w, axis=0), np.cumsum(a, axis=0)
    rows = [start[j - 1] + p[j] for j in range(1, p.shape[0])]
    for i in range(p.shape[0]):
        rows += [w_links[i], a_links[i]]
    return np.array(rows)


@functools.lru_cache(maxsize=1)
def _handle():
    """ctypes handle of the compiled motion-phase loops, or None (no compiler / TAPERARM_NO_COMPILE=1)."""
    return load_library("taperarm.transient", C_SOURCE, CFLAGS, "the numpy step loop")


def _function(name: str, pointers: int):
    """The compiled ``name`` (three int arguments, then ``pointers`` pointers), or None without the library."""
    handle = _handle()
    if handle is None:
        return None
    fn = getattr(handle, name)
    fn.restype = ctypes.c_int
    fn.argtypes = [ctypes.c_int] * 3 + [ctypes.c_void_p] * pointers
    return fn


@functools.lru_cache(maxsize=1)
def _library():
    """The compiled two-link loop (``reduced_run``: the matrices assembled in C), or None."""
    return _function("reduced_run", 17)


@functools.lru_cache(maxsize=1)
def _steps_library():
    """The compiled steps with the matrices given at every point (``reduced_steps``, N links), or None."""
    return _function("reduced_steps", 11)


def piece_intervals(duration: float, rate: float) -> int:
    """The number of uniform collocation intervals of a piece of ``duration`` s at ``rate`` per second:
    ceil(duration rate), at least one, a product within round-off of an integer taken as that integer
    (:func:`taperarm.core.grid_counts.ceil_count`) — a phase time given as 0.9 s with the rate 100 gives 90,
    not the 91 of the float product 90.00000000000001, and 3 s at 1600 per second 4800 also after a change
    of 1e-12 of the 3 s."""
    return max(1, ceil_count(duration * rate))


@functools.lru_cache(maxsize=8)
def _collocation_constants(d: int) -> tuple[np.ndarray, ...]:
    _, C, _ = radau(d)
    A1 = np.ascontiguousarray(C[1:, 1:].T)  # A1[j, i]: weight of η_i in η̇_j (times h)
    c0 = np.ascontiguousarray(C[0, 1:])
    out = (A1, A1 @ A1, c0, A1 @ c0)
    for a in out:
        a.flags.writeable = False
    return out


def _run_numpy(r, d, h, M, D, S, F, A1, A2, c0, Ac0, x) -> int:
    """The step loop of ``reduced_step.c`` in numpy (the same algebra), the matrices at the collocation points
    given."""
    n = d * r
    for s in range(h.size):
        h1 = 1.0 / h[s]
        eta0, etad0 = x[s, :r], x[s, r:2 * r]
        Ms, Ds, Ss, Fs = (X[s * d:(s + 1) * d] for X in (M, D, S, F))
        L = (np.einsum("jab,ji->jaib", Ms, A2 * h1 * h1) + np.einsum("jab,ji->jaib", Ds, A1 * h1))
        for j in range(d):
            L[j, :, j, :] += Ss[j]
        b = Fs - np.einsum("jab,jb->ja", Ms, c0[:, None] * h1 * etad0 + Ac0[:, None] * h1 * h1 * eta0) \
            - np.einsum("jab,b->ja", Ds, eta0) * (c0 * h1)[:, None]
        try:
            E = np.linalg.solve(L.reshape(n, n), b.ravel()).reshape(d, r)
        except np.linalg.LinAlgError:
            return 1 + s
        rate = (c0[:, None] * eta0 + A1 @ E) * h1
        x[s + 1, :r] = E[-1]
        x[s + 1, r:2 * r] = rate[-1]
        x[s + 1, 2 * r:] = (c0[-1] * etad0 + A1[-1] @ rate) * h1
    return 0


@dataclass(frozen=True, eq=False)
class MotionRun:
    """One integration of the motion phase: the step ends and (η, η̇, η̈) there (η̈ the piece's own limit)."""

    t: np.ndarray
    piece: np.ndarray  #: (N+1,) the piece whose formulas hold at each step end (0 for t = 0)
    eta: np.ndarray  #: (N+1, r)
    etad: np.ndarray
    etadd: np.ndarray


def integrate(rarm: ReducedArm, motion: JointMotion, start, rate: float, d: int = DEGREE) -> MotionRun:
    """The motion phase from rest at ``start`` = (θ2, θ3 relative; or q1..qN; rad) with ``ceil(T rate)`` Radau
    steps per smooth piece (module docstring): the kinematics of every collocation point from the pieces'
    formulas in one call, then the matrices, the steps and the state at the step ends in one compiled call (or
    the same algorithm in numpy); for N links the matrices come from
    :func:`taperarm.model.reduced.terms_at_joints` and the steps from the compiled ``reduced_steps``.  The start
    is at rest with the consistent acceleration η̈(0) = Mr⁻¹ F of the first piece's formulas at t = 0."""
    red = rarm.red
    r = red.size
    grid = _steps(motion, rate, d)
    N = grid.h.size
    times = np.concatenate([[0.0], grid.points.ravel()])
    pieces = np.concatenate([[0], np.repeat(grid.piece, d)])
    kin = joint_values(motion, start[1:], times, pieces)  # (3N - 1, 1 + N d): t = 0, then the points
    A1, A2, c0, Ac0 = _collocation_constants(d)
    x = np.zeros((N + 1, 3 * r))
    two_link = rarm.coefficients is not None
    fn = _library() if two_link else _steps_library()
    h = grid.h
    work = np.empty((d * r) ** 2 + 2 * d * r + d * (3 * r * r + r))
    if fn is not None and two_link:
        tables = rarm.coefficients.tables
        status = fn(r, d, N, h.ctypes.data, kin.ctypes.data, tables[4].ctypes.data,
                    *(a.ctypes.data for table in tables[:4] for a in table),
                    *(a.ctypes.data for a in (A1, A2, c0, Ac0, x, work)))
    else:
        if two_link:
            M, D, S, F = rarm.coefficients.evaluate(*kin)
        else:
            terms = reduced.terms_at_joints(red, kin)
            M, D, S, F = (np.ascontiguousarray(a) for a in (terms.mass, terms.damping, terms.stiffness, terms.load))
        if fn is not None:
            status = fn(r, d, N, h.ctypes.data, *(a.ctypes.data for a in (M, D, S, F, A1, A2, c0, Ac0, x, work)))
        else:
            try:
                x[0, 2 * r:] = np.linalg.solve(M[0], F[0])
            except np.linalg.LinAlgError:
                status = -1
            else:
                status = _run_numpy(r, d, h, M[1:], D[1:], S[1:], F[1:], A1, A2, c0, Ac0, x)
    if status:
        where = "the start (t = 0)" if status < 0 else f"t = {grid.t[status - 1]:.6g} s"
        raise TaperarmError(f"the reduced {'mass' if status < 0 else 'step'} matrix is singular at {where}")
    return MotionRun(grid.t, np.concatenate([[0], grid.piece]), x[:, :r], x[:, r:2 * r], x[:, 2 * r:])


# ------------------------------------------------------------------------------------------------ outputs
def _target_records(arm: ArmModel, rarm: ReducedArm, dofs: np.ndarray, angles: tuple[float, ...],
                    final_link2_angle: float) -> ModalBasis:
    """The reduced modes at the target pose (the links' absolute ``angles``) with, as shapes, the global-axes
    values of ``dofs`` per unit η (u = Pᵀ T X η) and, as a last row, the sensor signal per unit η
    (:func:`taperarm.transient.residual.point_signal` of the sensor element's rows); built once per model,
    move, pose and DOFs."""
    key = ("reduced_records", rarm.key, tuple(int(d) for d in dofs), tuple(float(a) for a in angles),
           float(final_link2_angle))
    return arm.derived(key, lambda: _records(arm, rarm.red, rarm.omega, rarm.zeta, dofs, angles, final_link2_angle))


def sensor_power_matrix(arm: ArmModel, red: reduced.ReducedModel, theta2: float, sample_rate: float,
                        count: int) -> np.ndarray:
    """Q (2r, 2r): the sum of the squared residual samples of the sensor signal, Σ_n y_n² = xᵀ Q x, for the
    reduced state x = (η, η̇) at tm of the model ``red`` stopped at its target pose (link 1 at ``theta2`` rad),
    the ``count`` samples at ``sample_rate`` from tm on (:func:`taperarm.transient.free_vibration.sampled_power_matrix`
    of the reduced modes, the sensor as :func:`_target_records` reads it): the residual RMS is
    sqrt(xᵀ Q x / count), as :class:`ReducedRun` reports it."""
    link2 = float(theta2) + float(red.phi_target)
    modes = _records(arm, red, *target_modes(arm, red), np.zeros(0, int), (float(theta2), link2), link2)
    return sampled_power_matrix(modes, 0, sample_rate, count)


def _records(arm, red, omega, zeta, dofs, angles, final_link2_angle) -> ModalBasis:
    q = reduced.RelativeFrame(arm).transform(red.phi_target) @ red.basis
    G = link_axes_matrix(arm.layout, *angles).T @ q  # u = Pᵀ q (n, r)
    sysm = arm.system
    point = residual.sensor_point(arm.layout, sysm.sensor_distance, sysm.links[-1].length)
    r = red.size
    weights = residual.point_signal(point, G[list(point.dofs)].T, np.full(r, angles[-1]), final_link2_angle)
    return ModalBasis(omega, zeta, np.ascontiguousarray(np.vstack([G[dofs], weights])), np.eye(r))


def _global_motion(arm: ArmModel, red: reduced.ReducedModel, rigid: RigidMotion, run: MotionRun,
                   dofs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(u, u̇, ü) global axes at ``dofs`` of the motion-phase samples (module docstring), any number of links:
    q = T(ψ) z with T = I + Σ_(k<i) (link i's node pairs <- link k's end pair) R(ψ_i - ψ_k)
    (:func:`taperarm.model.reduced.relative_operators`), so with Δ = ψ_i - ψ_k each term adds R z_k,
    R ż_k + Δ̇ R' z_k and R z̈_k + 2 Δ̇ R' ż_k + Δ̈ R' z_k + Δ̇² R'' z_k to q, q̇, q̈; then u̇ = q̇ + Ω q,
    ü = q̈ + 2 Ω q̇ + Ω̇ q + Ω² q with Ω = Σ_i ω_i J_i, and u = Pᵀ q."""
    X = red.basis
    z, zd, zdd = run.eta @ X.T, run.etad @ X.T, run.etadd @ X.T
    q, qd, qdd = z.copy(), zd.copy(), zdd.copy()
    pairs = arm.layout.node_pairs()
    w, al = rigid.omegas, rigid.alphas
    for i, k, rows, src, (R0, R1, R2) in reduced.relative_terms(arm.layout, rigid.angles):
        src = list(src)
        rate, accel = (w[i] - w[k])[:, None], (al[i] - al[k])[:, None]

        def turn(R, x):
            return np.einsum("nab,nb->na", R, x[:, src])
        for out, e in ((q, turn(R0, z)), (qd, turn(R0, zd) + rate * turn(R1, z)),
                       (qdd, turn(R0, zdd) + 2 * rate * turn(R1, zd) + accel * turn(R1, z)
                        + rate**2 * turn(R2, z))):
            out[:, rows[:, 0]] += e[:, :1]
            out[:, rows[:, 1]] += e[:, 1:]

    def omega(x, rates):  # Ω x = Σ_i ω_i J_i x
        return spin(x, tuple((pairs[i], rates[i][:, None]) for i in range(len(pairs))))

    Oq = omega(q, w)
    ud = qd + Oq
    udd = qdd + 2 * omega(qd, w) + omega(q, al) + omega(Oq, w)
    return tuple(link_axes_to_global(arm.layout, x, *rigid.angles)[:, dofs] for x in (q, ud, udd))


class ReducedRun:
    """The move ``motion`` from ``start`` on the reduced arm (module docstring), what
    :func:`taperarm.transient.simulation.simulate_motion` reports: the :data:`BASIS` model at the steps
    1/:func:`step_rate` (``rate``, raised for a stiff arm), its residual RMS over the ``count`` samples at
    ``sample_rate`` from tm on in closed form
    (:func:`taperarm.transient.free_vibration.sampled_power`: the same sampled RMS, no samples) — computed at
    once; the error estimate (two more runs) and the samples (sample times, sensor signal, the recorded
    ``dofs`` as the full engine's, the rigid motion) on first access, each once."""

    def __init__(self, arm: ArmModel, motion: JointMotion, start, tres: float, dofs: np.ndarray,
                 final_link2_angle: float, sample_rate: float, stiffening: bool = True, rate: float = RATE,
                 strain_rate: bool = False):
        self._arm, self._motion, self._start, self._dofs = arm, motion, start, dofs
        self._final, self._stiffening, self._rate = final_link2_angle, stiffening, rate
        self._strain_rate = strain_rate
        end = motion.final_rotation
        final = [s_ + e for s_, e in zip(start, end)]  # the target pose: q1, then the relative angles
        #: the relative angles of the start and the target: θ3 for two links, q2..qN for N
        self._phi_start, self._phi_target = (start[1], final[1]) if len(final) == 2 else \
            (tuple(start[1:]), tuple(final[1:]))
        self._angles = tuple(float(a) for a in np.cumsum(final))  #: the links' absolute angles at the target
        self.sample_rate = sample_rate
        self.count = floor_count(tres * sample_rate) + 1  #: residual samples, tm included
        _check_steps(arm, motion, rate)  # before the basis is built: the fewest steps it can take
        self.rarm = reduced_arm(arm, self._phi_start, self._phi_target, BASIS, stiffening, strain_rate)
        self.rate = self._rate = rate = step_rate(self.rarm, rate)  #: steps per second of the reported run
        _check_steps(arm, motion, rate)
        self.phase = integrate(self.rarm, motion, start, rate)
        self.rms = self._rms(self.rarm, self.phase)
        last = self.phase.t.size - 1
        self.window = (last, last + self.count - 1)
        self.step = float(self.phase.t[1] - self.phase.t[0])
        self.basis_size = self.rarm.red.size

    def _records(self, rarm: ReducedArm) -> ModalBasis:
        return _target_records(self._arm, rarm, self._dofs, self._angles, self._final)

    def _rms(self, rarm: ReducedArm, run: MotionRun) -> float:
        """The residual RMS of the run's state at tm: xᵀ Q x of the closed form, Q kept per model, move, pose
        and sampling."""
        key = ("reduced_power", rarm.key, self._dofs.size, self._angles, float(self._final), self.sample_rate,
               self.count)
        Q = self._arm.derived(key, lambda: sampled_power_matrix(self._records(rarm), self._dofs.size,
                                                                self.sample_rate, self.count))
        x = np.concatenate([run.eta[-1], run.etad[-1]])
        return float(np.sqrt((x @ Q @ x) / self.count))

    @functools.cached_property
    def _errors(self) -> tuple[float, float]:
        """(|RMS - RMS at the steps 1/(2 rate)|, |RMS - RMS of the CHECK_BASIS model at 1/rate|)."""
        halved = integrate(self.rarm, self._motion, self._start, 2 * self._rate)
        check = reduced_arm(self._arm, self._phi_start, self._phi_target, CHECK_BASIS, self._stiffening,
                            self._strain_rate)
        return (abs(self.rms - self._rms(self.rarm, halved)),
                abs(self.rms - self._rms(check, integrate(check, self._motion, self._start, self._rate))))

    @property
    def time_error_estimate(self) -> float:
        """Step halving (m/s²): the time part of :attr:`reduction_error_estimate`."""
        return self._errors[0]

    @property
    def reduction_error_estimate(self) -> float:
        """Step halving plus the basis part (m/s²; module docstring)."""
        return self._errors[0] + self._errors[1]

    @functools.cached_property
    def _offsets(self) -> np.ndarray:
        return np.arange(self.count) / self.sample_rate

    @functools.cached_property
    def t(self) -> np.ndarray:
        """The sample times: the motion phase's step ends before tm, then tm + n / sample_rate."""
        last = self.window[0]
        return np.concatenate([self.phase.t[:last], self._motion.tm + self._offsets])

    @functools.cached_property
    def _samples(self) -> tuple:
        """(signal, u, v, a, rigid motion) at :attr:`t`: the motion phase mapped from the reduced state, the
        residual phase in closed form."""
        arm, motion, start, dofs, run = self._arm, self._motion, self._start, self._dofs, self.phase
        s = self._offsets
        U, V, A = free_responses(self._records(self.rarm), [(run.eta[-1], run.etad[-1])], s,
                                 np.arange(dofs.size + 1))[0]
        last = self.window[0]
        rigid_moving = rigid_motion_from(lambda tt: motion.evaluate_pieces(tt, run.piece[:last]), start,
                                         run.t[:last])
        um, vm, am = _global_motion(arm, self.rarm.red, rigid_moving, _head(run, last), dofs)
        sysm = arm.system
        point = residual.sensor_point(arm.layout, sysm.sensor_distance, sysm.links[-1].length)
        cols = np.searchsorted(dofs, point.dofs)
        sig_moving = residual.point_signal(point, am[:, cols], rigid_moving.angles[-1], self._final)
        rigid = RigidMotion.concatenate([rigid_moving, RigidMotion.at_rest(motion.tm + s, *self._angles)])
        return (np.concatenate([sig_moving, A[:, -1]]), np.concatenate([um, U[:, :-1]]),
                np.concatenate([vm, V[:, :-1]]), np.concatenate([am, A[:, :-1]]), rigid)

    @property
    def signal(self) -> np.ndarray:
        """The sensor signal at :attr:`t` (m/s²)."""
        return self._samples[0]

    @functools.cached_property
    def history(self) -> NewmarkHistory:
        """(u, u̇, ü) of the recorded DOFs at :attr:`t` (global axes)."""
        return NewmarkHistory(self._dofs, *self._samples[1:4])

    @property
    def rigid(self) -> RigidMotion:
        return self._samples[4]


def _check_steps(arm: ArmModel, motion: JointMotion, rate: float) -> None:
    """Refuse a run whose finest steps (at twice ``rate``) times the DOFs exceed the cap ``LOAD_STEP_DOFS``."""
    steps = sum(piece_intervals(b - a, 2 * rate) for a, b, _ in motion.pieces())
    check_cap("LOAD_STEP_DOFS", steps * arm.n_dofs,
              f"steps of the reduced engine's finest run x DOFs = {steps} x {arm.n_dofs}")


def run_reduced(arm: ArmModel, motion: JointMotion, start, tres: float, dofs: np.ndarray,
                final_link2_angle: float, sample_rate: float, stiffening: bool = True,
                rate: float = RATE, strain_rate: bool = False) -> ReducedRun:
    """The :class:`ReducedRun` of ``motion`` from ``start`` (``strain_rate``: with the strain-rate damping) at
    ``rate`` steps per second, raised for a stiff arm (:func:`step_rate`).  The history it reports holds every step
    end of its finest run (the estimate's, at twice the rate) for ``dofs``: refused before any step when that
    exceeds the cap ``LOAD_STEP_DOFS`` (a saved profile gets a step a row)."""
    return ReducedRun(arm, motion, start, tres, dofs, final_link2_angle, sample_rate, stiffening, rate, strain_rate)


def _head(run: MotionRun, n: int) -> MotionRun:
    return MotionRun(run.t[:n], run.piece[:n], run.eta[:n], run.etad[:n], run.etadd[:n])
