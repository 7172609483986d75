"""Global model: assembly, DOF placement, symmetry and definiteness, element data of the three readings."""
import dataclasses
import math

import numpy as np
import pytest
import scipy.sparse

from taperarm.core.errors import TaperarmError
from taperarm.model.arm import build_model
from taperarm.model.system import load_system
import taperarm.model.assembly as assembly
from taperarm.model.system import PointMass
from taperarm.thesis.quirks import appendix_a2_taper_parameter

from oracles import assemble_global, dense_to_banded

POSES = [(0.0, 0.0), (math.radians(45), math.radians(90)), (math.radians(90), math.radians(170)),
         (-1.1, 2.7), (3.0, -0.4)]
MODELS = [("stepped", False), ("exact", False), ("exact", True)]


@pytest.fixture(scope="module")
def sy1():
    return load_system("sy1")


@pytest.mark.parametrize("model, thesis", MODELS)
def test_M_K_symmetric_positive_definite(sy1, model, thesis):
    arm = build_model(sy1, model, thesis, elements=(4, 7))
    for pose in POSES:
        M, K, C = arm.matrices(*pose)
        for A in (M, K, C):
            assert np.array_equal(A, A.T)
        np.linalg.cholesky(M)
        np.linalg.cholesky(K)
        assert np.all(np.linalg.eigvalsh(K) > 0) and np.all(np.linalg.eigvalsh(M) > 0)


@pytest.mark.parametrize("model, thesis", MODELS)
def test_fast_banded_assembly_equals_elementwise_reference(sy1, model, thesis):
    arm = build_model(sy1, model, thesis, elements=(3, 5))
    for pose in POSES:
        angles = arm.link_angles(*pose)
        K_ref = assemble_global(arm.layout, arm.k_local, angles, assembly.joint_springs(arm.layout, sy1))
        M_ref = assemble_global(arm.layout, arm.m_local, angles, assembly.point_masses(arm.layout, sy1))
        np.testing.assert_allclose(arm.stiffness(*pose), K_ref, rtol=0, atol=1e-12 * np.abs(K_ref).max())
        np.testing.assert_allclose(arm.mass(*pose), M_ref, rtol=0, atol=1e-13 * np.abs(M_ref).max())


def test_dense_banded_sparse_forms_agree(sy1):
    arm = build_model(sy1, "exact", elements=(5, 6))
    pose = POSES[3]
    for name in ("mass", "stiffness", "damping"):
        dense = getattr(arm, name)(*pose)
        banded = getattr(arm, name)(*pose, "banded")
        sparse = getattr(arm, name)(*pose, "sparse")
        assert banded.shape == (arm.bandwidth + 1, arm.n_dofs)
        assert scipy.sparse.issparse(sparse)
        np.testing.assert_array_equal(assembly.banded_to_dense(banded), dense)
        np.testing.assert_array_equal(sparse.toarray(), dense)
        np.testing.assert_array_equal(dense_to_banded(dense, arm.bandwidth), banded)
        # nothing outside the band
        i, j = np.nonzero(dense)
        assert np.abs(i - j).max() <= arm.bandwidth


def test_bandwidth_is_six_at_the_elbow(sy1):
    for counts in ((1, 1), (20, 40), (3, 2)):
        assert build_model(sy1, "stepped", elements=counts).bandwidth == 6


def test_joint_springs_and_point_masses_on_the_thesis_dofs(sy1):
    arm = build_model(sy1, "stepped", elements=(2, 3))
    lay = arm.layout
    bare = build_model(dataclasses.replace(sy1, kmot2=1.0, kmot3=1.0, elbow=PointMass(0.0, 0.0),
                                           tip=PointMass(0.0, 0.0)), "stepped", elements=(2, 3))
    dK = arm.stiffness(0.3, 0.2) - bare.stiffness(0.3, 0.2)
    dM = arm.mass(0.3, 0.2) - bare.mass(0.3, 0.2)
    a, b = lay.elbow_rotation_link1, lay.elbow_rotation_link2
    expected_K = np.zeros_like(dK)
    expected_K[0, 0] = sy1.kmot2 - 1.0
    expected_K[a, a] = expected_K[b, b] = sy1.kmot3 - 1.0
    expected_K[a, b] = expected_K[b, a] = -(sy1.kmot3 - 1.0)
    np.testing.assert_allclose(dK, expected_K, atol=1e-6)
    expected_M = np.zeros_like(dM)
    for i in lay.elbow:
        expected_M[i, i] = sy1.elbow.mass
    expected_M[a, a] = sy1.elbow.inertia
    tu, tv, tth = lay.tip
    expected_M[tu, tu] = expected_M[tv, tv] = sy1.tip.mass
    expected_M[tth, tth] = sy1.tip.inertia
    np.testing.assert_allclose(dM, expected_M, atol=1e-14)


def test_damping_is_rayleigh(sy1):
    arm = build_model(sy1, "exact", elements=(3, 4))
    M, K, C = arm.matrices(0.4, -0.9)
    np.testing.assert_allclose(C, sy1.rayleigh_alpha * M + sy1.rayleigh_beta * K, rtol=1e-15, atol=0)


@pytest.mark.parametrize("model", ["stepped", "exact"])
def test_element_data_integrate_the_real_link_mass(sy1, model):
    arm = build_model(sy1, model, elements=(7, 9))
    for number, link in zip((1, 2), sy1.links):
        on = arm.elements.link == number
        expected = sy1.rho * link.width * link.length * 0.5 * (link.height_root + link.height_tip)
        assert math.isclose(arm.elements.element_mass[on].sum(), expected, rel_tol=1e-12)
        assert math.isclose(arm.elements.length[on].sum(), link.length, rel_tol=1e-12)


def test_exact_taper_follows_the_geometry(sy1):
    el = build_model(sy1, "exact", elements=(4, 5)).elements
    assert np.all(el.alpha < 0)
    h_end = el.A1 * (1 + el.alpha) / sy1.link1.width
    h_next_start = el.A1[1:] / sy1.link1.width
    same_link = el.link[1:] == el.link[:-1]
    np.testing.assert_allclose(h_end[:-1][same_link], h_next_start[same_link], rtol=1e-12)
    assert math.isclose(h_end[-1], sy1.link2.height_tip, rel_tol=1e-12)


def test_stepped_uses_mid_length_sections(sy1):
    el = build_model(sy1, "stepped", elements=(20, 40)).elements
    assert np.all(el.alpha == 0)
    assert math.isclose(el.A1[0] / sy1.link1.width, 0.099, rel_tol=1e-12)  # appendix: l2_b1 - fark2
    assert math.isclose(el.A1[20] / sy1.link2.width, 0.0795, rel_tol=1e-12)


def test_thesis_exact_uses_one_positive_ccc_and_start_heights(sy1):
    el = build_model(sy1, "exact", thesis=True).elements
    ccc = appendix_a2_taper_parameter(sy1, 40)
    assert math.isclose(ccc, 0.001 / 0.041, rel_tol=1e-12)
    assert np.all(el.alpha == ccc)
    exact = build_model(sy1, "exact").elements
    np.testing.assert_allclose(el.A1, exact.A1, rtol=1e-15)
    np.testing.assert_allclose(el.I1, exact.I1, rtol=1e-15)


def test_thesis_stepped_equals_default(sy1):
    a, b = build_model(sy1, "stepped", thesis=True), build_model(sy1, "stepped")
    np.testing.assert_array_equal(a.stiffness(0.2, 0.5), b.stiffness(0.2, 0.5))
    np.testing.assert_array_equal(a.mass(0.2, 0.5), b.mass(0.2, 0.5))


def test_node_positions_reach_the_tip(sy1):
    arm = build_model(sy1, "exact", elements=(3, 4))
    n1, n2 = arm.node_positions(math.radians(90), math.radians(-90))
    np.testing.assert_allclose(n1[-1], [0, sy1.link1.length], atol=1e-15)
    np.testing.assert_allclose(n2[-1], [sy1.link2.length, sy1.link1.length], atol=1e-15)
    np.testing.assert_array_equal(n1[-1], n2[0])


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(model="beam"), "unknown model 'beam'"),
    (dict(elements=(0, 4)), "ne2"),
    (dict(elements="4,x"), "'4,x'"),
    (dict(elements=(3,)), "(3,)"),
])
def test_bad_model_arguments(sy1, kwargs, fragment):
    with pytest.raises(TaperarmError) as info:
        build_model(sy1, **kwargs)
    assert fragment in str(info.value)


def test_bad_pose_and_form(sy1):
    arm = build_model(sy1, "stepped", elements=(2, 2))
    with pytest.raises(TaperarmError, match="theta3"):
        arm.stiffness(0.0, float("nan"))
    with pytest.raises(TaperarmError, match="'full'"):
        arm.mass(0.0, 0.0, "full")


def test_models_are_immutable(sy1):
    arm = build_model(sy1, "exact", elements=(2, 3))
    with pytest.raises(AttributeError, match="immutable"):
        arm.m_local = arm.m_local.copy()
    with pytest.raises(ValueError):
        arm.k_local[0, 0, 0] = 1.0


def test_errata_what_if_builds_a_new_model_and_leaves_the_original(sy1):
    from taperarm.study.errata import U2, V2, TH2, with_printed_mass
    arm = build_model(sy1, "exact", elements=(2, 3))
    before = arm.m_local.copy()
    alt = with_printed_mass(arm)
    assert alt is not arm
    np.testing.assert_array_equal(arm.m_local, before)
    changed = np.zeros((6, 6), bool)
    changed[U2, U2] = changed[V2, TH2] = changed[TH2, V2] = True
    assert np.all(alt.m_local[:, changed] != before[:, changed])
    np.testing.assert_array_equal(alt.m_local[:, ~changed], before[:, ~changed])
    np.testing.assert_array_equal(alt.k_local, arm.k_local)


def test_derived_data_lives_and_dies_with_the_model(sy1):
    import gc
    import weakref
    from taperarm.model.link_axes import link_axes_model
    from taperarm.modal.analysis import natural_frequencies
    from taperarm.transient.kinematics import RigidMotion
    from taperarm.transient.loads import link_axes_inertia_loads
    from taperarm.transient.newmark_fast import mass_plan
    arm = build_model(sy1, "exact", elements=(4, 6))
    lax = link_axes_model(arm)
    assert link_axes_model(arm) is lax
    natural_frequencies(arm, 0.3, 0.5)
    mass_plan(arm)
    link_axes_inertia_loads(arm, RigidMotion.at_rest(np.zeros(2), 0.1, 0.4))
    ref = weakref.ref(arm)
    del arm, lax
    gc.collect()
    assert ref() is None
