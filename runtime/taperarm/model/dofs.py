"""Global degree-of-freedom layout of the two-link arm (thesis Fig. 2.3, Table 2.1, appendix `de`).

All indices are 0-based (the thesis is 1-based).  With ``ne2`` elements on link 1 (member 2, O-A) and
``ne3`` on link 2 (member 3, A-B) the model has ``3*(ne2+ne3) + 2`` DOFs:

* ``0``                          rotation of link 1 at the shoulder O (spring ``kmot2`` to ground;
                                 the shoulder translations are fixed and removed);
* ``1+3(j-1) .. 3+3(j-1)``       (u, v, theta) of link-1 node j = 1..ne2, global x, y and rotation;
                                 node ne2 is the elbow A: its u, v are shared by both links and its
                                 theta is link 1's rotation at A;
* ``3*ne2 + 1``                  rotation of link 2 at the elbow (spring ``kmot3`` to link 1's);
* ``3*ne2 + 2 + 3(j-1) ..``      (u, v, theta) of link-2 node j = 1..ne3; node ne3 is the tip B.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

FIXED = -1  #: marker for a removed (fixed) DOF in an element's index vector


@dataclass(frozen=True)
class DofLayout:
    ne2: int
    ne3: int

    def __post_init__(self):
        for name in ("ne2", "ne3"):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")

    @property
    def n_elements(self) -> int:
        return self.ne2 + self.ne3

    @property
    def n_dofs(self) -> int:
        return 3 * self.n_elements + 2

    @property
    def shoulder_rotation(self) -> int:
        return 0

    def link1_node(self, j: int) -> tuple[int, int, int]:
        """(u, v, theta) of link-1 node j (1..ne2; j = ne2 is the elbow)."""
        if not 1 <= j <= self.ne2:
            raise ValueError(f"link-1 node index must be in 1..{self.ne2}, got {j}")
        b = 1 + 3 * (j - 1)
        return (b, b + 1, b + 2)

    @property
    def elbow(self) -> tuple[int, int]:
        """(u, v) of the elbow A, shared by both links."""
        u, v, _ = self.link1_node(self.ne2)
        return (u, v)

    @property
    def elbow_rotation_link1(self) -> int:
        return self.link1_node(self.ne2)[2]

    @property
    def elbow_rotation_link2(self) -> int:
        return 3 * self.ne2 + 1

    def link2_node(self, j: int) -> tuple[int, int, int]:
        """(u, v, theta) of link-2 node j (1..ne3; j = ne3 is the tip B)."""
        if not 1 <= j <= self.ne3:
            raise ValueError(f"link-2 node index must be in 1..{self.ne3}, got {j}")
        b = 3 * self.ne2 + 2 + 3 * (j - 1)
        return (b, b + 1, b + 2)

    @property
    def tip(self) -> tuple[int, int, int]:
        return self.link2_node(self.ne3)

    def element_dofs(self, e: int) -> np.ndarray:
        """Global indices of the 6 local DOFs (u1, v1, th1, u2, v2, th2) of element e (0-based,
        link 1 first).  Fixed DOFs are ``FIXED``."""
        if not 0 <= e < self.n_elements:
            raise ValueError(f"element index must be in 0..{self.n_elements - 1}, got {e}")
        if e < self.ne2:
            start = (FIXED, FIXED, self.shoulder_rotation) if e == 0 else self.link1_node(e)
            end = self.link1_node(e + 1)
        else:
            k = e - self.ne2
            start = (*self.elbow, self.elbow_rotation_link2) if k == 0 else self.link2_node(k)
            end = self.link2_node(k + 1)
        return np.array([*start, *end], dtype=int)

    def element_dof_table(self) -> np.ndarray:
        """(n_elements, 6) table of :meth:`element_dofs`."""
        return np.array([self.element_dofs(e) for e in range(self.n_elements)], dtype=int)

    def node_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """((ne2, 2) global (u, v) of link 1's nodes 1..ne2, elbow last; (ne3, 2) of link 2's nodes 1..ne3,
        tip last) — the translations a rotation into a link's axes acts on (read-only arrays)."""
        return _node_pairs(self.ne2, self.ne3)


@functools.lru_cache(maxsize=64)
def _node_pairs(ne2: int, ne3: int) -> tuple[np.ndarray, np.ndarray]:
    lay = DofLayout(ne2, ne3)
    n1 = np.array([lay.link1_node(j)[:2] for j in range(1, ne2 + 1)])
    n2 = np.array([lay.link2_node(j)[:2] for j in range(1, ne3 + 1)])
    for a in (n1, n2):
        a.flags.writeable = False
    return n1, n2
