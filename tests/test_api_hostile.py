"""Hostile calls of the Python API, as a script would make them: each is refused with a TaperarmError naming the
value, or gives the right answer — never a raw exception, a NaN, an ignored argument or a stale cached value."""
import math

import numpy as np
import pytest

from taperarm import build_model, load_system, simulate
from taperarm.core.errors import TaperarmError
from taperarm.modal import first_natural_frequency, frequency_map
from taperarm.model.system import with_frequencies_scaled
from taperarm.model.system_edit import with_parameters
from taperarm.transient.motions import poly7_motion, sampled_motion, shaped_motion, trapezoid_motion
from taperarm.transient.profiles import TrapezoidalProfile
from taperarm.transient.simulation import residual_table, simulate_motion


@pytest.fixture(scope="module")
def arm():
    return build_model("sy1", "stepped", elements=(4, 4))


def test_the_typed_f1_of_the_thesis_belongs_to_the_shipped_sy1_only():
    changed = with_parameters(load_system("sy1"), {"m3": 2.0})  # keeps the name sy1
    arm = build_model(changed, "exact", thesis=True)
    r = simulate(changed, model="exact", case="FF", k=2, thesis=True, tm=1.0, tres=0.5, arm=arm)
    assert r.f1_target_hz == pytest.approx(first_natural_frequency(arm, math.pi / 2, 0.0), rel=1e-12)
    shipped = simulate("sy1", model="exact", case="FF", k=2, thesis=True, tm=1.0, tres=0.5)
    assert shipped.f1_target_hz == 2.8706  # the listing's typed value


def test_a_motion_keeps_its_own_inputs(arm):
    move = np.array([0.5, 0.3])
    m = poly7_motion(1.0, move)
    before = simulate_motion(arm, m, (0.0, 0.0), tres=0.5).rms_residual
    move[:] = [1.0, 1.0]  # the caller's array changed afterwards
    assert simulate_motion(arm, m, (0.0, 0.0), tres=0.5).rms_residual == before
    t = np.linspace(0.0, 1.0, 41)
    s = t**3 * (10 - 15 * t + 6 * t**2)
    omega = np.vstack([30 * t**2 * (1 - t) ** 2, 0 * t]) * 0.5
    sampled = sampled_motion(t, np.vstack([0.5 * s, 0 * t]), omega)
    first = simulate_motion(arm, sampled, (0.0, 0.0), tres=0.5).rms_residual
    omega *= 2.0
    assert simulate_motion(arm, sampled, (0.0, 0.0), tres=0.5).rms_residual == first


@pytest.mark.parametrize("amplitudes,times,words", [
    ([0.5, 0.5], [0.3, 0.0], "shaper times must increase from t >= 0"),
    ([0.5, 0.5], [-0.3, 0.0], "shaper times must increase from t >= 0"),
    ([0.3, 0.3, 0.4], [0.0, 0.3], "one time per amplitude"),
    ([], [], "non-empty"),
])
def test_a_shaper_impulse_train_is_checked(amplitudes, times, words):
    with pytest.raises(TaperarmError, match=words):
        shaped_motion(poly7_motion(1.0, (0.5, 0.3)), amplitudes, times, "s")


def test_a_result_that_is_not_a_number_is_an_error(arm):
    with pytest.raises(TaperarmError, match="exceeds the cap|is not a finite number"):
        simulate_motion(arm, poly7_motion(1.0, (1e20, 0.0)), (0.0, 0.0), tres=0.5, stiffening=False)
    with pytest.raises(TaperarmError, match="is not a finite number"):
        profile = TrapezoidalProfile(1e-300, 0.2, 0.8)
        simulate_motion(arm, trapezoid_motion(profile, (0.5, 0.3)), (0.0, 0.0), tres=0.5)


def test_a_polynomial_motion_too_short_for_its_move_is_refused_not_nan():
    with pytest.raises(TaperarmError, match=r"tm = 1e-300 s is too short for the move \[0.5, 0.3\] rad"):
        poly7_motion(1e-300, (0.5, 0.3))
    # a short motion's peaks are sampled inside it, not only at its ends (where the acceleration is zero)
    speed, accel = poly7_motion(1e-4, (0.5, 0.3)).peaks()
    assert np.allclose(accel, 7.5132 * np.array([0.5, 0.3]) / 1e-8, rtol=1e-4)


@pytest.mark.parametrize("start,move", [((1e300, 0.0), (0.5, 0.3)), ((0.0, 0.0), (90.0, 170.0))])
def test_the_api_caps_angles_as_the_command_line(arm, start, move):
    # (90, 170) "degrees" passed as radians: 5157 deg and more, beyond ten turns
    with pytest.raises(TaperarmError, match="exceeds the cap of 3600|must be finite"):
        simulate_motion(arm, poly7_motion(1.0, move), start, tres=0.5)


@pytest.mark.parametrize("f1", [0.0, -1.0, math.nan])
def test_an_f1_override_is_checked(arm, f1):
    with pytest.raises(TaperarmError, match="first natural frequency f1 must be > 0 Hz"):
        simulate_motion(arm, poly7_motion(1.0, (0.5, 0.3)), (0.0, 0.0), tres=0.5, f1=f1)


def test_a_sample_rate_with_the_newmark_scheme_is_refused(arm):
    with pytest.raises(TaperarmError, match="sample_rate belongs to the converged scheme"):
        simulate_motion(arm, poly7_motion(1.0, (0.5, 0.3)), (0.0, 0.0), tres=0.5, scheme="newmark", sample_rate=100)


@pytest.mark.parametrize("key", ["case", "start", "move"])
def test_residual_table_runs_its_own_cases(arm, key):
    with pytest.raises(TaperarmError, match=f"{key} cannot be given"):
        residual_table("sy1", arm=arm, tm=1.0, tres=0.5, ks=(1,), cases=("FF",), **{key: "FF" if key == "case" else (10, 10)})


@pytest.mark.parametrize("kw,words", [(dict(model="exact"), "model = 'stepped', but model = 'exact'"),
                                      (dict(thesis=True), "thesis = False, but thesis = True"),
                                      (dict(elements=(6, 8)), "elements = (4, 4), but elements = (6, 8)")])
def test_a_prebuilt_arm_must_be_the_model_asked_for(arm, kw, words):
    with pytest.raises(TaperarmError, match=words.replace("(", r"\(").replace(")", r"\)")):
        simulate("sy1", case="FF", tm=1.0, tres=0.5, arm=arm, **kw)


def test_a_sampled_motion_is_checked():
    t = np.linspace(0.0, 1.0, 5)
    with pytest.raises(TaperarmError, match="profile angles .* must be finite"):
        sampled_motion(t, np.array([[0, 0.1, np.nan, 0.3, 0.4], [0] * 5]), np.zeros((2, 5)))
    with pytest.raises(TaperarmError, match=r"must be \(joints, 5\) each"):
        sampled_motion(t, np.zeros((2, 5)), np.zeros((2, 4)))


@pytest.mark.parametrize("kw,words", [(dict(intervals=200000), "exceeds the cap of 2000"),
                                      (dict(control_every=0), "control_every must be an integer >= 1"),
                                      (dict(smooth_weight=-1.0), "smooth_weight must be a finite number > 0"),
                                      (dict(stiffening="no"), "stiffening must be True or False")])
def test_ocp_settings_are_checked(kw, words):
    pytest.importorskip("casadi")
    from taperarm.optimal.problem import OcpSettings

    with pytest.raises(TaperarmError, match=words):
        OcpSettings(**kw)


def test_save_motion_checks_its_start_and_size(tmp_path):
    from taperarm.transient.motion_file import save_motion

    m = poly7_motion(1.0, (0.5, 0.3))
    for start in ((0.3,), (math.nan, 0.0)):
        with pytest.raises(TaperarmError, match="start pose must be 2 finite joint angles"):
            save_motion(tmp_path / "p.csv", m, start, 0.01)
    with pytest.raises(TaperarmError, match="PROFILE_SAMPLES"):
        save_motion(tmp_path / "p.csv", m, (0.0, 0.0), 1e-9)
    assert not (tmp_path / "p.csv").exists()


def test_frequency_map_is_capped(arm):
    with pytest.raises(TaperarmError, match="poses of the frequency map = 20001 exceeds the cap of 10000"):
        frequency_map(arm, np.linspace(-math.pi, math.pi, 20001))


def test_scaled_frequencies_stay_in_the_physical_range():
    with pytest.raises(TaperarmError, match=r"material.E must be in \[1e\+06, 1e\+13\]"):
        with_frequencies_scaled(load_system("sy1"), 1e10)


@pytest.mark.parametrize("call", [lambda: build_model("sy1", thesis="no"),
                                  lambda: simulate("sy1", tm=1.0, tres=0.5, stiffening="no"),
                                  lambda: simulate("sy1", tm=1.0, tres=0.5, triangular="no")])
def test_a_flag_is_a_bool_not_a_truthy_string(call):
    with pytest.raises(TaperarmError, match="must be True"):
        call()


def test_an_override_of_the_scheme_stays_in_the_system_files_range():
    with pytest.raises(TaperarmError, match=r"gamma must be in \[0, 0.5\]"):
        simulate("sy1", tm=1.0, tres=0.5, scheme="newmark", gamma=5.0)
    with pytest.raises(TaperarmError, match=r"dt must be in \[1e-07, 0.1\]"):
        simulate("sy1", tm=1.0, tres=0.5, dt=0.5)


def test_one_parameter_under_two_names_is_refused():
    with pytest.raises(TaperarmError, match="tip.mass given twice"):
        with_parameters(load_system("sy1"), {"m3": 0.5, "tip.mass": 0.7})


def test_wrong_types_are_one_line_errors(arm):
    from taperarm.model.element import stiffness

    with pytest.raises(TaperarmError, match="takes an ArmModel and a JointMotion"):
        simulate_motion(arm, None, (0.0, 0.0))
    with pytest.raises(TaperarmError, match="start pose must be 2 joint angles"):
        simulate_motion(arm, poly7_motion(1.0, (0.5, 0.3)), "0,0", tres=0.5)
    assert np.array_equal(stiffness(7e10, 1e-4, 1e-9, 0.1, 0.2, n=1.0), stiffness(7e10, 1e-4, 1e-9, 0.1, 0.2, n=1))
    with pytest.raises(TaperarmError, match="section exponent n must be one of"):
        stiffness(7e10, 1e-4, 1e-9, 0.1, 0.2, n=1.5)


@pytest.mark.parametrize("call,words", [
    (lambda e: e.stiffness([], 1e-4, 1e-9, 0.1, 0.2), r"E is empty \(shape \(0,\)\)"),
    (lambda e: e.mass(2700.0, 1e-4, np.zeros(0), 0.0), r"L is empty \(shape \(0,\)\)"),
    (lambda e: e.stiffness(7e10, 1e-4, 1e-9, 0.1, 0.2, beta=[]), "beta is empty"),
    (lambda e: e.inertia_load(2700.0, 1e-4, 0.1, 0.0, np.zeros((0, 2)), [0.0, 0.0]), r"a0 is empty \(shape \(0, 2\)\)"),
    (lambda e: e.geometric_stiffness(0.1, np.zeros((0, 4))), "n is empty"),
    (lambda e: e.rotation_components(np.zeros((0, 6, 6))), "k is empty"),
    (lambda e: e.stiffness([7e10] * 2, [1e-4] * 3, 1e-9, 0.1, 0.2),
     r"the arrays do not broadcast to one batch: E \(2,\), A1 \(3,\)"),
    (lambda e: e.inertia_load([2700.0] * 3, 1e-4, 0.1, 0.0, np.zeros((2, 2)), [0.0, 0.0]), r"rho \(3,\).*a0 \(2,\)"),
    (lambda e: e.geometric_stiffness([0.1] * 3, np.zeros((2, 4))), r"L \(3,\), n \(2,\)"),
    (lambda e: e.stiffness(7e10, None, 1e-9, 0.1, 0.2), "A1 must be a real number or an array of them, got None"),
    (lambda e: e.mass("2700", 1e-4, 0.1, 0.0), "rho must be a real number"),
    (lambda e: e.stiffness(7e10, 1e-4, 1e-9, 0.1, 0.2 + 1j), "alpha must be a real number"),
    (lambda e: e.mass([2700.0, [1.0, 2.0]], 1e-4, 0.1, 0.0), "rho must be a real number"),
    (lambda e: e.inertia_load(2700.0, 1e-4, 0.1, 0.0, [np.inf, 0.0], [0.0, 0.0]), "a0 must be finite"),
    (lambda e: e.geometric_stiffness(0.1, [1.0, 2.0, 3.0]), "n must have a last dimension of 4"),
    (lambda e: e.rotation_components(np.full((6, 6), np.nan)), "k must be finite"),
    (lambda e: e.rotation_components(np.eye(6), nodes=2), r"nodes must be \(1, 2\) or \(1,\)"),
])
def test_the_element_kernels_refuse_empty_mismatched_and_non_real_arrays(call, words):
    from taperarm.model import element

    with pytest.raises(TaperarmError, match=words):
        call(element)


@pytest.mark.parametrize("theta", [[0.3, 0.4], np.zeros(6), np.array([0.3]), math.nan, "0.3", True, None])
def test_to_global_turns_by_one_angle(theta):
    from taperarm.model.element import stiffness, to_global

    k = stiffness(7e10, 1e-4, 1e-9, [0.1, 0.2], 0.2)  # a stack of two
    with pytest.raises(TaperarmError, match="theta must be"):
        to_global(k, theta)  # six angles would turn the six columns of each matrix
    turned = to_global(k, np.float64(0.3))
    assert np.array_equal(turned[1], to_global(k[1], 0.3))


@pytest.mark.parametrize("kw,words", [
    (dict(method="foo"), "method must be one of auto, subspace, lapack, dense, got 'foo'"),
    (dict(method=None), "method must be one of"),
    (dict(method="foo", speeds=(0.0, 0.0)), "method must be one of"),
    (dict(method="lapack", shapes=False, speeds=(1.0, 0.5)), "no method choice"),
    (dict(start=np.zeros((26, 2)), speeds=(1.0, 0.5)), "no start block"),
    (dict(start=np.zeros(3)), r"start must be a block of modes \(n_dofs = 26, k >= 1\)"),
    (dict(start=np.full((26, 2), np.nan)), "start must be finite"),
    (dict(method="lapack", start=np.ones((26, 2))), "method 'lapack' is direct and takes none"),
    (dict(shapes="no"), "shapes must be True or False, got 'no'"),
    (dict(speeds=(1.0, 0.5), stiffening="no"), "stiffening must be True, False or None, got 'no'"),
    (dict(n_modes=0), "number of modes must be an integer in 1..26"),
    (dict(n_modes=-2), "number of modes"),
    (dict(n_modes=True), "number of modes"),
    (dict(n_modes=10**9), "number of modes"),
    (dict(theta3=math.inf), "pose angle theta3 must be a finite number"),
    (dict(theta3=1e300), "exceeds the cap of 3600"),
    (dict(theta3=1e300, speeds=(1.0, 0.5)), "exceeds the cap of 3600"),
])
def test_natural_modes_checks_its_arguments(arm, kw, words):
    from taperarm.modal import natural_modes

    kw = {"theta3": 0.3, **kw}
    with pytest.raises(TaperarmError, match=words):
        natural_modes(arm, 0.0, **kw)


@pytest.mark.parametrize("kw,words", [
    (dict(k=-5), "deceleration multiple k must be > 0, got -5"),
    (dict(k=3), r"k = 3 gives tdec = k T1h = 0.52.* s \(T1h = 0.17.* s\), not the explicit profile's tdec = 0.3 s"),
    (dict(k=True), "deceleration multiple k must be a number > 0, got True"),
    (dict(triangular=True), "triangular has tcon = 0, not the explicit profile's tcon = 0.2 s"),
    (dict(triangular="no"), "triangular must be True or False, got 'no'"),
    (dict(tm=2.0), "tm = 2.0 is not the explicit profile's motion time tacc [+] tcon [+] tdec = 1 s"),
    # the rule's default values given explicitly are checked too
    (dict(k=1), r"k = 1 gives tdec = k T1h = 0.17.* s \(T1h = 0.17.* s\), not the explicit profile's tdec = 0.3 s"),
    (dict(tm=3.0), "tm = 3.0 is not the explicit profile's motion time tacc [+] tcon [+] tdec = 1 s"),
    (dict(profile=poly7_motion(1.0, (0.5, 0.3))), "profile must be a TrapezoidalProfile .*, got JointMotion"),
    (dict(profile=None, k=True), "deceleration multiple k must be a number > 0, got True"),
    (dict(profile=None, k="2"), "deceleration multiple k must be a number > 0, got '2'"),
    (dict(profile=None, k=-5), "deceleration multiple k must be > 0, got -5"),
])
def test_an_explicit_profile_checks_the_options_of_the_rule(arm, kw, words):
    kw = {"profile": TrapezoidalProfile(0.5, 0.2, 0.3), **kw}
    with pytest.raises(TaperarmError, match=words):
        simulate("sy1", arm=arm, tres=0.5, **kw)


def test_an_explicit_profile_takes_its_own_k_and_tm(arm):
    from taperarm.model.poses import load_case
    from taperarm.transient.profiles import deceleration_time_profile
    from taperarm.transient.simulation import target_f1

    profile = deceleration_time_profile(1.0, target_f1(arm, load_case("FF")), 2)
    r = simulate("sy1", arm=arm, tres=0.5, profile=profile)
    for kw in (dict(k=2), dict(tm=1.0), dict(k=2.0, tm=1.0)):
        assert simulate("sy1", arm=arm, tres=0.5, profile=profile, **kw).rms_residual == r.rms_residual


@pytest.mark.parametrize("args,words", [
    (("ei", 4.0, 0.004, 0.0), r"EI vibration tolerance v_tol must be in \(0, 0.15\]"),
    (("ei", 4.0, 0.004, -0.05), r"v_tol must be in \(0, 0.15\]"),
    (("ei", 4.0, 0.004, 0.5), r"v_tol must be in \(0, 0.15\]"),
    (("ei", 4.0, 0.004, math.nan), r"v_tol must be in \(0, 0.15\] .*, got nan"),
    (("ei", 4.0, 0.004, True), "v_tol must be a number, got True"),
    (("ei", 4.0, 0.004, "0.05"), "v_tol must be a number"),
    (("zv", 4.0, 0.004, 0.05), "v_tol is the vibration tolerance of the EI shaper; the zv shaper has none"),
    (("ei", 4.0, 0.5), "the EI shaper's curve fit holds for damping ratios up to 0.3, got 0.5"),
    (("zvd", "4", 0.004), "shaper frequency must be a number, got '4'"),
    (("zv", True, 0.004), "shaper frequency must be a number, got True"),
    (("zv", 4.0, "0"), "shaper damping ratio must be a number, got '0'"),
    (("zv", 4.0, math.nan), r"shaper damping ratio must be in \[0, 1\)"),
    (("zx", 4.0, 0.0), r"unknown input shaper 'zx' \(choose from zv, zvd, ei\)"),
    ((None, 4.0, 0.0), "unknown input shaper None"),
])
def test_shaper_impulses_checks_its_arguments(args, words):
    from taperarm.transient.motions import shaper_impulses

    with pytest.raises(TaperarmError, match=words):
        shaper_impulses(*args)


def test_the_ei_shaper_defaults_to_a_five_percent_tolerance():
    from taperarm.transient.motions import shaper_impulses

    for default, given in zip(shaper_impulses("ei", 4.0, 0.004), shaper_impulses("ei", 4.0, 0.004, 0.05)):
        assert np.array_equal(default, given)


def test_the_messages_of_a_one_link_arm_count_in_the_singular():
    from dataclasses import replace

    from taperarm.core.errors import counted, numbered
    from taperarm.modal import natural_modes
    from taperarm.model.arm import parse_element_counts
    from taperarm.model.poses import make_case, named_pose_deg
    from taperarm.model.system import Link, PointMass

    assert (counted(1, "link"), counted(0, "link"), counted(2, "frequency", "frequencies")) == \
        ("1 link", "0 links", "2 frequencies")
    assert (numbered("q", 1), numbered("q", 2), numbered("q", 4, ":")) == ("q1", "q1,q2", "q1:...:q4")
    link = Link(length=0.5, height_root=0.05, height_tip=0.05, width=0.006, elements=4, joint_stiffness=1e4)
    one = build_model(replace(load_system("sy1"), links=(link,), tip=PointMass(0.1, 0.0), name="cantilever"))
    for call, words in [(lambda: natural_modes(one, (0.1, 0.2)), "cantilever has 1 joint angle (rad), got 2"),
                        (lambda: natural_modes(one, (0.1,), speeds=(1.0, 2.0)), "must be 1 joint speed (w1) in rad/s"),
                        (lambda: parse_element_counts("3,3", 1), "elements must be 1 integer, one per link, 'n1',"),
                        (lambda: parse_element_counts((3, 3), 1), "elements must be 1 count, one per link,"),
                        (lambda: make_case(None, None, None, 1), "a move of an arm of 1 link needs --move 'd1' "),
                        (lambda: make_case(None, "1,2", "3", 1), "start pose must be 1 number 'q1' in degrees"),
                        (lambda: named_pose_deg("F", 1), "this arm has 1 link: give 1 angle 'q1' in degrees"),
                        (lambda: one.layout.ne2, "this layout has 1 link")]:
        with pytest.raises(TaperarmError) as e:
            call()
        assert words in str(e.value)


def test_one_parameter_under_two_names_is_one_check_with_one_message():
    from taperarm.study.calibration import calibrate, checked_bounds, parse_measurements

    sy1 = load_system("sy1")
    words = "tip.mass given twice (as m3 and tip.mass)"
    for call, prefix in [(lambda: with_parameters(sy1, {"m3": 0.5, "tip.mass": 0.7}), ""),
                         (lambda: checked_bounds(sy1, {"m3": (0.1, 1.0), "tip.mass": (0.2, 2.0)}, ("m3",)),
                          "bounds of "),
                         (lambda: calibrate(sy1, parse_measurements("F=2.9374,R{m3=0.4;tip.mass=2.0}=3.088"), ("m2",)),
                          "R{m3=0.4;tip.mass=2.0}: test condition ")]:
        with pytest.raises(TaperarmError) as e:
            call()
        assert str(e.value) == prefix + words


@pytest.mark.parametrize("value", [pytest.param(10**400, id="10**400"), "x", math.inf, 0.0, -1.0])
def test_identify_refuses_what_the_core_positive_check_refuses(value):
    from taperarm.core.limits import check_positive
    from taperarm.measured.identify import identify_record

    t = np.arange(2000) / 500.0
    with pytest.raises(TaperarmError, match="fmax must be a finite number > 0"):
        identify_record(t, np.exp(-0.2 * t) * np.sin(2 * np.pi * 3.3 * t), fmax=value)
    with pytest.raises(TaperarmError, match="motion time tm must be > 0 s"):
        check_positive("tm", value)


@pytest.mark.parametrize("value", [True, "3", b"3"])
def test_a_positive_quantity_is_a_number_not_a_flag_or_a_text(value):
    """tm=True would run a 1 s move, tm="3" a 3 s one: both refused like any other value that is not a number."""
    from taperarm.core.limits import check_positive

    with pytest.raises(TaperarmError, match="motion time tm must be > 0 s"):
        check_positive("tm", value)


@pytest.mark.parametrize("start", ["0,0", None, (0.0, "a")])
def test_a_start_pose_is_numbers(start):
    from taperarm.transient.motions import poly7_motion, start_pose

    with pytest.raises(TaperarmError, match="the start pose must be 2 finite joint angles"):
        start_pose(poly7_motion(1.0, (0.5, 0.3)), start)
