"""The reduced model's residual energy and sensor RMS and their gradients in the motion parameters
(taperarm.optimal.gradients): the adjoint of the collocation pass chained with CasADi's derivative of the motion,
against central differences."""
import numpy as np
import pytest

import taperarm.optimal as optimal
from taperarm.core.errors import TaperarmError
from taperarm.model import reduced
from taperarm.model.arm import build_model
from taperarm.optimal import gradients, shooting
from taperarm.transient import motions
from taperarm.transient.profiles import TrapezoidalProfile

MOVE_FR = np.deg2rad([90.0, 170.0])


@pytest.fixture(scope="module")
def arm():
    return build_model("sy1", "exact")


@pytest.fixture(scope="module")
def red(arm):
    return reduced.reduce(arm, 0.0, MOVE_FR[1], 3)


def _central(fn, x, step):
    out = np.zeros(x.size)
    for i in range(x.size):
        up, down = x.copy(), x.copy()
        up.flat[i] += step[i]
        down.flat[i] -= step[i]
        out[i] = (fn(up) - fn(down)) / (2 * step[i])
    return out


def test_jerk_gradient_is_the_central_difference(red):
    """All 40 jerk knots of a perturbed bang-bang FR profile (tm = 3 s, the OCP's grid): relative error of the
    gradient <= 1e-6 (measured ~1e-9), and every component above 1 % of the largest to 1e-6 of itself."""
    rng = np.random.default_rng(0)
    jerks = np.outer(MOVE_FR, np.repeat([1.0, -1.0, -1.0, 1.0], 5)) * 32 / 27 + 0.1 * rng.normal(size=(2, 20))
    E, grad = gradients.jerk_energy_gradient(red, 3.0, jerks)
    fd = _central(lambda x: gradients.jerk_energy_gradient(red, 3.0, x.reshape(2, -1))[0], jerks.ravel(),
                  np.full(jerks.size, 1e-4))
    g = grad.ravel()
    assert np.max(np.abs(fd - g)) <= 1e-6 * np.max(np.abs(g)), np.max(np.abs(fd - g)) / np.max(np.abs(g))
    big = np.abs(g) > 0.01 * np.max(np.abs(g))
    np.testing.assert_allclose(fd[big], g[big], rtol=1e-6)
    # the energy is the OCP's own (the same transcription)
    grid = shooting.Grid(3.0, 80, 4, 3)
    assert E == pytest.approx(reduced.terminal_energy(red, *shooting.elastic_end_state(red, grid, 0.0, jerks)),
                              rel=1e-13)


@pytest.mark.parametrize("times", [(0.9, 1.3, 0.8), (1.2, 0.0, 1.8)])
def test_trapezoid_gradient_is_the_central_difference(red, times):
    """∂E/∂(tacc, tcon, tdec) of a trapezoid moving FR (with and without a constant-speed phase), interval counts
    held: each component to 1e-6 relative (measured <= 1e-8); the energy is that of
    shooting.motion_end_state for the same trapezoid (to 1e-10)."""
    profile = TrapezoidalProfile(*times)
    n = gradients.trapezoid_intervals(profile)
    E, grad = gradients.trapezoid_energy_gradient(red, profile, MOVE_FR)
    idx = np.flatnonzero(np.array(times) > 0)  # tcon = 0: no constant-speed phase, its component is NaN
    assert np.isnan(grad[1]) == (times[1] == 0)

    def energy(sub):
        theta = np.zeros(3)
        theta[idx] = sub
        return gradients.trapezoid_energy_gradient(red, TrapezoidalProfile(*theta), MOVE_FR, intervals=n)[0]

    fd = _central(energy, np.array(times)[idx], np.full(idx.size, 1e-6))
    np.testing.assert_allclose(fd, grad[idx], rtol=1e-6)
    motion = motions.trapezoid_motion(profile, MOVE_FR)
    assert E == pytest.approx(reduced.terminal_energy(red, *shooting.motion_end_state(red, motion, 0.0)), rel=1e-10)


def test_phase_interval_counts_are_robust_to_the_float_product():
    """0.9 s at 100 intervals/s is 90 intervals, although 0.9 * 100 = 90.00000000000001."""
    assert shooting.piece_intervals(0.9, 100.0) == 90
    assert shooting.piece_intervals(1e-6, 100.0) == 1
    assert gradients.trapezoid_intervals(TrapezoidalProfile(0.9, 1.3, 0.8)) == (90, 130, 80)


def test_gradient_inputs_are_refused_in_one_line(red):
    with pytest.raises(TaperarmError, match="jerks"):
        gradients.jerk_energy_gradient(red, 3.0, np.zeros(20))
    with pytest.raises(TaperarmError, match="motion time"):
        gradients.jerk_energy_gradient(red, -1.0, np.zeros((2, 20)))
    with pytest.raises(TaperarmError, match="collocation rate"):
        gradients.trapezoid_energy_gradient(red, TrapezoidalProfile(1.0, 1.0, 1.0), MOVE_FR, rate=0.0)
    with pytest.raises(TaperarmError, match="interval count"):
        gradients.trapezoid_energy_gradient(red, TrapezoidalProfile(1.0, 1.0, 1.0), MOVE_FR, intervals=(10, 10))
    with pytest.raises(TaperarmError, match="move"):
        gradients.trapezoid_energy_gradient(red, TrapezoidalProfile(1.0, 1.0, 1.0), [np.nan, 1.0])
    with pytest.raises(TaperarmError, match="mu_strategy"):
        optimal.OcpSettings(mu_strategy="fast")


def test_collocation_sensitivity_in_the_start_state_and_the_step(red):
    """shooting.simulate's adjoint in the start state and the interval length against central differences
    (one piece of 40 intervals of a trapezoid's acceleration phase, from a nonzero state)."""
    rng = np.random.default_rng(1)
    n, d = 40, 3
    h = 0.02
    t = (np.arange(n)[:, None] + shooting.radau(d)[0][1:][None, :]).ravel() * h
    kin = np.vstack([0.3 + 0.5 * t**2, t, np.ones_like(t), 1.5 * t, 1.5 * np.ones_like(t)])
    start = 1e-4 * rng.normal(size=2 * red.size)
    end, sens = shooting.simulate(red, kin, h, d, start, sensitivity=True)
    w = rng.normal(size=end.size)  # a random functional of the end state
    fd_start = _central(lambda s: w @ shooting.simulate(red, kin, h, d, s), start, np.full(start.size, 1e-7))
    np.testing.assert_allclose(fd_start, w @ sens.start, rtol=1e-6, atol=1e-9 * np.abs(w @ sens.start).max())
    fd_h = _central(lambda x: w @ shooting.simulate(red, kin, x[0], d, start), np.array([h]), [1e-7])
    assert fd_h[0] == pytest.approx(w @ sens.step, rel=1e-6)


def test_amplitude_scenarios_of_the_ocp_energy(red):
    """OcpSettings.robust_amplitude = δa: the energy the OCP minimises is the mean of E(a x)/a² over a = 1, 1 ± δa
    (each scaled move from the same start), and its gradient (the adjoint, as IPOPT gets it) is the central
    difference to 1e-6; the nominal energy is the move's own."""
    from taperarm.optimal.problem import scenarios

    rng = np.random.default_rng(1)
    x = (np.outer(MOVE_FR, np.repeat([1.0, -1.0, -1.0, 1.0], 5)) * 32 / 27 + 0.1 * rng.normal(size=(2, 20))).ravel()
    grid = shooting.Grid(3.0, 80, 4, 3)
    energy = scenarios(red, grid, 0.0, optimal.OcpSettings(robust_amplitude=0.1))
    assert [m.amplitude for m in energy.models] == [1.0, 0.9, 1.1]
    one = shooting.JerkEndState(red, grid, 0.0)

    def E(a):
        return reduced.terminal_energy(red, *np.split(one(a * x), 2)) / a**2

    assert energy.value(x) == pytest.approx(np.mean([E(1.0), E(0.9), E(1.1)]), rel=1e-12)
    assert energy.nominal_value(x) == pytest.approx(E(1.0), rel=1e-13)
    assert abs(E(1.1) / E(1.0) - 1) > 1e-3  # the scenarios differ: the reduced model is not linear in the move
    value, grad, _ = energy.derivatives(x)
    assert value == pytest.approx(energy.value(x), rel=1e-13)
    fd = _central(energy.value, x, np.full(x.size, 1e-4))
    assert np.max(np.abs(fd - grad)) <= 1e-6 * np.max(np.abs(grad)), np.max(np.abs(fd - grad)) / np.max(np.abs(grad))
    with pytest.raises(TaperarmError, match="robust amplitude must be in"):
        optimal.OcpSettings(robust_amplitude=0.5)


def test_jerk_rms_gradient_is_the_central_difference(arm, red):
    """The residual RMS of the sensor signal (the closed-form quadratic form of the end state) in all 40 jerk
    knots of the perturbed bang-bang FR profile: relative error of the gradient <= 1e-6 (measured 5e-9 at the
    step 1e-4); the RMS is sqrt(xᵀ Q x / N) of the end state the energy's gradient sees."""
    rng = np.random.default_rng(0)
    jerks = np.outer(MOVE_FR, np.repeat([1.0, -1.0, -1.0, 1.0], 5)) * 32 / 27 + 0.1 * rng.normal(size=(2, 20))
    rms, grad = gradients.jerk_rms_gradient(arm, red, 3.0, jerks)
    fd = _central(lambda x: gradients.jerk_rms_gradient(arm, red, 3.0, x.reshape(2, -1))[0], jerks.ravel(),
                  np.full(jerks.size, 1e-4))
    g = grad.ravel()
    assert np.max(np.abs(fd - g)) <= 1e-6 * np.max(np.abs(g)), np.max(np.abs(fd - g)) / np.max(np.abs(g))
    eta, rate = shooting.elastic_end_state(red, shooting.Grid(3.0, 80, 4, 3), 0.0, jerks)
    from taperarm.transient.reduced_engine import sensor_power_matrix

    x = np.concatenate([eta, rate])
    count = int(5.0 / arm.system.dt) + 1
    for theta2 in (0.0, 1.3):  # the signal is normal to link 2's final direction: link 1's angle drops out
        Q = sensor_power_matrix(arm, red, theta2, 1.0 / arm.system.dt, count)
        assert rms == pytest.approx(np.sqrt(x @ Q @ x / count), rel=1e-13)


@pytest.mark.parametrize("times", [(0.9, 1.3, 0.8), (1.2, 0.0, 1.8)])
def test_trapezoid_rms_gradient_is_the_central_difference(arm, red, times):
    """∂ρ/∂(tacc, tcon, tdec) of the sensor's residual RMS, interval counts held, with and without a
    constant-speed phase: each component to 1e-6 relative (measured <= 2e-8 at the step 1e-5)."""
    profile = TrapezoidalProfile(*times)
    n = gradients.trapezoid_intervals(profile)
    rms, grad = gradients.trapezoid_rms_gradient(arm, red, profile, MOVE_FR)
    idx = np.flatnonzero(np.array(times) > 0)
    assert np.isnan(grad[1]) == (times[1] == 0) and rms > 0

    def value(sub):
        theta = np.zeros(3)
        theta[idx] = sub
        return gradients.trapezoid_rms_gradient(arm, red, TrapezoidalProfile(*theta), MOVE_FR, intervals=n)[0]

    fd = _central(value, np.array(times)[idx], np.full(idx.size, 1e-5))
    np.testing.assert_allclose(fd, grad[idx], rtol=1e-6)


def test_trapezoid_rms_gradient_is_the_reduced_engines(arm):
    """With the reduced engine's discretisation (degree 6 at 15 intervals/s) and basis, the RMS is what
    simulate(engine="reduced") reports (to 1e-10) and the gradient is the central difference of the engine's RMS
    in the phase times (FR k = 2, to 1e-6)."""
    from taperarm.transient import reduced_engine
    from taperarm.transient.simulation import simulate

    r = simulate("sy1", arm=arm, case="FR", k=2, engine="reduced")
    kw = dict(rate=reduced_engine.RATE, degree=reduced_engine.DEGREE)
    rms, grad = gradients.trapezoid_rms_gradient(arm, r.run.rarm.red, r.profile, MOVE_FR, **kw)
    assert rms == pytest.approx(r.rms_residual, rel=1e-10)
    base = np.array([r.profile.tacc, r.profile.tcon, r.profile.tdec])

    def engine_rms(theta):
        return simulate("sy1", arm=arm, case="FR", profile=TrapezoidalProfile(*theta), engine="reduced").rms_residual

    fd = _central(engine_rms, base, np.full(3, 1e-5))
    np.testing.assert_allclose(fd, grad, rtol=1e-6)


def test_rms_gradient_inputs_are_refused_in_one_line(arm, red):
    with pytest.raises(TaperarmError, match="sample rate"):
        gradients.jerk_rms_gradient(arm, red, 3.0, np.zeros((2, 20)), sample_rate=0.0)
    with pytest.raises(TaperarmError, match="residual window"):
        gradients.trapezoid_rms_gradient(arm, red, TrapezoidalProfile(1.0, 1.0, 1.0), MOVE_FR, tres=np.nan)
    with pytest.raises(TaperarmError, match="RMS is 0"):
        gradients.jerk_rms_gradient(arm, red, 3.0, np.zeros((2, 20)))
