"""taperarm identify: modes of synthetic records of a perturbed arm against its modal truth, and bad records."""
from __future__ import annotations

import json

import numpy as np
import pytest

from taperarm.cli import main
from taperarm.measured.identify import identify_record
from taperarm.measured.synthetic import synthetic_record

#: final poses of the cases (start + move, degrees)
TARGETS = {"FF": "90,0", "FS": "45,90", "SR": "90,170"}


@pytest.fixture(scope="module")
def records():
    # records of the formulation without the geometric stiffening: the gates below were measured on them, and the
    # test is about the identification, not about what the record's simulator includes
    return {case: synthetic_record(case=case, stiffening=False) for case in TARGETS}


#: regression gates beside the targets of the tests below (0.2 % in f, 20 % in zeta, 10 % noise, 0.01 bias), ~2x
#: the measured worst of FF, FS, SR: relative f error of mode 1 6.1e-6 (mode 2: 1.1e-3, FF, not gated: within 2x
#: of its target), relative zeta error 7.3e-4 (mode 1) and 1.07e-2 (mode 2), relative noise error 1.2e-3, bias
#: error 6.0e-4; clipped SR: f 2.6e-6, zeta 7.9e-4.  Measure: pytest tests/test_identify.py -rP | grep "gate "
F1_GATE, ZETA_GATES, NOISE_GATE, BIAS_GATE = 1.2e-5, (1.5e-3, 0.022), 2.5e-3, 1.2e-3


@pytest.mark.parametrize("case", list(TARGETS))
def test_two_modes_within_tolerance_of_the_perturbed_arm(records, gate, case):
    rec = records[case]
    r = identify_record(rec.t, rec.acceleration)
    assert r.window[0] >= rec.tm  # found after the stop, from the record alone
    assert len(r.modes) >= 2
    for j in range(2):
        m = r.modes[j]
        assert abs(m.frequency_hz / rec.frequencies_hz[j] - 1) < 0.002
        assert abs(m.damping_ratio / rec.damping_ratios[j] - 1) < 0.20
        assert 0 < m.frequency_std_hz < 0.01 * m.frequency_hz and 0 < m.damping_std < m.damping_ratio
        gate(f"|zeta error| {case} mode {j + 1}", abs(m.damping_ratio / rec.damping_ratios[j] - 1), ZETA_GATES[j])
    gate(f"|f error| {case} mode 1", abs(r.modes[0].frequency_hz / rec.frequencies_hz[0] - 1), F1_GATE)
    assert r.noise_rms == pytest.approx(rec.noise_rms, rel=0.1)
    assert r.bias == pytest.approx(rec.bias, abs=0.01)
    gate(f"|noise error| {case}", abs(r.noise_rms / rec.noise_rms - 1), NOISE_GATE)
    gate(f"|bias error| {case}", abs(r.bias - rec.bias), BIAS_GATE)


def test_the_uncertainty_covers_the_error_of_the_first_mode(records):
    for rec in records.values():
        m = identify_record(rec.t, rec.acceleration).modes[0]
        assert abs(m.frequency_hz - rec.frequencies_hz[0]) < 6 * m.frequency_std_hz
        assert abs(m.damping_ratio - rec.damping_ratios[0]) < 6 * m.damping_std


def test_cli_json_with_channels_and_model_overlay(records, tmp_path, capsys):
    rec = records["FS"]
    path = tmp_path / "rec.csv"
    noise = np.random.default_rng(1).standard_normal(rec.t.size)
    lines = ["t,gyro,acc"] + [f"{t:.6f},{g:.6g},{a:.9g}" for t, g, a in zip(rec.t, noise, rec.acceleration)]
    path.write_text("\n".join(lines) + "\n")
    plot = tmp_path / "id.png"
    assert main(["identify", str(path), "--channel", "acc", "--json", "--system", "sy1", "--pose", TARGETS["FS"],
                 "--plot", str(plot)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"record", "window_s", "sample_rate_hz", "modes", "noise_rms"}
    assert out["sample_rate_hz"] == pytest.approx(1000.0)
    assert out["modes"][0]["frequency_hz"] == pytest.approx(rec.frequencies_hz[0], rel=0.002)
    assert set(out["modes"][0]) == {"frequency_hz", "damping_ratio", "frequency_std_hz", "damping_std"}
    assert len(out["model_frequencies_hz"]) == 4 and plot.stat().st_size > 10_000


def test_clipped_samples_are_left_out_with_a_warning(records, gate):
    rec = records["SR"]
    top = 0.8 * rec.acceleration[rec.t > rec.tm].max()
    clipped = np.minimum(rec.acceleration, top)
    r = identify_record(rec.t, clipped)
    assert r.warnings and "clipped" in r.warnings[0]
    assert abs(r.modes[0].frequency_hz / rec.frequencies_hz[0] - 1) < 0.002
    assert abs(r.modes[0].damping_ratio / rec.damping_ratios[0] - 1) < 0.20
    assert identify_record(rec.t, rec.acceleration).warnings == ()
    gate("|f error| clipped SR mode 1", abs(r.modes[0].frequency_hz / rec.frequencies_hz[0] - 1), 6e-6)
    gate("|zeta error| clipped SR mode 1", abs(r.modes[0].damping_ratio / rec.damping_ratios[0] - 1), ZETA_GATES[0])


def _write(tmp_path, text, name="bad.csv"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def _csv(t, a, header="t,a"):
    return header + "\n" + "\n".join(f"{x:.9g},{y:.9g}" for x, y in zip(t, a)) + "\n"


def test_bad_records_are_one_line_errors(records, tmp_path, fails):
    rec = records["FF"]
    t, a = rec.t, rec.acceleration
    plot = tmp_path / "never.png"
    bad = {
        "empty record": "",
        "only one column": "t\n" + "\n".join(f"{x}" for x in t[:50]) + "\n",
        "not a number: 'abc'": _csv(t[:50], a[:50]).replace(f"\n{t[7]:.9g},{a[7]:.9g}\n", f"\n{t[7]:.9g},abc\n"),
        "nan is not a finite number": _csv(t[:50], np.where(np.arange(50) == 9, np.nan, a[:50])),
        "non-uniform sampling": _csv(np.delete(t[:60], 20), np.delete(a[:60], 20)),
        "t must increase strictly": _csv(np.where(np.arange(50) == 30, t[29], t[:50]), a[:50]),
    }
    for words, text in bad.items():
        fails(["identify", _write(tmp_path, text), "--plot", str(plot)], *words.split(": ")[:1])
        assert not plot.exists()


def test_records_without_usable_free_vibration_are_refused(records, tmp_path, fails):
    rec = records["FF"]
    noise = np.random.default_rng(3).standard_normal(4000) * 0.01
    fails(["identify", _write(tmp_path, _csv(np.arange(4000) / 1000, noise))], "no free vibration")
    path = _write(tmp_path, _csv(rec.t, rec.acceleration), "ok.csv")
    fails(["identify", path, "--window", "4:4.8"], "shorter than 3 periods of the lowest mode")
    fails(["identify", path, "--system", "sy1", "--pose", "90,0", "--window", "3.2:4.0"],
           "shorter than 3 periods")
    slow = rec.t[::60], rec.acceleration[::60]  # 16.7 Hz
    path = _write(tmp_path, _csv(*slow), "slow.csv")
    fails(["identify", path, "--system", "sy1", "--pose", "90,0", "--modes", "2"],
           "below twice the highest mode requested")
    fails(["identify", path, "--fmax", "10"], "below twice the highest mode requested")
