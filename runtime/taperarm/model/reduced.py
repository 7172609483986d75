"""Ritz-reduced model of the arm, valid over a whole move (for optimal control and the reduced transient engine).

**Relative coordinates.**  Start from the link-axes equation of :mod:`taperarm.model.link_axes` (q: every node's
translations in its link's axes, the elbow A in link 1's).  Write each link-2 node's translation as the
elbow's, seen in link 2's axes, plus a translation relative to the elbow::

    q = T(φ) z,     q_i = R(φ) d_A + w_i  (link-2 nodes i),  q = z elsewhere,

with R(φ) the 2x2 rotation of Eq. 2.12 and d_A the elbow's translation in link 1's axes.  A translation of
link 2 as a whole strains nothing, so the stiffness in z, K_z = Tᵀ K_h(φ) T, does **not** depend on φ
(checked to 1e-16 by the tests); all of the pose dependence is in the mass, M_z(φ) = Tᵀ M_h T.
In plain link axes, by contrast, a mode shape taken at one φ stretches link 2 axially at another φ: a Ritz
basis of such shapes carries stiff directions (8-9 kHz for sy1's move FR) that made the optimal-control
problem ill-conditioned.  In z the same basis stays below 0.7 kHz.

**Equation.**  With q̇ = T ż + φ̇ T' z and q̈ = T z̈ + 2 φ̇ T' ż + (φ̈ T' + φ̇² T'') z substituted into the
link-axes equation and premultiplied by Tᵀ (exact; φ = θ3 the joint angle relative to link 1, φ̇ = ω3 - ω2
with ω3 and α3 link 2's *absolute* rate and acceleration, as in :mod:`taperarm.model.link_axes`)::

    Mr(φ) η̈ + Σ_m m D_m(φ) η̇ + Σ_m m S_m(φ) η = Σ_m m F_m(φ),     z = X η,

the sums over the monomials m of the joint rates (:data:`VELOCITY`, :data:`POSITION`, :data:`LOAD`), every
matrix a trigonometric polynomial in φ of degree <= 4 (T is of degree 1, M_h and the rigid-acceleration
patterns of degree 2 and 1), stored as its exact Fourier coefficients (:func:`fourier_components`).

**Basis** (:func:`ritz_basis`): the first ``modes`` natural modes of (K_z, M_z(φ)) at the start, middle
and target φ of the move.  f1 changes by ~50% between poses F and R, but in z only the mass depends on φ
and the span of the low modes hardly changes: for a minimum-jerk FR move the residual energy of the 3-pose
basis (6 vectors) is 1.010 x the full model's (checked by the tests) and that of the target's 3 modes
alone 1.011 (in plain link axes a one-pose basis missed it by 68%); the extra poses are kept as a margin.
The vectors are M-orthonormalised at the target, near-dependent ones dropped; the reduced coordinates η
are the modal coordinates of the reduced problem at the target.

**Geometric stiffening (the default, ``stiffening=True``; ``False``: without).**  The full model's default K_G of
the rigid motion's axial forces (:mod:`taperarm.model.geometric`, added to K in :mod:`taperarm.transient.stiffening`; the Rayleigh damping
keeps K alone) is, in link axes, K_G,h = P K_G Pᵀ, a function of φ and of the rates only.  The axial forces are
linear in (ω2², α2, ω3², α3), so K_G,h = Σ_m m K_G,m(φ) over m in :data:`GEOMETRIC` (K_G,m: the unit rate),
and its projection Tᵀ K_G,m T is added to S_m, the η term of the same monomial (:func:`_geometric_terms`).  In
link axes K_G,m is of degree <= 3 in φ (link 2's forces carry the elbow's acceleration in link 2's axes, degree 1;
link 1's carry link 2's root force projected on link 1's axis, degree 1; link 2's first element's elbow node is
in link 1's axes, degree 2), and in z the link-2 elements see R(φ) d_A on both nodes, so Tᵀ K_G,m T is of degree
<= 3: inside :data:`HARMONICS`, its Fourier components are exact like the other terms' (checked by the tests at
random angles).  At rest K_G = 0, so the terminal energy is unchanged.
"""
from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from taperarm.model import link_axes
from taperarm.model.arm import ArmModel
from taperarm.model.axes import rotation
from taperarm.model.link_axes import LinkAxesModel, link_axes_model, rigid_coefficients


HARMONICS = 4  #: degree of the trigonometric polynomials in φ
#: the monomials of the link rates multiplying η̇, η and the load (ω, α of the links, absolute: "w3" is link 2's
#: absolute rate ω3 = ω2 + φ̇)
VELOCITY = ("1", "w2", "w3")
POSITION = ("1", "w2", "w3", "a2", "a3", "w2w2", "w3w3", "w2w3")
LOAD = ("w2w2", "a2", "w3w3", "a3")
#: the monomials the axial forces of the geometric stiffening are linear in, and the unit rates
#: (ω2, α2, ω3, α3) that give each
GEOMETRIC = {"w2w2": (1.0, 0.0, 0.0, 0.0), "a2": (0.0, 1.0, 0.0, 0.0), "w3w3": (0.0, 0.0, 1.0, 0.0),
             "a3": (0.0, 0.0, 0.0, 1.0)}


def monomials(w2, a2, w3, a3) -> dict:
    """The monomials of :data:`VELOCITY`, :data:`POSITION` and :data:`LOAD` from the links' absolute rates and
    accelerations (numbers or arrays)."""
    return {"1": 1.0, "w2": w2, "w3": w3, "a2": a2, "a3": a3, "w2w2": w2 * w2, "w3w3": w3 * w3, "w2w3": w2 * w3}


@dataclass(frozen=True, eq=False)
class ReducedModel:
    basis: np.ndarray  #: X (n, r), relative coordinates z
    mass: np.ndarray  #: (2H+1, r, r) Fourier components of Mr(φ)
    velocity: dict  #: monomial -> (2H+1, r, r): D_m
    position: dict  #: monomial -> (2H+1, r, r): S_m (S_1 = Kr, constant)
    load: dict  #: monomial -> (2H+1, r): F_m
    phi_target: float
    stiffening: bool = False  #: S_m include the projected geometric stiffness (module docstring)

    @property
    def size(self) -> int:
        return self.basis.shape[1]

    @property
    def stiffness(self) -> np.ndarray:
        """Kr = Xᵀ K_z X (r, r): the constant component of S_1 (no φ dependence)."""
        return self.position["1"][0]

    @property
    def target_mass(self) -> np.ndarray:
        """Mr(φ_target) (r, r): the reduced mass at rest at the target pose (identity for the modal basis)."""
        return combine(self.mass, trig(self.phi_target))


def trig(phi) -> list:
    """:func:`taperarm.model.link_axes.trig` up to :data:`HARMONICS`."""
    return link_axes.trig(phi, HARMONICS)


def fourier_components(fn, harmonics: int = HARMONICS) -> dict:
    """Exact Fourier coefficients (in :func:`trig` order, shape (2·harmonics+1, …)) of every array of the
    dict fn(φ), each a trigonometric polynomial of degree <= ``harmonics``, from 4·harmonics equispaced
    samples (exact for degree < 2·harmonics)."""
    N = 4 * harmonics
    phis = 2 * np.pi * np.arange(N) / N
    samples = [fn(p) for p in phis]
    weights = np.stack([np.full(N, 1.0 / N)] + [2.0 / N * f(h * phis) for h in range(1, harmonics + 1)
                                                for f in (np.cos, np.sin)])
    return {k: np.tensordot(weights, np.stack([s[k] for s in samples]), axes=1) for k in samples[0]}


def combine(X: np.ndarray, basis):
    """Σ_b basis_b X_b; components that are round-off (<= 1e-13 of the largest) are skipped."""
    scale = np.abs(X).max()
    out = 0
    for b, Xb in zip(basis, X):
        if np.abs(Xb).max() <= 1e-13 * scale:
            continue
        out = out + b * Xb
    return out


def apply_relative_transform(lax: LinkAxesModel, c: np.ndarray, s: np.ndarray, z: np.ndarray,
                             derivative: int = 0) -> np.ndarray:
    """Rows T^(derivative)(φ_i) z_i of the rows z_i of ``z`` (N, n), c, s = cos φ_i, sin φ_i (N,): link-axes
    q = T z, in which only link 2's translations see the elbow's, rotated by R(φ) (Eq. 2.12)."""
    out = z.copy() if derivative == 0 else np.zeros_like(z)
    R = rotation(c, s, derivative)  # (N, 2, 2)
    e = np.einsum("nab,nb->na", R, z[:, list(lax.pairs1[-1])])
    out[:, lax.pairs2[:, 0]] += e[:, :1]
    out[:, lax.pairs2[:, 1]] += e[:, 1:]
    return out


def relative_transform(lax: LinkAxesModel, phi: float, derivative: int = 0) -> np.ndarray:
    """T(φ) (or its first/second derivative in φ): link-axes q = T z with z the relative coordinates (the
    matrix of :func:`apply_relative_transform`)."""
    n = lax.n
    rows = apply_relative_transform(lax, np.full(n, np.cos(phi)), np.full(n, np.sin(phi)), np.eye(n), derivative)
    return np.ascontiguousarray(rows.T)  # C order, as the products with it expect


def relative_matrices(lax: LinkAxesModel, phi: float) -> tuple[np.ndarray, np.ndarray]:
    """(K_z, M_z(φ)) = Tᵀ (K_h, M_h) T."""
    T = relative_transform(lax, phi)
    return T.T @ lax.stiffness(phi) @ T, T.T @ lax.mass(phi) @ T


def ritz_basis(arm: ArmModel, phis, modes: int = 3, drop: float = 1e-9, static: bool = False) -> np.ndarray:
    """X (n, r) in relative coordinates: ``modes`` natural modes at each φ in ``phis`` (last: the target);
    with ``static`` also the static responses K_z⁻¹ Tᵀ M_h r_m to the rigid-acceleration loads at each φ
    (:func:`static_responses`)."""
    lax = link_axes_model(arm)
    mats = [relative_matrices(lax, float(p)) for p in phis]
    Kz, Mt = mats[-1]  # K_z is the same at every φ
    V = np.hstack([sla.eigh(Kz, M, subset_by_index=[0, modes - 1])[1] for _, M in mats]
                  + ([static_responses(lax, Kz, float(p)) for p in phis] if static else []))
    V = V / np.sqrt(np.einsum("ni,nm,mi->i", V, Mt, V))  # unit M-norm: the drop test compares directions
    G = V.T @ Mt @ V
    g, U = np.linalg.eigh(G)
    keep = g > drop * g.max()
    W = V @ U[:, keep] / np.sqrt(g[keep])
    _, Z = sla.eigh(W.T @ Kz @ W, W.T @ Mt @ W)
    return W @ Z


def static_responses(lax: LinkAxesModel, Kz: np.ndarray, phi: float) -> np.ndarray:
    """(n, 4): the static deflections z = K_z⁻¹ T(φ)ᵀ M_h(φ) r_m(φ) under the inertia loads of a unit ω2², α2,
    ω3², α3 (the rigid patterns of :func:`_rigid_patterns`) — the load-dependent Ritz vectors (Wilson, Yuan and
    Dickens 1982) that a basis of natural modes lacks: the quasi-static part of the truncated modes (for sy1's
    move FF it is what a basis of 3 or 5 modes misses, 5e-4 of the RMS at k = 4)."""
    T = relative_transform(lax, phi)
    F = T.T @ lax.mass(phi) @ np.column_stack(_rigid_patterns(lax, phi))
    return np.linalg.solve(Kz, F)


def _projected_terms(lax: LinkAxesModel, X: np.ndarray, phi: float) -> dict:
    """Every matrix of the reduced equation at one φ (the substitution in the module docstring)."""
    T, Tp, Tpp = (relative_transform(lax, phi, d) @ X for d in range(3))
    M, K = lax.mass(phi), lax.stiffness(phi)
    a, b = lax.rayleigh
    C = a * M + b * K
    J1, J2 = lax.generator(1), lax.generator(2)
    E1, E2 = lax.translations(1), lax.translations(2)
    MT, CT = T.T @ M, T.T @ C
    rho = dict(zip(LOAD, _rigid_patterns(lax, phi)))
    return {
        "mass": MT @ T,
        "v:1": CT @ T,
        "v:w2": 2 * MT @ (J1 @ T - Tp),
        "v:w3": 2 * MT @ (J2 @ T + Tp),
        "p:1": T.T @ K @ T,
        "p:w2": CT @ (J1 @ T - Tp),
        "p:w3": CT @ (J2 @ T + Tp),
        "p:a2": MT @ (J1 @ T - Tp),
        "p:a3": MT @ (J2 @ T + Tp),
        "p:w2w2": MT @ (-E1 @ T - 2 * J1 @ Tp + Tpp),
        "p:w3w3": MT @ (-E2 @ T + 2 * J2 @ Tp + Tpp),
        "p:w2w3": MT @ (2 * (J1 - J2) @ Tp - 2 * Tpp),
        **{f"f:{m}": -MT @ rho[m] for m in LOAD},
    }


def _geometric_terms(arm: ArmModel, lax: LinkAxesModel, X: np.ndarray, phi: float) -> dict:
    """(T X)ᵀ K_G,m(φ) (T X) per monomial m of :data:`GEOMETRIC` ("p:m"): the projected geometric stiffness of
    a unit ω2², α2, ω3², α3 (link axes, :func:`taperarm.model.geometric.link_axes_geometric_stiffness`)."""
    # imported here: the unstiffened reduced model does not touch the geometric stiffness
    from taperarm.model.geometric import link_axes_geometric_stiffness

    T = relative_transform(lax, phi) @ X
    return {f"p:{m}": T.T @ link_axes_geometric_stiffness(arm, phi, *unit) @ T for m, unit in GEOMETRIC.items()}


def _rigid_patterns(lax: LinkAxesModel, phi: float):
    """Rigid nodal accelerations (link axes) per unit ω2², α2, ω3², α3 at φ (the order of :data:`LOAD`):
    the rigid-acceleration coefficients of :mod:`taperarm.model.link_axes` are linear in those four."""
    return [lax.patterns.T @ rigid_coefficients(phi, *unit) for unit in np.eye(4)]


def reduce(arm: ArmModel, phi_start: float, phi_target: float, modes: int = 3, poses: int = 3,
           stiffening: bool = True, static: bool = False) -> ReducedModel:
    """Reduced model for a move from relative angle ``phi_start`` to ``phi_target`` (rad): ``modes`` modes
    at each of ``poses`` equispaced relative angles from the start to the target (1: the target alone), with
    ``static`` also the static responses to the rigid loads at those angles (:func:`static_responses`).
    ``stiffening`` (default True, as the full model's default; False: the thesis formulation's physics): with
    the projected geometric stiffness of the rigid motion (module docstring; the basis is the same)."""
    lax = link_axes_model(arm)
    phis = np.linspace(phi_start, phi_target, poses) if poses > 1 else np.array([phi_target])
    X = ritz_basis(arm, list(phis), modes, static=static)
    parts = fourier_components(lambda p: _projected_terms(lax, X, p))
    position = {m: parts[f"p:{m}"] for m in POSITION}
    if stiffening:
        geo = fourier_components(lambda p: _geometric_terms(arm, lax, X, p))
        position = {m: A + geo[f"p:{m}"] if f"p:{m}" in geo else A for m, A in position.items()}
    return ReducedModel(X, parts["mass"], {m: parts[f"v:{m}"] for m in VELOCITY}, position,
                        {m: parts[f"f:{m}"] for m in LOAD}, float(phi_target), bool(stiffening))


def with_frequencies_scaled(red: ReducedModel, factor: float) -> ReducedModel:
    """The same reduced model with every natural frequency times ``factor``: Kr (the η term ``position['1']``)
    times factor²; mass, gyroscopic terms, damping, loads and the geometric stiffness (if any: it comes from the
    inertia, not from E) unchanged (for robust profiles: the model's frequencies known to ±δ)."""
    return dataclasses.replace(red, position=dict(red.position, **{"1": red.position["1"] * factor**2}))


#: the joint values the reduced equation's coefficients depend on, in this order: the relative angle φ (θ3) and
#: the links' absolute rates and accelerations ω2, α2, ω3, α3
KINEMATICS = ("phi", "w2", "a2", "w3", "a3")


def monomial_rates(w2, a2, w3, a3) -> dict:
    """∂m/∂(ω2, α2, ω3, α3) of every monomial of :func:`monomials` (numpy arrays: (4, …))."""
    w2, a2, w3, a3 = np.broadcast_arrays(*(np.asarray(v, float) for v in (w2, a2, w3, a3)))
    zero, one = np.zeros_like(w2), np.ones_like(w2)
    return {"1": np.stack([zero, zero, zero, zero]), "w2": np.stack([one, zero, zero, zero]),
            "a2": np.stack([zero, one, zero, zero]), "w3": np.stack([zero, zero, one, zero]),
            "a3": np.stack([zero, zero, zero, one]), "w2w2": np.stack([2 * w2, zero, zero, zero]),
            "w3w3": np.stack([zero, zero, 2 * w3, zero]), "w2w3": np.stack([w3, zero, w2, zero])}


@dataclass(frozen=True, eq=False)
class PointTerms:
    """The reduced equation Mr η̈ + Dv η̇ + S η = F at P points (one joint state each), and with
    ``derivatives`` the same four terms' derivatives in the :data:`KINEMATICS` (an axis of 5 after P)."""

    mass: np.ndarray  #: (P, r, r) Mr(φ)
    damping: np.ndarray  #: (P, r, r) Dv = Σ_m m D_m(φ): Rayleigh damping and gyroscopic terms
    stiffness: np.ndarray  #: (P, r, r) S = Σ_m m S_m(φ)
    load: np.ndarray  #: (P, r) F = Σ_m m F_m(φ)


def _significant(X: np.ndarray) -> np.ndarray:
    """X (2H+1, …) with the round-off components (<= 1e-13 of the largest) zeroed: :func:`combine`'s rule."""
    keep = np.abs(X).reshape(len(X), -1).max(axis=1) > 1e-13 * np.abs(X).max()
    return X * keep.reshape((-1,) + (1,) * (X.ndim - 1))


@functools.lru_cache(maxsize=32)
def _stacked(red: ReducedModel) -> list:
    """Per term of :class:`PointTerms`: (monomial names, their Fourier components (2H+1, monomials·size))."""
    out = []
    for terms in ({"1": red.mass}, red.velocity, red.position, red.load):
        names = list(terms)
        X = np.stack([_significant(terms[m]) for m in names], axis=1)  # (2H+1, monomials, …)
        out.append((names, X.reshape(X.shape[0], -1), X.shape[2:]))
    return out


def terms_at(red: ReducedModel, phi, w2, a2, w3, a3, derivatives: bool = False):
    """The :class:`PointTerms` at P points (arrays (P,) of φ and the links' absolute rates and accelerations),
    every matrix Σ_m m Σ_b basis_b(φ) X_m,b of its exact Fourier components (:func:`trig`); with
    ``derivatives`` also the :class:`PointTerms` of their derivatives in the :data:`KINEMATICS` (shapes
    (P, 5, …)): in φ through the basis, in the rates through the monomials (:func:`monomial_rates`)."""
    phi = np.atleast_1d(np.asarray(phi, float))
    P = phi.size
    H = np.arange(1, HARMONICS + 1)[None, :]
    c, s = np.cos(H * phi[:, None]), np.sin(H * phi[:, None])
    B = np.concatenate([np.ones((P, 1)), np.stack([c, s], axis=2).reshape(P, -1)], axis=1)
    mono = {m: np.broadcast_to(np.asarray(v, float), phi.shape) for m, v in monomials(w2, a2, w3, a3).items()}
    if derivatives:
        dB = np.concatenate([np.zeros((P, 1)), np.stack([-H * s, H * c], axis=2).reshape(P, -1)], axis=1)
        rates = monomial_rates(w2, a2, w3, a3)
    values, slopes = [], []
    for names, X, shape in _stacked(red):
        nm = len(names)
        vals = (B @ X).reshape(P, nm, -1)  # every monomial's matrix at every point
        mm = np.stack([mono[m] for m in names], axis=1)[:, None, :]  # (P, 1, monomials)
        values.append((mm @ vals).reshape((P,) + shape))
        if derivatives:
            d_phi = mm @ (dB @ X).reshape(P, nm, -1)  # (P, 1, size)
            dr = np.stack([np.broadcast_to(rates[m], (4, P)) for m in names], axis=2).transpose(1, 0, 2)
            slopes.append(np.concatenate([d_phi, dr @ vals], axis=1).reshape((P, 5) + shape))
    value = PointTerms(*values)
    return (value, PointTerms(*slopes)) if derivatives else value


def residual_force(red: ReducedModel, phi, w2, a2, w3, a3, eta, etad, etadd):
    """The reduced equation's residual Mr η̈ + Dv η̇ + S η - F (zero along solutions) at the relative angle
    ``phi`` (θ3), the links' absolute rates and accelerations (w2, a2, w3, a3) and the reduced state."""
    t = terms_at(red, phi, w2, a2, w3, a3)
    return t.mass[0] @ etadd + t.damping[0] @ etad + t.stiffness[0] @ eta - t.load[0]


def terminal_energy(red: ReducedModel, eta, etad):
    """½ η̇ᵀ Mr η̇ + ½ ηᵀ Kr η at the target pose (links at rest: the full model's elastic energy)."""
    M, K = red.target_mass, red.stiffness
    return 0.5 * etad @ M @ etad + 0.5 * eta @ K @ eta
