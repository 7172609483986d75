"""Ritz-reduced model of the arm in link axes, valid over a whole move (for optimal control).

Basis (``ritz_basis``): the first ``modes`` natural modes in link axes at several relative angles along
the move (start, middle, target) — optionally (``static=True``) also the static deflections
K_h(φ)⁻¹ M_h(φ) ρ_j under the eight rigid-acceleration load patterns ρ_j at the start and the target.
In link axes the modes change only through φ; sampling φ along the move spans the response of the full
model during the move — f1 changes by ~50% between poses F and R, which a basis from one pose alone
would not follow (measured: the target's modes alone (f <= 100 Hz, 4 vectors) under-predict the residual
energy of a minimum-jerk FR move by 68%, the 3-pose basis (7 vectors) is within 5%, tests/test_optimal.py).
The vectors are M-orthonormalised at the target and near-dependent ones dropped; the reduced coordinates
are the modal coordinates of the reduced problem at the target.  Some of them are stiff (hundreds of Hz
to kHz: the links' axial stiffness seen through the elbow as φ changes); they are kept, and the NLP
scales them by 1/ω² (:func:`taperarm.optimal._eta_scaling`).

The reduced equation (projection of :mod:`taperarm.link_axes` onto q = Φ η)::

    Mr(φ) η̈ + [2 (ω2 G1 + ω3 G2)(φ) + Cr(φ)] η̇ + [(α2 G1 + α3 G2)(φ) - (ω2² H1 + ω3² H2)(φ)
        + (ω2 CJ1 + ω3 CJ2)(φ) + Kr(φ)] η = Σ_j z_j Fr_j(φ)

every X(φ) a trigonometric polynomial Σ_b basis_b(φ) X_b (b over 1, cos φ, sin φ, cos 2φ, sin 2φ).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .link_axes import LinkAxesModel, link_axes_model


@dataclass(frozen=True, eq=False)
class ReducedModel:
    basis: np.ndarray  #: Φ (n, r), link axes
    Mr: np.ndarray  #: (5, r, r)
    Kr: np.ndarray
    Cr: np.ndarray
    G1: np.ndarray  #: Φᵀ M_b J1 Φ
    G2: np.ndarray
    H1: np.ndarray  #: Φᵀ M_b E1 Φ
    H2: np.ndarray
    CJ1: np.ndarray  #: Φᵀ C_b J1 Φ
    CJ2: np.ndarray
    Fr: np.ndarray  #: (5, 8, r): -Φᵀ M_b ρ_j
    phi_target: float

    @property
    def size(self) -> int:
        return self.basis.shape[1]


def _modes(lax: LinkAxesModel, phi: float, count: int) -> np.ndarray:
    w, v = sla.eigh(lax.stiffness(phi), lax.mass(phi), subset_by_index=[0, count - 1])
    return v


def ritz_basis(arm, phis, phi_static, modes: int = 3, drop: float = 1e-9, f_cut: float | None = None) -> np.ndarray:
    lax = link_axes_model(arm)
    vecs = [_modes(lax, float(p), modes) for p in phis]
    for p in phi_static:
        Kp, Mp = lax.stiffness(p), lax.mass(p)
        vecs.append(sla.solve(Kp, Mp @ lax.patterns.T, assume_a="pos"))
    V = np.hstack(vecs)
    Mt, Kt = lax.mass(phis[-1]), lax.stiffness(phis[-1])
    V = V / np.sqrt(np.einsum("ni,nm,mi->i", V, Mt, V))  # unit M-norm: the drop test compares directions
    # M-orthonormalise at the target, dropping near-dependent directions
    G = V.T @ Mt @ V
    g, U = np.linalg.eigh(G)
    keep = g > drop * g.max()
    W = V @ U[:, keep] / np.sqrt(g[keep])
    # modal coordinates of the reduced problem at the target
    w2, Z = sla.eigh(W.T @ Kt @ W, W.T @ Mt @ W)
    if f_cut is not None:
        Z = Z[:, np.sqrt(np.maximum(w2, 0)) <= 2 * np.pi * f_cut]
    return W @ Z


def reduce(arm, phi_start: float, phi_target: float, modes: int = 3, static: bool = False,
           f_cut: float | None = None) -> ReducedModel:
    """Reduced model for a move from relative angle ``phi_start`` to ``phi_target`` (rad)."""
    lax = link_axes_model(arm)
    phis = [phi_start, 0.5 * (phi_start + phi_target), phi_target]
    Phi = ritz_basis(arm, phis, [phi_start, phi_target] if static else [], modes, f_cut=f_cut)
    J1, J2 = lax.generator(1), lax.generator(2)
    E1, E2 = lax.translations(1), lax.translations(2)
    C = lax.C

    def proj(A):  # (5, n, n) -> (5, r, r)
        return np.einsum("ni,bnm,mj->bij", Phi, A, Phi)

    Mr, Kr, Cr = proj(lax.M), proj(lax.K), proj(C)
    G1, G2 = proj(lax.M @ J1), proj(lax.M @ J2)
    H1, H2 = proj(lax.M @ E1), proj(lax.M @ E2)
    CJ1, CJ2 = proj(C @ J1), proj(C @ J2)
    Fr = -np.einsum("ni,bnm,jm->bji", Phi, lax.M, lax.patterns)
    return ReducedModel(Phi, Mr, Kr, Cr, G1, G2, H1, H2, CJ1, CJ2, Fr, float(phi_target))


def trig(phi, lib=np):
    """(1, cos φ, sin φ, cos 2φ, sin 2φ) with numpy or casadi."""
    return [1.0, lib.cos(phi), lib.sin(phi), lib.cos(2 * phi), lib.sin(2 * phi)]


def combine(X: np.ndarray, basis, lib=np) -> object:
    """Σ_b basis_b X_b; with ``lib=casadi`` the numpy X_b enter as DM (the basis may be symbolic)."""
    out = 0
    for b, Xb in zip(basis, X):
        out = out + b * (Xb if lib is np else lib.DM(Xb))
    return out


def target_frequencies_hz(red: ReducedModel) -> np.ndarray:
    """Frequencies of the reduced coordinates at the target pose (they are its modal coordinates)."""
    B = trig(red.phi_target)
    return np.sqrt(np.diag(combine(red.Kr, B)) / np.diag(combine(red.Mr, B))) / (2 * np.pi)


def residual_force(red: ReducedModel, phi, w2, a2, w3, a3, eta, etad, etadd, lib=np):
    """The reduced equation's residual Mr η̈ + D η̇ + S η - F (zero along solutions); ω3, α3 absolute."""
    B = trig(phi, lib)
    cos, sin = B[1], B[2]
    z = [w2 * w2, a2, w3 * w3, a3, cos * w2 * w2, sin * w2 * w2, cos * a2, sin * a2]
    mt = (lambda A, x: lib.mtimes(A, x)) if lib is not np else (lambda A, x: A @ x)
    M = combine(red.Mr, B, lib)
    D = 2 * (w2 * combine(red.G1, B, lib) + w3 * combine(red.G2, B, lib)) + combine(red.Cr, B, lib)
    S = (a2 * combine(red.G1, B, lib) + a3 * combine(red.G2, B, lib)
         - w2 * w2 * combine(red.H1, B, lib) - w3 * w3 * combine(red.H2, B, lib)
         + w2 * combine(red.CJ1, B, lib) + w3 * combine(red.CJ2, B, lib) + combine(red.Kr, B, lib))
    F = 0
    for j, zj in enumerate(z):
        F = F + zj * combine(red.Fr[:, j, :], B, lib)
    return mt(M, etadd) + mt(D, etad) + mt(S, eta) - F


def terminal_energy(red: ReducedModel, eta, etad, lib=np):
    """½ η̇ᵀ Mr η̇ + ½ ηᵀ Kr η at the target pose (links at rest: the full model's elastic energy)."""
    B = trig(red.phi_target, np)
    M = combine(red.Mr, B, lib)
    K = combine(red.Kr, B, lib)
    if lib is np:
        return 0.5 * etad @ M @ etad + 0.5 * eta @ K @ eta
    return 0.5 * lib.dot(etad, lib.mtimes(M, etad)) + 0.5 * lib.dot(eta, lib.mtimes(K, eta))
