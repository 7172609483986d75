"""The reduced model of the optimal-control problem (taperarm.model.reduced) and its simulation (taperarm.optimal.shooting)."""
import numpy as np
import pytest
import scipy.linalg as sla

import taperarm.transient.motions as motions
import taperarm.optimal as optimal
import taperarm.model.reduced as reduced
import taperarm.optimal.shooting as shooting
from taperarm.model import geometric
from taperarm.model.link_axes import link_axes_model
from taperarm.model.arm import build_model

MOVE_FR = np.deg2rad([90.0, 170.0])


@pytest.fixture(scope="module")
def arm():
    return build_model("sy1", "exact")


@pytest.fixture(scope="module")
def red_fr(arm):
    return reduced.reduce(arm, 0.0, MOVE_FR[1], 3, stiffening=False)


@pytest.fixture(scope="module")
def red_fr_stiffened(arm):
    return reduced.reduce(arm, 0.0, MOVE_FR[1], 3, stiffening=True)


def test_stiffness_in_relative_coordinates_does_not_depend_on_the_pose(arm):
    frame = reduced.RelativeFrame(arm)
    K0 = frame.relative_matrices(0.0)[0]
    for phi in (0.3, 1.7, 2.97, -2.0):
        K, M = frame.relative_matrices(phi)
        assert np.abs(K - K0).max() <= 1e-12 * np.abs(K0).max()
        assert np.abs(M - frame.relative_matrices(0.0)[1]).max() > 1e-3  # the mass does


def test_relative_transform_derivatives_are_the_derivatives(arm):
    lax = link_axes_model(arm)
    phi, h = 0.7, 1e-5
    T = [reduced.relative_transform(lax, phi + s * h) for s in (-1, 0, 1)]
    np.testing.assert_allclose((T[2] - T[0]) / (2 * h), reduced.relative_transform(lax, phi, 1), atol=1e-9)
    np.testing.assert_allclose((T[2] - 2 * T[1] + T[0]) / h**2, reduced.relative_transform(lax, phi, 2), atol=1e-4)


def test_fourier_components_reproduce_the_projection_at_any_angle(arm, red_fr):
    for phi in (0.123, 2.5, -1.1):
        direct = reduced._projected_terms(reduced.RelativeFrame(arm), red_fr.basis, phi)
        B = reduced.trig(phi)
        M = reduced.combine(red_fr.mass, B)
        np.testing.assert_allclose(M, direct["mass"], atol=1e-12 * np.abs(M).max())
        for m in ("a2", "w3w3"):
            S = reduced.combine(red_fr.position[m], B)
            np.testing.assert_allclose(S, direct[f"p:{m}"], atol=1e-12 * np.abs(S).max())
        F = reduced.combine(red_fr.load["w2w2"], B)
        np.testing.assert_allclose(F, direct["f:w2w2"], atol=1e-12 * np.abs(F).max())


def test_stiffened_fourier_components_are_the_projected_geometric_stiffness(arm, red_fr, red_fr_stiffened):
    """With stiffening, S_m of each monomial of the axial forces (ω2², α2, ω3², α3) gains exactly
    (T X)ᵀ K_G,m(φ) (T X) at any angle (the Fourier components are exact: K_G,m is of degree <= 3 in φ);
    everything else, and the basis, is the unstiffened model's, bit for bit."""
    lax = link_axes_model(arm)
    st, plain = red_fr_stiffened, red_fr
    assert st.stiffening and not plain.stiffening
    assert np.array_equal(st.basis, plain.basis) and np.array_equal(st.mass, plain.mass)
    for part in ("velocity", "load"):
        assert all(np.array_equal(getattr(st, part)[m], A) for m, A in getattr(plain, part).items())
    assert set(st.position) == set(plain.position)
    for m in set(plain.position) - set(reduced.GEOMETRIC):
        assert np.array_equal(st.position[m], plain.position[m]), m
    for phi in (0.123, 2.5, -1.1):
        B = reduced.trig(phi)
        T = reduced.relative_transform(lax, phi) @ st.basis
        for m, unit in reduced.GEOMETRIC.items():
            direct = T.T @ geometric.link_axes_geometric_stiffness(arm, phi, *unit) @ T
            got = reduced.combine(st.position[m], B) - reduced.combine(plain.position[m], B)
            np.testing.assert_allclose(got, direct, atol=1e-12 * np.abs(direct).max())


@pytest.mark.parametrize("stiffening", [False, True])
def test_reduced_equation_is_the_link_axes_equation_projected(arm, red_fr, red_fr_stiffened, stiffening):
    """Residual of the reduced equation = (T X)ᵀ × the link-axes equation's residual (module docstring of
    taperarm.model.link_axes) for q = T X η and its time derivatives, at a random state and joint motion; with
    stiffening the link-axes equation has K_h + K_G,h (K_G,h = P K_G Pᵀ of the rates, Rayleigh damping of K_h
    alone, as in the full model's transient)."""
    if stiffening:
        red_fr = red_fr_stiffened
    lax = link_axes_model(arm)
    rng = np.random.default_rng(1)
    r = red_fr.size
    eta, etad, etadd = rng.normal(size=(3, r))
    phi, w2, a2, w3, a3 = 1.3, 0.8, -2.0, 1.9, 3.1
    phid, phidd = w3 - w2, a3 - a2
    X = red_fr.basis
    T, Tp, Tpp = (reduced.relative_transform(lax, phi, d) @ X for d in range(3))
    q = T @ eta
    qd = T @ etad + phid * Tp @ eta
    qdd = T @ etadd + 2 * phid * Tp @ etad + (phidd * Tp + phid**2 * Tpp) @ eta
    M, K = lax.mass(phi), lax.stiffness(phi)
    a, b = lax.rayleigh
    C = a * M + b * K
    J1, J2 = lax.generator(1), lax.generator(2)
    E1, E2 = lax.translations(1), lax.translations(2)
    Om, Omd, Om2 = w2 * J1 + w3 * J2, a2 * J1 + a3 * J2, -(w2**2 * E1 + w3**2 * E2)
    rigid = sum(reduced._rigid_patterns(lax, phi)[i] * z for i, z in enumerate((w2**2, a2, w3**2, a3)))
    KG = geometric.link_axes_geometric_stiffness(arm, phi, w2, a2, w3, a3) if stiffening else 0
    full = M @ qdd + (2 * M @ Om + C) @ qd + (M @ (Omd + Om2) + C @ Om + K + KG) @ q + M @ rigid
    expected = T.T @ full
    got = reduced.residual_force(red_fr, phi, w2, a2, w3, a3, eta, etad, etadd)
    np.testing.assert_allclose(got, expected, atol=1e-9 * np.abs(expected).max())


def test_reduced_basis_has_no_stiff_directions_along_the_move(arm, red_fr):
    """In relative coordinates the 3-pose basis stays below 1 kHz over the whole move FR; the same shapes
    in plain link axes (q = T(φ_pose) z) reach several kHz (link 2's axial stiffness through the elbow)."""
    lax = link_axes_model(arm)
    Kr = red_fr.stiffness
    phis = [0.0, MOVE_FR[1] / 2, MOVE_FR[1]]
    frame = reduced.RelativeFrame(arm)
    Kz = frame.relative_matrices(0.0)[0]
    plain = np.hstack([reduced.relative_transform(lax, p)
                       @ sla.eigh(Kz, frame.relative_matrices(p)[1], subset_by_index=[0, 2])[1] for p in phis])
    worst_relative, worst_plain = 0.0, 0.0
    for phi in np.linspace(0.0, MOVE_FR[1], 7):
        Mr = reduced.combine(red_fr.mass, reduced.trig(phi))
        worst_relative = max(worst_relative, np.sqrt(sla.eigh(Kr, Mr, eigvals_only=True).max()) / (2 * np.pi))
        Kp, Mp = plain.T @ lax.stiffness(phi) @ plain, plain.T @ lax.mass(phi) @ plain
        g, U = np.linalg.eigh(Mp)
        W = U[:, g > 1e-9 * g.max()] / np.sqrt(g[g > 1e-9 * g.max()])
        worst_plain = max(worst_plain, np.sqrt(np.linalg.eigvalsh(W.T @ Kp @ W).max()) / (2 * np.pi))
    assert worst_relative < 1000.0, worst_relative
    assert worst_plain > 5000.0, worst_plain


def test_kinematic_map_is_the_exact_piecewise_jerk_motion():
    grid = shooting.Grid(2.0, 12, 3, 3)
    rng = np.random.default_rng(3)
    jerk = rng.normal(size=grid.controls)
    t = np.linspace(0, 2.0, 57)
    K = shooting.kinematic_map(grid, t)
    tc = grid.control_nodes()
    Kn = shooting.kinematic_map(grid, tc)
    m = motions.piecewise_jerk_motion(tc, np.vstack([Kn[0] @ jerk] * 2), np.vstack([Kn[1] @ jerk] * 2),
                                      np.vstack([Kn[2] @ jerk] * 2), np.vstack([jerk] * 2))
    p_, w_, a_ = m.sample(t[:-1])
    for i, ref in enumerate((p_[0], w_[0], a_[0])):
        np.testing.assert_allclose(K[i][:-1] @ jerk, ref, atol=1e-12)


def test_radau_simulation_converges_at_fifth_order(red_fr):
    """The reduced response to one minimum-jerk FR move (the same 20 jerk intervals) integrated on 80,
    160 and 320 Radau intervals against 640: the energy error drops ~2^5 per halving."""
    limits = optimal.Limits((2.0, 3.0), (3.0, 5.0))

    def energy(n):
        s = optimal.OcpSettings(intervals=n, control_every=n // 20)
        return optimal.reduced_energy_of(red_fr, (0.0, 0.0), MOVE_FR, 3.0, limits, s)[1]

    ref = energy(640)
    errors = [abs(energy(n) / ref - 1) for n in (80, 160, 320)]
    print("energy errors", errors)
    assert errors[0] < 0.02, errors  # the default grid
    assert errors[1] < errors[0] / 16 and errors[2] < errors[1] / 16, errors


def test_motion_end_state_is_the_ocp_simulation_on_the_ocp_grid(red_fr_stiffened):
    """shooting.motion_end_state (any joint motion, piece by piece) on a piecewise-jerk motion with the OCP's
    intervals per control piece is the OCP's own simulation (stiffened model: the same collocation)."""
    limits = optimal.Limits((2.0, 3.0), (3.0, 5.0))
    s = optimal.OcpSettings(intervals=40, control_every=4)  # 10 pieces of 0.3 s, 4 intervals each
    motion, E = optimal.reduced_energy_of(red_fr_stiffened, (0.0, 0.0), MOVE_FR, 3.0, limits, s)
    eta, etad = shooting.motion_end_state(red_fr_stiffened, motion, 0.0, rate=4 / 0.3 * (1 - 1e-9))
    assert reduced.terminal_energy(red_fr_stiffened, eta, etad) == pytest.approx(E, rel=1e-9)
