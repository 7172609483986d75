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
third order in the response.  The motion phase of both runs steps with the trapezoidal rule (Newmark γ = 0) on
the nested grids of :data:`LEVELS`, landing on every switching instant, on the compiled link-axes loop of the
converged scheme (:func:`_motion_phase`: its step groups, the linear run first with every DOF recorded, then f₂
of it as the corrected run's added load).  In the residual phase (:func:`_residual`) the linear run's free
vibration is in closed form, as the converged scheme's, and the correction u₁ - u₀, which f₂ keeps driving
while the arm vibrates, is stepped.  The dense global-axes loop (:meth:`taperarm.model.arm.ArmModel.matrices`
rebuilt and factored at every step, :func:`_integrate`) is the check, ``backend="reference"``.  The signal is
Richardson-extrapolated from the two grids, (4 s_fine - s_coarse) / 3, and ``time_error_estimate`` is the change
from the fine run's RMS (the error of the extrapolation is smaller).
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
from . import converged, newmark_fast, residual, stiffening, strain_rate
from .converged import extrapolate, piece_grid
from .free_vibration import free_responses, modal_basis, quasi_static
from .loads import inertia_loads_direct, link_axes_inertia_loads
from .motions import JointMotion, rigid_motion_from
from .newmark import NewmarkCoefficients, acceleration_step
from .simulation import quasi_static_cut

if TYPE_CHECKING:
    from taperarm.model.arm import ArmModel

#: Gauss-Legendre points on [0, 1] for ∫ ½ EA q'² dx (the integrand is a polynomial of degree 4 + the taper's 2)
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(6)
_GAUSS_X, _GAUSS_W = (_GAUSS_X + 1) / 2, _GAUSS_W / 2
#: an element's two (u, v) pairs among its six DOFs (u1, v1, θ1, u2, v2, θ2)
_NODE_PAIRS = np.array([[0, 1], [3, 4]])
#: the step unit, a fraction of the system's dt, and the two runs' refinements of it: a piece of length T gets
#: refine * max(1, ceil(T / unit)) equal steps (nested grids: the step ratio is exactly 2 also in a piece shorter
#: than the unit, such as a sampled profile's), the residual phase steps of unit / refine (the residual samples
#: are multiples of dt)
STEP_UNIT, LEVELS = 0.5, (1, 2)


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


def _sensor_signals(model: ArmModel, pose, accelerations) -> np.ndarray:
    """(2, n_samples) sensor signals of the two runs from their accelerations at the sensor's DOFs
    (n_samples, len(dofs)) at the residual samples, the arm at rest at ``pose``."""
    point = _sensor(model)
    final = float(np.sum(pose))
    return np.array([residual.point_signal(point, A, np.full(A.shape[0], final), final) for A in accelerations])


def _integrate(model: ArmModel, motion: JointMotion, start, unit: float, refine: int, tres: float,
               terms=TERMS) -> tuple[np.ndarray, np.ndarray]:
    """The linear and the corrected run together (see the module docstring): steps of at most ``unit / refine``
    landing on every switching instant (:func:`taperarm.transient.converged.piece_grid`), the residual phase in
    :func:`_residual` on steps of exactly h = ``unit / refine``.  Both share each step's matrix and
    factorisation; the corrected run's load at a step is F + f₂ of the linear run's displacements there.
    Returns the sensor signal of both, (2, n_samples), at the residual samples (tm on, the system's dt)."""
    n = model.n_dofs
    h = unit / refine
    edges, lengths, counts, _ = piece_grid(motion, unit, refine)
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
    f_rate = converged.load_rate_at_tm(model, motion, start, direct=True)
    M, K, C = model.matrices(tuple(q[:, -1]))
    factor = factorised(M + h / 2 * C + h * h / 4 * K)
    coeffs = NewmarkCoefficients(0.0, h)

    def step_correction(f2, w):
        """The correction's trapezoidal steps at rest over the loads f2 (k+1, n) from w = (u, v, a): its
        accelerations at the k+1 samples and the final state."""
        w = [x.copy() for x in w]
        out = [w[2].copy()]
        for f in f2[1:]:
            w = list(acceleration_step(lambda rhs: getrs(*factor, rhs)[0], C, K, f, *w, coeffs))
            out.append(w[2])
        return np.array(out), tuple(w)

    return _residual(model, tuple(q[:, -1]), (u, v), F[-1], f_rate, h, tres, terms, step_correction)


#: steps per call of the compiled loop: a group of pieces or the residual phase is run in segments of at most this
#: many steps, so that the histories of every DOF (and f₂ of them) take a few MB whatever the move's and the
#: residual's length
SEGMENT = 2048


def _segments(m: int) -> list[tuple[int, int]]:
    """[(i0, i1)]: the sample ranges of at most :data:`SEGMENT` steps covering the samples 0..m."""
    bounds = list(range(0, m, SEGMENT)) + [m]
    return list(zip(bounds[:-1], bounds[1:]))


def _motion_phase(model: ArmModel, motion: JointMotion, start, unit: float, refine: int, terms):
    """The motion phase of both runs on the compiled loop, in the step groups of the converged scheme
    (:func:`taperarm.transient.converged.step_groups`: consecutive pieces of equal step, the jumps at their
    breakpoints inside the loop), each group in segments of at most :data:`SEGMENT` steps.  In a segment the
    linear run goes first with every DOF recorded; f₂ of its displacements, at the samples and at the right
    limits of the breakpoints, is added to the corrected run's loads.  Returns the state at tm of both runs (u,
    v: (2, n) each, global axes), the linear run's load there (n) and the rigid motion of the last group (its last
    sample is tm)."""
    n = model.n_dofs
    lay = model.layout
    mplan = newmark_fast.mass_plan(model)
    everything = np.arange(n)
    edges, lengths, counts, steps = piece_grid(motion, unit, refine)
    state = [None, None]  # per run: (u, v, a) in permuted link axes at the segment's start
    f_prev = [None, None]  # per run: the load at the previous segment's last sample (link axes, global DOF order)
    coef_prev = [None, None]  # per run: the axial-force coefficients there
    for p0, p1 in converged.step_groups(lengths, steps):
        t, grid, at, right = converged.group_samples(motion, start, edges, counts, p0, p1)
        plan = newmark_fast.plan_for(model, converged.step_coefficients(steps[p0]))
        rec = newmark_fast.recording_for(plan, model, everything)
        for i0, i1 in _segments(t.size - 1):
            part = grid.at(slice(i0, i1 + 1))
            inner = (at > i0) & (at <= i1)
            at_part, right_part = at[inner] - i0, right.at(inner)
            kgs = stiffening.step_stiffening(model, mplan.pos, part, right_part, at_part, geometric=True,
                                             strain_rate=True)
            F = link_axes_inertia_loads(model, part)
            F_right = link_axes_inertia_loads(model, right_part)
            records, state[0], coef_prev[0] = converged.run_group(model, mplan, plan, rec, part, at_part, F, F_right,
                                                                  kgs, True, state[0], f_prev[0], coef_prev[0])
            linear_u = newmark_fast.from_link_axes(rec, records, part.angles).u
            # the corrected run: + f₂ of the linear run's displacements, at the samples and the right limits
            f2 = second_order_load(model, linear_u, part.joint_angles, stiffening.coefficients(model, part), terms)
            F_corrected = F + global_to_link_axes(lay, f2, *part.angles)
            F_right_corrected = F_right
            if at_part.size:
                f2_right = second_order_load(model, linear_u[at_part], right_part.joint_angles,
                                             stiffening.coefficients(model, right_part), terms)
                F_right_corrected = F_right + global_to_link_axes(lay, f2_right, *right_part.angles)
            _, state[1], coef_prev[1] = converged.run_group(model, mplan, plan, rec, part, at_part, F_corrected,
                                                            F_right_corrected, kgs, True, state[1], f_prev[1],
                                                            coef_prev[1])
            f_prev = [F[-1], F_corrected[-1]]
    end = grid.angles[:, -1:]
    inverse = np.argsort(mplan.perm)
    tm_state = tuple(np.stack([link_axes_to_global(lay, x[i][inverse][None, :], *end)[0] for x in state])
                     for i in range(2))
    return tm_state, link_axes_to_global(lay, f_prev[0][None, :], *end)[0], grid


def _integrate_fast(model: ArmModel, motion: JointMotion, start, unit: float, refine: int, tres: float,
                    terms=TERMS) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_integrate` on the compiled link-axes step loop of the converged scheme (the stiffening and the
    strain-rate damping in its fixed-point iteration): the motion phase in :func:`_motion_phase`, the residual
    phase in :func:`_residual` with the correction stepped at rest by
    :func:`taperarm.transient.newmark_fast.integrate_fast`."""
    n = model.n_dofs
    h = unit / refine
    (u, v), load, rigid = _motion_phase(model, motion, start, unit, refine, terms)
    f_rate = converged.load_rate_at_tm(model, motion, start, direct=False)
    pose = tuple(rigid.joint_angles[:, -1])
    coeffs = NewmarkCoefficients(0.0, h)

    def step_correction(f2, w):
        at_rest = np.repeat(np.asarray(pose, float)[:, None], f2.shape[0], axis=1)
        run = newmark_fast.integrate_fast(model, at_rest, f2, coeffs, w[2], np.arange(n), u_initial=w[0],
                                          v_initial=w[1])
        return run.a, (run.u[-1], run.v[-1], run.a[-1])

    return _residual(model, pose, (u, v), load, f_rate, h, tres, terms, step_correction)


def _residual(model: ArmModel, pose, state, load: np.ndarray, load_rate: np.ndarray, h: float, tres: float, terms,
              step_correction) -> np.ndarray:
    """The residual phase of both runs, the arm at rest at ``pose`` from ``state`` = (u, v) at tm, (2, n) each
    (row 0 linear, row 1 corrected; global axes).

    The linear run's free vibration is in closed form, as the converged scheme's
    (:mod:`taperarm.transient.free_vibration`: the modes of the final pose with their Rayleigh damping, the modes
    beyond any step at their quasi-static state of the load at tm, ``load``, and its rate).  Stepped with the
    trapezoidal rule instead, the modes of a few hundred hertz and up, which a step of dt/4 does not resolve,
    leave an error of ~1e-6 m/s² in the residual, the size of an optimal profile's.  The correction
    w = u₁ - u₀ obeys the same equations loaded by f₂(u₀(t)); it is stepped (``step_correction(f2, (w, w', w''))``
    -> its accelerations at the steps and its final state) in segments of at most :data:`SEGMENT` steps, from
    the difference of the two runs at tm and the acceleration of the equations at rest there, so its step error
    is that of the correction, not of the whole residual.  Returns the sensor signals (2, n_samples) of the
    linear and the corrected run at the samples tm + j dt."""
    n = model.n_dofs
    everything = np.arange(n)
    u, v = state
    basis = modal_basis(model, pose)
    linear = quasi_static(basis, basis.modal_state(u[0], v[0]), load, load_rate, quasi_static_cut(model.system))
    M, K, C = model.matrices(pose)
    rest = np.asarray(pose, float)[:, None]
    u0_start = free_responses(basis, [linear], np.zeros(1), everything)[0][0]
    w = (u[1] - u[0], v[1] - v[0])
    w = (*w, np.linalg.solve(M, second_order_load(model, u0_start, rest, None, terms)[0] - C @ w[1] - K @ w[0]))
    steps = int(round(tres / h))
    per_sample = int(round(model.system.dt / h))
    sensor = list(_sensor(model).dofs)
    linear_samples, corrected_samples = [], []  # the sensor's accelerations at the samples
    for i0, i1 in _segments(steps):
        times = h * np.arange(i0, i1 + 1)
        U0, _, A0 = free_responses(basis, [linear], times, everything)[0]
        Aw, w = step_correction(second_order_load(model, U0, np.repeat(rest, times.size, axis=1), None, terms), w)
        first = 0 if i0 == 0 else (-i0 % per_sample or per_sample)  # the segment's first sample not yet taken
        picks = np.arange(first, i1 - i0 + 1, per_sample)
        linear_samples.append(A0[picks][:, sensor])
        corrected_samples.append(A0[picks][:, sensor] + Aw[picks][:, sensor])
    return _sensor_signals(model, pose, (np.concatenate(linear_samples), np.concatenate(corrected_samples)))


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
    coarse, fine = (BACKENDS[backend](model, motion, start, STEP_UNIT * dt, level, tres, terms) for level in LEVELS)
    linear_signal, signal = extrapolate(fine, coarse)
    rms = _rms(signal)
    t = motion.tm + dt * np.arange(signal.size)
    return SecondOrderResult(t, signal, linear_signal, rms, _rms(linear_signal), abs(rms - _rms(fine[1])))
