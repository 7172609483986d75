"""Parameters addressed per link and joint (taperarm.model.system_edit) and model updating on an arm of N links:
the names and their one-line refusals, the setter against the file loader, the two-link names as aliases of the
per-link ones (the same numbers), the exact per-link frequency sensitivities against central differences on
arm3, and a fit of arm3 that recovers a perturbed joint stiffness and link length from a wrong start."""
import json
import math
from dataclasses import replace

import numpy as np
import pytest

from taperarm import TaperarmError, build_model, load_system
from taperarm.cli import main
from taperarm.modal.analysis import natural_frequencies
from taperarm.modal.sensitivity import frequency_sensitivities, supported_parameters
from taperarm.model.system_edit import parameter_value, parse_parameter, resolve, system_to_toml, with_parameters
from taperarm.study.calibration import Measurement, calibrate, parse_measurements

ELEMENTS = (4, 4, 4)  # the exact element: f1 within 1e-6 of the converged mesh (docs/guide/n-link.md)
POSES_DEG = [(0, 0, 0), (0, 60, -60), (30, 90, 45), (0, 120, 30)]
TRUTH = {"links[2].joint_stiffness": 9000.0, "links[3].length": 0.33}  # arm3 has 12000 N m/rad and 0.30 m


@pytest.fixture(scope="module")
def arm3():
    return load_system("arm3")


def _rad(pose):
    return tuple(math.radians(q) for q in pose)


# ------------------------------------------------------------------------------------------ names


@pytest.mark.parametrize("name,message", [
    ("links[4].length", "links[4].length: arm3 has 3 links"),
    ("links[0].length", "links[0].length: the links are numbered from 1"),
    ("links[x].length", "links[x].length: a link is addressed by its number"),
    ("links[2].colour", "links[2].colour: unknown key 'colour' of a link"),
    ("links[1].motor_mass", "links[1].motor_mass: the first joint's motor sits on the ground"),
    ("links[2].width", "links[2].width: link 2 tapers in width (0.008 to 0.005 m); address links[2].width_root"),
    ("kmot2", "kmot2 names a parameter of the thesis's two-link arm; arm3 has 3 links: use links[i].joint_stiffness"),
    ("m3", "m3 names a parameter of the thesis's two-link arm; arm3 has 3 links: use tip.mass"),
    ("link2.height_tip", "link2.height_tip names a parameter of the thesis's two-link arm"),
    ("mass", "unknown parameter 'mass' (names: links[i].KEY"),
])
def test_bad_names_are_one_line_errors_naming_them(arm3, name, message):
    with pytest.raises(TaperarmError) as err:
        resolve(arm3, name)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_the_two_link_names_are_aliases_of_the_per_link_names():
    sy1 = load_system("sy1")
    pairs = {"kmot2": "links[1].joint_stiffness", "kmot3": "links[2].joint_stiffness", "m2": "links[2].motor_mass",
             "ig2": "links[2].motor_inertia", "m3": "tip.mass", "ig3": "tip.inertia", "l2": "links[1].length",
             "l3": "links[2].length", "link2.height_tip": "links[2].height_tip", "elbow.mass": "links[2].motor_mass",
             "joints.kmot3": "links[2].joint_stiffness", "E": "material.E", "rayleigh_beta": "damping.rayleigh_beta"}
    for alias, name in pairs.items():
        assert resolve(sy1, alias).path == name
        assert parameter_value(sy1, alias) == parameter_value(sy1, name)
        value = 1.1 * parameter_value(sy1, name)
        assert with_parameters(sy1, {alias: value}) == with_parameters(sy1, {name: value})
    assert parse_parameter("links[2].height_tip").link == 2


def test_the_setter_is_the_file_loader(arm3):
    """Values replaced per link land on that link only, validated (and named) as the loader does."""
    s = with_parameters(arm3, {"links[3].height_tip": 0.02, "links[2].motor_mass": 1.5, "tip.mass": 0.3,
                               "links[1].elements": 7, "sensor.distance": 0.04})
    assert s.links[2].height_tip == 0.02 and s.links[1].motor_mass == 1.5 and s.tip.mass == 0.3
    assert s.links[0].elements == 7 and isinstance(s.links[0].elements, int) and s.sensor_distance == 0.04
    assert s.links[:2] == (replace(arm3.links[0], elements=7), replace(arm3.links[1], motor_mass=1.5))
    # widths: width makes a link one width, width_root / width_tip set that end
    one = with_parameters(arm3, {"links[2].width_root": 0.005})
    assert not one.links[1].tapers_in_width and one.links[1].width == 0.005
    assert parameter_value(one, "links[2].width") == 0.005
    tapered = with_parameters(arm3, {"links[3].width_tip": 0.004})
    assert (tapered.links[2].width, tapered.links[2].width_tip) == (0.005, 0.004)
    assert with_parameters(arm3, {"links[3].width": 0.007}).links[2].width_tip is None
    for values, message in (({"links[2].height_tip": -0.04}, "links[2].height_tip must be > 0, got -0.04"),
                            ({"links[1].elements": 2.5}, "links[1].elements must be an integer >= 1, got 2.5"),
                            ({"links[3].length": 0.01}, "sensor.distance must be < links[3].length = 0.01")):
        with pytest.raises(TaperarmError, match=message.replace("[", r"\[").replace("]", r"\]")):
            with_parameters(arm3, values)


def test_an_n_link_system_file_round_trips(arm3, tmp_path):
    path = tmp_path / "arm3_copy.toml"
    path.write_text(system_to_toml(with_parameters(arm3, {"links[3].width_tip": 0.004}), "a comment"))
    back = load_system(path)
    assert back.links == with_parameters(arm3, {"links[3].width_tip": 0.004}).links
    assert (back.E, back.rho, back.tip, back.sensor_distance, back.rayleigh_beta, back.dt) == \
           (arm3.E, arm3.rho, arm3.tip, arm3.sensor_distance, arm3.rayleigh_beta, arm3.dt)
    assert "[[links]]" in path.read_text()


# ------------------------------------------------------------------------------------------ sensitivities


def test_per_link_sensitivities_match_central_differences(arm3):
    """Every fittable per-link parameter of arm3 (link 2 tapers in width), modes 1-3 at three poses."""
    names = supported_parameters(arm3)
    assert "links[3].length" in names and "links[1].motor_mass" not in names and "links[2].height_tip" not in names
    poses, modes = [_rad(p) for p in POSES_DEG[:3]], [1, 2, 3]
    f, J = frequency_sensitivities(build_model(arm3, "exact", elements=ELEMENTS), names, poses, modes)
    for j, name in enumerate(names):
        p0 = parameter_value(arm3, name)
        h = 1e-4 * p0
        fd = [(natural_frequencies(build_model(with_parameters(arm3, {name: p0 + h}), "exact", elements=ELEMENTS),
                                   p, n_modes=3)[m - 1]
               - natural_frequencies(build_model(with_parameters(arm3, {name: p0 - h}), "exact", elements=ELEMENTS),
                                     p, n_modes=3)[m - 1]) / (2 * h) for p, m in zip(poses, modes)]
        # log-sensitivities d ln f / d ln p (measured: at most 1.6e-7 apart, the differences' truncation error)
        np.testing.assert_allclose(J[:, j] * p0 / f, np.array(fd) * p0 / f, rtol=0, atol=1e-6, err_msg=name)


# ------------------------------------------------------------------------------------------ the fit


@pytest.fixture(scope="module")
def measured(arm3):
    """Modes 1 and 2 of arm3 with TRUTH at four poses, written to 12 digits."""
    arm = build_model(with_parameters(arm3, TRUTH), "exact", elements=ELEMENTS)
    items = []
    for pose in POSES_DEG:
        f = natural_frequencies(arm, _rad(pose), n_modes=2)
        label = ":".join(str(q) for q in pose)
        items += [f"{label}={f[0]:.12f}", f"{label}/2={f[1]:.12f}"]
    return ",".join(items)


def test_fit_recovers_a_joint_stiffness_and_a_link_length(arm3, measured):
    meas = parse_measurements(measured, n_links=3)
    assert meas[2].pose_deg == (0.0, 60.0, -60.0) and meas[3].mode == 2
    r = calibrate(arm3, meas, list(TRUTH), elements=ELEMENTS)
    assert np.abs(r.initial_hz - r.measured_hz).max() > 0.1  # the start is wrong
    for name, value in TRUTH.items():
        assert r.fitted[name] == pytest.approx(value, rel=1e-8), name  # measured: 1.2e-9 and 1.2e-11
    assert np.abs(r.residuals_hz).max() < 1e-9  # the 12 digits written
    assert r.system.links[1].joint_stiffness == r.fitted["links[2].joint_stiffness"]
    assert min(r.identifiability.values()) > 1e-3


def test_per_link_names_on_the_two_link_arm_give_the_alias_fit():
    exp1 = parse_measurements("F=2.9374,S=3.6152,R=4.7450")
    a = calibrate(load_system("sy1"), exp1, ["m2", "m3"])
    b = calibrate(load_system("sy1"), exp1, ["links[2].motor_mass", "tip.mass"])
    assert list(a.fitted.values()) == list(b.fitted.values())  # bit for bit
    assert (a.model_hz == b.model_hz).all() and a.system.links == b.system.links
    with pytest.raises(TaperarmError, match=r"m2 and links\[2\].motor_mass are the same parameter"):
        calibrate(load_system("sy1"), exp1, ["m2", "links[2].motor_mass"])
    with pytest.raises(TaperarmError, match=r"cannot fit 'links\[2\].height_tip' \(fittable: kmot2"):
        calibrate(load_system("sy1"), exp1, ["links[2].height_tip"])


def test_measurement_poses_have_one_angle_per_joint(arm3):
    with pytest.raises(TaperarmError, match="pose must be 3 angles 'q1:...:q3'"):
        parse_measurements("10:20=3.0", n_links=3)
    with pytest.raises(TaperarmError, match="a pose of arm3 has 3 joint angles, got 2"):
        calibrate(arm3, [Measurement("x", (0.0, 0.0), 3.0)], ["E"])


def test_cli_calibrates_arm3_and_writes_the_fitted_file(measured, tmp_path, capsys):
    out = tmp_path / "arm3_fitted.toml"
    code = main(["calibrate", "--system", "arm3", "--elements", "4,4,4", "--measured", measured, "--fit",
                 "links[2].joint_stiffness,links[3].length", "--bounds", "links[2].joint_stiffness=1000:50000",
                 "--out", str(out), "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0
    assert data["fitted"]["links[3].length"] == pytest.approx(0.33, rel=1e-8)
    fitted = load_system(out)
    assert fitted.n_links == 3 and fitted.links[1].joint_stiffness == data["fitted"]["links[2].joint_stiffness"]
    for argv, message in ((["--fit", "links[4].length"], "links[4].length: arm3 has 3 links"),
                          (["--fit", "l3"], "l3 names a parameter of the thesis's two-link arm")):
        assert main(["calibrate", "--system", "arm3", "--measured", "0:0:0=2.6", *argv]) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1


def test_records_of_arm3_calibrate_it(arm3, tmp_path, capsys):
    """Free-vibration records of arm3 with TRUTH's joint stiffness (two damped modes at Rayleigh damping) at two
    poses of three angles: calibrate --records finds the stiffness again."""
    truth = with_parameters(arm3, {"links[2].joint_stiffness": 9000.0})
    arm = build_model(truth, "exact", elements=ELEMENTS)
    t = np.arange(0.0, 6.0, 1e-3)
    lines = ["[[records]]\n"]
    for i, pose in enumerate(POSES_DEG[1:3]):
        w = 2 * np.pi * natural_frequencies(arm, _rad(pose), n_modes=2)
        zeta = truth.rayleigh_alpha / (2 * w) + truth.rayleigh_beta * w / 2
        a = sum(amp * np.exp(-z * wi * t) * np.sin(wi * np.sqrt(1 - z * z) * t) for amp, wi, z in zip((3, 1), w, zeta))
        np.savetxt(tmp_path / f"rec{i}.csv", np.column_stack([t, a]), delimiter=",", header="t,a", comments="")
        lines.append(f'file = "rec{i}.csv"\npose = "{",".join(str(q) for q in pose)}"\n\n[[records]]\n')
    (tmp_path / "records.toml").write_text("".join(lines)[:-len("\n[[records]]\n")])
    code = main(["calibrate", "--system", "arm3", "--elements", "4,4,4", "--records", str(tmp_path / "records.toml"),
                 "--fit", "links[2].joint_stiffness", "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and len(data["records"]) == 2
    assert data["fitted"]["links[2].joint_stiffness"] == pytest.approx(9000.0, rel=1e-7)  # measured: 2.7e-11
