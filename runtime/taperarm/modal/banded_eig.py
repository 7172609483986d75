"""The lowest eigenpairs of the banded symmetric-definite problem K x = lambda M x.

Two methods, both working on the banded storage (never a dense n x n factorisation):

* :func:`subspace_eigh` (default for a few modes): subspace iteration with Rayleigh-Ritz on
  K^-1 M (Bathe & Wilson): one banded Cholesky of K (``dpbtrf``, O(n kd^2)) per pose, then per iteration
  one banded solve and one product with M for a block of p ~ 2*count vectors.  The ratio
  lambda_count/lambda_(p+1) (about 0.04 for 5 modes of the arm) sets the convergence: ~5 iterations from
  a cold start, 2-3 from a warm start (the previous pose's modes, as in a workspace map).
* :func:`lapack_eigh` (LAPACK ``dsbgvx``): direct, O(n^2 kd); used for many modes and as fallback.

``dsbgvx`` reduces the banded pencil to a banded standard problem (split Cholesky of M, Crawford's
``dsbgst``), tridiagonalises it (``dsbtrd``) and computes only the eigenvalues with index il..iu
(bisection + inverse iteration): O(n kd^2) work for the reduction, no dense n x n factorisation.  SciPy
does not wrap ``dsbgvx`` in ``scipy.linalg.lapack``, but exports it in ``scipy.linalg.cython_lapack``; it is
called here through that capsule.  If the capsule is unavailable, a dense ``scipy.linalg.eigh`` with
``subset_by_index`` is used instead (same results, slower).
"""
from __future__ import annotations

import ctypes

import numpy as np
import scipy.linalg

from taperarm.model.assembly import banded_to_dense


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


def subspace_eigh(k_ab: np.ndarray, m_ab: np.ndarray, count: int, vectors: bool = True,
                  start: np.ndarray | None = None, block: int | None = None, rtol: float = 1e-12,
                  max_iter: int = 60) -> tuple[np.ndarray, np.ndarray | None]:
    """``count`` smallest eigenpairs of K x = lambda M x by subspace iteration (see the module docstring).

    ``start`` (n, >= count) seeds the block (e.g. the previous pose's modes); the rest is a fixed-seed random
    block, so results are reproducible.  Converged when the predicted remaining error of every wanted
    eigenvalue (its last change times r/(1-r), r the convergence ratio estimated from the Ritz values) is
    below ``rtol`` (relative); falls back to :func:`lapack_eigh` if that takes more than ``max_iter``.
    Returns ``(w, X)`` as :func:`lapack_eigh` (X M-orthonormal).
    """
    kd1, n = k_ab.shape
    if not 1 <= count <= n:
        raise ValueError(f"number of eigenpairs must be in 1..{n}, got {count}")
    p = block or count + max(count, 5)
    if p >= n // 2:
        return lapack_eigh(k_ab, m_ab, count, vectors)
    chol, info = scipy.linalg.lapack.dpbtrf(k_ab)
    if info != 0:
        raise EigenError(f"K is not positive definite (dpbtrf info = {info})")
    X = np.random.default_rng(20170101).standard_normal((n, p))
    if start is not None:
        start = np.asarray(start, float)
        X[:, : min(p, start.shape[1])] = start[:, :p]
    Md = _dense_from_banded(m_ab) if n <= 500 else None
    mul = (lambda V: Md @ V) if Md is not None else (lambda V: banded_matmul(m_ab, V))
    MX = mul(X)
    previous = None
    for _ in range(max_iter):
        Y, info = scipy.linalg.lapack.dpbtrs(chol, MX)
        scale = np.linalg.norm(Y, axis=0)
        Y /= scale
        MY = mul(Y)
        Kr = Y.T @ (MX / scale)  # = Y^T K Y, since K Y = M X (columns scaled alike)
        Kr = 0.5 * (Kr + Kr.T)
        Mr = Y.T @ MY
        L = np.linalg.cholesky(0.5 * (Mr + Mr.T))
        Li = np.linalg.inv(L)
        w, Q = np.linalg.eigh(Li @ Kr @ Li.T)
        Q = Li.T @ Q
        X = Y @ Q
        MX = MY @ Q
        if previous is not None:
            # eigenvalue errors shrink by r = (lambda_i / lambda_(p+1))^2 per iteration; w[-1] >= lambda_p
            # over-estimates the ratio, so the remaining error |change| * r / (1 - r) is bounded safely.
            r = np.minimum((w[:count] / w[-1]) ** 2, 0.5)
            if np.all(np.abs(w[:count] - previous) * r / (1.0 - r) <= rtol * np.abs(w[:count])):
                break
        previous = w[:count]
    else:
        return lapack_eigh(k_ab, m_ab, count, vectors)
    return w[:count].copy(), (X[:, :count].copy() if vectors else None)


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
