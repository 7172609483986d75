"""The modal solver against dense eigensolutions of the same matrices: the pencil in link axes, the compiled
subspace iteration (its convergence bounds, its Sturm check, its numpy twin), the continuation of the map, and
a case of close frequencies."""
import math

import numpy as np
import pytest
import scipy.linalg

from taperarm.core.errors import TaperarmError
from taperarm.model.arm import build_model
from taperarm.model.assembly import banded_to_dense
from taperarm.model.axes import global_to_link_axes, link_axes_matrix
from taperarm.model.link_axes import banded_pencil
from taperarm.model.system import load_system
from taperarm.model.system_edit import parameter_value, with_parameters
from taperarm.modal import subspace
from taperarm.modal.analysis import (continued_frequency_map, frequency_map, natural_frequencies, natural_modes,
                                     stretched_block)
from taperarm.modal.banded_eig import RTOL, VTOL, block_size, subspace_block

GRID = np.radians(np.linspace(-180.0, 180.0, 73))  # the poses of `taperarm map`
#: what a dense solver (scipy.linalg.eigh, LAPACK) leaves in f of these matrices: up to 7e-10 measured, against
#: the exact eigenvalues of the same double-precision matrices (the Rayleigh quotients of its vectors in
#: extended precision, accurate to ~1e-13)
DENSE_FLOOR = 1.5e-9
#: the fast path against those exact eigenvalues: its bound (RTOL, relative in lambda, so half in f) plus the
#: extended-precision quotient's round-off
EXACT = RTOL


def _dense(Mb, Kb, count):
    """Dense reference of the banded pencil: (f_dense (count,), M-normalised vectors, f_exact (count,))."""
    M, K = banded_to_dense(Mb), banded_to_dense(Kb)
    mu, V = scipy.linalg.eigh(M, K)  # the inverse pencil, as natural_frequencies_dense
    mu, V = mu[::-1][:count], V[:, ::-1][:, :count]
    V = V / np.sqrt(np.einsum("ij,ij->j", V, M @ V))
    Ml, Kl, Vl = (a.astype(np.longdouble) for a in (M, K, V))
    exact = np.einsum("ij,ij->j", Vl, Kl @ Vl) / np.einsum("ij,ij->j", Vl, Ml @ Vl)
    hz = lambda lam: np.sqrt(np.asarray(lam, float)) / (2 * np.pi)
    return hz(1.0 / mu), V, M, hz(exact)


def test_the_pencil_in_link_axes_is_the_rotated_global_one():
    arm = build_model("sy1", "exact")
    t2, t3 = 0.3, 1.1
    Mb, Kb = banded_pencil(arm, t3)
    P = link_axes_matrix(arm.layout, *arm.link_angles(t2, t3))
    M, K, _ = arm.matrices(t2, t3)
    np.testing.assert_allclose(banded_to_dense(Mb), P @ M @ P.T, rtol=0, atol=1e-15 * np.abs(M).max())
    np.testing.assert_allclose(banded_to_dense(Kb), P @ K @ P.T, rtol=0, atol=1e-15 * np.abs(K).max())


@pytest.mark.parametrize("system", ["sy1", "sy2", "sy3"])
@pytest.mark.parametrize("model", ["stepped", "exact"])
def test_every_map_pose_is_the_dense_eigen_answer(system, model):
    """At each of the 73 poses of the map: f1, f2 of the (continued) map and f1..f5 with shapes of a single
    pose against a dense solve of the same matrices; both within RTOL of the exact eigenvalues, and the
    shapes within MAC 1 - 1e-10 of the dense vectors."""
    arm = build_model(system, model)
    fmap = frequency_map(arm, GRID, theta2=0.4, n_modes=2)
    worst = {"map": 0.0, "pose": 0.0, "dense": 0.0, "mac": 0.0, "gap": 1.0}
    for i, t3 in enumerate(GRID):
        f_dense, V, M, f_exact = _dense(*banded_pencil(arm, t3), 5)
        result = natural_modes(arm, 0.4, t3, 5)
        X = global_to_link_axes(arm.layout, result.shapes.T, 0.4, 0.4 + t3).T
        worst["map"] = max(worst["map"], np.max(np.abs(fmap[i] / f_exact[:2] - 1)))
        worst["pose"] = max(worst["pose"], np.max(np.abs(result.frequencies_hz / f_exact - 1)))
        worst["dense"] = max(worst["dense"], np.max(np.abs(result.frequencies_hz / f_dense - 1)))
        worst["mac"] = max(worst["mac"], np.max(1 - np.einsum("ij,ij->j", X, M @ V) ** 2))
        worst["gap"] = min(worst["gap"], np.min(np.diff(f_exact) / f_exact[1:]))
    assert worst["map"] <= EXACT and worst["pose"] <= EXACT, worst
    assert worst["gap"] >= 0.28, worst  # well separated (the close case: test_close_frequencies_no_mode_skipped)
    assert worst["dense"] <= DENSE_FLOOR, worst
    assert worst["mac"] <= 1e-10, worst


def test_the_continued_map_equals_independent_poses():
    arm = build_model("sy1", "exact")
    fmap, iterations = continued_frequency_map(arm, GRID, n_modes=2)
    # the extrapolated start passes the bound after one iteration at nearly every pose (the first poses, from
    # the stretched pose's block and with fewer stored blocks, take a few more)
    assert np.count_nonzero(iterations == 1) >= len(GRID) - 5 and iterations.max() <= 5
    independent = np.array([natural_frequencies(arm, 0.0, t3, 2) for t3 in GRID])
    np.testing.assert_allclose(fmap, independent, rtol=1e-11)
    # another order and other steps: only how fast the poses converge may change
    coarse = GRID[::6][::-1]
    np.testing.assert_allclose(frequency_map(arm, coarse, n_modes=2), independent[::6][::-1], rtol=1e-11)


def test_theta2_does_not_enter_the_solve():
    arm = build_model("sy1", "exact")
    ref = natural_modes(arm, 0.0, 1.3, 5).frequencies_hz
    np.testing.assert_array_equal(natural_modes(arm, 2.1, 1.3, 5).frequencies_hz, ref)


@pytest.fixture(scope="module")
def heavy_elbow():
    """sy1 with a 150x heavier elbow-motor inertia: f2 and f3 veer within 0.8 % near theta3 = +-75 deg."""
    sy1 = load_system("sy1")
    return build_model(with_parameters(sy1, {"ig2": 150 * parameter_value(sy1, "ig2")}), "exact")


@pytest.mark.parametrize("n_modes", [2, 3])
def test_close_frequencies_no_mode_skipped(heavy_elbow, n_modes):
    """The two close modes on either side of the wanted block (n_modes = 2) or inside it (3)."""
    grid = np.radians(np.linspace(60.0, 90.0, 31))
    fmap = frequency_map(heavy_elbow, grid, n_modes=n_modes)
    gaps = []
    for i, t3 in enumerate(grid):
        f_dense, _, _, f_exact = _dense(*banded_pencil(heavy_elbow, t3), 3)
        gaps.append(f_exact[2] / f_exact[1] - 1)
        np.testing.assert_allclose(fmap[i], f_exact[:n_modes], rtol=EXACT)
        np.testing.assert_allclose(natural_frequencies(heavy_elbow, 0.0, t3, 3), f_exact, rtol=EXACT)
    assert min(gaps) < 0.008  # the case is what it claims to be


def test_the_sturm_check_catches_a_skipped_mode():
    """A start block M-orthogonal to mode 1 converges, in exact arithmetic, to modes 2, 3, ...; the Ritz pairs
    pass the residual test, the Sturm count says three eigenvalues lie below the shift, not two."""
    arm = build_model("sy1", "exact")
    Mb, Kb = banded_pencil(arm, 1.0)
    f_dense, V, _, f_exact = _dense(Mb, Kb, 12)
    p = block_size(2)
    result = subspace.iterate(Kb, Mb, 2, V[:, 1:p + 1], RTOL, 0.0, 1)
    assert result.status == 4 and result.sturm == 3
    np.testing.assert_allclose(np.sqrt(result.w[:2]) / (2 * np.pi), f_exact[1:3], rtol=1e-9)  # modes 2, 3
    block = subspace_block(Kb, Mb, 2, start=V[:, 1:p + 1])  # falls back to the direct solver
    assert block.method == "lapack"
    np.testing.assert_allclose(np.sqrt(block.w[:2]) / (2 * np.pi), f_exact[:2], rtol=EXACT)


def test_negative_pivots_count_the_eigenvalues_below_the_shift():
    arm = build_model("sy3", "stepped")
    Mb, Kb = banded_pencil(arm, 2.0)
    lam = scipy.linalg.eigh(banded_to_dense(Kb), banded_to_dense(Mb), eigvals_only=True)
    for k in (0, 1, 2, 5, 9):
        sigma = lam[k] * 0.5 if k == 0 else 0.5 * (lam[k - 1] + lam[k])
        assert subspace.negative_pivots(Kb, Mb, sigma) == k


def test_the_bounds_bound_the_errors_of_an_unconverged_block():
    """After 1, 2, 3 iterations from the stretched pose's block: the a-posteriori bounds of the Ritz values and
    of the vectors' angles are at least the true errors (against the dense solution)."""
    arm = build_model("sy1", "exact")
    Mb, Kb = banded_pencil(arm, math.pi / 2)
    f_dense, V, M, f_exact = _dense(Mb, Kb, 5)
    lam_exact = (2 * np.pi * f_exact) ** 2
    for iterations in (1, 2, 3):
        r = subspace.iterate(Kb, Mb, 5, stretched_block(arm, 5), 0.0, 1e-300, iterations)
        assert r.status == 3 and r.iterations == iterations
        error = np.abs(r.w[:5] / lam_exact - 1)
        sine = np.sqrt(np.maximum(0.0, 1 - np.einsum("ij,ij->j", r.X[:, :5], M @ V) ** 2))
        floor = 2 * DENSE_FLOOR  # in lambda: the Ritz values before the extended-precision quotient carry the
        # factorisation's round-off, like a dense solver's
        assert np.all(error <= r.bound + floor), (iterations, error, r.bound)
        assert np.all(sine <= r.angle + 1e-7), (iterations, sine, r.angle)  # 1e-7: the floor of the dense vectors


@pytest.mark.skipif(subspace.backend_name() != "compiled", reason="no C compiler")
def test_compiled_and_numpy_iterations_agree():
    arm = build_model("sy2", "exact")
    Mb, Kb = banded_pencil(arm, -2.4)
    start = stretched_block(arm, 5)
    c = subspace.iterate(Kb, Mb, 5, start, RTOL, VTOL, 60, compiled=True)
    n = subspace.iterate(Kb, Mb, 5, start, RTOL, VTOL, 60, compiled=False)
    assert c.status == n.status == 0 and c.sturm == n.sturm == 5
    assert abs(c.iterations - n.iterations) <= 1
    np.testing.assert_allclose(c.w[:5], n.w[:5], rtol=RTOL)  # each within its bound of the exact values
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->j", c.X[:, :5], banded_to_dense(Mb) @ n.X[:, :5])), 1.0,
                               atol=1e-12)


def test_bad_poses_are_one_line_errors():
    arm = build_model("sy1", "stepped", elements=(3, 4))
    with pytest.raises(TaperarmError, match="theta3"):
        frequency_map(arm, [0.0, float("nan")])
    with pytest.raises(TaperarmError, match="theta2"):
        natural_modes(arm, float("inf"), 0.0)


@pytest.mark.skipif(subspace.backend_name() != "compiled", reason="no C compiler")
def test_the_compiled_map_equals_its_numpy_twin_and_resumes_after_a_failed_pose(monkeypatch):
    from taperarm.modal import continuation

    arm = build_model("sy3", "exact")
    compiled = frequency_map(arm, GRID, n_modes=3)
    monkeypatch.setattr(subspace, "map_kernel", lambda: None)
    twin = frequency_map(arm, GRID, n_modes=3)
    np.testing.assert_allclose(compiled, twin, rtol=RTOL)
    monkeypatch.undo()
    # one iteration allowed in the kernel: the poses that need more fail there, are solved by the fallback and
    # the kernel resumes with the next pose
    monkeypatch.setattr(continuation, "MAX_ITER", 1)
    fallbacks = []
    solve = continuation.subspace_block
    monkeypatch.setattr(continuation, "subspace_block", lambda *a, **k: fallbacks.append(1) or solve(*a, **k))
    np.testing.assert_allclose(frequency_map(arm, GRID, n_modes=3), compiled, rtol=RTOL)
    assert 0 < len(fallbacks) < len(GRID)
