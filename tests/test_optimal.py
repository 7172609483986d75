"""Building blocks of the optimal-profile work: motions, input shapers, and the reduced model's fidelity."""
import casadi as ca
import numpy as np
import pytest

import taperarm.transient.motions as motions
import taperarm.optimal as optimal
from taperarm.modal.analysis import first_natural_frequency
import taperarm.model.reduced as reduced
from taperarm.model.arm import build_model
from taperarm.transient.simulation import simulate_motion


def test_poly7_is_rest_to_rest_with_zero_jerk():
    m = motions.poly7_motion(2.0, (1.0, -0.5))
    p, w, a = m.sample(np.array([0.0, 2.0, 5.0]))
    np.testing.assert_allclose(p[:, 1], (1.0, -0.5))
    np.testing.assert_allclose(w, 0, atol=1e-15)
    np.testing.assert_allclose(a, 0, atol=1e-15)
    h = 1e-6
    jerk0 = (m.sample(np.array([2 * h]))[2] - m.sample(np.array([0.0]))[2]) / (2 * h)
    assert np.all(np.abs(jerk0) < 1e-3)  # O(h): a(t) ~ t^2 near the start


@pytest.mark.parametrize("kind", ["zv", "zvd", "ei"])
def test_shapers_cancel_vibration_at_their_design_frequency(kind):
    f, zeta = 4.0, 0.004
    A, t = motions.shaper_impulses(kind, f, zeta)
    assert abs(A.sum() - 1) < 1e-12
    wn = 2 * np.pi * f
    wd = wn * np.sqrt(1 - zeta**2)
    # residual amplitude of a damped oscillator after the impulse train (Singer & Seering)
    V = abs(np.sum(A * np.exp(zeta * wn * t) * np.exp(1j * wd * t))) / np.sum(A * np.exp(zeta * wn * t))
    assert V < (0.05 + 1e-3 if kind == "ei" else 1e-9)


def test_piecewise_jerk_motion_is_continuous_and_integrates_the_jerk():
    t_nodes = np.linspace(0, 1, 5)
    jerk = np.array([[6.0, -6.0, -6.0, 6.0], [0.0, 0.0, 0.0, 0.0]])
    phi, w, a = [np.zeros((2, 5)) for _ in range(3)]
    for k in range(4):  # exact integration node to node
        h = 0.25
        a[:, k + 1] = a[:, k] + jerk[:, k] * h
        w[:, k + 1] = w[:, k] + a[:, k] * h + jerk[:, k] * h**2 / 2
        phi[:, k + 1] = phi[:, k] + w[:, k] * h + a[:, k] * h**2 / 2 + jerk[:, k] * h**3 / 6
    m = motions.piecewise_jerk_motion(t_nodes, phi, w, a, jerk)
    tt = np.linspace(0, 1, 401)
    p_, w_, a_ = m.sample(tt)
    assert np.max(np.abs(np.diff(p_[0]))) < 1e-2  # continuous
    np.testing.assert_allclose(np.gradient(p_[0], tt), w_[0], atol=2e-4)
    np.testing.assert_allclose(m.sample(np.array([0.5]))[0][:, 0], phi[:, 2], atol=1e-15)


@pytest.mark.parametrize("poses", [3, 1])
def test_reduced_model_predicts_the_full_models_residual_energy(gate, poses):
    """The Ritz-reduced model inside the OCP (Radau, 80 intervals) against the full model (the converged
    scheme) for the same minimum-jerk move FR in 3 s: residual elastic energy at tm.  Measured: 0.994 with the
    3-pose basis (6 vectors), 0.995 with the target's 3 modes alone."""
    arm = build_model("sy1", "exact", elements=(6, 12))
    start, move, tm = np.zeros(2), np.deg2rad([90.0, 170.0]), 3.0
    # without the stiffening on both sides (the measured values above; the stiffened pair: the next test)
    red = reduced.reduce(arm, 0.0, move[1], 3, poses=poses, stiffening=False)
    limits = optimal.Limits((2.0, 3.0), (3.0, 5.0))
    motion, E_reduced = optimal.reduced_energy_of(red, start, move, tm, limits, optimal.OcpSettings(stiffening=False))
    r = simulate_motion(arm, motion, tuple(start), full_history=True, stiffening=False)
    i = r.window[0]  # the sample at tm
    M, K, _ = arm.matrices(move[0], move[1])
    u, v = r.history.u[i], r.history.v[i]
    E_full = 0.5 * v @ M @ v + 0.5 * u @ K @ u
    assert abs(E_reduced / E_full - 1) < 0.05, (E_reduced, E_full)
    # beside the 5 %: measured 0.0056 (3 poses) and 0.0047 (1 pose)
    gate(f"|E_reduced / E_full - 1|, {poses}-pose basis", abs(E_reduced / E_full - 1), 0.012)


def test_stiffened_reduced_model_predicts_the_stiffened_full_models_residual_energy(gate):
    """With the geometric stiffening on both sides (reduced.reduce(..., stiffening=True); the full model's
    simulate_motion(..., stiffening=True)), the reduced model predicts the residual energy at
    tm as well as the unstiffened one does without: move FR in 3 s, trapezoid k = 2 and poly7 (reduced:
    shooting.motion_end_state, Radau on each smooth piece; coarse full model 4 + 8 elements).  Measured
    (reduced / full - 1): trapezoid 0.0018 stiffened, 0.0019 unstiffened; poly7 0.0039 both; the unstiffened
    reduced model against the stiffened full one misses by 5.2 % and 3.5 %."""
    import taperarm.optimal.shooting as shooting
    from taperarm.transient.profiles import deceleration_time_profile

    arm = build_model("sy1", "exact", elements=(4, 8))
    start, move, tm = (0.0, 0.0), np.deg2rad([90.0, 170.0]), 3.0
    f1 = first_natural_frequency(arm, *move)
    profiles = {"trapezoid_k2": motions.trapezoid_motion(deceleration_time_profile(tm, f1, 2), move, "trapezoid_k2"),
                "poly7": motions.poly7_motion(tm, move)}
    M, K, _ = arm.matrices(move[0], move[1])
    reds = {st: reduced.reduce(arm, 0.0, move[1], 3, stiffening=st) for st in (False, True)}

    def full(motion, stiffening):
        r = simulate_motion(arm, motion, start, tres=0.5, full_history=True,
                            stiffening=stiffening)
        u, v = r.history.u[r.window[0]], r.history.v[r.window[0]]
        return 0.5 * v @ M @ v + 0.5 * u @ K @ u

    for name, motion in profiles.items():
        E = {st: reduced.terminal_energy(reds[st], *shooting.motion_end_state(reds[st], motion, 0.0))
             for st in (False, True)}
        E_full = {st: full(motion, st) for st in (False, True)}
        err = {st: abs(E[st] / E_full[st] - 1) for st in (False, True)}
        missing = abs(E[False] / E_full[True] - 1)  # what leaving the stiffening out of the reduced model costs
        print(name, err, missing)
        assert err[True] < 0.01 and err[True] <= err[False] + 1e-3, (name, err)
        assert missing > 0.03 and err[True] < missing / 5, (name, err, missing)
        gate(f"|E_reduced / E_full - 1| stiffened, {name}", err[True], 0.008)


def test_optimal_ff_beats_every_baseline_within_the_limits_by_10x(gate):
    """FF at tm = 3 s (sy1 exact): the verified residual RMS of the optimal profile is <= 10% of the best baseline
    that respects the same limits (the ``ocp_case_s`` benchmark's quick case; measured 0.19 %, gated at 0.4 %)."""
    from taperarm.bench.optimal import optimal_benchmarks

    result = optimal_benchmarks(quick=True)
    assert result["ocp_case"] == "FF"
    arm = build_model("sy1", "exact")
    move = np.deg2rad([90.0, 0.0])
    base = optimal.baseline_motions(arm, (0.0, 0.0), move, 3.0, first_natural_frequency(arm, *move))
    limits = optimal.default_limits(base)
    within = []
    for name, m in base.items():
        speed, accel = m.peaks(1e-4)
        if np.all(speed <= np.asarray(limits.speed) * (1 + 1e-9)) and np.all(accel <= np.asarray(limits.accel) * (1 + 1e-9)):
            within.append(simulate_motion(arm, m, (0.0, 0.0)).rms_residual)
    assert len(within) >= 4  # the four trapezoids
    assert result["ocp_case_rms"] <= 0.1 * min(within)
    gate("optimal / best within-limits baseline RMS, FF 3 s", result["ocp_case_rms"] / min(within), 0.004)
