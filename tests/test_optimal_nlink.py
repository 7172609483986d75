"""Optimal profiles of an arm of N links: the reduced model of N links (taperarm.model.reduced, relative coordinates
of every link), its OCP (taperarm.optimal) and one three-link optimum verified by the full model.  The arm3 model
here is coarse (4 exact elements per link: the exact element is mesh-converged there for this move,
docs/guide/n-link.md)."""
import numpy as np
import pytest

import taperarm.model.reduced as reduced
import taperarm.optimal as optimal
from taperarm.core.errors import TaperarmError
from taperarm.model.assembly import banded_to_dense
from taperarm.model import geometric, link_axes
from taperarm.model.arm import build_model
from taperarm.modal.analysis import first_natural_frequency
from taperarm.optimal import gradients, shooting
from taperarm.transient.motion_file import read_profile, save_motion
from taperarm.transient.simulation import simulate_motion

START3 = np.zeros(3)
MOVE3 = np.deg2rad([60.0, 90.0, 45.0])


@pytest.fixture(scope="module")
def arm3():
    return build_model("arm3", "exact", elements=(4, 4, 4))


@pytest.fixture(scope="module")
def red3(arm3):
    return reduced.reduce(arm3, START3[1:], MOVE3[1:])


@pytest.fixture(scope="module")
def sy1():
    return build_model("sy1", "exact", elements=(6, 12))


# ------------------------------------------------------------------------ two links: the N-link pieces reduce to them
def test_the_n_link_pieces_of_a_two_link_arm_are_the_two_link_ones(sy1):
    """On sy1 each N-link piece of the reduced model (relative transform, banded link-axes pencil, rigid patterns,
    geometric stiffness, the least-squares fit in the pair angle) gives the two-link construction's values."""
    lax = link_axes.link_axes_model(sy1)
    for phi in (0.0, 0.7, 2.9, -1.3):
        ops = reduced.relative_operators(sy1, phi)
        assert np.array_equal(ops.T, reduced.relative_transform(lax, phi))
        assert np.array_equal(ops.first[1], reduced.relative_transform(lax, phi, 1))
        assert np.array_equal(ops.first[0], -reduced.relative_transform(lax, phi, 1))
        assert np.array_equal(ops.second[(1, 1)], reduced.relative_transform(lax, phi, 2))
        assert np.array_equal(ops.second[(0, 1)], -reduced.relative_transform(lax, phi, 2))
        Mb, Kb = (banded_to_dense(x) for x in link_axes.banded_pencil(sy1, [phi]))
        np.testing.assert_allclose(Mb, lax.mass(phi), rtol=0, atol=1e-14 * np.abs(Mb).max())
        np.testing.assert_allclose(Kb, lax.stiffness(phi), rtol=0, atol=1e-14 * np.abs(Kb).max())
        for a, b in zip(link_axes.rigid_patterns(sy1, [phi]), reduced._rigid_patterns(lax, phi)):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-14)
        rates = (0.8, -2.0, 1.9, 3.1)
        KG = geometric.link_axes_geometric_stiffness(sy1, phi, *rates)
        assert np.array_equal(geometric.link_axes_geometric_stiffness_at(sy1, [phi], rates[0::2], rates[1::2]), KG)
    X = reduced.reduce(sy1, 0.0, np.deg2rad(170.0), stiffening=False).basis
    frame = reduced.RelativeFrame(sy1)
    exact = reduced.fourier_components(lambda p: reduced._projected_terms(frame, X, p))
    fitted = reduced.pose_components(lambda p: reduced._projected_terms(frame, X, p[0]),
                                     reduced.TWO_LINK_FREQUENCIES, 1)
    for key in ("mass", "v:w3", "p:w2w3", "f:a2"):
        np.testing.assert_allclose(fitted[key], exact[key], rtol=0, atol=1e-10 * np.abs(exact[key]).max())


def test_the_pair_angles_hold_every_term_and_a_wrong_basis_is_refused(arm3, red3):
    """The matrices of three links are trigonometric polynomials of degree 1 in the pair angles q2, q3, q2 + q3
    (the fit is checked inside ``reduce``); without the pair q2 + q3 the fit is refused in one line."""
    assert reduced.frequencies_of(3) == ((1, 0), (1, 1), (0, 1)) and red3.mass.shape[0] == 7
    frame = reduced.RelativeFrame(arm3)
    with pytest.raises(TaperarmError, match="is not a trigonometric polynomial of the pair angles"):
        reduced.pose_components(lambda p: reduced._projected_terms(frame, red3.basis, p), ((1, 0), (0, 1)), 2)


# ------------------------------------------------------------------------ three links: the reduced equation
def test_three_link_relative_transform_derivatives_are_the_derivatives(arm3):
    """T_[i] = ∂T/∂ψ_i: moving link i's absolute angle alone is q_i + h, q_(i+1) - h."""
    q, h = np.array([0.7, -1.1]), 1e-5
    ops = reduced.relative_operators(arm3, q)

    def shifted(i, s):
        d = np.zeros(3)
        d[i] = s
        return reduced.relative_operators(arm3, q + np.diff(d)).T  # (q2, q3) from (ψ1, ψ2, ψ3) shifts

    for i in range(3):
        np.testing.assert_allclose((shifted(i, h) - shifted(i, -h)) / (2 * h), ops.first[i], atol=1e-9)
        second = (shifted(i, h) - 2 * ops.T + shifted(i, -h)) / h**2
        np.testing.assert_allclose(second, ops.second[(i, i)], atol=1e-4)


def test_three_link_reduced_equation_is_the_projected_link_axes_equation(arm3, red3):
    """Along a quadratic path of the joints and of η, Tᵀ (M_h q̈ + (2 M_h Ω + C_h) q̇ + (M_h (Ω̇ + Ω²) + C_h Ω
    + K_h + K_G) q + M_h r) with q = T(φ(t)) X η(t) differentiated numerically in time is the reduced equation's
    residual (the stiffened model: every term of :func:`reduced._projected_terms` and the geometric ones)."""
    rng = np.random.default_rng(3)
    r = red3.size
    X = red3.basis
    eta0, etad, etadd = rng.normal(size=(3, r))
    psi0, om, al = np.array([0.2, 1.0, 0.4]), np.array([0.8, -1.3, 2.1]), np.array([-2.0, 1.5, 3.0])

    def q_at(t):
        psi = psi0 + om * t + al * t**2 / 2
        return reduced.relative_operators(arm3, np.diff(psi)).T @ X @ (eta0 + etad * t + etadd * t**2 / 2)

    h = 1e-4
    q, qd, qdd = q_at(0.0), (q_at(h) - q_at(-h)) / (2 * h), (q_at(h) - 2 * q_at(0.0) + q_at(-h)) / h**2
    rel = np.diff(psi0)
    frame = reduced.RelativeFrame(arm3)
    M, K = frame.matrices(rel)
    a, b = frame.rayleigh
    C = a * M + b * K
    J = frame.generators
    Om = sum(w * Ji for w, Ji in zip(om, J))
    Omd = sum(x * Ji for x, Ji in zip(al, J))
    Om2 = -sum(w**2 * frame.translations(i) for i, w in enumerate(om))
    patterns = link_axes.rigid_patterns(arm3, rel)
    rigid = sum(patterns[2 * i] * om[i] ** 2 + patterns[2 * i + 1] * al[i] for i in range(3))
    KG = geometric.link_axes_geometric_stiffness_at(arm3, rel, om, al)
    full = M @ qdd + (2 * M @ Om + C) @ qd + (M @ (Omd + Om2) + C @ Om + K + KG) @ q + M @ rigid
    T = reduced.relative_operators(arm3, rel).T
    expected = X.T @ T.T @ full
    kin = [*rel] + [x for pair in zip(om, al) for x in pair]
    t = reduced.terms_at_joints(red3, [np.array([v]) for v in kin])
    got = t.mass[0] @ etadd + t.damping[0] @ etad + t.stiffness[0] @ eta0 - t.load[0]
    np.testing.assert_allclose(got, expected, atol=2e-6 * np.abs(expected).max())


def test_three_link_energy_gradient_is_the_central_difference(red3):
    """∂E/∂jerks of a three-link OCP grid (5 controls per joint) against central differences, to 1e-6."""
    rng = np.random.default_rng(7)
    jerks = rng.normal(scale=2.0, size=(3, 5))
    E, grad = gradients.jerk_energy_gradient(red3, 1.5, jerks, START3[1:])
    x0, step = jerks.ravel(), 1e-4
    fd = np.empty_like(x0)
    for i in range(x0.size):
        e = np.zeros_like(x0)
        e[i] = step
        fd[i] = (gradients.jerk_energy_gradient(red3, 1.5, (x0 + e).reshape(3, -1), START3[1:])[0]
                 - gradients.jerk_energy_gradient(red3, 1.5, (x0 - e).reshape(3, -1), START3[1:])[0]) / (2 * step)
    assert E > 0
    np.testing.assert_allclose(grad.ravel(), fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())


def test_point_kinematics_sum_the_joints_into_the_links_rates():
    grid = shooting.Grid(2.0, 8, 2, 3)
    x = np.random.default_rng(1).normal(size=3 * grid.controls)
    offset, K = shooting.point_kinematics(grid, np.array([0.3, -0.2]))
    kin = offset + K @ x
    A = shooting.kinematic_map(grid, grid.collocation_times())
    joint = [np.stack([A[d] @ x[j * grid.controls:(j + 1) * grid.controls] for d in range(3)]) for j in range(3)]
    np.testing.assert_allclose(kin[0], 0.3 + joint[1][0])
    np.testing.assert_allclose(kin[1], -0.2 + joint[2][0])
    np.testing.assert_allclose(kin[6], joint[0][1] + joint[1][1] + joint[2][1])  # link 3's ω
    np.testing.assert_allclose(kin[7], joint[0][2] + joint[1][2] + joint[2][2])  # link 3's α


# ------------------------------------------------------------------------ three links: an optimum on the full model
@pytest.fixture(scope="module")
def optimum3(arm3):
    tm = 1.5
    f1 = first_natural_frequency(arm3, tuple(START3 + MOVE3))
    base = optimal.baseline_motions(arm3, START3, MOVE3, tm, f1)
    limits = optimal.default_limits(base)
    sol = optimal.solve_ocp(arm3, START3, MOVE3, tm, limits)
    return sol, base, limits


def test_three_link_optimum_verified_by_the_full_model(arm3, optimum3):
    """arm3, 0,0,0 by 60,90,45 deg in 1.5 s: the optimum, on the full model (reference backend, stiffened), within
    the limits and below 10 % of the baselines that come closest (ZV overall, trapezoid k = 2 within the limits,
    in the full comparison of docs/guide/n-link.md, whose command runs all of them)."""
    sol, base, limits = optimum3
    assert sol.status == "Solve_Succeeded" and sol.motion.joints == 3
    speed, accel = sol.motion.peaks(1e-4)
    assert limits.admit(speed, accel)
    end = sol.motion.final_rotation
    np.testing.assert_allclose(end, MOVE3, atol=1e-9)

    def rms(motion):
        return simulate_motion(arm3, motion, tuple(START3), 5.0, backend="reference", stiffening=True).rms_residual

    opt = rms(sol.motion)
    for name in ("zv", "trapezoid_k2"):
        assert opt <= 0.1 * rms(base[name]), name


def test_three_link_profile_saves_with_n_joint_columns(tmp_path, arm3, optimum3):
    """The saved optimum has the columns t, theta1..theta3, omega1..omega3 and reads back as the same motion."""
    sol = optimum3[0]
    path = tmp_path / "opt3.csv"
    save_motion(path, sol.motion, (0.1, 0.2, 0.3), arm3.system.dt / 8)
    assert path.read_text().splitlines()[0] == "t,theta1,theta2,theta3,omega1,omega2,omega3"
    saved = read_profile(path)
    assert saved.start == pytest.approx((0.1, 0.2, 0.3), abs=1e-15) and saved.motion.joints == 3
    t = np.linspace(0.0, sol.motion.tm, 301)
    np.testing.assert_allclose(saved.motion.sample(t)[0], sol.motion.sample(t)[0], atol=1e-6)
    np.testing.assert_allclose(saved.move_deg, np.rad2deg(MOVE3), atol=1e-9)
