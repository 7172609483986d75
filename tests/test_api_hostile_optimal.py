"""Hostile calls of the optimal-profile API, the trajectory export, the profile file and the figures, as a script
would make them: each is refused with a TaperarmError naming the value before any solve, or gives the right
answer — never a raw exception, a NaN, an endless loop or a file written over one taperarm did not write."""
import math

import numpy as np
import pytest

pytest.importorskip("casadi")

from taperarm import build_model
from taperarm.core.errors import TaperarmError
from taperarm.optimal import Limits, OcpSettings, baseline_motions, default_limits, minimum_time, optimize_case
from taperarm.optimal import check_feasible, mode1_damping_ratio, reduced_energy_of, rigid_min_time, solve_ocp
from taperarm.optimal import gradients, problem, shooting, studies
from taperarm.optimal.baselines import peak_jerk
from taperarm.optimal.problem import check_rest_to_rest, reduced_model
from taperarm.transient.export import read_export_csv, sample_trajectory, write_export
from taperarm.transient.motion_file import read_profile, save_motion, write_profile
from taperarm.transient.motions import JointMotion, poly7_motion
from taperarm.transient.profiles import TrapezoidalProfile

LIMITS = Limits((2.0, 2.0), (4.0, 4.0))
FAST = OcpSettings(intervals=40)
MOVE = poly7_motion(1.0, (0.5, 0.3))


@pytest.fixture(scope="module")
def arm():
    return build_model("sy1", "stepped", elements=(4, 8))


@pytest.fixture
def no_solve(monkeypatch):
    """Any OCP solve fails the test: the refusal must come before it."""
    def solve(*a, **k):
        raise AssertionError("the OCP was solved before the refusal")

    monkeypatch.setattr(studies, "solve_ocp", solve)


@pytest.mark.parametrize("start,move,words", [
    ((0.0, 0.0), (0.0, 0.0), r"move must turn at least one joint, got \(0.0, 0.0\)"),
    ((0.0, 0.0), (1e6, 0.0), "move .deg.: .angle. in degrees = 5.73e.07 exceeds the cap of 3600"),
    ((0.0, 0.0), (math.nan, 0.3), "move must be 2 finite joint angles"),
    ((0.0, 0.0), (0.5, 0.3, 0.1), "move must be 2 finite joint angles"),
    ((0.0, 0.0), "0.5,0.3", "move must be 2 finite joint angles"),
    ((0.0, 0.0, 0.0), (0.5, 0.3), "start pose must be 2 finite joint angles"),
    ((math.nan, 0.0), (0.5, 0.3), "start pose must be 2 finite joint angles"),
    ((1e300, 0.0), (0.5, 0.3), "start pose .deg.: .angle. in degrees = .* exceeds the cap of 3600"),
])
def test_solve_ocp_checks_the_move(arm, start, move, words):
    with pytest.raises(TaperarmError, match=words):
        solve_ocp(arm, start, move, 1.0, LIMITS, FAST)


@pytest.mark.parametrize("call,words", [
    (lambda arm: solve_ocp(None, (0, 0), (0.5, 0.3), 1.0, LIMITS, FAST), "the arm must be an ArmModel"),
    (lambda arm: solve_ocp(build_model("arm3", "stepped"), (0, 0), (0.5, 0.3), 1.0, LIMITS, FAST),
     "start pose must be 3 finite joint angles"),
    (lambda arm: solve_ocp(arm, (0, 0), (0.5, 0.3), 1.0, ((2, 2), (4, 4)), FAST), "limits must be a taperarm.optimal"),
    (lambda arm: solve_ocp(arm, (0, 0), (0.5, 0.3), 1.0, LIMITS, {"intervals": 40}), "settings must be an OcpSettings"),
    (lambda arm: solve_ocp(arm, (0, 0), (0.5, 0.3), 1.0, LIMITS, FAST, red="x"), "red must be the reduced model"),
    (lambda arm: solve_ocp(arm, (0, 0), (0.5, 0.3), 1.0, LIMITS, OcpSettings(intervals=40, modes=1000)),
     "OCP modes = 1000 exceeds the arm's 38 DOFs"),
])
def test_solve_ocp_checks_its_arguments(arm, call, words):
    with pytest.raises(TaperarmError, match=words):
        call(arm)


@pytest.mark.parametrize("kw,words", [
    (dict(speed=("2", 2.0), accel=(4.0, 4.0)), "joint speed limits must be two finite values >= 0"),
    (dict(speed=2.0, accel=4.0), "joint speed limits must be two"),
    (dict(speed=None, accel=(4.0, 4.0)), "joint speed limits must be two"),
    (dict(speed=((2.0, 2.0), (1.0, 1.0)), accel=(4.0, 4.0)), "joint speed limits must be two"),
    (dict(speed=(True, 2.0), accel=(4.0, 4.0)), "joint speed limits must be two"),
    (dict(speed=(), accel=()), "joint speed limits must be two"),
])
def test_limits_are_real_numbers_one_per_joint(kw, words):
    with pytest.raises(TaperarmError, match=words):
        Limits(**kw)


def test_limits_keep_a_copy_of_floats():
    speed = np.array([2.0, 2.0])
    limits = Limits(speed, np.array([4.0, 4.0]))
    speed[0] = 9.0
    assert limits.speed == (2.0, 2.0) and limits == Limits((2.0, 2.0), (4.0, 4.0))


@pytest.mark.parametrize("kw,words", [(dict(degree=100), "OCP degree must be at most 9"),
                                      (dict(max_iter=10**12), "OCP max_iter must be at most 2147483647")])
def test_ocp_settings_stay_in_what_ipopt_and_radau_take(kw, words):
    with pytest.raises(TaperarmError, match=words):
        OcpSettings(**kw)


@pytest.mark.parametrize("args", [(1.0, 7, 4, 3), (1.0, 0, 4, 3), (1.0, 4, 0, 3), (0.0, 4, 4, 3), (-1.0, 4, 4, 3),
                                  (1.0, 3, 4, 3), (1.0, 4, 4, 0), (1.0, 4, 4, 10), (1.0, 4.5, 4, 3),
                                  (1.0, 10**12, 1, 3)])
def test_a_grid_of_odd_sizes_is_refused(args):
    with pytest.raises(TaperarmError, match="grid|motion time tm|exceeds the cap"):
        shooting.Grid(*args)


@pytest.mark.parametrize("args,words", [((math.nan, 1.0, 1.0), "the move must be a finite number, got nan"),
                                        ((math.inf, 1.0, 1.0), "the move must be a finite number"),
                                        ((1.0, math.nan, 1.0), "the speed limit must be a finite number"),
                                        ((1.0, 1.0, math.inf), "the acceleration limit must be a finite number"),
                                        (("1", 1.0, 1.0), "the move must be a finite number, got '1'"),
                                        ((1.0, 1.0, 1.0, math.nan), "the jerk limit must be a finite number")])
def test_rigid_min_time_is_never_nan(args, words):
    with pytest.raises(TaperarmError, match=words):
        rigid_min_time(*args)


@pytest.mark.parametrize("kw,words", [
    (dict(tolerance=-1.0), "minimum-time tolerance must be a finite number > 0 s, got -1"),  # looped for ever
    (dict(tolerance=math.nan), "minimum-time tolerance"),  # returned tm_high unsearched
    (dict(tolerance=0.0), "minimum-time tolerance"),
    (dict(tm_low=2.0), "tm_low must be a number from 0 to below tm_high = 1 s, got 2.0"),
    (dict(tm_low=math.nan), "tm_low must be a number"),
    (dict(tres=-1.0), "residual window tres must be > 0 s, got -1"),  # was "no profile meets RMS <= 100"
    (dict(rms_bound="0.3"), "RMS bound must be > 0"),
    (dict(tm_high="x"), "motion time tm must be > 0 s, got 'x'"),
    (dict(limits=None), "limits must be a taperarm.optimal.Limits"),
    (dict(move=(0.0, 0.0)), "move must turn at least one joint"),
    (dict(move=(0.5, 0.3, 0.1)), "move must be 2 finite joint angles"),
])
def test_minimum_time_checks_its_arguments_before_any_solve(arm, no_solve, kw, words):
    kw = {"start": (0.0, 0.0), "move": (0.5, 0.3), "rms_bound": 100.0, "limits": LIMITS, "tm_high": 1.0,
          "tres": 0.5, "settings": FAST, **kw}
    with pytest.raises(TaperarmError, match=words):
        minimum_time(arm, **kw)


@pytest.mark.parametrize("kw,words", [(dict(move=(0.0, 0.0)), "move must turn at least one joint"),
                                      (dict(start=(0.0, 0.0, 0.0)), "start pose must be 2 finite joint angles"),
                                      (dict(baselines="no"), "baselines must be True or False, got 'no'"),
                                      (dict(limits=Limits((1, 1, 1), (1, 1, 1))), "the limits are for 3 joints")])
def test_optimize_case_checks_its_arguments_before_any_solve(arm, no_solve, kw, words):
    kw = {"start": (0.0, 0.0), "move": (0.5, 0.3), "tm": 1.0, "tres": 0.5, "settings": FAST, **kw}
    with pytest.raises(TaperarmError, match=words):
        optimize_case(arm, **kw)


@pytest.mark.parametrize("call,words", [
    (lambda arm: baseline_motions(arm, (0, 0), (0.5, 0.3), 1.0, 0.0), "first natural frequency f1 must be > 0 Hz"),
    (lambda arm: baseline_motions(arm, (0, 0), (0.5, 0.3), 1.0, math.nan), "f1 must be > 0 Hz, got nan"),
    (lambda arm: baseline_motions(arm, (0, 0), (0.5, 0.3, 0.1), 1.0, 3.0), "move must be 2 finite joint angles"),
    (lambda arm: baseline_motions(arm, (0, 0), (0.5, 0.3), 1.0, 3.0, dropped=[]), "dropped must be a dict"),
    (lambda arm: default_limits(None), "default_limits takes the dict"),
    (lambda arm: default_limits({"trapezoid_k1": "x"}), "default_limits takes the dict"),
    (lambda arm: default_limits({"trapezoid_k1": poly7_motion(1.0, (0.5, 0.3)),
                                 "trapezoid_k2": poly7_motion(1.0, (0.5, 0.3, 0.1))}), "different joint counts"),
    (lambda arm: peak_jerk(None), "peak_jerk takes a JointMotion"),
    (lambda arm: peak_jerk(JointMotion("nan", 1.0, lambda t: (np.zeros((2, np.size(t))),) * 2
                                       + (np.full((2, np.size(t)), np.nan),))),
     "peak jerk of the motion 'nan' .* is not a number"),
])
def test_the_baselines_check_their_arguments(arm, call, words):
    with pytest.raises(TaperarmError, match=words):
        call(arm)


@pytest.mark.parametrize("args,words", [((MOVE, (0.5, 0.3), 0.0), "motion time tm must be > 0 s"),
                                        ((MOVE, (0.5, 0.3), 0.5), "tm = 0.5 s is not the motion's tm = 1 s"),
                                        ((MOVE, (0.5, 0.3, 0.1), 1.0), "move must be 2 finite joint angles"),
                                        ((MOVE, (0.5,), 1.0), "move must be 2 finite joint angles"),
                                        ((None, (0.5, 0.3), 1.0), "check_rest_to_rest takes a JointMotion")])
def test_check_rest_to_rest_checks_its_arguments(args, words):
    with pytest.raises(TaperarmError, match=words):
        check_rest_to_rest(*args)


@pytest.mark.parametrize("call,words", [
    (lambda red: gradients.jerk_energy_gradient(red, 1.0, np.ones((2, 10)), intervals_per_control=0),
     "intervals_per_control must be an integer >= 1"),
    (lambda red: gradients.jerk_energy_gradient(red, 1.0, np.ones((2, 10)), degree=0), "grid degree"),
    (lambda red: gradients.jerk_energy_gradient(red, 1.0, np.ones((2, 0))), "grid intervals"),
    (lambda red: gradients.jerk_energy_gradient(red, 1.0, np.ones((2, 1)), intervals_per_control=10**9),
     "exceeds the cap"),
    (lambda red: gradients.jerk_energy_gradient(red, 1.0, np.ones((2, 10)), start_relative=math.nan),
     "start_relative must be 1 finite relative angle"),
    (lambda red: gradients.jerk_energy_gradient("x", 1.0, np.ones((2, 10))), "red must be a reduced model"),
    (lambda red: gradients.trapezoid_energy_gradient(red, TrapezoidalProfile(0.3, 0.4, 0.3), (0.5, 0.3), rate=1e9),
     "collocation intervals of the trapezoid = 1000000000 exceeds the cap"),
    (lambda red: gradients.trapezoid_energy_gradient(red, TrapezoidalProfile(0.3, 0.4, 0.3), (0.5, 0.3),
                                                     intervals=(1.5, 1, 1)), "interval count of a phase"),
    (lambda red: gradients.trapezoid_energy_gradient(red, None, (0.5, 0.3)), "profile must be a TrapezoidalProfile"),
    (lambda red: gradients.trapezoid_energy_gradient(red, TrapezoidalProfile(0.3, 0.4, 0.3), (0.5, 0.3),
                                                     start_theta3=math.nan), "start_relative must be"),
])
def test_the_gradients_check_their_arguments(arm, call, words):
    red = reduced_model(arm, (0.0, 0.0), (0.5, 0.3), FAST)
    with pytest.raises(TaperarmError, match=words):
        call(red)


# ------------------------------------------------------------------------------------------------ feasibility
#: a rigid arm needs 2 sqrt(pi/2 / (10 deg/s^2)) = 6 s for joint 2's 90 deg: infeasible in 1 s
SLOW = Limits(tuple(np.deg2rad((100.0, 100.0))), tuple(np.deg2rad((10.0, 10.0))))
QUARTER = (np.pi / 2, 0.3)


@pytest.fixture
def no_work(monkeypatch):
    """Any OCP solve, reduced model or NLP fails the test: the refusal must come before them."""
    def boom(*a, **k):
        raise AssertionError("the OCP was set up before the refusal")

    for module, name in ((studies, "solve_ocp"), (problem, "reduced_model"), (problem._JerkProblem, "build")):
        monkeypatch.setattr(module, name, boom)


INFEASIBLE = [
    (QUARTER, SLOW, r"joint 2 cannot move 90 deg in tm = 1 s under speed 100 deg/s, accel 10 deg/s\^2 "
                    r"\(a rigid arm needs 6 s\)"),
    ((0.5, 0.3), Limits((2.0, 0.0), (4.0, 4.0)), "joint 3 must move 17.1887 deg but its speed limit is 0"),
    ((0.5, 0.3), Limits((2.0, 2.0), (4.0, 4.0), (0.0, 10.0)), "joint 2 must move 28.6479 deg but its jerk limit is 0"),
    ((0.5, 0.3), Limits((2.0, 2.0), (4.0, 4.0), (np.deg2rad(1e-9),) * 2), r"joint 2 cannot move 28.6479 deg in tm = 1 s .*jerk 1e-09 deg/s\^3 \(a rigid arm needs 9714 s\)"),
]


@pytest.mark.parametrize("move,limits,words", INFEASIBLE)
def test_the_api_refuses_a_move_the_limits_cannot_make(arm, no_work, move, limits, words):
    """The rigid-motion check of the command line is the library's: every entry point refuses in one line."""
    calls = [lambda: check_feasible(limits, move, 1.0),
             lambda: solve_ocp(arm, (0.0, 0.0), move, 1.0, limits, FAST),
             lambda: optimize_case(arm, (0.0, 0.0), move, 1.0, limits, 0.5, FAST),
             lambda: minimum_time(arm, (0.0, 0.0), move, 100.0, limits, 1.0, tres=0.5, settings=FAST)]
    for call in calls:
        with pytest.raises(TaperarmError, match=words):
            call()


@pytest.mark.parametrize("move,limits,words", INFEASIBLE)
def test_reduced_energy_of_refuses_a_move_the_limits_cannot_make(arm, move, limits, words, monkeypatch):
    red = reduced_model(arm, (0.0, 0.0), move, FAST)
    monkeypatch.setattr(problem._JerkProblem, "build", lambda *a, **k: pytest.fail("built before the refusal"))
    with pytest.raises(TaperarmError, match=words):
        reduced_energy_of(red, (0.0, 0.0), move, 1.0, limits, FAST)


def test_a_feasible_move_passes_and_a_held_joint_may_have_zero_limits():
    check_feasible(LIMITS, (0.5, 0.3), 1.0)
    check_feasible(Limits((2.0, 0.0), (4.0, 0.0), (100.0, 0.0)), (0.5, 0.0), 1.0)
    check_feasible(SLOW, QUARTER, 6.0 + 1e-9)


@pytest.mark.parametrize("args,words", [((None, (0.5, 0.3), 1.0), "limits must be a taperarm.optimal.Limits"),
                                        ((LIMITS, (0.5, 0.3, 0.1), 1.0), "move must be 2 finite joint angles"),
                                        ((LIMITS, (0.5, "0.3"), 1.0), "move must be 2 finite joint angles"),
                                        ((LIMITS, (0.5, 0.3), math.nan), "motion time tm must be > 0 s"),
                                        ((LIMITS, (0.5, 0.3), True), "motion time tm must be > 0 s")])
def test_check_feasible_checks_its_arguments(args, words):
    with pytest.raises(TaperarmError, match=words):
        check_feasible(*args)


@pytest.mark.parametrize("args,words", [((1.0, -1.0, 1.0), "the speed limit of a joint that must move must be > 0, "
                                                           "got -1.0"),
                                        ((1.0, 1.0, 0.0), "the acceleration limit .* must be > 0, got 0.0"),
                                        ((1.0, 1.0, 1.0, -2.0), "the jerk limit .* must be > 0, got -2.0")])
def test_rigid_min_time_names_a_limit_that_is_not_positive(args, words):
    with pytest.raises(TaperarmError, match=words):
        rigid_min_time(*args)


# ------------------------------------------------------------------------------------------------ settings
@pytest.mark.parametrize("kw,words", [
    (dict(tol=1e300), r"OCP tol must be a finite number in \(0, 1\) .*got 1e\+300"),
    (dict(tol=1.0), r"OCP tol must be a finite number in \(0, 1\)"),
    (dict(tol=0.0), "OCP tol must be"), (dict(tol=-1e-6), "OCP tol must be"), (dict(tol=math.nan), "OCP tol"),
    (dict(tol=math.inf), "OCP tol"), (dict(tol=True), "OCP tol .*got True"), (dict(tol="1e-6"), "OCP tol .*'1e-6'"),
    (dict(smooth_weight=1e300), "OCP smooth_weight must be a finite number > 0 and at most 1"),
    (dict(smooth_weight=2.0), "OCP smooth_weight .*got 2.0"), (dict(smooth_weight=math.nan), "OCP smooth_weight"),
    (dict(smooth_weight=math.inf), "OCP smooth_weight"), (dict(smooth_weight=True), "OCP smooth_weight .*True"),
    (dict(max_iter=True), "OCP max_iter must be an integer >= 1"), (dict(max_iter=0), "OCP max_iter"),
    (dict(max_iter=100.0), "OCP max_iter"), (dict(intervals=np.float64(80)), "OCP intervals must be an integer"),
    (dict(degree=False), "OCP degree"), (dict(modes=-3), "OCP modes"), (dict(control_every="4"), "OCP control_every"),
    (dict(robust=math.nan), "robust frequency error"), (dict(robust_amplitude=True), "OCP robust_amplitude must be"),
    (dict(hessian=np.array(["gauss-newton", "x"])), "OCP hessian must be one of 'gauss-newton', 'limited-memory'"),
    (dict(hessian="exact"), "OCP hessian must be one of"), (dict(mu_strategy=None), "OCP mu_strategy must be one of"),
    (dict(mu_strategy=["adaptive"]), "OCP mu_strategy"), (dict(damping=np.array([1, 2])), "OCP damping must be one of"),
    (dict(damping=None), "OCP damping"), (dict(stiffening=np.float64(1.0)), "OCP stiffening must be True or False"),
])
def test_ocp_settings_refuse_absurd_values_in_one_line(kw, words):
    with pytest.raises(TaperarmError, match=words):
        OcpSettings(**kw)


@pytest.mark.parametrize("kw", [{}, dict(intervals=40), dict(intervals=4), dict(intervals=640, control_every=32),
                                dict(tol=1e-10), dict(tol=0.5), dict(smooth_weight=1.0), dict(smooth_weight=1e-9),
                                dict(max_iter=1), dict(degree=9), dict(robust=0.1), dict(robust_amplitude=0.0),
                                dict(hessian="limited-memory"), dict(mu_strategy="monotone"),
                                dict(damping="strain-rate"), dict(stiffening=False), dict(tol=np.float64(1e-8)),
                                dict(max_iter=np.int64(50))])
def test_ocp_settings_keep_every_meaningful_value(kw):
    s = OcpSettings(**kw)
    for name, value in kw.items():
        assert getattr(s, name) == value


# ------------------------------------------------------------------------------------------------ other numbers
@pytest.mark.parametrize("call,words", [
    (lambda arm: mode1_damping_ratio(arm, 0.0), "first natural frequency f1 must be > 0 Hz, got 0.0"),
    (lambda arm: mode1_damping_ratio(arm, math.nan), "f1 must be > 0 Hz, got nan"),
    (lambda arm: mode1_damping_ratio(arm, "3"), "f1 must be > 0 Hz, got '3'"),
    (lambda arm: mode1_damping_ratio(arm, True), "f1 must be > 0 Hz, got True"),
    (lambda arm: mode1_damping_ratio(None, 3.0), "the arm must be an ArmModel"),
    (lambda arm: default_limits({}, "1"), "motion time tm must be > 0 s, got '1'"),
    (lambda arm: LIMITS.admit(("1", 1.0), (1.0, 1.0)), r"peak speed must be 2 real numbers .*got \('1', 1.0\)"),
    (lambda arm: LIMITS.admit((1.0, 1.0), (True, 1.0)), "peak acceleration must be 2 real numbers"),
    (lambda arm: LIMITS.admit((math.nan, 1.0), (1.0, 1.0)), "peak speed must be 2 real numbers"),
    (lambda arm: LIMITS.admit((1.0, 1.0, 1.0), (1.0, 1.0)), "peak speed must be 2 real numbers"),
    (lambda arm: Limits((2.0, 2.0), (4.0, 4.0), (9.0, 9.0)).admit((1, 1), (1, 1), ("x", 1)), "peak jerk must be"),
    (lambda arm: studies.verification_options(FAST, "no"), "stiffening must be True or False, got 'no'"),
    (lambda arm: studies.verification_options(FAST, None, "fastest"),
     "backend must be one of 'fast', 'reference' .*got 'fastest'"),
    (lambda arm: studies.verification_options(None), "settings must be an OcpSettings"),
    (lambda arm: studies.check_verification_size(None, 1.0, 0.5), "the arm must be an ArmModel"),
    (lambda arm: studies.check_verification_size(arm, 1.0, 0.5, None), "settings must be an OcpSettings"),
    (lambda arm: studies.check_verification_size(arm, 1.0, 0.5, FAST, [1.0]), "baselines must be JointMotions"),
])
def test_numbers_flags_and_names_of_the_optimal_api_are_checked(arm, call, words):
    with pytest.raises(TaperarmError, match=words):
        call(arm)


def test_admit_still_reads_an_unbounded_jerk():
    lim = Limits((2.0, 2.0), (4.0, 4.0), (9.0, 9.0))
    assert lim.admit((1, 1), (1, 1), (1, 1)) and not lim.admit((1, 1), (1, 1), (math.inf, 1))
    assert LIMITS.admit(np.array([2.0, 2.0]), np.float64(4.0) * np.ones(2)) and not LIMITS.admit((3, 1), (1, 1))


@pytest.mark.parametrize("kw,words", [(dict(backend="fastest"), "backend must be one of"),
                                      (dict(stiffening="no"), "stiffening must be True or False")])
def test_the_verification_options_are_refused_before_any_solve(arm, no_solve, kw, words):
    """Once checked only after the solve: a bad backend, or a stiffening "no" read as yes."""
    with pytest.raises(TaperarmError, match=words):
        optimize_case(arm, (0.0, 0.0), (0.5, 0.3), 1.0, LIMITS, 0.5, FAST, **kw)
    with pytest.raises(TaperarmError, match=words):
        minimum_time(arm, (0.0, 0.0), (0.5, 0.3), 100.0, LIMITS, 1.0, tres=0.5, settings=FAST, **kw)


@pytest.mark.parametrize("call,words", [
    (lambda red: reduced_energy_of(red, (0.0, math.nan), (0.5, 0.3), 1.0, LIMITS, FAST), "start pose must be 2 finite"),
    (lambda red: reduced_energy_of(red, (0.0, 0.0), (0.5, True), 1.0, LIMITS, FAST), "move must be 2 finite"),
    (lambda red: reduced_energy_of(red, (0.0, 0.0), (0.0, 0.0), 1.0, LIMITS, FAST), "move must turn at least one"),
    (lambda red: reduced_energy_of(red, (0.0, 0.0, 0.0), (0.5, 0.3), 1.0, LIMITS, FAST), "start pose must be 2"),
    (lambda red: reduced_energy_of(None, (0.0, 0.0), (0.5, 0.3), 1.0, LIMITS, FAST), "red must be a reduced model"),
    (lambda red: gradients.jerk_energy_gradient(red, 1.0, np.ones((2, 10)), start_relative=True),
     "start_relative must be 1 finite relative angle"),
    (lambda red: gradients.jerk_energy_gradient(red, 1.0, np.ones((2, 10)), start_relative="0.1"),
     "start_relative must be"),
    (lambda red: gradients.jerk_energy_gradient(red, 1.0, np.ones((2, 10), bool)), "jerks must be a finite .* real"),
    (lambda red: gradients.jerk_energy_gradient(red, 1.0, [["1"] * 10] * 2), "jerks must be a finite .* real"),
    (lambda red: gradients.jerk_energy_gradient(red, 1.0, [[1.0] * 10, [1.0] * 9]), "jerks must be a finite"),
    (lambda red: gradients.trapezoid_energy_gradient(red, TrapezoidalProfile(0.3, 0.4, 0.3), (0.5, True)),
     "move must be 2 finite joint angles"),
    (lambda red: gradients.trapezoid_energy_gradient(red, TrapezoidalProfile(0.3, 0.4, 0.3), ("0.5", "0.3")),
     "move must be 2 finite joint angles"),
    (lambda red: gradients.trapezoid_energy_gradient(red, TrapezoidalProfile(0.3, 0.4, 0.3), (0.5, 0.3),
                                                     start_theta3="0"), "start_relative must be"),
    (lambda red: gradients.trapezoid_intervals(None), "profile must be a TrapezoidalProfile, got NoneType"),
    (lambda red: gradients.sensor_rms_measure(None, red), "the arm must be an ArmModel"),
    (lambda red: gradients.sensor_rms_measure(build_model("sy1", "stepped", elements=(4, 8)), "x"),
     "red must be a reduced model"),
    # one sample a window, or fewer than two a period of the first mode, measures no vibration
    (lambda red: gradients.sensor_rms_measure(build_model("sy1", "stepped", elements=(4, 8)), red, sample_rate=1e-9),
     "sample rate sample_rate must be at least twice f1 = .* got 1e-09 Hz"),
])
def test_the_reduced_energy_and_gradients_take_only_real_numbers(arm, call, words):
    red = reduced_model(arm, (0.0, 0.0), (0.5, 0.3), FAST)
    with pytest.raises(TaperarmError, match=words):
        call(red)


def test_the_gradients_still_take_numpy_numbers(arm):
    red = reduced_model(arm, (0.0, 0.0), (0.5, 0.3), FAST)
    jerks = np.linspace(-1.0, 1.0, 20).reshape(2, 10)
    ref = gradients.jerk_energy_gradient(red, 1.0, jerks, start_relative=0.1)
    for start in (np.float64(0.1), np.array(0.1), [0.1], np.array([0.1])):
        value, grad = gradients.jerk_energy_gradient(red, 1.0, jerks,
                                                     start_relative=start)
        assert value == ref[0] and np.array_equal(grad, ref[1])
    assert gradients.jerk_energy_gradient(red, 1.0, jerks.tolist(), start_relative=0.1)[0] == ref[0]
    assert gradients.jerk_energy_gradient(red, 1.0, (jerks * 2).astype(int), 0.1)[0] > 0


# ------------------------------------------------------------------------------------------------ export, profiles
@pytest.mark.parametrize("rate", ["1000", None, True])
def test_an_export_rate_is_a_real_number(rate):
    with pytest.raises(TaperarmError, match="--rate must be a finite number > 0 Hz"):
        sample_trajectory(MOVE, (0.0, 0.0), rate)


@pytest.mark.parametrize("call,words", [
    (lambda: sample_trajectory(None, (0.0, 0.0), 10.0), "the exported motion must be a JointMotion"),
    (lambda: sample_trajectory(MOVE, (1e300, 0.0), 10.0), "exceeds the cap of 3600"),
    (lambda: save_motion("p.csv", None, (0.0, 0.0), 0.01), "the saved motion must be a JointMotion"),
    (lambda: save_motion("p.csv", MOVE, (1e300, 0.0), 0.01), "exceeds the cap of 3600"),
    (lambda: save_motion("p.csv", MOVE, (0.0, 0.0), "0.01"), "profile sample step must be > 0 s"),
    (lambda: save_motion("p.csv", MOVE, (0.0, 0.0), True), "profile sample step must be > 0 s"),
    (lambda: write_profile("p.csv", [0, 1], np.zeros((2, 3)), np.zeros((2, 3))), r"must be \(joints, 2\)"),
    (lambda: write_profile("p.csv", [0, 1], np.full((2, 2), np.nan), np.zeros((2, 2))), "must be finite numbers"),
    (lambda: write_export("x.txt", MOVE, (0.0, 0.0), 10.0), "export 'x.txt' must end in .csv or .json"),
    (lambda: write_export(5, MOVE, (0.0, 0.0), 10.0), "export must be a file path, got 5"),
    (lambda: read_profile(5), "profile must be a file path, got 5"),
])
def test_export_and_profile_arguments_are_checked(tmp_path, monkeypatch, call, words):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(TaperarmError, match=words):
        call()
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("write", [lambda p: write_export(p, MOVE, (0.0, 0.0), 10.0),
                                   lambda p: save_motion(p, MOVE, (0.0, 0.0), 0.01),
                                   lambda p: write_profile(p, [0.0, 1.0], np.zeros((2, 2)), np.zeros((2, 2)))])
def test_an_output_never_replaces_a_foreign_file(tmp_path, write):
    mine = tmp_path / "mine.csv"
    mine.write_text("my own data\n")
    with pytest.raises(TaperarmError, match="exists and was not written by taperarm"):
        write(mine)
    assert mine.read_text() == "my own data\n"
    with pytest.raises(TaperarmError, match="is a directory|must end in"):
        write(tmp_path)
    write(tmp_path / "ours.csv")
    write(tmp_path / "ours.csv")  # its own output is replaced


def test_read_export_csv_refuses_what_is_not_an_export(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text(",".join(("t_s", "shoulder_rad", "elbow_rad", "shoulder_rad_s", "elbow_rad_s", "shoulder_rad_s2",
                             "elbow_rad_s2", "shoulder_rad_s3", "elbow_rad_s3")) + "\n1,2\n")
    for path, words in ((bad, "not a taperarm export"), (tmp_path / "none.csv", "No such file"),
                        (tmp_path, "not a regular file")):
        with pytest.raises(TaperarmError, match=words):
            read_export_csv(path)
    good = tmp_path / "good.csv"
    tr = write_export(good, MOVE, (0.0, 0.0), 10.0)
    assert np.array_equal(read_export_csv(good).position, tr.position)


def test_a_profile_with_a_huge_field_is_one_line(tmp_path):
    p = tmp_path / "p.csv"
    p.write_text("t,theta2,theta3,omega2,omega3\n0,0,0,0," + "0" * 200_000 + "\n1,0,0,0,0\n")
    with pytest.raises(TaperarmError, match="line 2: not a CSV row"):
        read_profile(p)


def test_the_profile_reader_holds_no_string_per_field(tmp_path, traced_peak):
    """A file of many (ignored) columns: the rows are read one at a time, not all kept as Python strings."""
    rows, extra = 2001, 400
    t = np.linspace(0.0, 1.0, rows)
    lines = ["t,theta2,theta3,omega2,omega3," + ",".join(f"x{i}" for i in range(extra))]
    tail = "," + ",".join("0" * extra)
    lines += [f"{x:.17g},0,0,0,0{tail}" for x in t]
    p = tmp_path / "wide.csv"
    p.write_text("\n".join(lines) + "\n")
    size = p.stat().st_size
    prof, peak = traced_peak(lambda: read_profile(p))
    assert prof.t.size == rows
    assert peak < 6 * size, (peak, size)  # 800k fields as strings and lists: ~70 MB; the text: ~4 x 1.6 MB


def test_blank_rows_end_a_profile_but_do_not_interrupt_it(tmp_path):
    p = tmp_path / "p.csv"
    p.write_text("t,theta2,theta3,omega2,omega3\n0,0,0,0,0\n1,0,0,0,0\n\n\n")
    assert read_profile(p).t.size == 2
    p.write_text("t,theta2,theta3,omega2,omega3\n0,0,0,0,0\n\n1,0,0,0,0\n")
    with pytest.raises(TaperarmError, match="line 3 has 0 values, the header 5"):
        read_profile(p)


# ------------------------------------------------------------------------------------------------ figures
@pytest.mark.parametrize("table,words", [({}, "plot_table takes a non-empty"), ({"FF": []}, "non-empty"),
                                         ({"FF": [math.nan, 1.0]}, "is not a finite number")])
def test_plot_table_refuses_empty_and_nan_tables(tmp_path, table, words):
    from taperarm.plots.figures import plot_table

    with pytest.raises(TaperarmError, match=words):
        plot_table(table, tmp_path / "t.png")
    assert not (tmp_path / "t.png").exists()


def test_a_figure_never_replaces_a_foreign_file(tmp_path):
    from taperarm.plots.figures import plot_table

    mine = tmp_path / "mine.png"
    mine.write_text("mine")
    for path, words in ((mine, "exists and was not written by taperarm"), (tmp_path, "must end in .png"),
                        (tmp_path / "x.jpg", "must end in .png or .pdf or .svg")):
        with pytest.raises(TaperarmError, match=words):
            plot_table({"FF": [1.0, 2.0]}, path)
    assert mine.read_text() == "mine"


@pytest.mark.parametrize("deg,hz,words", [(np.zeros(0), np.zeros((0, 2)), "m >= 1"),
                                          (np.array([0.0, 10.0]), np.full((2, 2), np.nan), "is not a finite number"),
                                          (np.array([0.0, 10.0, 20.0]), np.ones((2, 2)), r"got shapes \(3,\)"),
                                          (np.array([0.0, 10.0]), np.ones(2), r"got shapes \(2,\) and \(2,\)")])
def test_plot_frequency_map_checks_its_data(tmp_path, deg, hz, words):
    from taperarm.plots.modal import plot_frequency_map

    arm = build_model("sy1", "stepped", elements=(4, 4))
    with pytest.raises(TaperarmError, match=words):
        plot_frequency_map(arm, 0.0, deg, hz, tmp_path / "m.png")


def test_plot_mode_shapes_checks_its_result(tmp_path):
    from taperarm.modal import natural_modes
    from taperarm.plots.figures import plot_signal
    from taperarm.plots.modal import plot_mode_shapes

    arm = build_model("sy1", "stepped", elements=(4, 4))
    for result, model, words in ((natural_modes(arm, 0.0, 0.3, n_modes=2, shapes=False), arm, "were not computed"),
                                 (natural_modes(arm, 0.0, 0.3, n_modes=2), build_model("sy1", "stepped",
                                                                                       elements=(4, 8)),
                                  "they are of another model")):
        with pytest.raises(TaperarmError, match=words):
            plot_mode_shapes(model, result, tmp_path / "s.png")
    with pytest.raises(TaperarmError, match="plot_signal takes a TransientResult, got NoneType"):
        plot_signal(None, tmp_path / "g.png")
