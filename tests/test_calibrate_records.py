"""taperarm calibrate --records: synthetic records of a perturbed sy1 calibrate the nominal sy1 back to the
perturbed masses and damping; bad records files are one-line errors naming the record."""
from __future__ import annotations

import json

import numpy as np
import pytest

from taperarm import load_system
from taperarm.cli import main
from taperarm.core.errors import TaperarmError
from taperarm.study.record_calibration import calibrate_from_records, check_fit, record_spec
from taperarm.measured.synthetic import synthetic_record

#: the truth: elbow motor lighter, payload heavier, beta higher than sy1's
PERTURBATION = {"elbow_mass": 0.9, "tip_mass": 1.15, "rayleigh_beta": 1.3}
#: cases from F and the pose each one stops at (degrees or a thesis location)
CASES = {"FF": "90,0", "FS": "S", "FR": "R"}


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("records")
    entries = []
    for case, pose in CASES.items():
        rec = synthetic_record(case=case, perturbation=PERTURBATION)  # 1 kHz, 40 dB SNR, bias, 12 bits
        rec.write_csv(d / f"rec_{case}.csv")
        entries.append(f'[[records]]\nfile = "rec_{case}.csv"\npose = "{pose}"\n')
    (d / "records.toml").write_text("\n".join(entries))
    return d


def _ratios(fitted):
    sy1 = load_system("sy1")
    return (fitted["m2"] / sy1.elbow.mass, fitted["m3"] / sy1.tip.mass,
            fitted["rayleigh_beta"] / sy1.rayleigh_beta)


@pytest.mark.parametrize("model", ["stepped", "exact"])
def test_recovers_the_perturbed_masses_and_damping(folder, gate, model):
    r = calibrate_from_records(load_system("sy1"), folder / "records.toml", ["m2", "m3", "rayleigh_beta"],
                               model=model)
    m2, m3, beta = _ratios(r.fitted)
    assert m2 == pytest.approx(PERTURBATION["elbow_mass"], rel=0.03)
    assert m3 == pytest.approx(PERTURBATION["tip_mass"], rel=0.03)
    assert beta == pytest.approx(PERTURBATION["rayleigh_beta"], rel=0.20)
    # regression gates beside those targets, ~2x the measured relative errors (stepped / exact): m2 3.0e-4 / 3.1e-4,
    # m3 2.3e-3 / 2.1e-3, beta 3.8e-4 / 3.4e-4.  Measure: pytest tests/test_calibrate_records.py -rP | grep "gate "
    gate(f"|m2 error|, {model}", abs(m2 / PERTURBATION["elbow_mass"] - 1), 7e-4)
    gate(f"|m3 error|, {model}", abs(m3 / PERTURBATION["tip_mass"] - 1), 5e-3)
    gate(f"|beta error|, {model}", abs(beta / PERTURBATION["rayleigh_beta"] - 1), 8e-4)
    assert [[mode for mode, _ in rec.matched] for rec in r.records] == [[1, 2]] * 3
    assert len(r.measurements) == len(r.residuals_hz) == len(r.residuals_damping) == 6
    assert all(v > 0.1 for v in r.identifiability.values())
    assert r.system.rayleigh_beta == r.fitted["rayleigh_beta"] and r.system.elbow.mass == r.fitted["m2"]


def test_damping_only_keeps_the_masses_and_alpha_stays_non_negative(folder, gate):
    r = calibrate_from_records(load_system("sy1"), folder / "records.toml", ["rayleigh_alpha", "rayleigh_beta"],
                               model="stepped")
    assert r.frequency is None and r.system.elbow.mass == load_system("sy1").elbow.mass
    assert r.fitted["rayleigh_alpha"] >= 0
    beta = r.fitted["rayleigh_beta"] / load_system("sy1").rayleigh_beta
    assert beta == pytest.approx(1.3, rel=0.2)
    gate("|beta error|, damping only", abs(beta / 1.3 - 1), 7e-3)  # measured 3.4e-3 (alpha at its bound 0)


def test_cli_json_and_fitted_file(folder, tmp_path, capsys):
    out = tmp_path / "fitted.toml"
    assert main(["calibrate", "--system", "sy1", "--model", "stepped", "--records", str(folder / "records.toml"),
                 "--fit", "m2,m3,rayleigh_beta", "--out", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) >= {"fitted", "residuals_hz", "residuals_damping", "identifiability"}
    assert set(data["fitted"]) == set(data["identifiability"]) == {"m2", "m3", "rayleigh_beta"}
    assert len(data["residuals_hz"]) == len(data["residuals_damping"]) == 6
    fitted = load_system(out)
    assert fitted.elbow.mass == pytest.approx(data["fitted"]["m2"], rel=1e-12)
    assert fitted.tip.mass == pytest.approx(data["fitted"]["m3"], rel=1e-12)
    assert fitted.rayleigh_beta == pytest.approx(data["fitted"]["rayleigh_beta"], rel=1e-12)
    assert "records: " in out.read_text().splitlines()[1]


def test_cli_text(folder, capsys):
    assert main(["calibrate", "--records", str(folder / "records.toml"), "--fit", "m3,rayleigh_beta"]) == 0
    out = capsys.readouterr().out
    assert "damping ratio" in out and "rec_FR.csv@R/2" in out and "identifiability" in out


BAD = {
    "missing file": ('file = "nope.csv"\npose = "F"', ["record 1 (nope.csv)", "cannot read record"]),
    "unknown key": ('file = "rec_FF.csv"\npose = "F"\nsensor = 2', ["record 1 (rec_FF.csv)", "unknown key 'sensor'"]),
    "bad pose": ('file = "rec_FF.csv"\npose = "Q"', ["record 1 (rec_FF.csv)", "pose must be"]),
    "no pose": ('file = "rec_FF.csv"', ["record 1", "missing key 'pose'"]),
    "bad window": ('file = "rec_FF.csv"\npose = "F"\nwindow = "8:3"', ["record 1", "window must be two finite"]),
    "identify refuses": ('file = "rec_FF.csv"\npose = "F"\nwindow = "4:4.8"', ["record 1 (rec_FF.csv)",
                                                                               "shorter than 3 periods"]),
    "wrong pose": ('file = "rec_FF.csv"\npose = "R"', ["record 1 (rec_FF.csv)", "matches the model's first"]),
    "time-domain keys": ('file = "rec_FF.csv"\npose = "F"\ntm = 3.0', ["record 1", "time-domain fit"]),
    "missing channel": ('file = "rec_FF.csv"\npose = "F"\nchannel = "x"', ["record 1", "no channel 'x'"]),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_records_files_are_one_line_errors(folder, tmp_path, fails, case):
    body, words = BAD[case]
    path = folder / f"bad_{case.replace(' ', '_')}.toml"
    path.write_text(f"[[records]]\n{body}\n")
    out = tmp_path / "never.toml"
    fails(["calibrate", "--records", str(path), "--fit", "m2,m3", "--out", str(out)], *words)
    assert not out.exists()


def test_measured_and_records_exclude_each_other(folder, tmp_path, fails):
    records = str(folder / "records.toml")
    fails(["calibrate", "--records", records, "--measured", "F=2.9", "--fit", "m2"], "one of them")
    fails(["calibrate", "--fit", "m2"], "one of them")
    fails(["calibrate", "--records", str(tmp_path / "none.toml"), "--fit", "m2"], "records file not found")
    empty = tmp_path / "empty.toml"
    empty.write_text("")
    fails(["calibrate", "--records", str(empty), "--fit", "m2"], "no records")
    fails(["calibrate", "--records", records, "--fit", "m2", "--bounds", "rayleigh_beta=0:1"],
           "not fitted")
    fails(["calibrate", "--records", records, "--fit", "rayleigh_beta", "--bounds", "rayleigh_beta=-1:1"],
           ">= 0")
    fails(["calibrate", "--measured", "F=2.9", "--fit", "rayleigh_beta"], "cannot fit 'rayleigh_beta'")
    fails(["calibrate", "--records", records, "--fit", "m2", "--out", records])


@pytest.mark.parametrize("after,ok", [(np.float32(3.5), True), (np.int64(3), True), (3.5, True), (True, False),
                                      ("3.5", False), (float("nan"), False)])
def test_after_is_any_real_number_but_a_flag(tmp_path, after, ok):
    entry = {"file": "r.csv", "pose": "F", "after": after}
    if ok:
        assert record_spec(entry, 1, tmp_path, "records.toml").after == float(after)
    else:
        with pytest.raises(TaperarmError, match="after must be a finite number"):
            record_spec(entry, 1, tmp_path, "records.toml")


def test_a_bad_fit_name_is_refused_before_any_record_is_read(tmp_path):
    path = tmp_path / "records.toml"
    path.write_text('[[records]]\nfile = "missing.csv"\npose = "F"\n')  # reading it would fail: not found
    with pytest.raises(TaperarmError, match=r"cannot fit 'bogus' \(fittable: .*rayleigh_alpha, rayleigh_beta\)"):
        calibrate_from_records(load_system("sy1"), path, ["m2", "bogus"])
    with pytest.raises(TaperarmError, match="m2 and elbow.mass are the same parameter"):
        calibrate_from_records(load_system("sy1"), path, ["m2", "elbow.mass"])
    assert check_fit("sy1", ["rayleigh_beta", "m2"]) == ("rayleigh_beta", "m2")
    with pytest.raises(TaperarmError, match="cannot fit 'rayleigh_beta'"):
        check_fit("sy1", ["rayleigh_beta"], damping=False)


def test_a_record_sampled_below_the_model_s_first_mode_is_refused(tmp_path):
    t = np.arange(40) / 5.0  # Nyquist 2.5 Hz, below sy1's 2.85 Hz at F
    (tmp_path / "slow.csv").write_text("t,a\n" + "\n".join(f"{x:.3f},{np.sin(4 * np.pi * x):.6f}" for x in t) + "\n")
    (tmp_path / "records.toml").write_text('[[records]]\nfile = "slow.csv"\npose = "F"\n')
    with pytest.raises(TaperarmError, match=r"record 1 \(slow.csv\): the model's first natural frequency at pose F "
                                            r"= 2.84\d+ Hz is not below the record's Nyquist frequency 2.5 Hz"):
        calibrate_from_records(load_system("sy1"), tmp_path / "records.toml", ["m2"])
