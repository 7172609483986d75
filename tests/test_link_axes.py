"""The equations in link axes (taperarm.model.link_axes) are the global model's, transformed exactly."""
import numpy as np
import pytest

import taperarm.model.link_axes as la
from taperarm.model.axes import global_to_link_axes, link_axes_matrix
import taperarm.transient.loads as loads
from taperarm.model.arm import build_model
from taperarm.transient.motions import poly7_motion, rigid_motion_of


@pytest.fixture(scope="module")
def arm():
    return build_model("sy1", "exact", elements=(4, 6))


@pytest.mark.parametrize("theta2, phi", [(0.3, 1.1), (-1.0, 2.9), (2.0, -0.4)])
def test_link_axes_matrices_equal_rotated_global_ones(arm, theta2, phi):
    lax = la.link_axes_model(arm)
    P = link_axes_matrix(arm.layout, theta2, theta2 + phi)
    M, K, _ = arm.matrices(theta2, phi)
    np.testing.assert_allclose(P @ M @ P.T, lax.mass(phi), rtol=0, atol=1e-13 * np.abs(M).max())
    np.testing.assert_allclose(P @ K @ P.T, lax.stiffness(phi), rtol=0, atol=1e-13 * np.abs(K).max())


def test_consistent_loads_are_minus_mass_times_rigid_accelerations(arm):
    lax = la.link_axes_model(arm)
    t = np.linspace(0.0, 1.5, 16)
    motion = rigid_motion_of(poly7_motion(1.5, (1.2, 2.5)), (0.2, 0.3), t)
    f = loads.inertia_loads(arm, motion)
    fh = global_to_link_axes(arm.layout, f, motion.theta2, motion.link2_angle)
    z = la.rigid_coefficients(motion.relative_angle, motion.omega2, motion.alpha2, motion.link2_omega,
                              motion.link2_alpha)
    rh = np.einsum("jt,jn->tn", z, lax.patterns)
    pred = -np.stack([lax.mass(p) @ r for p, r in zip(motion.relative_angle, rh)])
    np.testing.assert_allclose(pred, fh, rtol=0, atol=1e-12 * np.abs(fh).max())


def test_link_axes_equation_matches_global_equation(arm):
    """P (M ü + C u̇ + K u) = M_h q̈ + (2 M_h Ω + C_h) q̇ + (M_h (Ω̇ + Ω²) + C_h Ω + K_h) q for q = P u,
    checked with central differences on a smooth u(t) and motion θ(t)."""
    lax = la.link_axes_model(arm)
    n = lax.n
    A = np.random.default_rng(0).normal(size=(n, 3)) * 1e-3

    def u(t):
        return A @ np.array([np.sin(3 * t), np.cos(2 * t), t**2])

    def th2(t):
        return 0.3 + 0.8 * t + 0.5 * t**2

    def phi(t):
        return 0.2 + 1.1 * t - 0.3 * t**3

    def q(t):
        return link_axes_matrix(arm.layout, th2(t), th2(t) + phi(t)) @ u(t)

    h = 1e-4

    def d1(f, t):
        return (f(t + h) - f(t - h)) / (2 * h)

    def d2(f, t):
        return (f(t + h) - 2 * f(t) + f(t - h)) / h**2

    t = 0.7
    M, K, C = arm.matrices(th2(t), phi(t))
    lhs_global = M @ d2(u, t) + C @ d1(u, t) + K @ u(t)
    w2, w3 = d1(th2, t), d1(th2, t) + d1(phi, t)
    a2, a3 = d2(th2, t), d2(th2, t) + d2(phi, t)
    J1, J2 = lax.generator(1), lax.generator(2)
    Om = w2 * J1 + w3 * J2
    Om_dot = a2 * J1 + a3 * J2
    Om_sq = -(w2**2 * lax.translations(1) + w3**2 * lax.translations(2))
    np.testing.assert_allclose(Om @ Om, Om_sq, atol=1e-12)
    Mh, Kh = lax.mass(phi(t)), lax.stiffness(phi(t))
    Ch = lax.rayleigh[0] * Mh + lax.rayleigh[1] * Kh
    lhs_link = Mh @ d2(q, t) + (2 * Mh @ Om + Ch) @ d1(q, t) + (Mh @ (Om_dot + Om_sq) + Ch @ Om + Kh) @ q(t)
    P = link_axes_matrix(arm.layout, th2(t), th2(t) + phi(t))
    assert np.abs(P @ lhs_global - lhs_link).max() < 1e-8 * np.abs(lhs_link).max()
