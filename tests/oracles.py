"""Test-only reference implementations (oracles): slow, element-by-element versions of what the runtime does in
vectorised or banded form, used to check it.  No runtime path calls them."""
import numpy as np

from taperarm.model.assembly import element_rotation
from taperarm.model.dofs import FIXED, DofLayout


def dense_to_banded(A: np.ndarray, kd: int) -> np.ndarray:
    """Upper banded storage of a symmetric matrix with half-bandwidth ``kd``."""
    n = A.shape[0]
    ab = np.zeros((kd + 1, n))
    for k in range(kd + 1):
        off = kd - k
        j = np.arange(off, n)
        ab[k, off:] = A[j - off, j]
    return ab


def assemble_global(layout: DofLayout, local: np.ndarray, link_angles: tuple[float, float],
                    entries=()) -> np.ndarray:
    """Reference dense assembly, element by element as the appendix code: sum of P^T T^T k T P + entries.

    ``local`` (n_elements, 6, 6) in element axes; ``link_angles`` = (phi1, phi2) absolute link angles.
    """
    n = layout.n_dofs
    A = np.zeros((n, n))
    for e in range(layout.n_elements):
        phi = link_angles[0] if e < layout.ne2 else link_angles[1]
        T = element_rotation(phi)
        ke = T.T @ local[e] @ T
        dofs = layout.element_dofs(e)
        for a in range(6):
            for b in range(6):
                if dofs[a] != FIXED and dofs[b] != FIXED:
                    A[dofs[a], dofs[b]] += ke[a, b]
    for i, j, value in entries:
        A[i, j] += value
    return A
