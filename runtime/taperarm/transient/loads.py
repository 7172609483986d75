"""Rigid-body inertia loads on the elastic arm (thesis §2.6): the right-hand side f of M u'' + C u' + K u = f.

The arm's elastic displacements u are measured from the rigid configuration, so every mass particle carries
the d'Alembert load ``-dm * a_rigid`` with the rigid-body acceleration of Eq. 2.17 (:mod:`taperarm.transient.kinematics`).

* Distributed link mass: per element the *consistent* load ``int N^T rho A(x) (-a(x)) dx`` of
  :func:`taperarm.model.element.inertia_load` (the same shape functions and area law as the mass matrix).  Along a
  link the rigid acceleration is linear in x, so with its local components at the element's ends,
  ``a(x) = a_start + (a_end - a_start) x/L``, the load is exact.  It equals ``-M_links @ a_rigid_nodal``.
* Point masses (as in the mass matrix, :mod:`taperarm.model.assembly`): ``-m2 a_A`` on the elbow (u, v) and
  ``-ig2 alpha2`` on link 1's elbow rotation; ``-m3 a_B`` on the tip (u, v) and ``-ig3 link2_alpha`` (link 2's
  absolute acceleration) on the tip rotation.  On N links each joint's motor on the previous link's end (that
  link's acceleration on its rotation) and the payload on the last link's end.

All functions are vectorised over the time samples of a :class:`~taperarm.transient.kinematics.RigidMotion`: the
result is ``(n_times, n_dofs)`` in global axes.  The appendix code's own load schemes (``--thesis``) live
in :mod:`taperarm.thesis.quirks`.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from taperarm.model import element
from taperarm.model.axes import link_axes_to_global, to_global_axes, to_link_axes
from taperarm.model.dofs import FIXED, DofLayout
from taperarm.model.geometric import link_root_accelerations
from .kinematics import RigidMotion, joint_accelerations, link_point_acceleration

if TYPE_CHECKING:
    from taperarm.model.arm import ArmModel


def element_load_matrices(elements) -> np.ndarray:
    """(n_elements, 6, 4): the local inertia load of each element per unit local acceleration components
    (a0_axial, a0_transverse, a1_axial, a1_transverse) of the field a(x) = a0 + a1 x/L, d'Alembert sign
    included (the load is ``G @ [a0, a1]`` = ``inertia_load(..., -a0, -a1)``)."""
    unit = np.eye(4)
    out = np.empty((elements.count, 6, 4))
    for e in range(elements.count):
        args = (elements.rho, elements.A1[e], elements.length[e], elements.alpha[e])
        beta = None if elements.beta is None else elements.beta[e]
        for j in range(4):
            out[e, :, j] = -element.inertia_load(*args, unit[j, :2], unit[j, 2:], beta=beta)
    return out


def _cached_load_matrices(model) -> np.ndarray:
    """:func:`element_load_matrices` of the model's elements, once per model."""
    return model.derived("element_load_matrices", lambda: element_load_matrices(model.elements))


def scatter_element_vectors(layout: DofLayout, vectors: np.ndarray) -> np.ndarray:
    """Sum (n_times, n_elements, 6) global-axes element vectors into (n_times, n_dofs)."""
    table = layout.element_dof_table()
    out = np.zeros((vectors.shape[0], layout.n_dofs + 1))
    idx = np.where(table == FIXED, layout.n_dofs, table)  # fixed DOFs go to a dropped column
    for j in range(6):
        np.add.at(out, (slice(None), idx[:, j]), vectors[:, :, j])
    return out[:, :-1]


def element_end_accelerations(model: ArmModel, motion: RigidMotion) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Global rigid accelerations (ax, ay) at the start and end of every element, (n_times, n_el) each,
    and the absolute angle of each element's axis (n_times, n_el); any number of links."""
    el = model.elements
    lengths = [link.length for link in model.system.links]
    x0, x1 = el.x_start, el.x_start + el.length
    ax0 = np.empty((motion.t.size, el.count))
    ay0, ax1, ay1, phi = (np.empty_like(ax0) for _ in range(4))
    for i in range(model.layout.n_links):
        on = el.link == i + 1
        ax0[:, on], ay0[:, on] = link_point_acceleration(motion, lengths, i, x0[on])
        ax1[:, on], ay1[:, on] = link_point_acceleration(motion, lengths, i, x1[on])
        phi[:, on] = motion.angles[i][:, None]
    return (ax0, ay0), (ax1, ay1), phi


def distributed_inertia_loads(model: ArmModel, motion: RigidMotion) -> np.ndarray:
    """Consistent loads of the distributed link mass, (n_times, n_dofs), global axes."""
    (ax0, ay0), (ax1, ay1), phi = element_end_accelerations(model, motion)
    c, s = np.cos(phi), np.sin(phi)
    p0, q0 = to_link_axes(ax0, ay0, c, s)
    p1, q1 = to_link_axes(ax1, ay1, c, s)
    acc = np.stack([p0, q0, p1 - p0, q1 - q0], axis=-1)  # (nt, nel, 4)
    local = np.einsum("eja,tea->tej", _cached_load_matrices(model), acc)
    glob = local.copy()
    for i in (0, 3):  # global = T^T local for each node's (u, v)
        glob[..., i], glob[..., i + 1] = to_global_axes(local[..., i], local[..., i + 1], c, s)
    return scatter_element_vectors(model.layout, glob)


def point_mass_loads(model: ArmModel, motion: RigidMotion) -> np.ndarray:
    """Loads of the joint motors (each on the previous link's end: ``-m a_joint`` on its (u, v), ``-J alpha``
    of the previous link on its end rotation) and the tip payload, (n_times, n_dofs); any number of links."""
    sysm, lay = model.system, model.layout
    lengths = [link.length for link in sysm.links]
    f = np.zeros((motion.t.size, lay.n_dofs))
    jx, jy = joint_accelerations(motion, lengths)
    last = lay.n_links - 1
    bx, by = link_point_acceleration(motion, lengths, last, np.array([lengths[last]]))
    for i in range(2, lay.n_links + 1):
        u, v, th = lay.link_end(i - 1)
        motor = sysm.links[i - 1].motor
        f[:, u] -= motor.mass * jx[i - 1]
        f[:, v] -= motor.mass * jy[i - 1]
        f[:, th] -= motor.inertia * motion.alphas[i - 2]
    tu, tv, tth = lay.tip
    f[:, tu] -= sysm.tip.mass * bx[:, 0]
    f[:, tv] -= sysm.tip.mass * by[:, 0]
    f[:, tth] -= sysm.tip.inertia * motion.alphas[last]
    return f


def inertia_loads(model: ArmModel, motion: RigidMotion) -> np.ndarray:
    """f(t) of the equation of motion (default, consistent scheme), (n_times, n_dofs), global axes."""
    return link_axes_to_global(model.layout, link_axes_inertia_loads(model, motion), *motion.angles)


def inertia_loads_direct(model: ArmModel, motion: RigidMotion) -> np.ndarray:
    """The same loads assembled element by element in global axes, for any number of links (for two links
    slower than the basis form, and a check of it)."""
    return distributed_inertia_loads(model, motion) + point_mass_loads(model, motion)


def _load_basis(model) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_assembled_load_basis`, once per model."""
    return model.derived("link_axes_load_basis", lambda: _assembled_load_basis(model))


def _column(link: int) -> int:
    """The first coefficient of link ``link`` (1..N) in the load basis: link 1 has (ω1², α1), every further
    link (p, q, ω², α)."""
    return 0 if link == 1 else 4 * (link - 2) + 2


def _assembled_load_basis(model) -> tuple[np.ndarray, np.ndarray]:
    """Link-axes load basis of an arm of N links: f_link(t) = B @ c(t) + the joint elements' root terms, with
    c = (ω1², α1) of link 1 and (p_i, q_i, ω_i², α_i) of every further link i — its absolute rate and
    acceleration and (p_i, q_i) its root joint's rigid acceleration in its own axes
    (:func:`taperarm.model.geometric.link_root_accelerations`).  In link i's axes a point at x from its root
    accelerates by (p_i - ω_i² x, q_i + α_i x), linear in x, so each element's consistent load is linear in
    those four numbers.  Returns (B (n, 4N - 2), Q (N - 1, 2, 4)) where Q[j] maps link j+2's four coefficients
    to the local (u1, v1) load of its first element, whose root (u, v) are in the previous link's axes (rotated
    there per sample).  For two links c = (ω2², α2, p_A, q_A, ω3², α3)."""
    el, lay, sysm = model.elements, model.layout, model.system
    N = lay.n_links
    G = _cached_load_matrices(model)
    B = np.zeros((lay.n_dofs, 4 * N - 2))
    Q = np.zeros((N - 1, 2, 4))
    joint_element = {lay.first_element(i): i - 2 for i in range(2, N + 1)}
    for e in range(el.count):
        x0, L, link = el.x_start[e], el.length[e], int(el.link[e])
        b = _column(link)
        if link == 1:
            cols = {0: G[e] @ [-x0, 0, -L, 0], 1: G[e] @ [0, x0, 0, L]}
        else:
            cols = {b: G[e] @ [1, 0, 0, 0], b + 1: G[e] @ [0, 1, 0, 0], b + 2: G[e] @ [-x0, 0, -L, 0],
                    b + 3: G[e] @ [0, x0, 0, L]}
        dofs = model.element_dofs[e]
        for c, vec in cols.items():
            for j in range(6):
                if dofs[j] == FIXED:
                    continue
                if e in joint_element and j < 2:
                    Q[joint_element[e], j, c - b] += vec[j]
                else:
                    B[dofs[j], c] += vec[j]
    lengths = [link.length for link in sysm.links]
    for i in range(2, N + 1):  # the motor of joint i on link i-1's end
        _end_mass(B, lay.link_end(i - 1), sysm.links[i - 1].motor, i - 1, lengths[i - 2])
    _end_mass(B, lay.tip, sysm.tip, N, lengths[-1])
    return B, Q


def _end_mass(B: np.ndarray, dofs, mass, link: int, length: float) -> None:
    """The d'Alembert load of a point mass on link ``link``'s end, -m (p - ω² l, q + α l) on its (u, v) and
    -J α on its rotation (link 1: p = q = 0), into the basis B."""
    u, v, th = dofs
    b = _column(link)
    if link == 1:
        B[u, 0] += mass.mass * length  # -m (-l ω²)
        B[v, 1] -= mass.mass * length
        B[th, 1] -= mass.inertia
        return
    B[u, b] -= mass.mass
    B[u, b + 2] += mass.mass * length
    B[v, b + 1] -= mass.mass
    B[v, b + 3] -= mass.mass * length
    B[th, b + 3] -= mass.inertia


def link_axes_inertia_loads(model: ArmModel, motion: RigidMotion) -> np.ndarray:
    """The consistent loads in link axes (global DOF order), (n_times, n_dofs), any number of links: a few
    constant vectors weighted by the rigid-motion quantities (see :func:`_assembled_load_basis`)."""
    B, Q = _load_basis(model)
    lay = model.layout
    lengths = [link.length for link in model.system.links]
    trig = [(np.cos(q), np.sin(q)) for q in motion.joint_angles[1:]]
    w2 = [w**2 for w in motion.omegas]
    root = link_root_accelerations(lengths, trig, w2, motion.alphas, 0.0)
    columns = [w2[0], motion.alphas[0]]
    for i in range(1, lay.n_links):
        columns += [root[i][0], root[i][1], w2[i], motion.alphas[i]]
    coef = np.stack(columns, axis=1)
    f = coef @ B.T
    for j in range(lay.n_links - 1):  # the joint elements' root loads: link j+2's axes -> link j+1's, R^T
        b = _column(j + 2)
        loc = coef[:, b:b + 4] @ Q[j].T
        u, v = lay.link_end(j + 1)[:2]
        gu, gv = to_global_axes(loc[:, 0], loc[:, 1], *trig[j])
        f[:, u] += gu
        f[:, v] += gv
    return f


def rigid_nodal_accelerations(model: ArmModel, motion: RigidMotion) -> np.ndarray:
    """The rigid-body acceleration of every DOF, (n_times, n_dofs): nodal (ax, ay) by Eq. 2.17, the rotations
    of link i (its root rotation and its nodes') link i's absolute acceleration; any number of links.  For
    consistent loads ``inertia_loads == -M @ rigid_nodal_accelerations`` (a check of both)."""
    lay = model.layout
    lengths = [link.length for link in model.system.links]
    out = np.zeros((motion.t.size, lay.n_dofs))
    for i in range(1, lay.n_links + 1):
        n = lay.counts[i - 1]
        out[:, lay.joint_rotation(i)] = motion.alphas[i - 1]
        ax, ay = link_point_acceleration(motion, lengths, i - 1, np.arange(1, n + 1) * (lengths[i - 1] / n))
        for j in range(1, n + 1):
            u, v, th = lay.link_node(i, j)
            out[:, u], out[:, v], out[:, th] = ax[:, j - 1], ay[:, j - 1], motion.alphas[i - 1]
    return out
