"""Mode shapes as curves in the plane: the arm deformed over its undeformed shape.

Within each element the displacement is interpolated with the element's own shape functions (linear
axial, cubic Hermite transverse, thesis Eq. 2.6) in element axes, so the drawn curve is the finite-element
displacement field, not a polyline through the nodes.
"""
from __future__ import annotations

import numpy as np

from taperarm.model.arm import ArmModel
from taperarm.model.axes import element_rotation, rotation
from taperarm.model.dofs import FIXED


def element_dof_values(model: ArmModel, q: np.ndarray) -> np.ndarray:
    """(n_elements, 6) global-axis values of each element's DOFs (0 for fixed ones)."""
    q = np.asarray(q, float)
    table = model.element_dofs
    return np.where(table == FIXED, 0.0, q[np.where(table == FIXED, 0, table)])


def deformed_links(model: ArmModel, theta2, theta3, q: np.ndarray, scale: float = 1.0,
                   points_per_element: int = 8) -> list[tuple[np.ndarray, np.ndarray]]:
    """Undeformed and deformed (x, y) curves of every link: ``[(undeformed, deformed), (...)]``, each (m, 2); the
    pose is (theta2, theta3), or (q1, ..., qN) as ``theta2`` with ``theta3`` None."""
    s = np.linspace(0.0, 1.0, points_per_element + 1)
    n_ax = np.stack([1 - s, s])  # axial shape functions of u1, u2
    n_tr = np.stack([1 - 3 * s**2 + 2 * s**3, s - 2 * s**2 + s**3, 3 * s**2 - 2 * s**3, -(s**2) + s**3])
    angles = model.link_angles(theta2, theta3)
    nodes = model.node_positions(theta2, theta3)
    values = element_dof_values(model, q)
    out = []
    for link_index, link_number in enumerate(range(1, model.layout.n_links + 1)):
        phi = angles[link_index]
        ex, ey = rotation(np.cos(phi), np.sin(phi))  # the link's axial and transverse unit vectors
        T = element_rotation(phi)
        under, over = [], []
        for k, e in enumerate(np.flatnonzero(model.elements.link == link_number)):
            L = model.elements.length[e]
            ql = T @ values[e]
            u = n_ax[0] * ql[0] + n_ax[1] * ql[3]
            v = n_tr[0] * ql[1] + n_tr[1] * L * ql[2] + n_tr[2] * ql[4] + n_tr[3] * L * ql[5]
            base = nodes[link_index][k] + np.outer(s * L, ex)
            pts = slice(0 if k == 0 else 1, None)
            under.append(base[pts])
            over.append((base + scale * (np.outer(u, ex) + np.outer(v, ey)))[pts])
        out.append((np.vstack(under), np.vstack(over)))
    return out


def tip_and_nodes_displacement_max(model: ArmModel, q: np.ndarray) -> float:
    """Largest nodal translation magnitude of ``q`` (m per unit modal amplitude)."""
    values = element_dof_values(model, q)
    return float(np.max(np.hypot(values[:, [0, 3]], values[:, [1, 4]])))


def normalise_sign(q: np.ndarray) -> np.ndarray:
    """Flip ``q`` so its largest-magnitude entry is positive (deterministic plots and outputs)."""
    q = np.asarray(q, float)
    return q if q[np.argmax(np.abs(q))] >= 0 else -q
