"""Modal analysis: Tables 5.1-5.2, the appendix-code values, convergence, theta2-invariance, the solvers."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from taperarm.core.errors import TaperarmError
from taperarm.model.arm import build_model
from taperarm.model.poses import THESIS_POSES_DEG
from taperarm.model.system import load_system
from taperarm.modal.banded_eig import banded_generalized_eigh, lapack_available
from taperarm.modal.analysis import first_natural_frequency, frequency_map, natural_frequencies, natural_frequencies_dense, natural_modes
from taperarm.thesis.published import modal_f1

DATA = json.loads((Path(__file__).parent / "data" / "thesis_modal_tables.json").read_text())
POSES = {k: tuple(math.radians(a) for a in v) for k, v in THESIS_POSES_DEG.items()}
CODE = DATA["appendix_code_f1_hz"]
#: Round-off floor of f1 for 20 + 40 elements: K spans ~1e12 (bending 12EI/h^3 against kmot), so two correct
#: solvers (or two mirror-image poses) agree to ~1e-9 relative, not to machine precision.
ROUNDOFF = 1e-8


@pytest.fixture(scope="module")
def sy1():
    return load_system("sy1")


def _f1(arm):
    return {name: first_natural_frequency(arm, *pose) for name, pose in POSES.items()}


def test_table_5_1_stepped_to_four_decimals(sy1):
    f1 = _f1(build_model(sy1, "stepped"))
    for name, ref in modal_f1("sy1")["M1"].items():
        assert abs(f1[name] - ref) <= 0.00005, (name, f1[name], ref)
        assert abs(f1[name] - CODE["a1_stepped"][name]) <= 5e-7  # the listing A1 run in Octave


def test_table_5_1_exact_thesis_within_0_05_percent(sy1):
    f1 = _f1(build_model(sy1, "exact", thesis=True))
    for name, ref in modal_f1("sy1")["M2"].items():
        assert abs(f1[name] / ref - 1) <= 0.0005, (name, f1[name], ref)
        assert abs(f1[name] - CODE["a2_exact_thesis"][name]) <= 5e-7  # the listing A2 run in Octave


def test_exact_with_the_real_taper(sy1):
    f1 = _f1(build_model(sy1, "exact"))
    for name, ref in CODE["a2_correct_taper"].items():
        assert abs(f1[name] - ref) <= 0.00005, (name, f1[name], ref)


def test_table_5_2_sy2_stepped_within_half_percent():
    f1 = _f1(build_model("sy2", "stepped"))
    for name, ref in modal_f1("sy2")["M2"].items():
        assert abs(f1[name] / ref - 1) <= 0.005, (name, f1[name], ref)


def test_sy2_uniform_models_coincide():
    """For uniform links the stepped and exact (and --thesis, ccc = 0) models are the same model."""
    f = [natural_frequencies(build_model("sy2", m, t), *POSES["S"], 3) for m, t in
         (("stepped", False), ("exact", False), ("exact", True))]
    np.testing.assert_allclose(f[1], f[0], rtol=1e-10)
    np.testing.assert_allclose(f[2], f[0], rtol=1e-10)


def test_sy3_runs_and_frequency_rises_toward_R():
    f1 = _f1(build_model("sy3", "exact"))
    assert f1["F"] < f1["S"] < f1["R"]


@pytest.mark.parametrize("model, thesis", [("stepped", False), ("exact", False), ("exact", True)])
def test_theta2_does_not_change_the_frequencies(sy1, model, thesis):
    arm = build_model(sy1, model, thesis, elements=(6, 9))
    for theta3 in (0.0, 1.2, -2.5, math.pi):
        ref = natural_frequencies(arm, 0.0, theta3, 5)
        for theta2 in (0.7, -1.9, 3.1):
            np.testing.assert_allclose(natural_frequencies(arm, theta2, theta3, 5), ref, rtol=ROUNDOFF)


def test_frequencies_are_even_in_theta3(sy1):
    """The arm mirrored about link 1 has the same frequencies: f(theta3) = f(-theta3)."""
    arm = build_model(sy1, "exact")
    for theta3 in (0.3, 1.5, 2.9):
        np.testing.assert_allclose(natural_frequencies(arm, 0.2, theta3, 4), natural_frequencies(arm, 0.2, -theta3, 4),
                                   rtol=ROUNDOFF)


def test_frequency_depends_on_theta3(sy1):
    """Thesis claim: the first natural frequency depends on the relative angle theta3."""
    arm = build_model(sy1, "exact")
    assert first_natural_frequency(arm, 0.0, math.radians(170)) > 1.4 * first_natural_frequency(arm, 0.0, 0.0)


@pytest.mark.parametrize("model", ["stepped", "exact"])
def test_banded_solver_matches_dense_eigh(sy1, model):
    arm = build_model(sy1, model)
    for pose in [*POSES.values(), (0.4, -2.2)]:
        np.testing.assert_allclose(natural_frequencies(arm, *pose, 5), natural_frequencies_dense(arm, *pose, 5),
                                   rtol=ROUNDOFF)


@pytest.mark.skipif(not lapack_available(), reason="dsbgvx capsule not available in this SciPy")
def test_subspace_lapack_and_dense_methods_agree(sy1):
    arm = build_model(sy1, "exact")
    Mb, Kb = arm.banded_mk(*POSES["R"])
    w = {m: banded_generalized_eigh(Kb, Mb, 6, vectors=False, method=m)[0] for m in ("subspace", "lapack", "dense")}
    np.testing.assert_allclose(w["subspace"], w["dense"], rtol=ROUNDOFF)
    np.testing.assert_allclose(w["lapack"], w["dense"], rtol=ROUNDOFF)


def test_mode_shapes_are_M_orthonormal_eigenvectors(sy1):
    arm = build_model(sy1, "exact")
    pose = POSES["S"]
    result = natural_modes(arm, *pose, 5)
    M, K, _ = arm.matrices(*pose)
    X, w = result.shapes, result.angular_frequencies**2
    np.testing.assert_allclose(X.T @ M @ X, np.eye(5), atol=1e-10)
    residual = K @ X - (M @ X) * w
    assert np.all(np.linalg.norm(residual, axis=0) <= 1e-6 * np.linalg.norm(K @ X, axis=0))


def test_warm_started_map_equals_independent_poses(sy1):
    arm = build_model(sy1, "exact")
    grid = np.radians(np.linspace(-180, 180, 73))
    fmap = frequency_map(arm, grid, n_modes=2)
    assert fmap.shape == (73, 2)
    for i in (0, 17, 36, 50, 72):
        np.testing.assert_allclose(fmap[i], natural_frequencies(arm, 0.0, grid[i], 2), rtol=ROUNDOFF)
    assert np.all(np.diff(fmap[:37, 0]) < 0) and np.all(np.diff(fmap[36:, 0]) > 0)  # f1 lowest when stretched
    np.testing.assert_allclose(fmap[::-1], fmap, rtol=ROUNDOFF)


# ------------------------------------------------------------------------------------------- convergence

@pytest.fixture(scope="module")
def converged(sy1):
    """The continuum limit, from the exact model with many elements."""
    return _f1(build_model(sy1, "exact", elements=(60, 80)))


def test_both_models_converge_to_the_same_limit(sy1, converged):
    errors = []
    for n in (5, 20, 80, 200):
        f1 = _f1(build_model(sy1, "stepped", elements=(n, n)))
        errors.append(max(abs(f1[p] / converged[p] - 1) for p in POSES))
    assert all(b < a / 10 for a, b in zip(errors, errors[1:-1]))  # O(h^2): 4x more elements, >10x smaller
    assert errors[-1] < 2e-6


def test_exact_with_2_plus_3_elements_within_0_01_percent(sy1, converged):
    f1 = _f1(build_model(sy1, "exact", elements=(2, 3)))
    for p in POSES:
        assert abs(f1[p] / converged[p] - 1) <= 1e-4, (p, f1[p], converged[p])


def test_exact_stays_correct_at_the_element_cap(sy1, converged):
    """At 250 + 500 elements (the ELEMENTS cap on link 2) the round-off of the short elements costs f1 at most
    ~2e-6 (measured 1.9e-6 at F); the cap is set where it stays so."""
    f1 = _f1(build_model(sy1, "exact", elements=(250, 500)))
    for p in POSES:
        assert abs(f1[p] / converged[p] - 1) <= 1e-5, (p, f1[p], converged[p])


def test_thesis_exact_is_stiffer_than_the_real_taper(sy1, converged):
    """A2's positive ccc widens every element toward its tip: f1 about 0.9-1.1 % too high."""
    f1 = _f1(build_model(sy1, "exact", thesis=True))
    for p in POSES:
        assert 0.008 < f1[p] / converged[p] - 1 < 0.012


def test_bad_mode_count(sy1):
    arm = build_model(sy1, "stepped", elements=(2, 2))
    for bad in (0, -3, arm.n_dofs + 1, 2.5):
        with pytest.raises(TaperarmError, match="number of modes"):
            natural_modes(arm, 0.0, 0.0, bad)


def test_small_model_all_modes_through_the_direct_path(sy1):
    arm = build_model(sy1, "exact", elements=(1, 1))
    np.testing.assert_allclose(natural_frequencies(arm, 0.3, 0.4, arm.n_dofs),
                               natural_frequencies_dense(arm, 0.3, 0.4, arm.n_dofs), rtol=ROUNDOFF)


def test_mode_shape_curves_follow_the_nodes(sy1):
    from taperarm.modal.shapes import deformed_links

    arm = build_model(sy1, "exact", elements=(3, 4))
    pose = POSES["S"]
    q = natural_modes(arm, *pose, 1).shapes[:, 0]
    (u1, d1), (u2, d2) = deformed_links(arm, *pose, q, scale=0.01, points_per_element=5)
    n1, n2 = arm.node_positions(*pose)
    np.testing.assert_allclose(u1[::5], n1, atol=1e-15)
    np.testing.assert_allclose(u2[::5], n2, atol=1e-15)
    tu, tv, _ = arm.layout.tip
    np.testing.assert_allclose(d2[-1], n2[-1] + 0.01 * q[[tu, tv]], atol=1e-14)
    eu, ev = arm.layout.elbow
    np.testing.assert_allclose(d1[-1], d2[0], atol=1e-14)  # the elbow is shared
    np.testing.assert_allclose(d1[-1], n1[-1] + 0.01 * q[[eu, ev]], atol=1e-14)
    np.testing.assert_allclose(d1[0], [0.0, 0.0], atol=1e-15)  # shoulder translations fixed
