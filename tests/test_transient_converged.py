"""The default (converged) time scheme: the dt -> 0 answer of the model, robust to round-off in the times.

Reference: the same scheme with every step halved (``dt=dt/2``: steps of at most 0.625 dt, dt/2 and dt/4 instead
of 1.25 dt, dt and dt/2); its error is ~16 times smaller than the default's (fourth order after the
extrapolation), so the difference to it is the default's error to within several per cent.
"""
import dataclasses

import numpy as np
import pytest
import scipy.linalg

import taperarm.transient.converged as converged
import taperarm.transient.residual as residual
from taperarm.transient.free_vibration import ModalBasis, free_response
from taperarm.model.arm import build_model
from taperarm.transient.profiles import TrapezoidalProfile, deceleration_time_profile
from taperarm.model.system import load_system
from taperarm.model.poses import load_case
from taperarm.transient.simulation import simulate, target_f1

#: the accuracy the default scheme promises against the dt -> 0 limit: 1e-3 relative plus 1e-4 m/s^2
RTOL, ATOL = 1e-3, 1e-4
#: the default's error is within a tenth of that promise in every cell (measured against a sixth-order limit of the
#: steps dt/4, dt/8, dt/16: at most 4.6e-2 of it, SR k = 4; docs/performance.md)
MARGIN = 0.1
#: regression gates beside that promise, ~2x the worst of the 40 cells below (measured: error 1.5e-5 of the RMS and
#: estimate 9.6e-5 of the RMS — the cells whose cheap-schedule estimate exceeds converged.RELATIVE_TARGET = 1e-4 of
#: the RMS are repeated on finer steps; error / estimate 0.63, FF k = 1: the bound has a factor 1.6 to spare
#: there, so this gate is set at 0.9, not twice it).  Measure:
#: ``pytest tests/test_transient_converged.py -rP | grep "gate "``.  (The +-1e-12 s shift test is not gated: what it
#: moves is round-off, 1e-12 typically and 9.6e-11 at worst, and a scheme that does not land on the switching
#: instants moves the RMS by ~dt, far above its 1e-9.)
ERROR_GATE, ESTIMATE_GATE, SHARPNESS_GATE = 3e-5, 2e-4, 0.9

#: Table 5.10 (tm = 3 s) and Table 5.11 (FR, tm = 2 s), both models
CELLS = [(m, c, k, 3.0) for m in ("stepped", "exact") for c in ("FF", "FS", "FR", "SR") for k in (1, 2, 3, 4)] + \
        [(m, "FR", k, 2.0) for m in ("stepped", "exact") for k in (1, 2, 3, 4)]


@pytest.fixture(scope="module")
def arms():
    return {m: build_model("sy1", model=m) for m in ("stepped", "exact")}


@pytest.fixture(scope="module")
def defaults():
    """The full-order runs of the cells with every step halved (the reference of the first test, ~16 times more
    accurate than the default), filled by the test that computes them, for the reduced engine's comparison at the
    end of the module (a cell missing when that test runs alone is computed there)."""
    return {}


def _cell_profile(arm, case, k, tm):
    return deceleration_time_profile(tm, target_f1(arm, load_case(case)), k)


@pytest.mark.parametrize("model,case,k,tm", CELLS)
def test_default_is_the_time_converged_answer(arms, defaults, gate, model, case, k, tm):
    """Within 1e-3 relative + 1e-4 m/s^2 of the limit, with a margin of 10; the reported estimate bounds the
    true error and is itself within that tolerance; shifting every switching time by +-1e-12 s moves the RMS by < 1e-9."""
    arm = arms[model]
    dt = arm.system.dt
    profile = _cell_profile(arm, case, k, tm)
    r = simulate("sy1", arm=arm, case=case, k=k, profile=profile)
    ref = simulate("sy1", arm=arm, case=case, k=k, profile=profile, dt=dt / 2)
    defaults[model, case, k, tm] = ref
    error = abs(r.rms_residual - ref.rms_residual)
    assert error <= MARGIN * (RTOL * ref.rms_residual + ATOL)
    assert error <= r.time_error_estimate
    assert r.time_error_estimate <= RTOL * r.rms_residual + ATOL
    gate("error / RMS", error / ref.rms_residual, ERROR_GATE)
    gate("estimate / RMS", r.time_error_estimate / r.rms_residual, ESTIMATE_GATE)
    gate("error / estimate", error / r.time_error_estimate, SHARPNESS_GATE)
    for shift in (1e-12, -1e-12):  # moves tacc, tacc + tcon and tm together
        q = simulate("sy1", arm=arm, case=case, k=k,
                     profile=TrapezoidalProfile(profile.tacc + shift, profile.tcon, profile.tdec))
        assert abs(q.rms_residual - r.rms_residual) <= 1e-9 * r.rms_residual


@pytest.mark.parametrize("thesis", [True, False])
def test_thesis_scheme_decides_the_stop_sample_by_step_index(arms, thesis):
    """The thesis scheme's sample on t = tm is at rest whatever the last bit of tm: FS k = 2 with tm
    3 - 1e-12, 3 and 3 + 1e-12 (the float sum tacc + tcon + tdec lands on either side of 3) agree to 1e-9."""
    arm = build_model("sy1", "stepped", thesis=True) if thesis else arms["stepped"]
    f1 = target_f1(arm, load_case("FS"))
    base = deceleration_time_profile(3.0, f1, 2)
    values = [simulate("sy1", arm=arm, case="FS", k=2, thesis=thesis, scheme="newmark",
                       profile=TrapezoidalProfile(base.tacc + d, base.tcon, base.tdec)).rms_residual
              for d in (-1e-12, 0.0, 1e-12)]
    assert max(values) - min(values) <= 1e-9 * values[1]


def test_converged_scheme_has_no_gamma(arms):
    from taperarm.core.errors import TaperarmError

    with pytest.raises(TaperarmError, match="gamma"):
        simulate("sy1", arm=arms["stepped"], case="FF", k=1, gamma=0.005)


@pytest.mark.parametrize("zeta", [0.02, 1.0, 3.0])
def test_free_response_is_the_exact_solution(zeta):
    """The closed form against the matrix exponential of the first-order system, for an underdamped,
    a critically damped and an overdamped oscillator pair."""
    omega = np.array([3.0, 7.0])
    basis = ModalBasis(omega, np.array([zeta, 0.5]), np.eye(2), np.eye(2))
    u0, v0 = np.array([0.3, -0.2]), np.array([1.1, 0.4])
    s = np.linspace(0.0, 2.0, 41)
    u, v, a = free_response(basis, u0, v0, s, np.arange(2))
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.diag(omega**2), -np.diag(2 * basis.zeta * omega)]])
    for i, si in enumerate(s):
        x = scipy.linalg.expm(A * si) @ np.concatenate([u0, v0])
        assert np.allclose(u[i], x[:2], rtol=0, atol=1e-12) and np.allclose(v[i], x[2:], rtol=0, atol=1e-12)
        assert np.allclose(a[i], (A @ x)[2:], rtol=0, atol=1e-11)


def test_sensor_point_interpolates_between_the_nodes():
    """At a node the point signal is the node's; between nodes it is the Hermite interpolation, so a linear
    field of transverse values is reproduced exactly."""
    lay = build_model("sy1").layout
    s = load_system("sy1")
    he = s.link2.length / lay.ne3
    on_node = residual.sensor_point(lay, 6 * he, s.link2.length)
    assert on_node.xi in (0.0, 1.0)
    point = residual.sensor_point(lay, s.sensor_distance, s.link2.length)
    assert 0 < point.xi < 1
    x = (s.link2.length - s.sensor_distance) / he
    assert point.xi == pytest.approx(x - np.floor(x), abs=1e-12)
    th = np.array([0.7])
    c, sn = np.cos(th[0]), np.sin(th[0])
    # transverse (local) values 1 and 3 at the nodes, slope 2/he: linear, reproduced exactly by Hermite
    nodal = np.array([[-sn * 1.0, c * 1.0, 2.0 / he, -sn * 3.0, c * 3.0, 2.0 / he]])
    assert residual.point_signal(point, nodal, th, th[0])[0] == pytest.approx(1.0 + 2.0 * point.xi, rel=1e-12)


def test_sensor_at_its_stated_distance_changes_the_rms_a_little(arms):
    """The listings read the node 6 elements inboard (86.25 mm); the default reads 85 mm (measured: -0.20 %
    FF k = 1 in an independent model; here the difference must be small and of that order)."""
    arm = arms["stepped"]
    r = simulate("sy1", arm=arm, case="FF", k=1)
    moved = dataclasses.replace(arm.system, sensor_distance=6 * arm.system.link2.length / arm.layout.ne3)
    q = simulate(moved, model="stepped", case="FF", k=1)
    assert 1e-4 < abs(q.rms_residual / r.rms_residual - 1) < 1e-2


#: cells where the reduced engine's estimate falls short of its error against the full model (measured, both
#: sy1 models: FS k = 1, error 1.3e-5 of the RMS, estimate 7.0e-6, ratio 0.55 — the two bases agree better with
#: each other than with the full model there); the test holds them to at least half of the error
REDUCED_UNBOUNDED = {("stepped", "FS", 1, 3.0), ("exact", "FS", 1, 3.0)}


def test_reduced_engine_matches_the_full_order_model(arms, defaults):
    """The reduced engine on the 32 Table 5.10 cells and Table 5.11: max relative error <= 1 %, median <= 0.2 %
    against the full model; its reduction_error_estimate bounds the error in every cell except
    :data:`REDUCED_UNBOUNDED`, where it is at least half of it."""
    errors, unbounded = [], set()
    for cell in CELLS:
        model, case, k, tm = cell
        arm = arms[model]
        profile = _cell_profile(arm, case, k, tm)
        full = defaults.get(cell) or simulate("sy1", arm=arm, case=case, k=k, profile=profile, dt=arm.system.dt / 2)
        red = simulate("sy1", arm=arm, case=case, k=k, profile=profile, engine="reduced")
        assert red.engine == "reduced" and red.summary()["reduction_error_estimate"] == red.reduction_error_estimate
        error = abs(red.rms_residual - full.rms_residual)
        errors.append(error / full.rms_residual)
        if error > red.reduction_error_estimate:
            unbounded.add(cell)
            assert red.reduction_error_estimate >= 0.5 * error, cell
    print(f"reduced vs full: max {max(errors):.3g}, median {np.median(errors):.3g}; not bounded: {sorted(unbounded)}")
    assert max(errors) <= 1e-2 and np.median(errors) <= 2e-3
    assert unbounded == REDUCED_UNBOUNDED


def test_schedule_takes_the_fewer_steps():
    """The trapezoid's long pieces get 4, 5 and 10 steps per 5 dt (steps of at most 1.25 dt, dt, dt/2); a motion
    of pieces shorter than dt (a sampled profile) 1, 2 and 4 per dt, fewer there; the fine run has twice the
    middle run's steps in every piece, so the reported extrapolation's ratio is exact."""
    from taperarm.transient.converged import schedule, step_counts

    dt = 0.0025
    trapezoid = np.array([2.4, 0.2, 0.4])
    plan = schedule(trapezoid, dt)
    assert plan.levels == (4, 5, 10) and plan.unit == pytest.approx(5 * dt) and plan.check_ratio == 1.25
    coarse, mid, fine = (step_counts(trapezoid, plan.unit, level) for level in plan.levels)
    assert np.all(trapezoid / mid <= dt * (1 + 1e-9)) and np.array_equal(fine, 2 * mid)
    assert np.all(trapezoid / coarse <= 1.25 * dt * (1 + 1e-9))
    sampled = schedule(np.full(200, dt / 8), dt)
    assert sampled.levels == (1, 2, 4) and sampled.unit == dt and sampled.step == dt / 4


def test_a_residual_far_below_the_absolute_tolerance_is_refined_to_the_relative_target():
    """The cheap schedule's estimate of FF k = 2 (RMS 0.20 m/s²) is 3.4e-4 of its RMS — inside the promised 1e-3
    relative + 1e-4 m/s² but above :data:`converged.RELATIVE_TARGET`: the run is repeated on the steps dt, dt/2,
    dt/4 (reported step dt/4) and gives the fine schedule's answer; FF k = 1 (estimate 3.6e-7 of its RMS) is not."""
    from taperarm import build_model

    arm = build_model("sy1", model="exact")
    dt = arm.system.dt
    small, large = (simulate("sy1", arm=arm, case="FF", k=k) for k in (2, 1))
    assert small.step == pytest.approx(dt / 4) and large.step == pytest.approx(dt / 2)
    assert large.time_error_estimate < converged.RELATIVE_TARGET * large.rms_residual
    motion = small.joint_motion
    plain = converged.converged_motion(arm, motion, small.case.start, dt, np.arange(3), stiffening=True)
    assert plain.schedule.step == pytest.approx(dt / 2)
    fine = converged.finer(plain.schedule, dt)
    assert fine.step == pytest.approx(dt / 4) and converged.finer(fine, dt) is None
