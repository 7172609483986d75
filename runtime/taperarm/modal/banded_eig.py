"""The lowest eigenpairs of the banded symmetric-definite problem K x = lambda M x.

Two methods, both working on the banded storage (never a dense n x n factorisation):

* :func:`subspace_eigh` / :func:`subspace_block` (default for a few modes): subspace iteration with
  Rayleigh-Ritz on K^-1 M (Bathe & Wilson; :mod:`taperarm.modal.subspace`, compiled): one banded Cholesky of
  K (O(n kd^2)) per pose, then per iteration one banded solve and one product with M for a block of
  p = 2 count (at least count + 5) vectors.  It stops on an a-posteriori bound of every wanted eigenvalue's
  relative error (Kato-Temple, below :data:`RTOL`) and checks by a Sturm count that no mode was skipped.
  The ratio lambda_count/lambda_(p+1) (about 0.04 for 5 modes of the arm) sets the convergence: ~4
  iterations from the stretched pose's modes, one from the neighbouring pose of a map.
* :func:`lapack_eigh` (LAPACK ``dsbgvx``): direct, O(n^2 kd); used for many modes and as fallback.

``dsbgvx`` reduces the banded pencil to a banded standard problem (split Cholesky of M, Crawford's
``dsbgst``), tridiagonalises it (``dsbtrd``) and computes only the eigenvalues with index il..iu
(bisection + inverse iteration): O(n kd^2) work for the reduction, no dense n x n factorisation.  SciPy
does not wrap ``dsbgvx`` in ``scipy.linalg.lapack``, but exports it in ``scipy.linalg.cython_lapack``; it is
called here through that capsule.  If the capsule is unavailable, a dense ``scipy.linalg.eigh`` with
``subset_by_index`` is used instead (same results, slower).

The subspace path refuses a wanted eigenvalue that the rounding of K's entries may have moved by more than
:data:`ROUND_OFF` of itself (:func:`taperarm.modal.subspace.round_off_bounds`, :class:`RoundOffError`): the frequency of a joint spring
many orders of magnitude softer than the links is otherwise returned with few or none of its digits right; and
one that the solver's arithmetic may have moved that far beside a far slower wanted mode (:func:`spread_bounds`:
a point mass many orders of magnitude heavier than the links).
"""
from __future__ import annotations

import ctypes
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from taperarm.model.assembly import banded_to_dense
from .subspace import iterate, rayleigh_quotient, round_off_bounds


_c_int_p = ctypes.POINTER(ctypes.c_int)
_c_dbl_p = ctypes.POINTER(ctypes.c_double)


def _load_dsbgvx():
    try:  # LAPACK's dsbgvx through scipy's capsule, when this scipy build exposes it
        from scipy.linalg import cython_lapack

        capsule = cython_lapack.__pyx_capi__["dsbgvx"]
        get = ctypes.pythonapi.PyCapsule_GetPointer
        get.restype = ctypes.c_void_p
        get.argtypes = [ctypes.py_object, ctypes.c_char_p]
        name = ctypes.pythonapi.PyCapsule_GetName
        name.restype = ctypes.c_char_p
        name.argtypes = [ctypes.py_object]
        address = get(capsule, name(capsule))
    except Exception:  # pragma: no cover - depends on the SciPy build
        return None
    char_p = ctypes.c_char_p
    argtypes = [char_p, char_p, char_p, _c_int_p, _c_int_p, _c_int_p, _c_dbl_p, _c_int_p, _c_dbl_p, _c_int_p,
                _c_dbl_p, _c_int_p, _c_dbl_p, _c_dbl_p, _c_int_p, _c_int_p, _c_dbl_p, _c_int_p, _c_dbl_p,
                _c_dbl_p, _c_int_p, _c_dbl_p, _c_int_p, _c_int_p, _c_int_p]
    return ctypes.CFUNCTYPE(None, *argtypes)(address)


_DSBGVX = _load_dsbgvx()
_ABSTOL = 2.0 * np.finfo(float).tiny  # LAPACK's advice for the most accurate eigenvalues


class EigenError(RuntimeError):
    """LAPACK reported failure (M not positive definite, or no convergence)."""


#: the largest relative round-off bound (:func:`taperarm.modal.subspace.round_off_bounds`) of a wanted eigenvalue that is returned:
#: the bound overestimates the error about a hundredfold, so 1e-2 leaves about 1e-4 in the eigenvalue at worst
ROUND_OFF = 1e-2


class RoundOffError(EigenError):
    """A wanted eigenvalue is within the round-off of the stiffness matrix, or of the solver's arithmetic beside
    a far slower mode (:func:`spread_bounds`): its digits are not the model's.

    ``mode`` (1-based), ``bound`` (the sum of both parts), ``eigenvalue`` and ``vector`` (M-normalised, in the
    coordinates of the pencil) let the caller name the part of the arm that holds the mode's energy; ``spread``
    is the part of ``bound`` from :func:`spread_bounds`, ``slowest`` (the lowest eigenvalue) and
    ``slowest_vector`` the mode that sets it."""

    def __init__(self, mode: int, bound: float, eigenvalue: float, vector: np.ndarray, spread: float = 0.0,
                 slowest: float | None = None, slowest_vector: np.ndarray | None = None):
        super().__init__(f"eigenvalue {mode} ({eigenvalue:.3g}) is within the round-off of K: its relative "
                         f"error may reach {bound:.2g}")
        self.mode, self.bound, self.eigenvalue, self.vector = mode, bound, eigenvalue, vector
        self.spread, self.slowest, self.slowest_vector = spread, slowest, slowest_vector


def spread_bounds(w: np.ndarray) -> np.ndarray:
    """eps λ_j / λ_1 for the ascending eigenvalues ``w``: the relative error the solver's own arithmetic may leave
    in λ_j beside the lowest one.  The pencil is solved inverted, M x = μ K x (μ = 1/λ), and every step of it
    (the solves with K, the products with M, the Ritz problem, LAPACK's reduction) rounds to eps times the
    largest μ, that is eps λ_j / λ_1 of μ_j.  Beside a mode billions of times slower (a point mass many orders
    of magnitude heavier than the links beside it) the faster wanted modes lose every digit: they come out of
    order, at twice or a thousandth of their frequency."""
    w = np.asarray(w, float)
    return np.finfo(float).eps * np.abs(w / w[0])


def check_round_off(bounds: np.ndarray, X: np.ndarray, w: np.ndarray) -> None:
    """Raise :class:`RoundOffError` for the first wanted eigenvalue of ``w`` (columns of ``X``; the
    ``len(bounds)`` lowest) whose round-off bound in ``bounds``
    (:func:`taperarm.modal.subspace.round_off_bounds`) plus :func:`spread_bounds` exceeds :data:`ROUND_OFF`
    (a bound that is not a number, too)."""
    bounds = np.asarray(bounds, float)
    spread = spread_bounds(w[:bounds.size])
    total = bounds + spread
    for c in np.flatnonzero(~(total <= ROUND_OFF))[:1]:
        raise RoundOffError(int(c) + 1, float(total[c]), float(w[c]), X[:, c].copy(), float(spread[c]),
                            float(w[0]), X[:, 0].copy())


def lapack_eigh(k_ab: np.ndarray, m_ab: np.ndarray, count: int, vectors: bool = True,
                use_lapack: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """The ``count`` smallest eigenpairs of K x = lambda M x, both in upper banded storage (kd+1, n).

    Returns ``(w, X)``: ascending eigenvalues (count,) and M-orthonormal eigenvectors (n, count), or
    ``X = None`` when ``vectors`` is False.

    Solved as the inverse pencil M x = mu K x for its ``count`` LARGEST mu = 1/lambda: the split Cholesky
    is then of K, and the wanted eigenvalues are the dominant ones of the reduced problem, so they keep full
    relative accuracy even though K's axial terms make lambda_max/lambda_min ~ 1e10 (solving K x = lambda M x
    directly loses ~1e-7 relative on f1 through the reduction).
    """
    kd1, n = k_ab.shape
    if m_ab.shape != k_ab.shape:
        raise ValueError(f"K and M banded shapes differ: {k_ab.shape} vs {m_ab.shape}")
    if not 1 <= count <= n:
        raise ValueError(f"number of eigenpairs must be in 1..{n}, got {count}")
    if _DSBGVX is None or not use_lapack:
        return _dense_fallback(k_ab, m_ab, count, vectors)
    mu, x = _dsbgvx(m_ab, k_ab, n - count + 1, n, vectors)
    if not np.all(mu > 0):
        raise EigenError(f"M is not positive definite (eigenvalue mu = {mu.min()!r} of M x = mu K x)")
    w = 1.0 / mu[::-1]
    if not vectors:
        return w, None
    x = x[:, ::-1] / np.sqrt(mu[::-1])  # K-normalised -> M-normalised: x^T M x = mu x^T K x
    return w, x


def _dsbgvx(a_ab: np.ndarray, b_ab: np.ndarray, il: int, iu: int, vectors: bool):
    """Eigenvalues il..iu (1-based, ascending) and B-orthonormal vectors of A x = mu B x (B pos. def.)."""
    kd1, n = a_ab.shape
    kd = kd1 - 1
    count = iu - il + 1
    ab = np.array(a_ab, dtype=float, order="F")
    bb = np.array(b_ab, dtype=float, order="F")
    ldq = n if vectors else 1
    q = np.zeros((ldq, n if vectors else 1), order="F")
    w = np.zeros(n)
    z = np.zeros((n, count), order="F") if vectors else np.zeros((1, 1), order="F")
    work = np.zeros(7 * n)
    iwork = np.zeros(5 * n, dtype=np.intc)
    ifail = np.zeros(n, dtype=np.intc)
    ints = {k: ctypes.c_int(v) for k, v in dict(n=n, ka=kd, kb=kd, ldab=kd1, ldbb=kd1, ldq=ldq, il=il, iu=iu,
                                                 m=0, ldz=z.shape[0], info=0).items()}
    vl, vu, abstol = ctypes.c_double(0.0), ctypes.c_double(0.0), ctypes.c_double(_ABSTOL)

    def p(a):
        return a.ctypes.data_as(_c_dbl_p)

    def pi(a):
        return a.ctypes.data_as(_c_int_p)

    r = ctypes.byref
    _DSBGVX(b"V" if vectors else b"N", b"I", b"U", r(ints["n"]), r(ints["ka"]), r(ints["kb"]), p(ab),
            r(ints["ldab"]), p(bb), r(ints["ldbb"]), p(q), r(ints["ldq"]), r(vl), r(vu), r(ints["il"]),
            r(ints["iu"]), r(abstol), r(ints["m"]), p(w), p(z), r(ints["ldz"]), p(work), pi(iwork), pi(ifail),
            r(ints["info"]))
    info = ints["info"].value
    if info != 0 or ints["m"].value != count:
        raise EigenError(f"LAPACK dsbgvx failed (info = {info}, {ints['m'].value} of {count} eigenvalues)")
    return w[:count].copy(), (np.array(z) if vectors else None)


def _dense_fallback(k_ab, m_ab, count, vectors):

    K, M = banded_to_dense(k_ab), banded_to_dense(m_ab)
    n = K.shape[0]
    out = scipy.linalg.eigh(M, K, subset_by_index=[n - count, n - 1], eigvals_only=not vectors)
    mu, x = (out, None) if not vectors else out
    w = 1.0 / mu[::-1]
    return (w, None) if not vectors else (w, x[:, ::-1] / np.sqrt(mu[::-1]))


def lapack_available() -> bool:
    return _DSBGVX is not None


def banded_matmul(ab: np.ndarray, X: np.ndarray) -> np.ndarray:
    """A @ X for symmetric A in upper banded storage (dense via a cached index map: fastest for n <~ 500)."""
    kd1, n = ab.shape
    if n <= 500:
        return _dense_from_banded(ab) @ X
    kd = kd1 - 1
    Y = ab[kd][:, None] * X
    for r in range(kd):
        k = kd - r
        d = ab[r, k:][:, None]
        Y[:-k] += d * X[k:]
        Y[k:] += d * X[:-k]
    return Y


_INDEX_CACHE: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}


def _dense_from_banded(ab: np.ndarray) -> np.ndarray:
    kd1, n = ab.shape
    key = (kd1, n)
    if key not in _INDEX_CACHE:
        kd = kd1 - 1
        src, dst = [], []
        for r in range(kd1):
            off = kd - r
            j = np.arange(off, n)
            src += [r * n + j] * (2 if off else 1)
            dst += [(j - off) * n + j] + ([j * n + j - off] if off else [])
        _INDEX_CACHE[key] = (np.concatenate(src), np.concatenate(dst))
    src, dst = _INDEX_CACHE[key]
    A = np.zeros(n * n)
    A[dst] = ab.ravel()[src]
    return A.reshape(n, n)


#: the subspace iteration (:mod:`.subspace`) stops when the bound of every wanted eigenvalue's relative error
#: is at most RTOL and, when the vectors are wanted, the bound of the sine of each vector's angle to its
#: eigenvector at most VTOL (what the rounding of a dense solver's vectors leaves, ~1e-7 for the arm)
RTOL = 1e-11
VTOL = 1e-7
MAX_ITER = 60


@dataclass(frozen=True, eq=False)
class Block:
    """The lowest eigenpairs of a pencil as a block: what a continuation carries from pose to pose."""

    w: np.ndarray  #: (p,) ascending; the first ``count`` converged (all p when ``method`` is "lapack")
    X: np.ndarray  #: (n, p) M-orthonormal
    count: int
    iterations: int  #: Rayleigh-Ritz steps of the subspace iteration (0: direct)
    method: str  #: "subspace" or "lapack" (the fallback)


def block_size(count: int) -> int:
    """The subspace iteration's block for ``count`` modes: 2 count, at least count + 5."""
    return count + max(count, 5)


def subspace_block(k_ab: np.ndarray, m_ab: np.ndarray, count: int, start: np.ndarray | None = None,
                   block: int | None = None, vectors: bool = True, rtol: float = RTOL, max_iter: int = MAX_ITER
                   ) -> Block:
    """The ``count`` smallest eigenpairs of K x = lambda M x with the whole iterated block (see :mod:`.subspace`).

    ``start`` (n, k) seeds the block (a nearby pose's modes or block); the remaining columns are a fixed-seed
    random block, so results are reproducible.  ``vectors``: the wanted vectors converged too (:data:`VTOL`),
    else the eigenvalues only.  Falls back to :func:`lapack_eigh` for the whole block when the iteration does
    not converge in ``max_iter`` iterations, the block loses rank or the Sturm check fails; with a block of n/2
    or more the direct method is used at once.  Either way the wanted eigenvalues are the Rayleigh quotients of
    their vectors in extended precision (:func:`taperarm.modal.subspace.rayleigh_quotient`).
    """
    kd1, n = k_ab.shape
    if not 1 <= count <= n:
        raise ValueError(f"number of eigenpairs must be in 1..{n}, got {count}")
    p = block or block_size(count)
    if p >= n // 2:
        return _direct_block(k_ab, m_ab, count, max(count, min(p, n)), 0)
    X = np.random.default_rng(20170101).standard_normal((n, p)) if start is None or start.shape[1] < p \
        else np.empty((n, p))
    if start is not None:
        k = min(p, start.shape[1])
        X[:, :k] = start[:, :k]
    result = iterate(k_ab, m_ab, count, X, rtol, VTOL if vectors else 0.0, max_iter)
    if result.status == 1:
        raise EigenError("K is not positive definite (banded Cholesky failed)")
    if result.status != 0:
        return _direct_block(k_ab, m_ab, count, p, result.iterations)
    check_round_off(result.roundoff, result.X, result.w)
    return Block(result.w, result.X, count, result.iterations, "subspace")


def _direct_block(k_ab, m_ab, count, p, iterations) -> Block:
    w, X = lapack_eigh(k_ab, m_ab, p, True)
    w[:count] = [rayleigh_quotient(k_ab, m_ab, X[:, c]) for c in range(count)]  # as the iteration's
    check_round_off(round_off_bounds(k_ab, X[:, :count], w[:count]), X, w)
    return Block(w, X, count, iterations, "lapack")


def subspace_eigh(k_ab: np.ndarray, m_ab: np.ndarray, count: int, vectors: bool = True,
                  start: np.ndarray | None = None, block: int | None = None, rtol: float = RTOL,
                  max_iter: int = MAX_ITER) -> tuple[np.ndarray, np.ndarray | None]:
    """``count`` smallest eigenpairs of K x = lambda M x by subspace iteration (:func:`subspace_block`).
    Returns ``(w, X)`` as :func:`lapack_eigh` (X M-orthonormal)."""
    result = subspace_block(k_ab, m_ab, count, start, block, vectors, rtol, max_iter)
    w = result.w[:count].copy()
    return w, (result.X[:, :count].copy() if vectors else None)


def banded_generalized_eigh(k_ab: np.ndarray, m_ab: np.ndarray, count: int, vectors: bool = True,
                            method: str = "auto", start: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """The ``count`` smallest eigenpairs of K x = lambda M x (upper banded storage): ``(w, X)``.

    ``method``: "subspace" (:func:`subspace_eigh`), "lapack" (:func:`lapack_eigh`, ``dsbgvx``),
    "dense" (``scipy.linalg.eigh`` on the dense inverse pencil) or "auto" (subspace for a few modes).
    """
    if method in ("auto", "subspace"):
        return subspace_eigh(k_ab, m_ab, count, vectors, start=start)
    if method == "lapack":
        return lapack_eigh(k_ab, m_ab, count, vectors)
    if method == "dense":
        return _dense_fallback(k_ab, m_ab, count, vectors)
    raise ValueError(f"unknown eigen method {method!r}")
