"""The one naming of the joints (taperarm.model.joint_names) in every header and message, the one reading of a
thesis location, and the shared pieces of the link-axes equations (generator, spin, K_G in link axes)."""
import numpy as np
import pytest

from taperarm.cli import main
from taperarm.core.errors import TaperarmError
from taperarm.model import geometric, link_axes, reduced
from taperarm.model.arm import build_model
from taperarm.model.axes import generator, spin
from taperarm.model.joint_names import joint_names, joint_numbers, pose_names
from taperarm.model.poses import THESIS_POSES_DEG, named_pose_deg
from taperarm.optimal.problem import joint_number
from taperarm.study.calibration import parse_measurements
from taperarm.study.sweep.grid import pose_columns, speed_columns
from taperarm.transient.export import csv_columns
from taperarm.transient.motion_file import columns
from taperarm.commands.simulate import csv_header


@pytest.fixture(scope="module")
def sy1():
    return build_model("sy1", "exact", elements=(4, 8))


def test_two_links_have_the_thesis_names_and_other_arms_numbers():
    assert joint_numbers(2) == (2, 3) and joint_numbers(3) == (1, 2, 3) and joint_numbers(1) == (1,)
    assert joint_names(2) == ("shoulder", "elbow") and joint_names(3) == ("joint1", "joint2", "joint3")
    assert pose_names(2) == ("theta2", "theta3") and pose_names(4) == ("q1", "q2", "q3", "q4")


def test_every_header_and_message_takes_the_names_of_joint_names():
    assert columns(2) == ("t", "theta2", "theta3", "omega2", "omega3")
    assert columns(3) == ("t", "theta1", "theta2", "theta3", "omega1", "omega2", "omega3")
    assert csv_columns(3)[:4] == ("t_s", "joint1_rad", "joint2_rad", "joint3_rad")
    assert csv_header(2).endswith("shoulder_torque_Nm,elbow_torque_Nm")
    assert csv_header(3).endswith("joint1_torque_Nm,joint2_torque_Nm,joint3_torque_Nm")
    assert pose_columns("start", 2) == ["start_theta2_deg", "start_theta3_deg"]
    assert pose_columns("target", 3) == ["target_q1_deg", "target_q2_deg", "target_q3_deg"]
    assert speed_columns(2) == ["peak_speed_2", "peak_speed_3"] and speed_columns(3)[0] == "peak_speed_1"
    assert [joint_number(q, 2) for q in range(2)] == [2, 3] and joint_number(0, 3) == 1


def test_a_thesis_location_is_read_in_one_place():
    assert named_pose_deg(" r ", 2) == THESIS_POSES_DEG["R"]
    assert named_pose_deg("30,45", 2) is None and named_pose_deg("30,45", 3) is None
    with pytest.raises(TaperarmError, match=r"pose 'F' names a location .* give 3 angles 'q1,\.\.\.,q3'"):
        named_pose_deg("F", 3)
    with pytest.raises(TaperarmError, match=r"give 3 angles 'q1:\.\.\.:q3'"):
        parse_measurements("F=3.0", 3)


def test_a_named_case_on_an_arm_of_other_than_two_links_is_refused_alike(capsys):
    """simulate and optimize refuse --case on a three-link arm with the same line."""
    for command in ("simulate", "optimize"):
        assert main([command, "--system", "arm3", "--case", "FR", "--move", "1,2,3"]) == 2
        err = capsys.readouterr().err
        assert "--case names a move of the thesis's two-link arm; this arm has 3 links" in err, command


def test_a_bad_sample_rate_is_named_by_its_option(capsys):
    assert main(["simulate", "--sample-rate", "-5", "--json"]) == 2
    assert capsys.readouterr().err.strip() == "taperarm: sample rate --sample-rate must be > 0 Hz, got -5.0"


def test_the_generator_is_the_matrix_of_spin(sy1):
    """J of the link-axes model, of the relative frame and the reduced engine's Ω x are one mechanism: spin at
    unit rate on the identity's rows is Jᵀ, and Ω x of random rows and rates is ω2 J1 x + ω3 J2 x exactly."""
    lax = link_axes.link_axes_model(sy1)
    J1, J2 = lax.generator(1), lax.generator(2)
    frame = reduced.RelativeFrame(sy1)
    assert all(np.array_equal(a, b) for a, b in zip(frame.generators, (J1, J2)))
    n = lax.n
    assert np.array_equal(spin(np.eye(n), ((lax.pairs1, 1.0),)), J1.T)
    assert np.array_equal(generator(n, lax.pairs2), J2)
    rng = np.random.default_rng(3)
    x, w2, w3 = rng.normal(size=(5, n)), rng.normal(size=5), rng.normal(size=5)
    got = spin(x, ((lax.pairs1, w2[:, None]), (lax.pairs2, w3[:, None])))
    np.testing.assert_allclose(got, w2[:, None] * x @ J1.T + w3[:, None] * x @ J2.T, rtol=0, atol=1e-15)


def test_the_two_link_link_axes_geometric_stiffness_is_the_n_link_one(sy1):
    """P K_G Pᵀ of the two-link names is the N-link function's, bit for bit, and equals P K_G Pᵀ of the global
    K_G at θ2 = 0 (the arithmetic the two-link function had)."""
    from taperarm.model.axes import link_axes_matrix

    for phi, rates in ((0.4, (0.8, -2.0, 1.9, 3.1)), (-2.2, (0.0, 1.0, 0.0, 0.0))):
        KG = geometric.link_axes_geometric_stiffness(sy1, phi, *rates)
        assert np.array_equal(KG, geometric.link_axes_geometric_stiffness_at(sy1, [phi], rates[0::2], rates[1::2]))
        P = link_axes_matrix(sy1.layout, 0.0, phi)
        assert np.array_equal(KG, P @ geometric.geometric_stiffness(sy1, 0.0, phi, *rates) @ P.T)
    units = reduced.geometric_units(3)
    assert list(units) == ["w2w2", "a2", "w3w3", "a3", "w4w4", "a4"]
    assert np.array_equal(units["a3"][1], [0.0, 1.0, 0.0]) and not units["a3"][0].any()
