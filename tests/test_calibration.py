"""Model updating: exact frequency sensitivities, the bounded fit, identifiability, the calibrate CLI."""
import json
import math

import numpy as np
import pytest

import taperarm.model.element as element
from taperarm import TaperarmError, build_model, load_system
from taperarm.study.calibration import Measurement, calibrate, parse_bounds, parse_measurements
from taperarm.cli import main
from taperarm.modal.analysis import first_natural_frequency
from taperarm.thesis.published import modal_f1
from taperarm.modal.sensitivity import MASS_POWER, STIFFNESS_POWER, frequency_sensitivities, supported_parameters
from taperarm.model.system_edit import parameter_value, system_to_toml, with_parameters

POSES = [(0.0, 0.0), (math.radians(45), math.radians(90)), (math.radians(90), math.radians(170))]
EXP1 = "F=2.9374,S=3.6152,R=4.7450"  # thesis Table 5.1, Exp-1, as typed (4 decimals: the precision of the fit)


def test_exp1_string_matches_the_published_table():
    exp = modal_f1("sy1")["Exp"]
    assert [m.frequency_hz for m in parse_measurements(EXP1)] == [exp["F"], exp["S"], exp["R"]]


@pytest.mark.parametrize("alpha", [0.0, -0.3, 0.7])
def test_length_powers_of_the_element_kernels(alpha):
    """k(sL) = s^P o k(L) and m(sL) = s^P o m(L) entry by entry: the rule behind dK/dl."""
    s = 1.37
    k1, k2 = element.stiffness(7e10, 1e-3, 2e-8, 0.03, alpha), element.stiffness(7e10, 1e-3, 2e-8, 0.03 * s, alpha)
    m1, m2 = element.mass(2700.0, 1e-3, 0.03, alpha), element.mass(2700.0, 1e-3, 0.03 * s, alpha)
    np.testing.assert_allclose(k2, k1 * s**STIFFNESS_POWER, rtol=1e-12, atol=1e-12 * abs(k1).max())
    np.testing.assert_allclose(m2, m1 * s**MASS_POWER, rtol=1e-12, atol=1e-12 * abs(m1).max())


@pytest.mark.parametrize("model,thesis", [("exact", False), ("stepped", False), ("exact", True)])
def test_sensitivities_match_central_differences(model, thesis):
    system = load_system("sy1")
    arm = build_model(system, model, thesis, elements=(5, 10))
    names = list(supported_parameters())
    f, J = frequency_sensitivities(arm, names, POSES)
    for j, name in enumerate(names):
        p0 = parameter_value(system, name)
        h = 1e-3 * p0
        fp, fm = ([first_natural_frequency(build_model(with_parameters(system, {name: p0 + d}), model, thesis,
                                                       (5, 10)), *p) for p in POSES] for d in (h, -h))
        fd_log = (np.array(fp) - np.array(fm)) / (2e-3 * f)
        np.testing.assert_allclose(J[:, j] * p0 / f, fd_log, rtol=0, atol=1e-5, err_msg=name)


def test_fit_recovers_known_parameters():
    """Frequencies of sy1 with m2 = 2.6, m3 = 0.31 at five poses -> the fit from the file's values finds them."""
    system = load_system("sy1")
    truth = with_parameters(system, {"m2": 2.6, "m3": 0.31})
    arm = build_model(truth, "exact")
    poses_deg = [(0, 0), (45, 90), (90, 170), (0, 45), (0, 135)]
    meas = [Measurement(str(p), p, first_natural_frequency(arm, *map(math.radians, p))) for p in poses_deg]
    r = calibrate(system, meas, ["m2", "m3"])
    assert r.fitted["m2"] == pytest.approx(2.6, rel=1e-6) and r.fitted["m3"] == pytest.approx(0.31, rel=1e-6)
    assert np.abs(r.residuals_hz).max() < 1e-7
    assert min(r.identifiability.values()) > 0.05
    assert np.abs(r.initial_hz - r.measured_hz).max() > 0.05  # it did have something to fit


def test_test_condition_in_a_measurement():
    """{m3=0.4} changes the tip mass for that measurement only (Table 5.3's 400 g test)."""
    system = load_system("sy3")
    arm = build_model(with_parameters(system, {"m3": 0.4}), "exact")
    f = first_natural_frequency(arm, math.radians(90), math.radians(170))
    meas = parse_measurements(f"R=3.2,R{{m3=0.4}}={f!r}")
    assert meas[1].overrides == (("m3", 0.4),)
    r = calibrate(system, meas, ["kmot2"])
    again = build_model(with_parameters(r.system, {"m3": 0.4}), "exact")
    assert r.model_hz[1] == pytest.approx(first_natural_frequency(again, math.radians(90), math.radians(170)), rel=1e-12)
    plain = first_natural_frequency(build_model(r.system, "exact"), math.radians(90), math.radians(170))
    assert r.model_hz[0] == pytest.approx(plain, rel=1e-12) and abs(plain / r.model_hz[1] - 1) > 0.05


def test_joint_stiffness_cannot_explain_exp1():
    """Rigid joints still leave the model well below Exp-1 at S and R; the stiffnesses are then unidentifiable."""
    r = calibrate(load_system("sy1"), parse_measurements(EXP1), ["kmot2", "kmot3"])
    rel = r.residuals_hz / r.measured_hz
    assert rel[1] < -0.03 and rel[2] < -0.03
    assert max(r.identifiability.values()) < 1e-4


def test_more_parameters_than_measurements_are_refused():
    """Three frequencies cannot determine four parameters: no unique answer, so no fit."""
    with pytest.raises(TaperarmError, match=r"3 independent measurements \(F, S, R\) for 4 fitted parameters"):
        calibrate(load_system("sy1"), parse_measurements(EXP1), ["m2", "m3", "ig2", "l3"])


@pytest.mark.parametrize("text", ["F", "F=abc", "X=2.9", "45=2.9", "F=-1", "F/0=2.9", "F{m3}=2.9", ""])
def test_bad_measurements(text):
    with pytest.raises(TaperarmError):
        parse_measurements(text)


def test_bad_fits():
    s, m = load_system("sy1"), parse_measurements(EXP1)
    for fit, bounds in ((["foo"], None), (["m2", "m2"], None), (["m2"], {"m3": (0, 1)}), ([], None)):
        with pytest.raises(TaperarmError):
            calibrate(s, m, fit, bounds=bounds)
    with pytest.raises(TaperarmError, match="give absolute bounds"):
        calibrate(load_system("sy3"), m, ["m3"])  # sy3 has no tip mass: no relative bounds
    with pytest.raises(TaperarmError):
        parse_bounds("m2=3:1")


def test_system_file_round_trip(tmp_path):
    s = load_system("sy1")
    path = tmp_path / "copy.toml"
    path.write_text(system_to_toml(s, "a comment"))
    back = load_system(path)
    for a, b in ((s, back),):
        assert (a.E, a.rho, a.link1, a.link2, a.kmot2, a.kmot3, a.elbow, a.tip, a.sensor_distance, a.dt) == \
               (b.E, b.rho, b.link1, b.link2, b.kmot2, b.kmot3, b.elbow, b.tip, b.sensor_distance, b.dt)


def test_cli_json_and_fitted_file(tmp_path, capsys):
    out = tmp_path / "fitted.toml"
    code = main(["calibrate", "--system", "sy1", "--measured", EXP1, "--fit", "m2,m3", "--out", str(out), "--json"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and set(data) == {"fitted", "residuals_hz", "identifiability", "undetermined"}
    assert data["undetermined"] == []  # three frequencies determine two masses
    assert set(data["fitted"]) == set(data["identifiability"]) == {"m2", "m3"} and len(data["residuals_hz"]) == 3
    fitted = load_system(out)
    assert fitted.elbow.mass == pytest.approx(data["fitted"]["m2"], rel=1e-12)
    f = first_natural_frequency(build_model(fitted, "exact"), math.radians(45), math.radians(90))
    assert f - modal_f1("sy1")["Exp"]["S"] == pytest.approx(data["residuals_hz"][1], abs=1e-9)


def test_cli_text_and_errors(tmp_path, capsys):
    assert main(["calibrate", "--measured", EXP1, "--fit", "m2"]) == 0
    assert "identifiability" in capsys.readouterr().out
    for argv in (["--fit", "nope"], ["--fit", "m2", "--out", str(tmp_path / "x.txt")], ["--fit", "m2", "--bounds", "m2=1"]):
        code = main(["calibrate", "--measured", EXP1, *argv])
        err = capsys.readouterr().err
        assert code == 2 and err.startswith("taperarm: ") and err.count("\n") == 1
    assert not list(tmp_path.iterdir())


def test_calibration_benchmark_keys():
    from taperarm.bench.calibration import calibration_benchmarks

    result = calibration_benchmarks(quick=True)
    assert set(result) == {"sensitivity_ms", "sensitivity_fd_ref_ms", "sensitivity_speedup"}
    assert result["sensitivity_speedup"] == pytest.approx(result["sensitivity_fd_ref_ms"] / result["sensitivity_ms"],
                                                          rel=1e-12)
    # what the exact Jacobian is for: cheaper than the 60 modal analyses of central differences (measured 8.6x)
    assert result["sensitivity_speedup"] > 2


def test_banded_quadratic_form():
    from taperarm.model.assembly import banded_to_dense
    from taperarm.modal.sensitivity import banded_quadratic

    arm = build_model("sy1", "exact", elements=(3, 4))
    Mb, Kb = arm.banded_mk(0.3, 1.1)
    x = np.random.default_rng(1).standard_normal(arm.n_dofs)
    for ab in (Mb, Kb):
        dense = banded_to_dense(ab)
        assert banded_quadratic(ab, x) == pytest.approx(x @ dense @ x, rel=1e-12)
