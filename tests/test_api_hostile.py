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
