"""Link axes and global axes: the one place the rotation between them is written (thesis Eq. 2.12).

A vector (x, y) in global axes has the components ``(p, q) = R(ψ) (x, y)`` in axes at the absolute angle ψ
(p along, q across), with ``R(ψ) = [[c, s], [-s, c]]``, c = cos ψ, s = sin ψ; back, ``(x, y) = R(ψ)ᵀ (p, q)``.
Every node's translations (u, v) rotate so, its rotation DOF does not:

* the *link axes* of the arm: link 1's nodes and the elbow A at θ2 (link 1's absolute angle), link 2's other
  nodes at ``link2_angle`` = θ2 + θ3 (link 2's absolute angle; θ3 is the joint angle relative to link 1); on
  an arm of N links, each link's nodes (its end included, its root joint not) at that link's absolute angle;
* an element's axes: T(ψ) of its six DOFs (u1, v1, θ1, u2, v2, θ2), ``local = T global``.

The primitives take (c, s) so that a caller may pass precomputed or exact values (a zero increment as
(1, 0)); the node-pair functions take the angles.  Each expression is written once here, in the order the
callers always evaluated it, so moving a caller onto these functions changes no digit.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import ArrayLike
    from taperarm.model.dofs import DofLayout


def to_link_axes(x: ArrayLike, y: ArrayLike, c: ArrayLike, s: ArrayLike) -> tuple:
    """(p, q) = R (x, y): global components -> axes with (cos, sin) = (c, s) (broadcasting)."""
    return c * x + s * y, -s * x + c * y


def to_global_axes(p: ArrayLike, q: ArrayLike, c: ArrayLike, s: ArrayLike) -> tuple:
    """(x, y) = Rᵀ (p, q): components in axes with (cos, sin) = (c, s) -> global (broadcasting)."""
    return c * p - s * q, s * p + c * q


def rotation(c: ArrayLike, s: ArrayLike, derivative: int = 0) -> np.ndarray:
    """R = [[c, s], [-s, c]] (or its first/second derivative in the angle), 2x2; with arrays c, s of shape
    (k,) a stack (k, 2, 2)."""
    rows = (((c, s), (-s, c)), ((-s, c), (-c, -s)), ((-c, -s), (s, -c)))[derivative]
    if isinstance(c, float) and isinstance(s, float):  # one angle: the same entries, without the stacking
        return np.array(rows)
    return np.stack([np.stack(rows[0], -1), np.stack(rows[1], -1)], -2)


def element_rotation(angle: float) -> np.ndarray:
    """T(ψ) of thesis Eq. 2.12: local = T @ global for an element's 6 DOFs (u1, v1, th1, u2, v2, th2)."""
    c, s = np.cos(angle), np.sin(angle)
    r = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    T = np.zeros((6, 6))
    T[:3, :3] = r
    T[3:, 3:] = r
    return T


def rotate_pairs(vectors: np.ndarray, pairs: np.ndarray, c: ArrayLike, s: ArrayLike, to_global: bool = False,
                 out: np.ndarray | None = None) -> np.ndarray:
    """``vectors`` (..., n) with the (u, v) columns ``pairs`` (m, 2) rotated into the axes (c, s), or back to
    global with ``to_global``; c, s broadcast against ``vectors[..., :1]``.  Written into ``out`` (default: a
    copy of ``vectors``), which is returned."""
    if out is None:
        out = np.array(vectors, dtype=float, copy=True)
    rotate = to_global_axes if to_global else to_link_axes
    out[..., pairs[:, 0]], out[..., pairs[:, 1]] = rotate(vectors[..., pairs[:, 0]], vectors[..., pairs[:, 1]], c, s)
    return out


def spin(vectors: np.ndarray, pairs_rates, out: np.ndarray | None = None) -> np.ndarray:
    """Ω x for the rows x of ``vectors`` (..., n): on each link's node pairs (m, 2) of ``pairs_rates`` [(pairs,
    rate), ...] the rate times J (u, v) = (-v, u), J the skew generator of the link's axes (Ω = P Ṗᵀ =
    Σ_i ω_i J_i in link axes, :mod:`taperarm.model.link_axes`); a rate broadcasts against ``vectors[..., :1]``.
    The other columns are zero.  Written into ``out`` (default: zeros), which is returned."""
    out = np.zeros_like(vectors) if out is None else out
    for pairs, rate in pairs_rates:
        out[..., pairs[:, 0]] = -rate * vectors[..., pairs[:, 1]]
        out[..., pairs[:, 1]] = rate * vectors[..., pairs[:, 0]]
    return out


def generator(n: int, pairs: np.ndarray) -> np.ndarray:
    """J (n, n): the matrix of :func:`spin` at unit rate on the node pairs ``pairs`` (J[u, v] = -1,
    J[v, u] = 1), the skew generator of those nodes' axes."""
    J = np.zeros((n, n))
    for u, v in pairs:
        J[u, v], J[v, u] = -1.0, 1.0
    return J


def link_axes_element_product(dofs: np.ndarray, rotated: np.ndarray, x: np.ndarray, c, s, multiply) -> np.ndarray:
    """Σ_e (element e's matrix) x_e in (permuted) link axes: every element's six DOFs ``dofs`` (n_elements, 6;
    < 0: fixed) gathered from ``x``, a joint element's root (u, v) — in the previous link's axes — rotated by
    R(φ_j) into the element's (``rotated[e]`` = j, the joint, or < 0), ``multiply`` (xe (n_elements, 6) -> ye)
    applied, rotated back and scattered; (c, s) = (cos, sin) of the joints' relative angles ((J,), or scalars for
    two links).  The geometric stiffness and the strain-rate damping's products in the numpy step loop."""
    idx = np.where(dofs < 0, 0, dofs)
    live = dofs >= 0
    xe = np.where(live, x[idx], 0.0)
    e = np.flatnonzero(rotated >= 0)
    c, s = (np.atleast_1d(np.asarray(v, float))[rotated[e]] for v in (c, s))
    x0, x1 = xe[e, 0], xe[e, 1]
    xe[e, 0], xe[e, 1] = c * x0 + s * x1, -s * x0 + c * x1
    ye = multiply(xe)
    y0, y1 = ye[e, 0], ye[e, 1]
    ye[e, 0], ye[e, 1] = c * y0 - s * y1, s * y0 + c * y1
    out = np.zeros_like(x)
    np.add.at(out, idx[live], ye[live])
    return out


def _per_sample(angle) -> tuple:
    """(cos, sin) of the angles (one per row of the vectors) as columns; of a scalar angle, scalars."""
    angle = np.asarray(angle, float)
    c, s = np.cos(angle), np.sin(angle)
    return (c[..., None], s[..., None]) if angle.ndim else (c, s)


def _node_pairs_rotated(layout, vectors: np.ndarray, angles, to_global: bool) -> np.ndarray:
    out = np.array(vectors, dtype=float, copy=True)
    for pairs, angle in zip(layout.node_pairs(), angles, strict=True):
        rotate_pairs(vectors, pairs, *_per_sample(angle), to_global, out)
    return out


def global_to_link_axes(layout: DofLayout, vectors: np.ndarray, *link_angles: ArrayLike) -> np.ndarray:
    """Nodal (u, v) of (n_times, n_dofs) vectors, global -> link axes: each link's nodes by its absolute angle
    (two links: ``theta2, link2_angle``, link 1's nodes and the elbow by θ2), one angle per row (scalars: one
    pose for every row)."""
    return _node_pairs_rotated(layout, vectors, link_angles, to_global=False)


def link_axes_to_global(layout: DofLayout, vectors: np.ndarray, *link_angles: ArrayLike) -> np.ndarray:
    """The inverse of :func:`global_to_link_axes`."""
    return _node_pairs_rotated(layout, vectors, link_angles, to_global=True)


def link_axes_matrix(layout: DofLayout, *link_angles: float) -> np.ndarray:
    """P (n, n): the orthogonal global -> link-axes map at one pose (the links' absolute angles), as a matrix
    (q = P u)."""
    P = np.eye(layout.n_dofs)
    for pairs, angle in zip(layout.node_pairs(), link_angles, strict=True):
        R = rotation(np.cos(angle), np.sin(angle))
        for u, v in pairs:
            P[np.ix_([u, v], [u, v])] = R
    return P
