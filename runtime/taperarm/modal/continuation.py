"""Start blocks for the subspace iteration along a sequence of poses (a workspace map).

In link axes the pencil depends on the relative angle φ only, smoothly (:mod:`taperarm.model.link_axes`), and
so do its Ritz vectors.  The start block at the next φ is the polynomial (Lagrange) extrapolation of the blocks
of the last :data:`POSES` poses, column by column: a column is extrapolated where it is the same Ritz vector at
each of those poses (|cos| >= :data:`SAME_VECTOR` between neighbours; its sign is aligned when it is stored),
otherwise it is the latest block's column.  On the 5-degree map of sy1-sy3 the bound of
:mod:`taperarm.modal.subspace` after one iteration is then ~1e-13 (at most 5e-13), against ~1e-8 from the
latest block alone, so each pose passes the convergence test after one iteration instead of two.  The start
changes only how fast a pose converges, never what it converges to.
"""
from __future__ import annotations

import numpy as np

POSES = 4  #: blocks kept: a cubic in φ
SAME_VECTOR = 0.9  #: |cos| between a column at neighbouring poses for it to be extrapolated


class Continuation:
    """The blocks (n, p) of the last poses, latest last: :meth:`add` each solved pose, :meth:`start` the next."""

    def __init__(self):
        self._phi: list[float] = []
        self._blocks: list[np.ndarray] = []
        self._same: list[np.ndarray] = []  #: per stored block after the first: columns matching the one before

    def add(self, phi: float, X: np.ndarray) -> None:
        """Store the block ``X`` solved at ``phi`` (its columns' signs aligned with the previous block)."""
        X = np.array(X, dtype=float)
        if self._blocks and (self._blocks[-1].shape != X.shape or phi in self._phi):
            self.__init__()
        if self._blocks:
            last = self._blocks[-1]
            cos = np.einsum("ij,ij->j", X, last) / (np.linalg.norm(X, axis=0) * np.linalg.norm(last, axis=0))
            X *= np.where(cos < 0, -1.0, 1.0)
            self._same.append(np.abs(cos) >= SAME_VECTOR)
        self._phi.append(float(phi))
        self._blocks.append(X)
        if len(self._blocks) > POSES:
            del self._phi[0], self._blocks[0], self._same[0]

    def start(self, phi: float) -> np.ndarray | None:
        """The start block at ``phi``: the extrapolation of the stored blocks (None before the first)."""
        if not self._blocks:
            return None
        latest = self._blocks[-1]
        if len(self._blocks) == 1:
            return latest
        same = np.logical_and.reduce(self._same)
        nodes = self._phi
        weights = [np.prod([(phi - b) / (a - b) for b in nodes if b != a]) for a in nodes]
        predicted = sum(w * X for w, X in zip(weights, self._blocks))
        return np.where(same, predicted, latest)
