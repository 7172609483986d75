"""Start blocks for the subspace iteration along a sequence of poses (a workspace map).

In link axes the pencil depends on the relative angle φ only, smoothly (:mod:`taperarm.model.link_axes`), and
so do its Ritz vectors.  The start block at the next φ is the polynomial (Lagrange) extrapolation of the blocks
of the last :data:`POSES` poses, column by column: a column is extrapolated where it is the same Ritz vector at
each of those poses (|cos| >= :data:`SAME_VECTOR` between neighbours; its sign is aligned when it is stored),
otherwise it is the latest block's column.  On the 5-degree map of sy1-sy3 the bound of
:mod:`taperarm.modal.subspace` after one iteration is then ~1e-13 (at most 5e-13), against ~1e-8 from the
latest block alone, so each pose passes the convergence test after one iteration instead of two.  The start
changes only how fast a pose converges, never what it converges to; with it the block can be small
(:func:`continuation_block`).
"""
from __future__ import annotations

import math

import numpy as np

POSES = 4  #: blocks kept: a cubic in φ
SAME_VECTOR = 0.9  #: |cos| between a column at neighbouring poses for it to be extrapolated


def continuation_block(count: int) -> int:
    """The block of a continuation: the wanted modes, the next one (the convergence test's neighbour and the
    Sturm shift's bound) and one more.  Smaller than a cold start's (2 count, at least count + 5): from a close
    start the block need not filter out the higher modes, and each iteration costs ~p² per DOF."""
    return count + 2


class Continuation:
    """The blocks (n, p) of the last poses: :meth:`add` each solved pose, :meth:`start` the next."""

    def __init__(self):
        self._phi: list[float] = []  #: the poses of the stored blocks, oldest first
        self._stack: np.ndarray | None = None  #: (POSES, n, p): the blocks, in the order of ``_phi``
        self._same: list[np.ndarray] = []  #: per stored block after the first: columns matching the one before
        self._extrapolate: np.ndarray | None = None  #: columns matching at every stored pose
        self._norm2: np.ndarray | None = None  #: the squared column norms of the latest block

    def add(self, phi: float, X: np.ndarray) -> None:
        """Store the block ``X`` solved at ``phi`` (its columns' signs aligned with the previous block)."""
        phi = float(phi)
        X = np.asarray(X, dtype=float)
        k = len(self._phi)
        if k and (self._stack.shape[1:] != X.shape or phi in self._phi):
            self.__init__()
            k = 0
        norm2 = np.einsum("ij,ij->j", X, X)
        if k == 0:
            self._stack = np.empty((POSES, *X.shape))
            self._stack[0] = X
        else:
            dot = np.einsum("ij,ij->j", X, self._stack[k - 1])
            self._same.append(dot * dot >= SAME_VECTOR**2 * norm2 * self._norm2)
            if k == POSES:  # drop the oldest
                self._stack[:-1] = self._stack[1:]
                del self._phi[0], self._same[0]
                k -= 1
            np.multiply(X, np.where(dot < 0, -1.0, 1.0), out=self._stack[k])
        self._phi.append(phi)
        self._norm2 = norm2
        self._extrapolate = np.logical_and.reduce(self._same) if self._same else None

    def start(self, phi: float) -> np.ndarray | None:
        """The start block at ``phi``: the extrapolation of the stored blocks (None before the first)."""
        k = len(self._phi)
        if k == 0:
            return None
        latest = self._stack[k - 1]
        if k == 1:
            return latest.copy()
        nodes = self._phi
        weights = np.array([math.prod((phi - b) / (a - b) for b in nodes if b != a) for a in nodes])  # Lagrange
        predicted = (weights @ self._stack[:k].reshape(k, -1)).reshape(latest.shape)
        return np.where(self._extrapolate, predicted, latest)
