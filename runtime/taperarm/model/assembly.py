"""Global assembly of M and K for an arm of N links (thesis §2.5-2.7, appendix ``fe_model``; two links there).

Element matrices are rotated to global axes with the nodal rotation T(phi) of thesis Eq. 2.12 (:mod:`.axes`),
``k_global = T^T k_local T``, scattered with the DOF table of :class:`taperarm.model.dofs.DofLayout`, and the joint
springs and point masses are added:

* link 1's joint stiffness on the shoulder rotation (to ground; ``kmot2``), link i's (i >= 2) between link
  i-1's end rotation and link i's root rotation (``kmot3`` at the elbow of two links);
* link i's motor (i >= 2) on link i-1's end: its mass on the (u, v), its inertia on link i-1's end rotation
  (``m2``, ``ig2`` at the elbow); payload ``m3`` on the tip (u, v), ``ig3`` on the tip rotation (appendix:
  ``ms(n,n) = ms(n,n) + m2`` ...).

All elements of a link share its absolute angle phi (link 1: theta2, link 2: theta2 + theta3, ...).
:class:`BandedAssembler` precomputes the scatter of every element entry into banded storage, so evaluating
M and K at a pose is one stacked 6x6 rotation of all elements and one ``bincount``.  (The rotation is applied
to the element matrices, as the appendix does, rather than through a trigonometric expansion in phi: an
expansion adds round-off of order eps*max|k| to every entry, which at 400 + 800 elements — K entries up
to ~1e13 — already moves f1 by ~3e-5 relative at theta = 0, where T = I makes the direct product exact.)

Banded storage is LAPACK's upper form (``uplo='U'``, as ``scipy.linalg.solveh_banded``/``eig_banded`` with
``lower=False``): ``ab[kd + i - j, j] = A[i, j]`` for ``max(0, j - kd) <= i <= j``.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from . import element
from .axes import element_rotation
from .discretize import ElementSet
from .dofs import FIXED, DofLayout
from .system import System


def element_matrices(elements: ElementSet) -> tuple[np.ndarray, np.ndarray]:
    """Local stiffness and consistent mass of every element, each (n_elements, 6, 6) (batched kernels)."""
    e = elements
    k = element.stiffness(e.E, e.A1, e.I1, e.length, e.alpha, e.n, beta=e.beta)
    m = element.mass(e.rho, e.A1, e.length, e.alpha, beta=e.beta)
    return np.asarray(k, float).reshape(-1, 6, 6), np.asarray(m, float).reshape(-1, 6, 6)


def half_bandwidth(layout: DofLayout) -> int:
    """Largest |i - j| over the nonzeros of M and K (6 at each joint after the first, where a link starts)."""
    table = layout.element_dof_table()
    kd = 0
    for row in table:
        free = row[row != FIXED]
        kd = max(kd, int(free.max() - free.min()))
    for i in range(2, layout.n_links + 1):  # the joint spring between the two rotations
        kd = max(kd, abs(layout.joint_rotation(i) - layout.link_end(i - 1)[2]))
    return kd


class BandedAssembler:
    """Assembles element matrices of a layout into upper banded storage at given link angles."""

    def __init__(self, layout: DofLayout, link_of_element: np.ndarray, kd: int | None = None):
        self.layout = layout
        self.kd = half_bandwidth(layout) if kd is None else kd
        self.n = layout.n_dofs
        table = layout.element_dof_table()
        gi = np.broadcast_to(table[:, :, None], (table.shape[0], 6, 6))
        gj = np.broadcast_to(table[:, None, :], (table.shape[0], 6, 6))
        keep = (gi != FIXED) & (gj != FIXED) & (gi <= gj)
        self._select = np.flatnonzero(keep.ravel())
        self._dest = ((self.kd + gi - gj) * self.n + gj).ravel()[self._select]
        link = np.asarray(link_of_element)
        self._on_link = [link == i for i in range(1, layout.n_links + 1)]

    def rotate(self, local: np.ndarray, link_angles: tuple[float, ...]) -> np.ndarray:
        """T^T k T for every element (n_elements, 6, 6), T of Eq. 2.12 at its link's absolute angle."""
        out = np.empty_like(local)
        for on_link, angle in zip(self._on_link, link_angles, strict=True):
            T = element_rotation(angle)
            out[on_link] = T.T @ local[on_link] @ T
        return out

    def entries_banded(self, entries) -> np.ndarray:
        """Banded array holding only the (i, j, value) entries (joint springs, point masses)."""
        return add_entries_banded(np.zeros((self.kd + 1, self.n)), entries)

    def banded(self, local: np.ndarray, link_angles: tuple[float, ...], constant=None) -> np.ndarray:
        """Global matrix in upper banded storage: rotated element blocks plus a constant banded array."""
        ab = self.scatter(self.rotate(local, link_angles))
        return ab if constant is None else ab + constant

    def scatter(self, blocks: np.ndarray) -> np.ndarray:
        """Upper banded storage of the element blocks (n_elements, 6, 6) as they are (no rotation)."""
        flat = np.bincount(self._dest, weights=blocks.ravel()[self._select], minlength=(self.kd + 1) * self.n)
        return flat.reshape(self.kd + 1, self.n)

    def element_slots(self, e: int) -> tuple[np.ndarray, np.ndarray]:
        """(positions in a (6, 6) block, flat positions in banded storage) of element ``e``'s upper entries."""
        lo, hi = np.searchsorted(self._select, [36 * e, 36 * (e + 1)])
        return self._select[lo:hi] - 36 * e, self._dest[lo:hi]


def joint_springs(layout: DofLayout, system: System) -> list[tuple[int, int, float]]:
    """(i, j, value) stiffness entries of the flexible joints (appendix ``ks(1,1) = ks(1,1) + kmot2`` ...): the
    shoulder's to ground, each other joint's between the two rotations it couples."""
    links = system.links
    out = [(layout.shoulder_rotation, layout.shoulder_rotation, links[0].joint_stiffness)]
    for i in range(2, layout.n_links + 1):
        a, b, k = layout.link_end(i - 1)[2], layout.joint_rotation(i), links[i - 1].joint_stiffness
        out += [(a, a, k), (b, b, k), (a, b, -k), (b, a, -k)]
    return out


def point_masses(layout: DofLayout, system: System) -> list[tuple[int, int, float]]:
    """(i, i, value) mass entries of the joint motors (each on the previous link's end) and the tip payload."""
    out = []
    for i in range(2, layout.n_links + 1):
        u, v, th = layout.link_end(i - 1)
        motor = system.links[i - 1].motor
        out += [(u, u, motor.mass), (v, v, motor.mass), (th, th, motor.inertia)]
    tu, tv, tth = layout.tip
    return out + [(tu, tu, system.tip.mass), (tv, tv, system.tip.mass), (tth, tth, system.tip.inertia)]


def add_entries_banded(ab: np.ndarray, entries) -> np.ndarray:
    """Add symmetric (i, j, value) entries (both triangles listed) to upper banded storage, in place."""
    kd = ab.shape[0] - 1
    for i, j, value in entries:
        if i <= j:
            ab[kd + i - j, j] += value
    return ab


def banded_to_dense(ab: np.ndarray) -> np.ndarray:
    """Full symmetric matrix from upper banded storage."""
    kd1, n = ab.shape
    kd = kd1 - 1
    A = np.zeros((n, n))
    for k in range(kd1):  # row k holds the super-diagonal of offset kd - k
        off = kd - k
        j = np.arange(off, n)
        A[j - off, j] = ab[k, off:]
        A[j, j - off] = ab[k, off:]
    return A


def banded_to_sparse(ab: np.ndarray) -> sp.csr_array:
    """Symmetric CSR matrix from upper banded storage."""
    kd1, n = ab.shape
    kd = kd1 - 1
    rows, cols, vals = [], [], []
    for k in range(kd1):
        off = kd - k
        j = np.arange(off, n)
        rows.append(j - off)
        cols.append(j)
        vals.append(ab[k, off:])
        if off:
            rows.append(j)
            cols.append(j - off)
            vals.append(ab[k, off:])
    A = sp.coo_array((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)).tocsr()
    A.eliminate_zeros()
    return A
