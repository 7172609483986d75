"""The second-order (von Kármán) correction of a move: the terms of the links' strain energy that are cubic in
the elastic response, applied as a load computed from the linear response.

**Why.**  taperarm's transient model is linear in the elastic displacements u about the rigid motion, plus the
geometric stiffness K_G of the rigid motion's own axial forces (:mod:`taperarm.transient.stiffening`).  What a
geometrically exact beam adds at the next order comes from its axial strain, to second order in the local
displacements (p along the element, q across it; ' = d/dx)

    ε = p' + ½ q'²,     U = ∫ ½ EA ε² dx + ∫ ½ EI q''² dx,                                            (1)

whose cubic part U₃ = ∫ EA p' · ½ q'² dx gives two forces, both of second order in the response:

* **the geometric stiffness of the response's own axial force**, -K_G(N - N₀) u with N = EA p' the axial force
  of the linear response (N₀, the rigid motion's, is already in K_G);
* **the foreshortening**, the axial pair ∓ ∫ ½ EA q'² dx / L at each element's ends: a bent element draws its
  ends together, and through the joints that moves the next link sideways.

Each alone moves the result away from a geometrically exact reference; together, as (1) has them, they close
most of the gap the linear model leaves on the small residuals of the k = 2, 4 moves (measured:
``docs/validation.md``, "The second-order correction").

**Why only with the strain-rate damping.**  The thesis's damping force β K(θ) u̇ acts on the global velocity
of the elastic displacements, so a deflected link that turns with the arm feels an axial damping force
β EA ω q' (up to 2 kN on sy1's link 2 at FR) that the axial strain balances: N = EA p' of the linear response
is then not the physical axial force.  With the frame-indifferent damping
(:mod:`taperarm.transient.strain_rate`) it is (≤ 15 N on the same move).

**The scheme.**  The correction is one Picard pass: the linear response u₀(t) (the strain-rate damping and
the rigid motion's K_G, both phases), then the same linear system loaded by F + f₂(u₀(t)); the error is of
third order in the response.  Both runs step with the trapezoidal rule (Newmark γ = 0) on steps that land on
every switching instant of the motion and on every residual sample; the residual phase is stepped too (the
load f₂ keeps acting while the arm vibrates).  They run on the compiled link-axes loop
(:func:`taperarm.transient.newmark_fast.integrate_fast`, :func:`_integrate_fast`: piece by piece, the linear run
first with every DOF recorded, then f₂ of it at every step as the corrected run's added load); the dense
global-axes loop (:meth:`taperarm.model.arm.ArmModel.matrices` rebuilt and factored at every step,
:func:`_integrate`) is the check, ``backend="reference"``.  The signal is Richardson-extrapolated from the steps
dt/2 and dt/4, (4 s_fine - s_coarse) / 3, and ``time_error_estimate`` is the change from the fine run's RMS (the
error of the extrapolation is smaller).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy import sparse
from scipy.linalg.lapack import dgetrf as getrf, dgetrs as getrs

from taperarm.core.errors import TaperarmError
from taperarm.model.axes import global_to_link_axes, link_axes_to_global, rotate_pairs
from taperarm.model.geometric import components, link_axial_forces
from . import newmark_fast, residual, stiffening, strain_rate
from .converged import extrapolate, piece_grid
from .loads import inertia_loads_direct, link_axes_inertia_loads
from .motions import JointMotion, rigid_motion_from
from .newmark import NewmarkCoefficients, acceleration_step

if TYPE_CHECKING:
    from taperarm.model.arm import ArmModel

#: Gauss-Legendre points on [0, 1] for ∫ ½ EA q'² dx (the integrand is a polynomial of degree 4 + the taper's 2)
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(6)
_GAUSS_X, _GAUSS_W = (_GAUSS_X + 1) / 2, _GAUSS_W / 2
#: an element's two (u, v) pairs among its six DOFs (u1, v1, θ1, u2, v2, θ2)
_NODE_PAIRS = np.array([[0, 1], [3, 4]])
#: the steps of the two runs, as fractions of the system's dt (the residual samples are multiples of dt)
LEVELS = (2, 4)


@dataclass(frozen=True)
class _Elements:
    """Per element: the global DOFs (-1 fixed), the link (0-based), the length, EA(x) at the Gauss points and
    the coefficients of EA(s) = Σ e_k s^k (s = x / L; the section law A = A1 (1 + α s)(1 + β s))."""

    dofs: np.ndarray
    link: np.ndarray
    length: np.ndarray
    EA: np.ndarray
    EA_coefficients: np.ndarray  #: (n_elements, 4 or 5): the layout of the axial-force coefficients of K_G


def _elements(model: ArmModel) -> _Elements:
    def build():
        els = model.elements
        beta = np.zeros(els.count) if els.beta is None else els.beta
        x = _GAUSS_X[None, :]
        EA1 = els.E * els.A1
        EA = EA1[:, None] * (1 + els.alpha[:, None] * x) * (1 + beta[:, None] * x)
        coef = np.zeros((els.count, 4 if els.beta is None else 5))
        coef[:, 0], coef[:, 1], coef[:, 2] = EA1, EA1 * (els.alpha + beta), EA1 * els.alpha * beta
        return _Elements(model.layout.element_dof_table(), np.asarray(els.link) - 1, els.length, EA, coef)
    return model.derived("second_order_elements", build)


def _local(model: ArmModel, u: np.ndarray, link_angles) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(..., n_elements, 6) element-axes displacements (p1, q1, θ1, p2, q2, θ2) of the global ``u`` (..., n),
    and each element's (cos, sin) (..., n_elements); ``link_angles`` (N, ...) the links' absolute angles."""
    el = _elements(model)
    angle = np.moveaxis(np.asarray(link_angles, float)[el.link], 0, -1)
    c, s = np.cos(angle), np.sin(angle)
    d = np.where(el.dofs >= 0, u[..., np.maximum(el.dofs, 0)], 0.0)
    return rotate_pairs(d, _NODE_PAIRS, c[..., None], s[..., None]), c, s


def _foreshortening(model: ArmModel, d: np.ndarray) -> np.ndarray:
    """P = ∫ ½ EA q'² dx / L of each element, q' from its Hermite interpolation of (q1, θ1, q2, θ2)."""
    el = _elements(model)
    L, x = el.length[:, None], _GAUSS_X[None, :]
    slope = ((-6 * x + 6 * x * x) / L * d[..., 1:2] + (1 - 4 * x + 3 * x * x) * d[..., 2:3]
             + (6 * x - 6 * x * x) / L * d[..., 4:5] + (-2 * x + 3 * x * x) * d[..., 5:6])
    return (0.5 * el.EA * slope**2) @ _GAUSS_W


def _scatter(model: ArmModel):
    """The sparse (n_elements * 6, n) map that sums element DOF values into the global DOF vector."""
    def build():
        el = _elements(model)
        rows = np.flatnonzero(el.dofs.ravel() >= 0)
        return sparse.csr_matrix((np.ones(rows.size), (rows, el.dofs.ravel()[rows])),
                                 shape=(el.dofs.size, model.n_dofs))
    return model.derived("second_order_scatter", build)


def _to_global(model: ArmModel, f_local: np.ndarray, c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Element-axes nodal forces (..., n_elements, 6) rotated to global axes and summed into the DOF vectors
    (..., n)."""
    f = rotate_pairs(f_local, _NODE_PAIRS, c[..., None], s[..., None], to_global=True)
    lead = f.shape[:-2]
    flat = f.reshape(-1, f.shape[-2] * 6)
    return np.asarray((_scatter(model).T @ flat.T).T).reshape(*lead, model.n_dofs)


#: the two forces of U₃ (module docstring); ``terms`` of :func:`second_order_residual` takes one of them alone
#: to measure it (each alone is not a consistent model)
TERMS = ("stiffness", "foreshortening")


#: samples per block of the batched load (bounds its work arrays to a few MB)
_BLOCK = 256


def second_order_load(model: ArmModel, u: np.ndarray, pose, rigid_coefficients: np.ndarray | None,
                      terms=TERMS) -> np.ndarray:
    """f₂(u) = -∂U₃/∂u of Eq. (1) at the pose ``pose`` (joint angles, rad), global axes: -K_G(N - N₀) u plus
    the foreshortening load, element by element in element axes (K_G = Σ_k n_k G_k,
    :func:`taperarm.model.geometric.components`).  ``rigid_coefficients``: N₀, the rigid motion's
    axial-force coefficients at this instant (:func:`taperarm.model.geometric.link_axial_forces`), whose K_G
    the linear model already has; None at rest.  ``terms``: which of :data:`TERMS`.

    Batched: ``u`` (nt, n) with ``pose`` (N, nt) and ``rigid_coefficients`` (nt, n_elements, m) give (nt, n)."""
    u = np.asarray(u, float)
    if u.ndim == 2 and u.shape[0] > _BLOCK:
        pose = np.asarray(pose, float)
        return np.concatenate([second_order_load(model, u[i:i + _BLOCK], pose[:, i:i + _BLOCK],
                                                 None if rigid_coefficients is None
                                                 else rigid_coefficients[i:i + _BLOCK], terms)
                               for i in range(0, u.shape[0], _BLOCK)])
    el = _elements(model)
    d, c, s = _local(model, u, np.cumsum(np.asarray(pose, float), axis=0))
    f = np.zeros_like(d)
    if "stiffness" in terms:
        coef = el.EA_coefficients * ((d[..., 3] - d[..., 0]) / el.length)[..., None]
        if rigid_coefficients is not None:
            coef = coef - rigid_coefficients
        Gd = np.einsum("ekij,...ej->...eki", components(model), d)
        f -= np.einsum("...ek,...eki->...ei", coef, Gd)
    if "foreshortening" in terms:
        P = _foreshortening(model, d)
        f[..., 0] += P
        f[..., 3] -= P
    return _to_global(model, f, c, s)


def _added_stiffness(model: ArmModel, rigid, i: int, coefficients) -> np.ndarray:
    """K_G + K_D of sample ``i`` of ``rigid`` (dense, global axes; ``coefficients`` its axial forces): what the
    linear operator adds to K there."""
    K = np.zeros((model.n_dofs, model.n_dofs))
    for part in (stiffening.sample_stiffness(model, rigid, i, coefficients),
                 strain_rate.dense_correction(model, rigid, i)):
        if part is not None:
            K = K + part
    return K


def _after_switch(M: np.ndarray, a, u: np.ndarray, before, after) -> np.ndarray:
    """The accelerations (2, n) of both runs after a switching instant, where the loads (2, n) and the added
    stiffness step from ``before`` = (loads, K) to ``after`` (``a`` None: the start, from rest)."""
    loads, K = after
    if a is None:
        return np.linalg.solve(M, (loads - u @ K.T).T).T
    return a + np.linalg.solve(M, ((loads - before[0]) - u @ (K - before[1]).T).T).T


def _sensor(model: ArmModel):
    sysm = model.system
    return residual.sensor_point(model.layout, sysm.sensor_distance, sysm.links[-1].length)


def _sensor_signals(model: ArmModel, pose, accelerations, on_sensor: bool = False) -> np.ndarray:
    """(2, n_samples) sensor signals of the two runs from their accelerations (n_samples, n; ``on_sensor``: only
    the sensor's DOFs) at the residual samples, the arm at rest at ``pose``."""
    point = _sensor(model)
    final = float(np.sum(pose))
    return np.array([residual.point_signal(point, A if on_sensor else A[:, list(point.dofs)],
                                           np.full(A.shape[0], final), final) for A in accelerations])


def _integrate(model: ArmModel, motion: JointMotion, start, h: float, tres: float,
               terms=TERMS) -> tuple[np.ndarray, np.ndarray]:
    """The linear and the corrected run together (see the module docstring): steps of at most ``h`` landing on
    every switching instant, the residual phase on steps of exactly ``h``.  Both share each step's matrix and
    factorisation; the corrected run's load at a step is F + f₂ of the linear run's displacements there.
    Returns the sensor signal of both, (2, n_samples), at the residual samples (tm on, the system's dt)."""
    n = model.n_dofs
    edges, lengths, counts, _ = piece_grid(motion, h)
    u, v, a = np.zeros((2, n)), np.zeros((2, n)), None
    jump_from = None

    def advance(factor, step, load_linear, load_correction, C, K):
        """One trapezoidal step of both runs (:func:`taperarm.transient.newmark.acceleration_step`);
        ``load_correction(u_linear)`` the corrected run's load; ``factor`` LAPACK's (LU, pivots) of the step's
        matrix (called directly: scipy's checking wrappers cost more than these small solves)."""
        coeffs = NewmarkCoefficients(0.0, step)
        for row in (0, 1):
            f = load_linear if row == 0 else load_correction(u[0])
            u[row], v[row], a[row] = acceleration_step(lambda rhs: getrs(*factor, rhs)[0], C, K, f, u[row],
                                                       v[row], a[row], coeffs)

    def factorised(S):
        lu, piv, info = getrf(S)
        if info != 0:
            raise TaperarmError(f"the second-order run's step matrix is singular (LAPACK getrf info {info})")
        return lu, piv

    for piece, (length, m) in enumerate(zip(lengths, counts)):
        t = edges[piece] + length * np.arange(m + 1) / m
        rigid = rigid_motion_from(lambda tt, p=piece: motion.evaluate_pieces(tt, np.full(np.size(tt), p)), start, t)
        F, q = inertia_loads_direct(model, rigid), rigid.joint_angles

        rigid_coefficients = link_axial_forces(model, q[1:], rigid.omegas, rigid.alphas)  # every sample at once

        def stiffness(i):
            return _added_stiffness(model, rigid, i, rigid_coefficients[i])

        def correction(i):
            coef = None if stiffening.at_rest(rigid, i) else rigid_coefficients[i]
            return lambda u_linear: F[i] + second_order_load(model, u_linear, q[:, i], coef, terms)

        a = _after_switch(model.mass(tuple(q[:, 0])), a, u, jump_from,
                          (np.stack([F[0], correction(0)(u[0])]), stiffness(0)))
        step = length / m
        for i in range(1, m + 1):
            M, K, C = model.matrices(tuple(q[:, i]))
            K = K + stiffness(i)
            advance(factorised(M + step / 2 * C + step**2 / 4 * K), step, F[i], correction(i), C, K)  # γ = 0
        jump_from = (np.stack([F[m], correction(m)(u[0])]), stiffness(m))
    pose = tuple(q[:, -1])
    M, K, C = model.matrices(pose)

    def at_rest(u_linear):
        return second_order_load(model, u_linear, pose, None, terms)

    a = _after_switch(M, a, u, jump_from, (np.stack([np.zeros(n), at_rest(u[0])]), np.zeros((n, n))))
    per_sample = int(round(model.system.dt / h))
    factor = factorised(M + h / 2 * C + h * h / 4 * K)
    samples = [a.copy()]
    for j in range(1, int(round(tres / h)) + 1):
        advance(factor, h, np.zeros(n), at_rest, C, K)
        if j % per_sample == 0:
            samples.append(a.copy())
    A = np.array(samples)  # (n_samples, 2, n)
    return _sensor_signals(model, pose, (A[:, 0], A[:, 1]))


#: steps per call of the compiled loop: a piece or the residual phase is run in segments of at most this many steps,
#: so that the histories of every DOF (and f₂ of them) take a few MB whatever the move's and the residual's length
SEGMENT = 2048


def _two_runs(model: ArmModel, q: np.ndarray, F_link: np.ndarray, N0, step: float, kgs, state, terms):
    """The linear and the corrected run over the samples of the joint angles ``q`` (N, m+1) from ``state`` =
    (u, v, a), (2, n) each (global axes; row 0 linear, row 1 corrected): the linear run with every DOF recorded,
    then f₂ of its displacements (``N0``: the rigid motion's axial forces per sample, or None at rest) added to
    the link-axes loads ``F_link`` of the corrected run.  Returns the state at the last sample, the two runs'
    accelerations at every sample (2, m+1, n) and f₂ at the last sample (n)."""
    n = model.n_dofs
    everything = np.arange(n)
    angles = newmark_fast.link_angles(q)
    coeffs = NewmarkCoefficients(0.0, step)
    u, v, a = state
    linear = newmark_fast.integrate_fast(model, q, F_link, coeffs, a[0], everything, link_axes_loads=True,
                                         stiffening=kgs, u_initial=u[0], v_initial=v[0])
    f2 = second_order_load(model, linear.u, q, N0, terms)
    corrected = newmark_fast.integrate_fast(model, q, F_link + global_to_link_axes(model.layout, f2, *angles), coeffs,
                                            a[1], everything, link_axes_loads=True, stiffening=kgs,
                                            u_initial=u[1], v_initial=v[1])
    end = tuple(np.stack([getattr(linear, x)[-1], getattr(corrected, x)[-1]]) for x in ("u", "v", "a"))
    return end, np.stack([linear.a, corrected.a]), f2[-1]


def _segments(m: int) -> list[tuple[int, int]]:
    """[(i0, i1)]: the sample ranges of at most :data:`SEGMENT` steps covering the samples 0..m."""
    bounds = list(range(0, m, SEGMENT)) + [m]
    return list(zip(bounds[:-1], bounds[1:]))


def _integrate_fast(model: ArmModel, motion: JointMotion, start, h: float, tres: float,
                    terms=TERMS) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_integrate` on the compiled link-axes step loop (:func:`taperarm.transient.newmark_fast.integrate_fast`,
    the stiffening and the strain-rate damping in its fixed-point iteration): the same steps, jumps and
    residual samples.  Piece by piece, and then over the residual phase, in segments of at most :data:`SEGMENT`
    steps (:func:`_two_runs`): the linear run with every DOF recorded, then f₂ of it at every step (batched) as
    the corrected run's added load."""
    n = model.n_dofs
    lay = model.layout
    pos = newmark_fast.mass_plan(model).pos
    edges, lengths, counts, _ = piece_grid(motion, h)
    state, jump_from = (np.zeros((2, n)), np.zeros((2, n)), None), None
    for piece, (length, m) in enumerate(zip(lengths, counts)):
        for i0, i1 in _segments(m):
            t = edges[piece] + length * np.arange(i0, i1 + 1) / m
            rigid = rigid_motion_from(lambda tt, p=piece: motion.evaluate_pieces(tt, np.full(np.size(tt), p)), start,
                                      t)
            q = rigid.joint_angles
            F_link = link_axes_inertia_loads(model, rigid)
            moving = stiffening.moving(rigid)
            N0 = link_axial_forces(model, q[1:], rigid.omegas, rigid.alphas) * moving[:, None, None]
            if i0 == 0:  # the switching instant at the piece's start: the accelerations jump
                u = state[0]
                F0 = link_axes_to_global(lay, F_link[:1], *newmark_fast.link_angles(q[:, :1]))[0]
                N0_start = N0[0] if moving[0] else None
                after = (np.stack([F0, F0 + second_order_load(model, u[0], q[:, 0], N0_start, terms)]),
                         _added_stiffness(model, rigid, 0, N0_start))
                state = (state[0], state[1], _after_switch(model.mass(tuple(q[:, 0])), state[2], u, jump_from, after))
            kgs = stiffening.step_stiffening(model, pos, rigid, geometric=True, strain_rate=True)
            state, _, f2_end = _two_runs(model, q, F_link, N0, length / m, kgs, state, terms)
        F_end = link_axes_to_global(lay, F_link[-1:], *newmark_fast.link_angles(q[:, -1:]))[0]
        jump_from = (np.stack([F_end, F_end + f2_end]), _added_stiffness(model, rigid, rigid.t.size - 1,
                                                                          N0[-1] if moving[-1] else None))
    pose = tuple(q[:, -1])
    u = state[0]
    after = (np.stack([np.zeros(n), second_order_load(model, u[0], pose, None, terms)]), np.zeros((n, n)))
    state = (state[0], state[1], _after_switch(model.mass(pose), state[2], u, jump_from, after))
    steps = int(round(tres / h))
    per_sample = int(round(model.system.dt / h))
    sensor = list(_sensor(model).dofs)
    samples = [state[2][:, sensor]]  # (2, the sensor's DOFs) per residual sample: both runs' accelerations
    for i0, i1 in _segments(steps):
        at_rest = np.repeat(np.asarray(pose, float)[:, None], i1 - i0 + 1, axis=1)
        state, A, _ = _two_runs(model, at_rest, np.zeros((i1 - i0 + 1, n)), None, h, None, state, terms)
        first = -i0 % per_sample or per_sample  # the segment's first residual sample after its start
        samples.extend(A[:, j][:, sensor] for j in range(first, i1 - i0 + 1, per_sample))
    A = np.array(samples)  # (n_samples, 2, the sensor's DOFs)
    return _sensor_signals(model, pose, (A[:, 0], A[:, 1]), on_sensor=True)


#: the step loops of :func:`second_order_residual`: the compiled link-axes loop, or the dense global-axes one
BACKENDS = {"fast": _integrate_fast, "reference": _integrate}


@dataclass(frozen=True)
class SecondOrderResult:
    """The residual of a move with and without the second-order correction (both with the strain-rate damping
    and the rigid motion's K_G), extrapolated in the step."""

    t: np.ndarray  #: residual sample times (s), tm .. tm + tres at the system's dt
    signal: np.ndarray  #: the corrected sensor acceleration (m/s^2)
    linear_signal: np.ndarray  #: the linear model's, same samples
    rms_residual: float  #: RMS of ``signal``
    rms_linear: float  #: RMS of ``linear_signal`` (the default model with ``damping="strain-rate"``)
    time_error_estimate: float  #: |RMS - the fine run's RMS| (m/s^2)


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def second_order_residual(model: ArmModel, motion: JointMotion, start, tres: float,
                          terms=TERMS, backend: str = "fast") -> SecondOrderResult:
    """The move ``motion`` from the joint angles ``start`` (rad) with the second-order correction (module
    docstring), its residual over [tm, tm + tres] at the system's dt; ``terms`` (default both of
    :data:`TERMS`) for a measurement of one force alone; ``backend`` one of :data:`BACKENDS` (the dense
    global-axes loop is the check of the compiled one)."""
    if not np.isfinite(tres) or tres <= 0:
        raise TaperarmError(f"tres must be a positive number of seconds, got {tres!r}")
    dt = model.system.dt
    unknown = [t for t in terms if t not in TERMS]
    if unknown or not terms:
        raise TaperarmError(f"terms must be among {', '.join(TERMS)}, got {tuple(terms)!r}")
    if backend not in BACKENDS:
        raise TaperarmError(f"unknown backend {backend!r} (choose from {', '.join(BACKENDS)})")
    coarse, fine = (BACKENDS[backend](model, motion, start, dt / level, tres, terms) for level in LEVELS)
    linear_signal, signal = extrapolate(fine, coarse)
    rms = _rms(signal)
    t = motion.tm + dt * np.arange(signal.size)
    return SecondOrderResult(t, signal, linear_signal, rms, _rms(linear_signal), abs(rms - _rms(fine[1])))
