"""The arm's equations of motion in the links' own axes (for reduced models and optimal control).

Express every node's (u, v) in the axes of its link: link 1's nodes and the elbow A in link 1's axes
(angle θ2), link 2's other nodes in link 2's (absolute angle θ2 + φ, φ = θ3 the joint angle relative to
link 1); rotations are untouched: ``q = P(t) u`` with P orthogonal and block-diagonal (2x2 blocks R(ψ) of
Eq. 2.12; :func:`taperarm.model.axes.link_axes_matrix`).

* **Matrices.**  (Two links; the banded pencil of modal analysis, :func:`banded_pencil`, is written for any
  number of links, one rotated element per joint after the first.)  ``M_h = P M(θ) Pᵀ`` depends on the pose only through φ, the relative angle: every
  element sits in its own link's axes except link 2's first element, whose elbow translations are in
  link 1's axes (rotation of node 1 only, :func:`taperarm.model.element.rotation_components` with
  ``nodes=(1,)``); point masses are isotropic and joint springs act on rotations.  So
  ``M_h(φ) = Σ_b basis_b(φ) M_b`` over the basis (1, cos φ, sin φ, cos 2φ, sin 2φ), and likewise K_h, C_h.
  For modal analysis the same pencil in banded storage, the one element rotated directly rather than through
  the trigonometric components: :func:`banded_pencil`, :func:`banded_pencils`.
* **Equation.**  The thesis' model ``M(θ) ü + C u̇ + K u = f`` (§2.3, global axes) with u = Pᵀ q,
  Ω = P Ṗᵀ = ω2 J1 + ω3 J2 (J_i: the 2x2 generator [[0, -1], [1, 0]] on link i's node translations; here
  ω3 = ω2 + φ̇ and α3 = α2 + φ̈ are link 2's *absolute* rate and acceleration), becomes exactly::

      M_h q̈ + (2 M_h Ω + C_h) q̇ + (M_h (Ω̇ + Ω²) + C_h Ω + K_h) q = P f

  with Ω̇ = α2 J1 + α3 J2 and Ω² = -(ω2² E1 + ω3² E2) (E_i: identity on link i's node translations).
* **Loads.**  For the consistent loads ``f = -M(θ) a_rigid`` (the Hermite element reproduces the linear
  rigid acceleration field exactly), so ``P f = -M_h(φ) r_h`` with the rigid nodal accelerations in link
  axes, linear in z = (ω2², α2, ω3², α3) and in cos φ, sin φ times (ω2², α2) (the elbow's acceleration seen
  in link 2's axes): :func:`rigid_acceleration_patterns`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from taperarm.core.errors import TaperarmError
from . import element
from .assembly import joint_springs, point_masses
from .axes import generator, rotation
from .dofs import FIXED

if TYPE_CHECKING:
    from taperarm.model.arm import ArmModel


BASIS = ("1", "cos", "sin", "cos2", "sin2")
#: the rigid-acceleration coefficients z (see :func:`rigid_acceleration_patterns`)
RIGID_TERMS = ("w2sq", "a2", "w3sq", "a3", "cos_w2sq", "sin_w2sq", "cos_a2", "sin_a2")


def trig(phi, harmonics: int = 2, lib=np) -> list:
    """(1, cos φ, sin φ, cos 2φ, sin 2φ, …) up to ``harmonics`` (2: the order of :data:`BASIS`), with numpy
    or casadi."""
    out = [1.0]
    for h in range(1, harmonics + 1):
        out += [lib.cos(h * phi), lib.sin(h * phi)]
    return out


@dataclass(frozen=True, eq=False)
class LinkAxesModel:
    """Constant data of the link-axes equations of one :class:`~taperarm.model.arm.ArmModel`."""

    M: np.ndarray  #: (5, n, n) trig components of M_h(φ)
    K: np.ndarray  #: (5, n, n) trig components of K_h(φ)
    rayleigh: tuple[float, float]  #: C_h = a M_h + b K_h
    pairs1: np.ndarray  #: (m1, 2) (u, v) DOFs of link-1 nodes, elbow included
    pairs2: np.ndarray  #: (m2, 2) (u, v) DOFs of link-2 nodes, elbow excluded
    patterns: np.ndarray  #: (8, n) rigid nodal accelerations per unit RIGID_TERMS coefficient

    @property
    def n(self) -> int:
        return self.M.shape[1]

    def mass(self, phi: float) -> np.ndarray:
        return np.tensordot(np.array(trig(phi)), self.M, axes=1)

    def stiffness(self, phi: float) -> np.ndarray:
        return np.tensordot(np.array(trig(phi)), self.K, axes=1)

    @property
    def C(self) -> np.ndarray:
        a, b = self.rayleigh
        return a * self.M + b * self.K

    def generator(self, link: int) -> np.ndarray:
        """J_link: the skew generator of the link-axes rotation on that link's node translations
        (:func:`taperarm.model.axes.generator`)."""
        return generator(self.n, self.pairs1 if link == 1 else self.pairs2)

    def translations(self, link: int) -> np.ndarray:
        """E_link = -J_link²: identity on that link's node translations."""
        return -self.generator(link) @ self.generator(link)


def _scatter(n: int, dofs: np.ndarray, block: np.ndarray, out: np.ndarray) -> None:
    keep = dofs != FIXED
    idx = dofs[keep]
    out[np.ix_(idx, idx)] += block[np.ix_(keep, keep)]


def link_axes_model(model: ArmModel) -> LinkAxesModel:
    """The link-axes data of an :class:`~taperarm.model.arm.ArmModel`, assembled once per model."""
    return model.derived("link_axes_model", lambda: _assemble(model))


def _assemble(model) -> LinkAxesModel:
    lay, sysm = model.layout, model.system
    n = lay.n_dofs
    M = np.zeros((5, n, n))
    K = np.zeros((5, n, n))
    first2 = lay.ne2  # index of link 2's first element
    for e in range(lay.n_elements):
        dofs = model.element_dofs[e]
        if e == first2:
            mc = element.rotation_components(model.m_local[e], nodes=(1,))
            kc = element.rotation_components(model.k_local[e], nodes=(1,))
            for b in range(5):
                _scatter(n, dofs, mc[b], M[b])
                _scatter(n, dofs, kc[b], K[b])
        else:
            _scatter(n, dofs, model.m_local[e], M[0])
            _scatter(n, dofs, model.k_local[e], K[0])
    for i, j, value in point_masses(lay, sysm):
        M[0, i, j] += value
    for i, j, value in joint_springs(lay, sysm):
        K[0, i, j] += value
    pairs1, pairs2 = lay.node_pairs()
    return LinkAxesModel(M, K, (sysm.rayleigh_alpha, sysm.rayleigh_beta), pairs1, pairs2,
                         rigid_acceleration_patterns(model, pairs1, pairs2))


@dataclass(frozen=True, eq=False)
class BandedPencil:
    """The constant part of (M_h, K_h) in upper banded storage and the first element of every link after the
    first, which carry all of their dependence on the relative joint angles (see :func:`banded_pencil`)."""

    base: np.ndarray  #: (2, kd + 1, n) M_h and K_h without those elements, point masses and joint springs included
    local: np.ndarray  #: (N - 1, 2, 6, 6) those elements' mass and stiffness in their own axes, joint 2 first
    block_slots: tuple[np.ndarray, ...]  #: per joint, the element's upper entries: flat positions in ``local`` ...
    banded_slots: tuple[np.ndarray, ...]  #: ... and in ``base``


def banded_pencil(model: ArmModel, phi) -> tuple[np.ndarray, np.ndarray]:
    """(M_h(φ), K_h(φ)) = P (M, K) Pᵀ at the relative joint angles φ (rad), in upper banded storage: φ = θ3 of
    a two-link arm, or the sequence (q2, ..., qN) of an arm of N links (empty for one link).

    Every element sits in its own link's axes, unrotated, except the first element of each link i >= 2, whose
    root translations (link i-1's end) are in link i-1's axes: its local DOFs are T q with T the rotation R(q_i)
    of Eq. 2.12 on node 1 only, so it adds Tᵀ k T.  The pencil has the eigenvalues of (M, K) at every pose,
    q1 (θ2) not entering at all, and the eigenvectors q = P u (:func:`taperarm.model.axes.link_axes_to_global`
    takes them back)."""
    data = _pencil_data(model)
    out = np.empty(data.base.shape)
    out[...] = data.base
    for j, angle in enumerate(_joint_angles(model, phi)):
        T = _IDENTITY6.copy()
        T[:2, :2] = rotation(math.cos(angle), math.sin(angle))
        _add_rotated(out, data, j, T)
    return out[0], out[1]


def banded_pencils(model: ArmModel, phis) -> np.ndarray:
    """(len(phis), 2, kd + 1, n): :func:`banded_pencil` (M_h then K_h) at each row of relative angles of
    ``phis`` ((k,) for two links, (k, N - 1) for N), in one pass (the same arithmetic)."""
    data = _pencil_data(model)
    joints = data.local.shape[0]
    phis = np.asarray(phis, dtype=float)
    phis = phis.reshape(-1, 1) if joints == 1 else phis.reshape(-1, joints)
    out = np.empty((phis.shape[0], *data.base.shape))
    out[...] = data.base
    for j in range(joints):
        T = np.broadcast_to(_IDENTITY6, (phis.shape[0], 6, 6)).copy()
        angle = np.ascontiguousarray(phis[:, j])
        T[:, :2, :2] = rotation(np.cos(angle), np.sin(angle))
        _add_rotated(out, data, j, T)
    return out


def _joint_angles(model: ArmModel, phi) -> list[float]:
    """The relative angles (q2, ..., qN) of ``phi`` (a scalar for two links), as floats."""
    joints = model.layout.n_links - 1
    values = [phi] if np.ndim(phi) == 0 and joints == 1 else list(np.ravel(phi)) if np.ndim(phi) else None
    if values is None or len(values) != joints:
        raise TaperarmError(f"the pencil of {model.system.name} takes its {joints} relative joint angles "
                            f"(q2..q{joints + 1}, rad), got {phi!r}")
    return [float(v) for v in values]


def _pencil_data(model: ArmModel) -> BandedPencil:
    return model.derived("link_axes_banded_pencil", lambda: _banded_pencil_data(model))


def _add_rotated(out: np.ndarray, data: BandedPencil, joint: int, T: np.ndarray) -> None:
    """Add Tᵀ k T of joint ``joint``'s element (T: (6, 6), or a stack (k, 6, 6) for the stack ``out``)."""
    lead = T.shape[:-2]
    local = data.local[joint]
    rotated = np.swapaxes(T, -1, -2)[..., None, :, :] @ local @ T[..., None, :, :]
    out.reshape(*lead, -1)[..., data.banded_slots[joint]] += rotated.reshape(*lead, -1)[..., data.block_slots[joint]]


_IDENTITY6 = np.eye(6)


def _banded_pencil_data(model: ArmModel) -> BandedPencil:
    lay = model.layout
    firsts = [lay.first_element(i) for i in range(2, lay.n_links + 1)]
    assembler = model.assembler
    parts = []
    for local, constant in ((model.m_local, point_masses), (model.k_local, joint_springs)):
        others = np.array(local)
        others[firsts] = 0.0
        parts.append(assembler.entries_banded(constant(lay, model.system)) + assembler.scatter(others))
    size = parts[0].size
    blocks, bandeds = [], []
    for e in firsts:
        block, banded = assembler.element_slots(e)
        blocks.append(np.concatenate([block, block + 36]))
        bandeds.append(np.concatenate([banded, banded + size]))
    local = np.array([[model.m_local[e], model.k_local[e]] for e in firsts]).reshape(len(firsts), 2, 6, 6)
    return BandedPencil(np.array(parts), local, tuple(blocks), tuple(bandeds))


def rigid_acceleration_patterns(model: ArmModel, pairs1, pairs2) -> np.ndarray:
    """(8, n): r_h = Σ_j z_j pattern_j, the rigid nodal accelerations in link axes (Eq. 2.17).

    Link 1 node at distance x from O: (-x ω2², x α2), rotation α2 (shoulder included).  Link 2 node at x
    from A: R(φ) (-l2 ω2², l2 α2) + (-x ω3², x α3), rotation α3 (link 2's elbow rotation included)."""
    lay, l2 = model.layout, model.system.link1.length
    n = lay.n_dofs
    P = np.zeros((len(RIGID_TERMS), n))
    idx = {name: i for i, name in enumerate(RIGID_TERMS)}
    x1 = np.arange(1, lay.ne2 + 1) * (l2 / lay.ne2)
    P[idx["w2sq"], pairs1[:, 0]] = -x1
    P[idx["a2"], pairs1[:, 1]] = x1
    rot1 = [lay.shoulder_rotation] + [lay.link1_node(j)[2] for j in range(1, lay.ne2 + 1)]
    P[idx["a2"], rot1] = 1.0
    x2 = np.arange(1, lay.ne3 + 1) * (model.system.link2.length / lay.ne3)
    P[idx["w3sq"], pairs2[:, 0]] = -x2
    P[idx["a3"], pairs2[:, 1]] = x2
    rot2 = [lay.elbow_rotation_link2] + [lay.link2_node(j)[2] for j in range(1, lay.ne3 + 1)]
    P[idx["a3"], rot2] = 1.0
    # R(φ) (ax, ay) = (c ax + s ay, -s ax + c ay) with (ax, ay) = (-l2 ω2², l2 α2)
    P[idx["cos_w2sq"], pairs2[:, 0]] = -l2
    P[idx["sin_w2sq"], pairs2[:, 1]] = l2
    P[idx["cos_a2"], pairs2[:, 1]] = l2
    P[idx["sin_a2"], pairs2[:, 0]] = l2
    return P


def rigid_coefficients(phi, w2, a2, w3, a3) -> np.ndarray:
    """z of :data:`RIGID_TERMS` (8, *shape) from the relative angle and absolute link rates."""
    c, s = np.cos(phi), np.sin(phi)
    w2sq = np.asarray(w2) ** 2
    return np.stack([w2sq, a2, np.asarray(w3) ** 2, a3, c * w2sq, s * w2sq, c * np.asarray(a2), s * np.asarray(a2)])


def rigid_patterns(model: ArmModel, relative) -> list[np.ndarray]:
    """The rigid nodal accelerations (n,) in link axes of an arm of N links at the relative angles ``relative``
    (q2..qN), one per unit ω_i² and α_i of each link i (absolute rates), in the order (ω1², α1, ω2², α2, ...):
    the N-link form of :func:`rigid_acceleration_patterns` (Eq. 2.17 link by link).

    Link i's root accelerates as the previous link's end, seen in link i's axes,
    ``a_root,i = R(q_i) (a_root,i-1 + (-l ω², l α)_(i-1))``; a node of link i at x from its root adds
    (-x ω_i², x α_i); link i's rotations (its root joint's included) accelerate by α_i."""
    lay, el = model.layout, model.elements
    links = lay.n_links
    relative = np.atleast_1d(np.asarray(relative, float))
    pairs = lay.node_pairs()
    lengths = [link.length for link in model.system.links]
    out = []
    for unit in range(2 * links):
        r = np.zeros(lay.n_dofs)
        root = end = np.zeros(2)
        for i in range(links):
            w2 = 1.0 if unit == 2 * i else 0.0
            a = 1.0 if unit == 2 * i + 1 else 0.0
            if i > 0:
                c, s = math.cos(relative[i - 1]), math.sin(relative[i - 1])
                root = rotation(c, s) @ end
            idx = np.flatnonzero(el.link == i + 1)
            x = el.x_start[idx] + el.length[idx]  # the nodes 1..n_i of the link, from its root
            r[pairs[i][:, 0]] = root[0] - x * w2
            r[pairs[i][:, 1]] = root[1] + x * a
            r[[lay.joint_rotation(i + 1)] + [lay.link_node(i + 1, j)[2] for j in range(1, lay.counts[i] + 1)]] = a
            end = root + np.array([-lengths[i] * w2, lengths[i] * a])
        out.append(r)
    return out
