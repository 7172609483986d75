"""The geometric (centrifugal) stiffening, opt-in (taperarm.model.geometric, modal.analysis.rotating_modes,
transient.stiffening): the runtime axial forces against the derivation and against the whole arm's d'Alembert
resultant, K_G against the classic beam-column matrix, the rotating cantilever against its exact continuum
solution (the Southwell coefficient), nothing changes at rest, and the transient against the nonlinear
reference."""
import functools

import numpy as np
import pytest
import scipy.optimize
import sympy as sp

from derive import geometric_stiffness as gs
from derive import tapered_element as te
from taperarm import build_model, load_system
from taperarm.core.errors import TaperarmError
from taperarm.modal.analysis import natural_modes, rotating_modes
from taperarm.model import element, geometric
from taperarm.model.system_edit import with_parameters
from taperarm.core.jit import compiler
from taperarm.model.axes import link_axes_to_global
from taperarm.model.poses import load_case
from taperarm.transient import newmark_fast, simulate
from taperarm.transient import stiffening as stiffening_module
from taperarm.transient.converged import integrate_motion
from taperarm.transient.kinematics import RigidMotion, link1_point_acceleration, link2_point_acceleration
from taperarm.transient.loads import link_axes_inertia_loads
from taperarm.transient.motions import grid_rigid_motion, trapezoid_motion
from taperarm.transient.newmark import NewmarkCoefficients, integrate_reference
from taperarm.transient.newmark_fast import integrate_fast
from taperarm.transient.profiles import TrapezoidalProfile, deceleration_time_profile
from taperarm.transient.simulation import recorded_dofs, target_f1


@pytest.fixture(scope="module")
def sy1_exact():
    return build_model("sy1", model="exact")


# ------------------------------------------------------------------------------------------ the axial force
@pytest.mark.parametrize("alpha", [0.0, -0.4, 1e-7, 0.3, -0.0227])
def test_axial_force_coefficients_match_the_derivation(alpha):
    """The numpy coefficients are derive's symbolic ones (Eq. 1 of derive/geometric_stiffness.py)."""
    case = dict(rho=2700.0, A1=4.8e-4, L=0.0144, a0x=-2.7, a1x=-0.13, N2=2.0)
    syms = [te.rho, te.A1, te.L, te.alpha, te.a0x, te.a1x, gs.N2]
    f = sp.lambdify(syms, sp.Matrix(gs.axial_force_coefficients()), modules="mpmath")
    import mpmath as mp
    mp.mp.dps = 40
    ref = np.array([float(v) for v in f(*(mp.mpf(x) for x in (case["rho"], case["A1"], case["L"], alpha,
                                                              case["a0x"], case["a1x"], case["N2"])))])
    got = geometric.axial_force_coefficients(case["rho"], case["A1"], case["L"], alpha, case["a0x"], case["a1x"],
                                             case["N2"])
    assert np.max(np.abs(got - ref)) <= 1e-14 * np.max(np.abs(ref))


def _gauss(model, link, nq=4):
    """Quadrature points (distance from the link's joint) and weights rho A dx of every element of ``link``."""
    el = model.elements
    g, w = np.polynomial.legendre.leggauss(nq)
    s, w = (g + 1) / 2, w / 2
    on = el.link == link
    x = el.x_start[on, None] + s[None, :] * el.length[on, None]
    dm = el.rho * el.A1[on, None] * (1 + el.alpha[on, None] * s[None, :]) * el.length[on, None] * w[None, :]
    return x.ravel(), dm.ravel()


def test_axial_forces_balance_the_inertia_of_the_outboard_arm(sy1_exact):
    """At the shoulder, link 1's axial force is the d'Alembert resultant of everything outboard projected on
    link 1's axis (independent quadrature of Eq. 2.17); at the elbow link 2's is that of link 2 and m3 on
    link 2's axis; the force is continuous between elements and -m3 a_p at the tip."""
    m, s = sy1_exact, sy1_exact.system
    th2, phi, w2, a2, w3, a3 = 0.4, 1.1, 1.3, -2.0, 0.7, 3.1
    motion = RigidMotion.two_link(*(np.array([v]) for v in (0.0, th2, th2 + phi, w2, w3, a2, a3)))
    n = geometric.axial_forces(m, phi, w2, a2, w3, a3)
    x1, dm1 = _gauss(m, 1)
    x2, dm2 = _gauss(m, 2)
    a1 = np.stack(link1_point_acceleration(motion, x1))[:, 0]  # (2, nq) global
    a2g = np.stack(link2_point_acceleration(motion, s.link1.length, x2))[:, 0]
    aA = np.stack(link1_point_acceleration(motion, np.array([s.link1.length])))[:, 0, 0]
    aB = np.stack(link2_point_acceleration(motion, s.link1.length, np.array([s.link2.length])))[:, 0, 0]
    e1 = np.array([np.cos(th2), np.sin(th2)])
    e2 = np.array([np.cos(th2 + phi), np.sin(th2 + phi)])
    F2 = -(a2g @ dm2) - s.tip.mass * aB  # the inertia resultant of link 2 and m3
    F1 = -(a1 @ dm1) - s.elbow.mass * aA + F2
    assert n[0, 0] == pytest.approx(F1 @ e1, rel=1e-12)
    assert n[m.layout.ne2, 0] == pytest.approx(F2 @ e2, rel=1e-12)
    ends, starts = n.sum(axis=1), n[:, 0]  # N(s = 1), N(s = 0) of every element
    inner = np.r_[0:m.layout.ne2 - 1, m.layout.ne2:m.elements.count - 1]
    assert np.max(np.abs(ends[inner] - starts[inner + 1])) <= 1e-13 * np.max(np.abs(n))
    assert ends[-1] == pytest.approx(-s.tip.mass * (aB @ e2), rel=1e-12)


def test_straight_arm_spinning_root_force_is_the_first_moment(sy1_exact):
    """N at the shoulder of the stretched arm spinning at w: w^2 times the first mass moment about O."""
    m, s = sy1_exact, sy1_exact.system
    w = 2.0
    n = geometric.axial_forces(m, 0.0, w, 0.0, w, 0.0)
    x1, dm1 = _gauss(m, 1)
    x2, dm2 = _gauss(m, 2)
    l2, l3 = s.link1.length, s.link2.length
    first = dm1 @ x1 + dm2 @ (l2 + x2) + s.elbow.mass * l2 + s.tip.mass * (l2 + l3)
    assert n[0, 0] == pytest.approx(w * w * first, rel=1e-12)


# ------------------------------------------------------------------------------------------ K_G
def test_uniform_link_under_constant_force_is_the_classic_matrix():
    """K_G of link elements under a constant N (n0 only), assembled at a pose, equals the classic beam-column
    matrix N/(30 L) [36, 3L, -36, 3L; 3L, 4L^2, -3L, -L^2; ...] rotated and assembled by hand."""
    m = build_model("sy2", model="stepped", elements=(3, 4))
    N = 7.5
    coeffs = np.zeros((m.elements.count, 4))
    coeffs[:, 0] = N
    th2, th3 = 0.3, -0.8
    got = m.assemble(geometric.local_geometric_stiffness(m, coeffs), th2, th3)
    want = np.zeros_like(got)
    for e, (L, link) in enumerate(zip(m.elements.length, m.elements.link)):
        kb = N / (30 * L) * np.array([[36, 3 * L, -36, 3 * L], [3 * L, 4 * L * L, -3 * L, -L * L],
                                      [-36, -3 * L, 36, -3 * L], [3 * L, -L * L, -3 * L, 4 * L * L]])
        k6 = np.zeros((6, 6))
        k6[np.ix_([1, 2, 4, 5], [1, 2, 4, 5])] = kb
        psi = th2 if link == 1 else th2 + th3
        c, s = np.cos(psi), np.sin(psi)
        T = np.kron(np.eye(2), np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]]))
        kg = T.T @ k6 @ T
        dofs = m.element_dofs[e]
        keep = dofs >= 0
        want[np.ix_(dofs[keep], dofs[keep])] += kg[np.ix_(keep, keep)]
    assert np.max(np.abs(got - want)) <= 1e-13 * np.max(np.abs(want))
    # the precomputed components are the kernel itself
    direct = element.geometric_stiffness(m.elements.length, np.array([N, 1.0, -2.0, 0.5]))
    comb = geometric.local_geometric_stiffness(m, np.broadcast_to([N, 1.0, -2.0, 0.5], (m.elements.count, 4)))
    assert np.max(np.abs(direct - comb)) <= 1e-13 * np.max(np.abs(direct))


def test_at_rest_nothing_changes(sy1_exact):
    """At rest the axial forces and K_G are exactly zero, and the frequencies with stiffening are bit-identical."""
    assert not np.any(geometric.geometric_stiffness(sy1_exact, 0.3, 1.2))
    at_rest = natural_modes(sy1_exact, 0.3, 1.2, 4, shapes=False).frequencies_hz
    for kw in (dict(stiffening=True), dict(speeds=(0.0, 0.0), stiffening=True), dict(speeds=(0.0, 0.0))):
        assert np.array_equal(natural_modes(sy1_exact, 0.3, 1.2, 4, shapes=False, **kw).frequencies_hz, at_rest)
    # the quadratic eigenproblem of the spinning arm tends to the symmetric one
    slow = rotating_modes(sy1_exact, 0.3, 1.2, (1e-9, 0.0), 4).frequencies_hz
    assert np.max(np.abs(slow / at_rest - 1)) <= 1e-8


# ------------------------------------------------------------------------------------------ Southwell
def _series_determinant(beta, lam2, terms=120):
    """The frequency determinant of the uniform rotating cantilever, zero hub radius, by the power series of
    Wright, Smith, Thompson & Green (1982): v'''' - (lam2/2)((1 - x^2) v')' = beta v on [0, 1],
    v(0) = v'(0) = 0, v''(1) = v'''(1) = 0 (beta = mu^2 of the flapwise problem)."""
    cols = []
    for c2, c3 in ((1.0, 0.0), (0.0, 1.0)):
        c = np.zeros(terms + 4)
        c[2], c[3] = c2, c3
        for k in range(terms):
            c[k + 4] = ((0.5 * lam2 * ((k + 2) * (k + 1) * c[k + 2] - k * (k + 1) * c[k]) + beta * c[k])
                        / ((k + 4) * (k + 3) * (k + 2) * (k + 1)))
        k = np.arange(c.size)
        cols.append((np.sum(k * (k - 1) * c), np.sum(k * (k - 1) * (k - 2) * c)))
    return cols[0][0] * cols[1][1] - cols[0][1] * cols[1][0]


def _flap_mu(lam):
    """The first flapwise frequency parameter mu = w sqrt(rho A L^4 / EI) at the speed parameter lam."""
    f = lambda b: _series_determinant(b, lam * lam)  # noqa: E731
    grid = np.linspace(1.0, 200.0, 400)
    v = np.array([f(b) for b in grid])
    i = int(np.flatnonzero(v[:-1] * v[1:] < 0)[0])
    return float(np.sqrt(scipy.optimize.brentq(f, grid[i], grid[i + 1], xtol=1e-13)))


def test_rotating_cantilever_series_is_the_classic_solution():
    """The series gives 1.8751^2 at rest, the tabulated first flapwise values (3.6816 at lam = 1, 4.1373 at 2,
    11.2023 at 10) and the Southwell coefficient d(mu^2)/d(lam^2) = 1.1933 of the first mode."""
    assert _flap_mu(0.0) == pytest.approx(1.8751040687119611**2, rel=1e-10)
    for lam, mu in ((1.0, 3.6816), (2.0, 4.1373), (10.0, 11.2023)):
        assert _flap_mu(lam) == pytest.approx(mu, abs=6e-5)
    e = 1e-3
    assert (_flap_mu(e) ** 2 - _flap_mu(0.0) ** 2) / e**2 == pytest.approx(1.1933, abs=1e-4)


@pytest.fixture(scope="module")
def cantilever():
    """sy1 made a uniform cantilever: link 2 uniform without a tip mass, clamped by a short stiff link 1 and stiff
    joints; spun about the elbow (w2 = 0): a cantilever rotating about its root in its plane of bending."""
    s = with_parameters(load_system("sy1"), {
        "link2.height_root": 0.06, "link2.height_tip": 0.06, "m3": 0.0, "ig3": 0.0, "kmot2": 1e10, "kmot3": 1e10,
        "l2": 0.05, "link1.width": 0.1, "link1.height_root": 0.1, "link1.height_tip": 0.1})
    m = build_model(s, model="exact", elements=(2, 40))
    link = s.link2
    scale = np.sqrt(s.E * link.second_moment(0.0) / (s.rho * link.area(0.0) * link.length**4))
    return m, scale


def test_southwell_in_plane(cantilever):
    """In the plane of rotation the bending sees the stiffening and the softening -w^2 rho A v, so
    w^2 = w_flap^2 - W^2 (the same eigenfunctions): the Southwell coefficient of the in-plane first mode is
    S1 - 1 = 0.1933.  taperarm's spinning arm against the exact series solution at W/w0 = 0.5, 1, 2: within
    1e-3 (measured -6e-5, -1.6e-4, -4.9e-4: the clamp's compliance (-2.5e-5 at rest) and the Coriolis coupling
    with the extensible axial motion, which the inextensible series leaves out); the linear Southwell relation
    itself is off by 4e-4, 5.5e-3, 4.9e-2 there.  Without the stiffening (the thesis formulation) the softening
    alone gives w^2 = w0^2 - W^2: the spinning beam diverges at W = w0 (Kane, Ryan & Banerjee 1987)."""
    m, scale = cantilever
    w0 = natural_modes(m, 0.0, 0.0, 1, shapes=False).angular_frequencies[0]
    assert w0 / scale == pytest.approx(1.8751040687119611**2, rel=5e-5)
    for r in (0.5, 1.0, 2.0):
        W = r * w0
        lam = W / scale
        exact = np.sqrt(_flap_mu(lam) ** 2 - lam**2) * scale
        got = rotating_modes(m, 0.0, 0.0, (0.0, W), 1).angular_frequencies[0]
        assert got / exact - 1 == pytest.approx(0.0, abs=1e-3)
    slope = (rotating_modes(m, 0.0, 0.0, (0.0, 0.1 * w0), 1).angular_frequencies[0] ** 2 - w0**2) / (0.1 * w0) ** 2
    assert slope == pytest.approx(1.1933 - 1.0, rel=1e-2)
    soft = rotating_modes(m, 0.0, 0.0, (0.0, 0.5 * w0), 1, stiffening=False).angular_frequencies[0]
    assert soft == pytest.approx(np.sqrt(w0**2 - (0.5 * w0) ** 2), rel=1e-3)
    with pytest.raises(TaperarmError, match="unstable"):
        rotating_modes(m, 0.0, 0.0, (0.0, 1.05 * w0), 1, stiffening=False)


# ------------------------------------------------------------------------------------------ transient
@pytest.fixture(scope="module")
def small_arm():
    return build_model("sy1", model="exact", elements=(10, 20))


@pytest.fixture(scope="module")
def ff_k2(small_arm):
    """sy1 exact FF k = 2 (tm = 3 s), converged scheme, 10 + 20 elements, with the stiffening on the dense
    reference step (~5 s) and on the compiled loop (~0.2 s)."""
    run = functools.partial(simulate, "sy1", model="exact", case="FF", k=2, arm=small_arm, stiffening=True)
    return run(backend="reference"), run()


def test_transient_ff_k2_moves_to_the_nonlinear_reference(small_arm, ff_k2):
    """With the stiffening the RMS moves from -2.6 % of the Exudyn reference (validation/results.json: 0.2043414)
    to within 0.1 % (measured -0.0067 %; with 20 + 40 elements -0.007 %), on either backend."""
    exudyn = 0.20434137862895674
    for r in ff_k2:
        assert r.stiffening and r.summary()["stiffening"] is True
        assert abs(r.rms_residual / exudyn - 1) < 1e-3
    plain = simulate("sy1", model="exact", case="FF", k=2, arm=small_arm, stiffening=False)
    assert plain.rms_residual / exudyn - 1 < -0.02 and plain.summary()["stiffening"] is False


def _agree(fast, ref, rms_rtol, signal_rtol):
    assert abs(fast.rms_residual / ref.rms_residual - 1) <= rms_rtol
    assert np.abs(fast.signal - ref.signal).max() <= signal_rtol * np.abs(ref.signal).max()


def test_fast_path_with_stiffening_matches_the_reference(ff_k2):
    """The compiled loop's fixed-point iteration (constant factorisation, K_G in link axes) against the dense
    reference, which adds K_G to K and solves: RMS within 3e-9 (measured -1.0e-9; without the stiffening the
    two backends differ by -2.8e-10 here, and by up to 1.1e-8 on the 20 + 40 model: the reference's own
    round-off, 1.5e-8 of the signal's peak), signal within 1e-8 of its peak (measured 3.5e-9, as without)."""
    ref, fast = ff_k2
    _agree(fast, ref, 3e-9, 1e-8)


@pytest.mark.parametrize("times,numpy_too", [((0.4, 0.4, 0.4), True), ((0.41, 0.437, 0.503), False)])
def test_stiffness_jumps_at_the_switching_instants(small_arm, monkeypatch, times, numpy_too):
    """FR (both joints), a short trapezoid, tres = 1 s: with equal phases one step loop takes the whole move
    and the stiffness part of the acceleration jump, M⁻¹(-ΔK_G u), is done inside the loop (C, and the numpy
    fallback); with unequal ones each phase is a loop and it is done at the loop's first sample.  Leaving it out
    moves the RMS by 5.7e-7 and 9.6e-7; fast (and numpy) against the reference: RMS within 3e-9 (measured
    3.1e-10 and 9.0e-11, numpy 3.0e-10), signal within 2e-8 of its peak (measured 6.4e-9, 6.7e-9)."""
    run = functools.partial(simulate, "sy1", model="exact", case="FR", arm=small_arm, tres=1.0, stiffening=True,
                            profile=TrapezoidalProfile(*times))
    ref, fast = run(backend="reference"), run()
    _agree(fast, ref, 3e-9, 2e-8)
    if numpy_too:
        monkeypatch.setattr(newmark_fast, "_library", lambda: None)
        _agree(run(), ref, 3e-9, 2e-8)


def _scaled_axial_forces(monkeypatch, factor):
    """K_G times ``factor`` on both backends (both take the axial forces from
    model.geometric.link_axial_forces)."""
    original = geometric.link_axial_forces
    scaled = lambda *a, **k: factor * original(*a, **k)  # noqa: E731
    monkeypatch.setattr(geometric, "link_axial_forces", scaled)
    monkeypatch.setattr(stiffening_module, "link_axial_forces", scaled)


def test_fast_path_with_thirtyfold_stiffening_matches_the_reference(small_arm, monkeypatch):
    """The newmark scheme (default loads), with K_G scaled by 30 so that a formulation difference between the
    backends could not hide under their round-off: the RMS moves by +140 % (0.1950 -> 0.4725) and the backends
    still agree to 3e-9 (measured -9.7e-10; the converged scheme, k = 2 and 4: -3.9e-10 and -3.7e-10), the
    signal to 1e-8 of its peak (measured 2.1e-9)."""
    _scaled_axial_forces(monkeypatch, 30.0)
    run = functools.partial(simulate, "sy1", model="exact", case="FF", k=2, arm=small_arm, scheme="newmark",
                            stiffening=True)
    ref, fast = run(backend="reference"), run()
    plain = simulate("sy1", model="exact", case="FF", k=2, arm=small_arm, scheme="newmark", stiffening=False)
    assert fast.rms_residual / plain.rms_residual > 2.2
    _agree(fast, ref, 3e-9, 1e-8)


def test_stiffened_step_iterations(small_arm):
    """The fixed-point iteration converges in a few solves of the constant factorisation: K_G(t) is ~1e-3 of K,
    and (α dt² K_G) against the step matrix has a spectral radius of 6.6e-5 at the peak speed (sy1 exact,
    20 + 40 elements, dt = 2.5 ms).  Measured here at dt, dt/2, dt/4: 3.65, 3.41, 3.11 solves per step, at
    most 4."""
    case = load_case("FF")
    f1 = target_f1(small_arm, case)
    profile = deceleration_time_profile(3.0, f1, 2)
    motion = trapezoid_motion(profile, case.move)
    dofs = recorded_dofs(small_arm)
    for refine in (1, 4):
        phase = integrate_motion(small_arm, motion, case.start, small_arm.system.dt, dofs, refine=refine,
                                 stiffening=True)
        total, most, steps = phase.stiffening_solves
        assert steps == phase.t.size - 1
        assert total / steps <= 4.0 and most <= 6
        assert integrate_motion(small_arm, motion, case.start, small_arm.system.dt, dofs,
                                refine=refine).stiffening_solves is None


def test_stiffened_fast_path_is_robust_to_the_last_bit_of_the_times(sy1_exact):
    """Shifting every switching time by +-1e-12 s moves the stiffened RMS by < 1e-9 relative (measured on k = 1..4:
    at most 1.0e-10, k = 4; without the stiffening 9.7e-11, the plain path's test is in
    tests/test_transient_converged.py): the fast path's own round-off, far below the reference's (the
    fast-vs-reference differences above)."""
    case = load_case("FF")
    f1 = target_f1(sy1_exact, case)
    for k in (2, 4):
        base = deceleration_time_profile(3.0, f1, k)
        values = [simulate("sy1", arm=sy1_exact, case="FF", k=k, stiffening=True,
                           profile=TrapezoidalProfile(base.tacc + d, base.tcon, base.tdec)).rms_residual
                  for d in (0.0, 1e-12, -1e-12)]
        assert max(abs(v / values[0] - 1) for v in values[1:]) <= 1e-9


def test_numpy_step_loop_with_stiffening_matches_the_compiled(small_arm):
    """The numpy fallback's iteration gives the compiled loop's answer, and both the reference's with its
    ``extra_stiffness``: FF k = 2, trapezoidal rule on t = i dt, the first 1.5 s, consistent initial
    acceleration.  Against each other within 2e-8 of the peak acceleration (measured 6.5e-9: the numpy loop is
    in double), against the reference within 1.5e-7 (measured 5.7e-8; without the stiffening the compiled loop
    and the reference differ by 5.1e-8 here: the reference's round-off); the stiffening itself moves them by
    4e-3."""
    if compiler() is None:
        pytest.skip("no C compiler: nothing compiled to compare the numpy loop with")
    case = load_case("FF")
    profile = deceleration_time_profile(3.0, target_f1(small_arm, case), 2)
    motion = trapezoid_motion(profile, case.move)
    rigid, _ = grid_rigid_motion(motion, case.start, small_arm.system.dt, 600)
    loads = link_axes_to_global(small_arm.layout, link_axes_inertia_loads(small_arm, rigid), rigid.theta2,
                                rigid.link2_angle)
    coeffs = NewmarkCoefficients(0.0, small_arm.system.dt)
    angles = (rigid.theta2, rigid.relative_angle)
    a0 = np.linalg.solve(small_arm.mass(rigid.theta2[0], rigid.relative_angle[0]), loads[0])
    dofs = recorded_dofs(small_arm)
    pos = newmark_fast.mass_plan(small_arm).pos
    out = []
    for force_numpy in (True, False):
        kg = stiffening_module.step_stiffening(small_arm, pos, rigid)
        out.append(integrate_fast(small_arm, angles, loads, coeffs, a0, dofs=dofs, force_numpy=force_numpy,
                                  stiffening=kg))
        assert kg.stats[2] == rigid.t.size - 1 and kg.stats[1] <= 6
    ref = integrate_reference(small_arm, angles, loads, coeffs, a0, dofs=dofs,
                              extra_stiffness=stiffening_module.stiffness_of(small_arm, rigid))
    plain = integrate_fast(small_arm, angles, loads, coeffs, a0, dofs=dofs)
    scale = np.abs(ref.a).max()
    assert np.abs(plain.a - ref.a).max() > 1e-3 * scale  # the stiffening shows
    assert np.abs(out[0].a - out[1].a).max() <= 2e-8 * scale
    for h in out:
        assert np.abs(h.a - ref.a).max() <= 1.5e-7 * scale


@pytest.mark.parametrize("force_numpy", [False, True])
def test_iteration_that_does_not_converge_is_an_error(small_arm, monkeypatch, force_numpy):
    """A step whose iteration is not converged within STIFFENING_MAXIT solves is an error naming the step."""
    monkeypatch.setattr(newmark_fast, "STIFFENING_MAXIT", 1)
    if force_numpy:
        monkeypatch.setattr(newmark_fast, "_library", lambda: None)
    with pytest.raises(TaperarmError, match="step 1 .*did not converge in 1 solves"):
        simulate("sy1", model="exact", case="FF", k=2, arm=small_arm, stiffening=True, scheme="newmark", tres=0.5)


def test_default_is_on_except_with_thesis(small_arm):
    """stiffening=None (the default) is on; with thesis=True it is off, silently (the thesis formulation has
    none); an explicit True with thesis=True stays an error (test_bad_combinations)."""
    from taperarm.transient.stiffening import check_options

    assert check_options(None, False, "fast") is True and check_options(None, True, "fast") is False
    assert check_options(False, False, "fast") is False and check_options(True, False, "reference") is True
    assert check_options(False, True, "fast") is False
    on = simulate("sy1", model="exact", case="FF", k=2, arm=small_arm, tres=0.5)
    off = simulate("sy1", model="exact", case="FF", k=2, arm=small_arm, tres=0.5, stiffening=False)
    assert on.stiffening and on.summary()["stiffening"] is True
    assert not off.stiffening and off.summary()["stiffening"] is False
    assert on.rms_residual != off.rms_residual
    thesis = simulate("sy1", case="FF", k=2, thesis=True, tres=0.5)
    assert not thesis.stiffening and thesis.summary()["stiffening"] is False


def test_bad_combinations():
    with pytest.raises(TaperarmError, match="thesis"):
        simulate("sy1", case="FF", k=2, stiffening=True, thesis=True)
    with pytest.raises(TaperarmError, match="thesis"):
        simulate("sy1", case="FF", k=2, stiffening=True, thesis=True, backend="reference")


def test_cli(capsys, fails):
    import json

    from taperarm.cli import main
    assert main(["modal", "--model", "exact", "--elements", "5,10", "--speed", "60,0", "--modes", "2", "--json"]) == 0
    data = data_modal = json.loads(capsys.readouterr().out)
    assert data["speeds_deg_s"] == [60.0, 0.0] and data["stiffening"] is True and len(data["frequencies_hz"]) == 2
    fails(["modal", "--speed", "60,0", "--thesis"], "--thesis")
    fails(["modal", "--speed", "60"], "--speed")
    fails(["modal", "--speed", "60,0", "--plot", "x.png"], "--plot")
    fails(["simulate", "--stiffening", "--thesis"], "thesis")
    fails(["simulate", "--stiffening", "--thesis", "--backend", "reference"], "thesis")
    assert main(["simulate", "--model", "exact", "--elements", "10,20", "--k", "2", "--stiffening", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["stiffening"] is True and abs(data["rms_residual"] / 0.20434137862895674 - 1) < 1e-3
    # --stiffening is the default now (kept as an alias); --no-stiffening: the thesis formulation's physics
    assert main(["simulate", "--model", "exact", "--elements", "10,20", "--k", "2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == data
    assert main(["simulate", "--model", "exact", "--elements", "10,20", "--k", "2", "--no-stiffening", "--json"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert plain["stiffening"] is False and abs(plain["rms_residual"] / 0.198986 - 1) < 1e-3
    assert main(["simulate", "--thesis", "--k", "2", "--tres", "0.5", "--json"]) == 0  # no error: off with --thesis
    assert json.loads(capsys.readouterr().out)["stiffening"] is False
    assert main(["modal", "--model", "exact", "--elements", "5,10", "--speed", "60,0", "--modes", "2", "--json",
                 "--no-stiffening"]) == 0
    soft = json.loads(capsys.readouterr().out)
    assert soft["stiffening"] is False and soft["frequencies_hz"][0] < data_modal["frequencies_hz"][0]
