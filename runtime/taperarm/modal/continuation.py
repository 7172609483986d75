"""Start blocks for the subspace iteration along a sequence of poses (a workspace map).

In link axes the pencil depends on the relative angle φ only, smoothly (:mod:`taperarm.model.link_axes`), and
so do its Ritz vectors.  The start block at the next φ is the polynomial (Lagrange) extrapolation of the blocks
of the last :data:`POSES` poses, column by column: a column is extrapolated where it is the same Ritz vector at
each of those poses (|cos| >= :data:`SAME_VECTOR` between neighbours; its sign is aligned when it is stored),
otherwise it is the latest block's column.  On the 5-degree map of sy1-sy3 a pose then passes the convergence
test of :mod:`taperarm.modal.subspace` after 1.06 iterations on average (``continued_frequency_map(...)[1]``
of :mod:`taperarm.modal.analysis`), against 2.01 from the latest block alone or a linear extrapolation
(POSES = 1, 2) and 1.36-1.45 from a quadratic one (3).  The start changes only how fast a pose converges,
never what it converges to; with it the block can be small (:func:`continuation_block`).

:func:`continued_map` runs the poses of a map in the compiled kernel (``subspace_map`` of ``subspace.c``:
start, iteration and the update of the stored blocks for every pose in one call, the state in the arrays of
:class:`Continuation`); without a compiler :meth:`Continuation.start` and :meth:`Continuation.add` are the same
steps in numpy.
"""
from __future__ import annotations

import math

import numpy as np

from . import subspace
from .banded_eig import MAX_ITER, ROUND_OFF, RTOL, spread_bounds, subspace_block

POSES = 4  #: blocks kept: a cubic in φ
SAME_VECTOR = 0.9  #: |cos| between a column at neighbouring poses for it to be extrapolated


def continuation_block(count: int) -> int:
    """The block of a continuation: the wanted modes, the next one (the convergence test's neighbour and the
    Sturm shift's bound) and one more.  Smaller than a cold start's (2 count, at least count + 5): from a close
    start the block need not filter out the higher modes, and each iteration costs ~p² per DOF."""
    return count + 2


class Continuation:
    """The blocks (n, p) of the last :data:`POSES` poses and what the next start needs, in arrays that the
    compiled map (``subspace_map`` of ``subspace.c``) reads and updates in place; :meth:`start` and :meth:`add`
    are the same steps in numpy."""

    def __init__(self, n: int, p: int):
        self.stack = np.zeros((POSES, n, p))  #: the stored blocks, oldest first
        self.phi = np.zeros(POSES)  #: their relative angles
        #: row t: the columns that kept their vector from block t to block t + 1
        self.same = np.zeros((POSES - 1, p), dtype=np.uint8)
        self.norm2 = np.zeros(p)  #: the squared column norms of the latest block
        self.stored = np.zeros(1, dtype=np.int64)  #: how many blocks are stored

    def start(self, phi: float, initial: np.ndarray) -> np.ndarray:
        """The start block at ``phi``: the extrapolation of the stored blocks (``initial`` before the first)."""
        k = int(self.stored[0])
        if k == 0:
            return np.array(initial, dtype=float)
        latest = self.stack[k - 1]
        if k == 1:
            return latest.copy()
        nodes = self.phi[:k]
        weights = np.array([math.prod((phi - b) / (a - b) for b in nodes if b != a) for a in nodes])  # Lagrange
        predicted = np.tensordot(weights, self.stack[:k], axes=1)
        return np.where(np.all(self.same[:k - 1], axis=0).astype(bool), predicted, latest)

    def add(self, phi: float, X: np.ndarray) -> None:
        """Store the block ``X`` solved at ``phi``, its columns' signs aligned with the latest block."""
        k = int(self.stored[0])
        if phi in self.phi[:k]:
            k = 0
        if k == POSES:  # drop the oldest block and its transition
            self.stack[:-1] = self.stack[1:].copy()
            self.phi[:-1] = self.phi[1:].copy()
            self.same[:-1] = self.same[1:].copy()
            k -= 1
        norm2 = np.einsum("ij,ij->j", X, X)
        sign = 1.0
        if k > 0:
            dot = np.einsum("ij,ij->j", X, self.stack[k - 1])
            self.same[k - 1] = dot * dot >= SAME_VECTOR**2 * norm2 * self.norm2
            sign = np.where(dot < 0, -1.0, 1.0)
        self.stack[k] = X * sign
        self.phi[k] = phi
        self.norm2[:] = norm2
        self.stored[0] = k + 1


def continued_map(pencils: np.ndarray, phis: np.ndarray, count: int, initial: np.ndarray,
                  continuation: Continuation) -> tuple[np.ndarray, np.ndarray]:
    """The ``count`` lowest eigenvalues (len(phis), count) of the pencils (len(phis), 2, kd + 1, n) (M then K
    at each relative angle of ``phis``), by continuation from ``continuation`` (updated) and, before its first
    block, from ``initial`` (n, p), and each pose's iterations (0: solved by the direct fallback).  Compiled
    when the kernel is there; a pose whose iteration fails is solved by
    :func:`taperarm.modal.banded_eig.subspace_block` (its fallback) and the continuation goes on.  A pose whose
    eigenvalues span more than the solver's arithmetic resolves (:func:`taperarm.modal.banded_eig.spread_bounds`)
    is solved again on its own with its vectors, which raises the
    :class:`~taperarm.modal.banded_eig.RoundOffError` that names the mode."""
    phis = np.asarray(phis, dtype=float)
    out = np.empty((phis.size, count))
    iterations = np.zeros(phis.size, dtype=np.int64)
    p = continuation.stack.shape[2]
    j = 0
    while j < phis.size:
        j = _compiled_poses(pencils, phis, count, initial, continuation, out, iterations, j)
        if j < phis.size:  # numpy, or the one pose the kernel could not solve
            start = continuation.start(phis[j], initial)
            block = subspace_block(pencils[j, 1], pencils[j, 0], count, start=start, block=p, vectors=False)
            out[j] = block.w[:count]
            iterations[j] = block.iterations if block.method == "subspace" else 0
            continuation.add(float(phis[j]), block.X)
            j += 1
    for j in np.flatnonzero([not np.all(spread_bounds(w) <= ROUND_OFF) for w in out]):
        out[j] = subspace_block(pencils[j, 1], pencils[j, 0], count, block=p).w[:count]
    return out, iterations


def _compiled_poses(pencils, phis, count, initial, continuation, out, iterations, first) -> int:
    """Poses ``first``, ... by the compiled ``subspace_map`` until one fails: the index of that pose (the
    number of poses when none did; ``first`` without a compiler)."""
    fn = subspace.map_kernel()
    if fn is None:
        return first
    npose, _, kd1, n = pencils.shape
    c = continuation
    p = c.stack.shape[2]
    pencils = np.ascontiguousarray(pencils[first:])
    rest = np.ascontiguousarray(phis[first:])
    initial = np.ascontiguousarray(initial, dtype=float)
    w = np.zeros((rest.size, count))
    steps = np.zeros(rest.size, dtype=np.int64)
    work = np.empty(6 * n * p + (kd1 + 1) * n + 6 * p * p + 10 * p)
    done = fn(n, kd1 - 1, rest.size, pencils.ctypes.data, rest.ctypes.data, p, count, initial.ctypes.data,
              c.stack.ctypes.data, c.phi.ctypes.data, c.same.ctypes.data, c.norm2.ctypes.data, c.stored.ctypes.data,
              POSES, SAME_VECTOR, RTOL, MAX_ITER, w.ctypes.data, steps.ctypes.data, work.ctypes.data)
    out[first:first + done] = w[:done]
    iterations[first:first + done] = steps[:done]
    return first + done
