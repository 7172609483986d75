"""Inertia loads, Newmark (§2.9) and the fast link-axes path against the dense reference."""
import numpy as np
import pytest

from taperarm.transient.motions import rigid_motion
from taperarm.transient.loads import inertia_loads, inertia_loads_direct, rigid_nodal_accelerations
from taperarm.core.jit import compiler
from taperarm.model.arm import build_model
from taperarm.transient.newmark import NewmarkCoefficients
from taperarm.transient.newmark_fast import backend_name, integrate_fast
from taperarm.transient.profiles import deceleration_time_profile
from taperarm.thesis.quirks import appendix_loads
from taperarm.transient.simulation import simulate


@pytest.fixture(scope="module")
def motion():
    p = deceleration_time_profile(3.0, 2.9, 1)
    return rigid_motion(p, (0.3, 0.5), (np.pi / 2, 1.2), np.array([0.1, 1.5, 2.9]))


@pytest.mark.parametrize("model", ["stepped", "exact"])
def test_consistent_load_is_minus_M_times_rigid_acceleration(model, motion):
    arm = build_model("sy1", model)
    f = inertia_loads(arm, motion)
    a = rigid_nodal_accelerations(arm, motion)
    for i in range(motion.t.size):
        M = arm.mass(motion.theta2[i], motion.relative_angle[i])
        assert np.abs(f[i] + M @ a[i]).max() < 1e-12 * np.abs(f[i]).max()
    assert np.allclose(f, inertia_loads_direct(arm, motion), rtol=0, atol=1e-12 * np.abs(f).max())


def test_appendix_loads_total_force(motion):
    """A1: half of each element's mid-point force to each node, so the nodal x-forces sum to
    -sum(dm a_mid) - m2 a_A - m3 a_B, less the half of element 1's force that falls on the fixed shoulder."""
    from taperarm.transient.kinematics import elbow_acceleration, link1_point_acceleration, link2_point_acceleration

    arm = build_model("sy1", "stepped", thesis=True)
    f = appendix_loads(arm, motion)
    lay, s, el = arm.layout, arm.system, arm.elements
    tx = [lay.link1_node(j)[0] for j in range(1, lay.ne2 + 1)] + [lay.link2_node(j)[0] for j in range(1, lay.ne3 + 1)]
    dm = el.rho * el.A1 * el.length
    xm = el.x_start + 0.5 * el.length
    on1 = el.link == 1
    a1, _ = link1_point_acceleration(motion, xm[on1])
    a2, _ = link2_point_acceleration(motion, s.link1.length, xm[~on1])
    ea, _ = elbow_acceleration(motion, s.link1.length)
    ba, _ = link2_point_acceleration(motion, s.link1.length, np.array([s.link2.length]))
    expected = (-(a1 * dm[on1]).sum(1) - (a2 * dm[~on1]).sum(1) - s.elbow.mass * ea - s.tip.mass * ba[:, 0]
                + 0.5 * dm[0] * a1[:, 0])
    assert np.allclose(f[:, tx].sum(axis=1), expected, rtol=1e-12)


def test_newmark_coefficients():
    c = NewmarkCoefficients(0.005, 0.0025)
    al, de = 0.25 * 1.005**2, 0.505
    assert c.alpha == al and c.delta == de
    a = c.a
    assert a[0] == pytest.approx(1 / (al * 0.0025**2)) and a[5] == pytest.approx(0.0025 / 2 * (de / al - 2))


def test_displacement_and_acceleration_forms_agree():
    kw = dict(model="exact", case="FS", k=1, tm=1.5, tres=0.5, backend="reference", scheme="newmark")
    import taperarm.transient.simulation as transient

    r = simulate("sy1", **kw)
    arm, motion = r.model, r.motion
    f = inertia_loads(arm, motion)
    from taperarm.transient.newmark import integrate_reference

    co = NewmarkCoefficients(arm.system.newmark_gamma, arm.system.dt)
    h1 = integrate_reference(arm, (motion.theta2, motion.relative_angle), f, co, form="displacement",
                             dofs=transient.recorded_dofs(arm))
    h2 = integrate_reference(arm, (motion.theta2, motion.relative_angle), f, co, form="acceleration",
                             dofs=transient.recorded_dofs(arm))
    assert np.abs(h1.a - h2.a).max() < 1e-6 * np.abs(h2.a).max()


@pytest.mark.parametrize("model,case,k,thesis,scheme", [("exact", "FF", 1, True, "newmark"),
                                                        ("stepped", "FR", 1, False, "newmark"),
                                                        ("stepped", "FR", 2, False, "converged")])
def test_fast_path_matches_reference(model, case, k, thesis, scheme):
    """The compiled link-axes loop (extended precision) against the dense double-precision oracle, whose own
    round-off reaches 1.5e-8 of the signal's peak (against an 80-bit run, see newmark.py)."""
    # the plain formulation (tests/test_stiffening.py compares the stiffened fast path with the reference; the
    # dense reference step with the stiffening costs 10x more)
    kw = dict(tm=2.0, tres=1.0, stiffening=False) if scheme == "converged" else dict(stiffening=False)
    ref = simulate("sy1", model, case, k, thesis, backend="reference", scheme=scheme, **kw)
    fast = simulate("sy1", model, case, k, thesis, backend="fast", arm=ref.model, scheme=scheme, **kw)
    assert abs(fast.rms_residual - ref.rms_residual) <= 1e-8 * ref.rms_residual
    assert np.abs(fast.signal - ref.signal).max() <= 2e-8 * np.abs(ref.signal).max()


def test_numpy_fallback_matches_compiled():
    """With a C compiler the step loop is the compiled one (a failed build falls back to numpy with only a
    warning: this catches it), and the numpy loop gives its answer.  Without one both calls would run numpy."""
    if compiler() is None:
        pytest.skip("no C compiler: nothing compiled to compare the numpy loop with")
    assert backend_name() == "compiled"
    r = simulate("sy1", "stepped", "SR", 2, tm=2.0, tres=0.5, scheme="newmark")
    motion = r.motion
    f = inertia_loads(r.model, motion)
    co = NewmarkCoefficients(0.005, 0.0025)
    ang = (motion.theta2, motion.relative_angle)
    from taperarm.transient.simulation import recorded_dofs

    dofs = recorded_dofs(r.model)
    h1 = integrate_fast(r.model, ang, f, co, force_numpy=True, dofs=dofs)
    h2 = integrate_fast(r.model, ang, f, co, dofs=dofs)
    assert np.abs(h1.a - h2.a).max() < 1e-8 * np.abs(h2.a).max()
