"""taperarm calibrate against hostile input: a setting or measurement given twice, too few measurements for the
fitted parameters, parameters the data do not determine, bad API arguments, and messages that name what the user
wrote (the option, the mode number typed) rather than an internal value or the system file."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from taperarm import TaperarmError, build_model, load_system
from taperarm.cli import main
from taperarm.modal.analysis import first_natural_frequency
from taperarm.model.system_edit import with_parameters
from taperarm.study.calibration import IDENTIFIABILITY_ROUNDOFF, Measurement, calibrate, parse_bounds, \
    parse_measurements
from taperarm.study.record_calibration import calibrate_from_records, fit_rayleigh

EXP1 = "F=2.9374,S=3.6152,R=4.7450"  # thesis Table 5.1, Exp-1


def _cli(capsys, *argv):
    code = main(["calibrate", "--system", "sy1", *argv])
    out, err = capsys.readouterr()
    return code, out, err


# ----------------------------------------------------------------------------- given twice

@pytest.mark.parametrize("measured,words", [
    ("R{m3=0.4;m3=2.0}=3.088", ["R{m3=0.4;m3=2.0}", "test condition m3 given twice"]),
    ("R{m3=0.4;tip.mass=2.0}=3.088", ["tip.mass", "given twice", "m3"]),  # an alias is the same parameter
])
def test_a_test_condition_given_twice_is_refused(fails, measured, words):
    fails(["calibrate", "--system", "sy1", "--measured", measured, "--fit", "m2"], *words)


@pytest.mark.parametrize("bounds,words", [
    ("m2=1:2,m2=3:4", ["m2 given twice", "m2=1:2", "m2=3:4"]),
    ("m2=1:2,elbow.mass=3:4", ["given twice", "m2", "elbow.mass"]),  # resolved to links[2].motor_mass
])
def test_bounds_given_twice_are_refused(fails, bounds, words):
    fails(["calibrate", "--system", "sy1", "--measured", EXP1, "--fit", "m2", "--bounds", bounds], *words)


def test_parse_bounds_refuses_a_name_twice():
    with pytest.raises(TaperarmError, match="m2 given twice"):
        parse_bounds("m2=1:2,m2=3:4")


@pytest.mark.parametrize("measured,words", [
    ("F=2.9374,F=2.9374", ["F given twice"]),
    ("F=2.9374,0:0=2.94", ["F and 0:0 are the same measurement", "given twice"]),  # F is 0:0, mode 1
    ("F=2.9374,S=3.6,F/1=2.9", ["F and F/1", "given twice"]),
])
def test_the_same_measurement_twice_is_refused(fails, measured, words):
    fails(["calibrate", "--system", "sy1", "--measured", measured, "--fit", "m2"], *words)


# ----------------------------------------------------------------------------- too few measurements

def test_fewer_measurements_than_parameters_is_refused(fails):
    fails(["calibrate", "--system", "sy1", "--measured", "F=2.9374", "--fit", "m2,m3", "--json"],
          "1 independent measurement (F) for 2 fitted parameters (m2, m3)", "no unique answer")


def test_a_repeated_measurement_does_not_count_as_independent():
    m = Measurement("F", (0.0, 0.0), 2.9374)
    with pytest.raises(TaperarmError, match="F given twice"):
        calibrate(load_system("sy1"), [m, m], ["m2", "m3"])
    with pytest.raises(TaperarmError, match="1 independent measurement"):
        calibrate(load_system("sy1"), [m, m], ["m2", "m3"], repeated=True)


def test_an_undetermined_parameter_is_a_warning_and_flagged_in_the_json(capsys):
    """Exp-1 cannot tell rigid joints from very stiff ones: the fit prints, and says so."""
    code, out, err = _cli(capsys, "--measured", EXP1, "--fit", "kmot2,kmot3", "--json")
    data = json.loads(out)
    assert code == 0 and data["undetermined"] == ["kmot2", "kmot3"]
    for name in ("kmot2", "kmot3"):
        assert f"taperarm: warning: {name}: identifiability" in err and f"do not determine {name}" in err
    code, out, err = _cli(capsys, "--measured", EXP1, "--fit", "kmot2,kmot3")
    assert code == 0 and out.count("undetermined") == 2


def test_a_determined_fit_has_no_undetermined_parameter(capsys):
    code, out, err = _cli(capsys, "--measured", EXP1, "--fit", "m2,m3", "--json")
    assert code == 0 and json.loads(out)["undetermined"] == [] and "identifiability" not in err


def test_the_floor_is_round_off_without_a_stated_precision():
    """API measurements carry no precision: only a numerically zero identifiability is undetermined."""
    system = load_system("sy1")
    truth = build_model(with_parameters(system, {"m2": 2.6}), "exact")
    meas = [Measurement(str(p), p, first_natural_frequency(truth, *map(math.radians, p))) for p in ((0, 0), (45, 90))]
    r = calibrate(system, meas, ["m2"])
    assert r.identifiability_floor == {"m2": IDENTIFIABILITY_ROUNDOFF} and r.undetermined == ()
    assert r.fitted["m2"] == pytest.approx(2.6, rel=1e-6)


# ----------------------------------------------------------------------------- the Python API

def test_no_measurements_is_refused():
    with pytest.raises(TaperarmError, match="no measurements given"):
        calibrate(load_system("sy1"), [], ["m2"])


@pytest.mark.parametrize("bounds,message", [
    ({"m2": (2.0, 1.0)}, r"bounds of m2 must have low < high, got \(2.0, 1.0\)"),
    ({"m2": (float("nan"), 1.0)}, "bounds of m2 must be two finite numbers"),
    ({"m2": 3.0}, r"bounds of m2 must be a pair \(low, high\), got 3.0"),
    ({"m2": (1.0, 2.0), "elbow.mass": (1.0, 3.0)}, "given twice"),
    ({"m2": (-1.0, 2.0)}, "lower bound of m2 must be >= 0"),
])
def test_bad_api_bounds_are_one_line_errors(bounds, message):
    with pytest.raises(TaperarmError, match=message):
        calibrate(load_system("sy1"), parse_measurements(EXP1), ["m2"], bounds=bounds)


@pytest.mark.parametrize("measurement,message", [
    (Measurement("x", (0.0, 0.0), float("nan")), "x: measured frequency must be a finite number > 0"),
    (Measurement("x", (0.0, 0.0), -3.0), "x: measured frequency must be a finite number > 0"),
    (Measurement("x", (0.0, 0.0), 3.0, 0), "x: mode number must be an integer >= 1"),
    (Measurement("x", (float("inf"), 0.0), 3.0), "pose of x must be finite"),
    ((0.0, 0.0, 3.0), "must be a Measurement"),
])
def test_bad_api_measurements_are_one_line_errors(measurement, message):
    with pytest.raises(TaperarmError, match=message):
        calibrate(load_system("sy1"), [measurement], ["m2"])


def test_one_name_as_a_string_is_one_parameter():
    r = calibrate(load_system("sy1"), parse_measurements(EXP1), "m2")
    assert r.names == ("m2",)


def test_default_bounds_stay_within_the_physical_range():
    """A modulus near the top of its physical range: the default 1.2 x the file's value is cut to 1e13, not
    refused as if the user had given it."""
    system = with_parameters(load_system("sy1"), {"E": 9.5e12})
    r = calibrate(system, parse_measurements(EXP1), ["E"])
    assert r.bounds["E"] == (pytest.approx(0.8 * 9.5e12), 1e13)


# ----------------------------------------------------------------------------- messages name what was typed

def test_a_mode_beyond_the_model_names_the_mode_typed(fails, capsys):
    fails(["calibrate", "--system", "sy1", "--measured", "F/999=3", "--fit", "m2"], "F/999: mode 999",
          "modes 1..181")
    main(["calibrate", "--system", "sy1", "--measured", "F/999=3", "--fit", "m2"])
    assert "1000" not in capsys.readouterr().err


def test_a_bad_test_condition_names_the_measurement_not_the_system_file(fails, capsys):
    fails(["calibrate", "--system", "sy1", "--measured", "R{m3=-1}=3", "--fit", "m2"],
          "R{m3=-1}: test condition m3 must be >= 0")
    main(["calibrate", "--system", "sy1", "--measured", "R{m3=-1}=3", "--fit", "m2"])
    assert "sy1.toml" not in capsys.readouterr().err


@pytest.fixture
def one_mode_records(tmp_path):
    """A records file listing the same single-mode free vibration at F twice (its frequency: sy1's at F)."""
    f = first_natural_frequency(build_model("sy1", "exact"), 0.0, 0.0)
    t = np.arange(0.0, 6.0, 1e-3)
    w, z = 2 * np.pi * f, 0.006
    a = np.exp(-z * w * t) * np.sin(w * np.sqrt(1 - z * z) * t)
    np.savetxt(tmp_path / "rec.csv", np.column_stack([t, a]), delimiter=",", header="t,a", comments="")
    path = tmp_path / "records.toml"
    path.write_text('[[records]]\nfile = "rec.csv"\npose = "F"\n\n[[records]]\nfile = "rec.csv"\npose = "F"\n')
    return path


def test_records_bounds_are_checked_as_the_option_before_any_record(fails, tmp_path, capsys):
    records = tmp_path / "records.toml"
    records.write_text('[[records]]\nfile = "missing.csv"\npose = "F"\n')  # read later: never reached
    fails(["calibrate", "--system", "sy1", "--records", str(records), "--fit", "m2,rayleigh_beta", "--bounds",
           "rayleigh_beta=0.5:1"], "--bounds rayleigh_beta=0.5:1: lower bound of rayleigh_beta must be in [0, 0.1]")
    fails(["calibrate", "--system", "sy1", "--records", str(records), "--fit", "m2", "--bounds",
           "m2=1:2,elbow.mass=3:4"], "given twice")


def test_default_damping_bounds_are_the_physical_ranges():
    """The bounds shown are the ones applied: beta within [0, 0.1] s, never fitted beyond it."""
    omega = 2 * np.pi * np.array([3.0, 10.0])
    fit = fit_rayleigh(load_system("sy1"), omega, np.array([0.9, 3.0]), np.array([1e-3, 1e-3]),
                       ["rayleigh_alpha", "rayleigh_beta"])
    assert fit.bounds == {"rayleigh_alpha": (0.0, 100.0), "rayleigh_beta": (0.0, 0.1)}
    assert fit.fitted["rayleigh_beta"] <= 0.1 and fit.fitted["rayleigh_alpha"] <= 100.0


def test_records_at_one_pose_count_once(one_mode_records, capsys):
    r = calibrate_from_records(load_system("sy1"), one_mode_records, ["m2"])  # two records of one pose: accepted
    assert len(r.measurements) == 2
    with pytest.raises(TaperarmError, match="1 independent measurement"):
        calibrate_from_records(load_system("sy1"), one_mode_records, ["m2", "m3"])
    with pytest.raises(TaperarmError, match="1 identified mode at distinct poses for 2 fitted damping parameters"):
        calibrate_from_records(load_system("sy1"), one_mode_records, ["rayleigh_alpha", "rayleigh_beta"])
