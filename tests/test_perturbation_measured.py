"""A change of 1e-12 of a record, of its window or of the move it is compared with moves no sample into or out of
a window and no identified or fitted value by more than round-off: the ends of a window are counts on the
record's samples (:func:`taperarm.measured.records.window_samples`, by :mod:`taperarm.core.grid_counts`), the
last Welch bin searched is a count of ``fmax``, and the damped-sinusoid fit ends at the least-squares minimum
whatever the path of its iterations."""
from __future__ import annotations

import json

import numpy as np
import pytest

from taperarm.cli import main
from taperarm.measured.identify import _band, identify_modes, identify_record, welch_spectrum
from taperarm.measured.records import window_samples
from taperarm.measured.synthetic import synthetic_record

UP, DOWN = 1 + 1e-12, 1 - 1e-12


@pytest.fixture(scope="module")
def record():
    return synthetic_record(case="FS", stiffening=False)


def _assert_same_modes(a, b, rel=1e-9):
    assert len(a.modes) == len(b.modes)
    for x, y in zip(a.modes, b.modes):
        for key in ("frequency_hz", "damping_ratio", "frequency_std_hz", "damping_std"):
            assert getattr(y, key) == pytest.approx(getattr(x, key), rel=rel), key
    assert b.noise_rms == pytest.approx(a.noise_rms, rel=rel)


def test_window_ends_within_round_off_of_a_sample_keep_it():
    t = np.arange(8001) / 1000.0
    for a, b in ((3.5 * UP, 8.0 * DOWN), (3.5 * DOWN, 8.0 * UP), (3.5, 8.0)):
        assert window_samples(t, a, b) == (3500, 8000)
    assert window_samples(t, 3.5002, 7.9998) == (3501, 7999)
    # on absolute (epoch) times and on jittered ones, a sample's own time is in, and 1e-12 s either side of it
    for times in (1.7e9 + t, t + 1e-5 * np.random.default_rng(3).uniform(-1, 1, t.size) / 1000.0):
        for da in (0.0, 1e-12, -1e-12):
            assert window_samples(times, times[3500] + da, times[-1] - da) == (3500, 8000)


def test_identified_modes_keep_their_window_under_round_off(record):
    """A window 3.5:8 s on a 1 kHz record: its ends on samples 3500 and 8000.  A change of 1e-12 of either end,
    of --after or of the time column dropped one of them and moved FS's second damping ratio by 1e-3."""
    t, a = record.t, record.acceleration
    base = identify_record(t, a, window=(3.5, 8.0))
    assert base.window == (3.5, 8.0)
    for kwargs, times in (({"window": (3.5 * UP, 8.0)}, t), ({"window": (3.5, 8.0 * DOWN)}, t),
                          ({"after": 3.5 * UP}, t), ({"window": (3.5, 8.0)}, t * UP),
                          ({"window": (3.5, 8.0)}, t * DOWN)):
        r = identify_record(times, a, **kwargs)
        assert r.window == pytest.approx(base.window, abs=1e-10)
        _assert_same_modes(base, r)


def test_a_window_from_1e_12_before_the_record_is_inside_it(record):
    """A record cut at 3.5 s and the window typed 3.5:8 with its last bits off: the record's first sample, not a
    refusal."""
    keep = record.t >= 3.5
    t, a = record.t[keep], record.acceleration[keep]
    assert t[0] == 3.5
    _assert_same_modes(identify_record(t, a, window=(3.5, 8.0)), identify_record(t, a, window=(3.5 * DOWN, 8.0)))


def test_the_fit_ends_at_the_minimum_whatever_its_start(record):
    """Levenberg-Marquardt alone stopped within 2e-7 of the minimum, where depending on its path (started from
    zeta 0.008 instead of 0.01: the damping ratios 2e-7 apart), so a change of the record that ended its
    iterations one step earlier moved them by that much; polished by Gauss-Newton steps they agree to round-off."""
    keep = record.t >= 3.5
    t, a = record.t[keep], record.acceleration[keep]
    base = identify_modes(t, a)
    for zeta in (0.008, 0.012, 0.02):
        _assert_same_modes(base, identify_modes(t, a, initial_zeta=zeta), rel=1e-11)


def test_an_fmax_on_a_welch_bin_keeps_that_bin():
    """1 kHz, 1024 samples a segment: bin 64 is 62.5 Hz; --fmax 62.5 with its last bits off still searches it
    (and the median of the band, the noise floor, stays that of 64 bins)."""
    f = welch_spectrum(np.random.default_rng(0).standard_normal(4501), 1000.0)[0]
    assert f[64] == 62.5
    for fmax in (62.5, 62.5 * UP, 62.5 * DOWN):
        assert np.flatnonzero(_band(f, fmax)).tolist() == list(range(1, 65))
    assert np.flatnonzero(_band(f, 62.4)).tolist() == list(range(1, 64))


@pytest.fixture(scope="module")
def compared(tmp_path_factory):
    folder = tmp_path_factory.mktemp("compare")
    rec = synthetic_record("sy1", case="FS", k=2, tres=4.0, perturbation={})
    rec.write_csv(folder / "rec.csv")
    cut = rec.t >= 3.0  # a record from the stop on
    (folder / "cut.csv").write_text("t,a\n" + "".join(f"{t:.17g},{a:.17g}\n" for t, a in
                                                      zip(rec.t[cut], rec.acceleration[cut])))
    return folder


def _compare(capsys, path, *argv):
    capsys.readouterr()
    assert main(["compare", str(path), "--case", "FS", "--k", "2", "--tres", "4", "--json", *argv]) == 0
    return json.loads(capsys.readouterr().out)


def test_compare_keeps_the_samples_of_its_window_under_round_off(compared, capsys):
    """The window tm <= t <= tm + tres (3 to 7 s, 4001 samples): a change of 1e-12 of --offset or --tm dropped
    the sample on the stop or on the end, and moved the bias by 8 %; a record starting at the stop was refused
    as starting after it."""
    base = _compare(capsys, compared / "rec.csv")
    assert base["samples"] == 4001
    runs = [(compared / "rec.csv", ["--offset", repr(1e-12)]), (compared / "rec.csv", ["--offset", repr(-1e-12)]),
            (compared / "rec.csv", ["--tm", repr(3.0 * UP)]), (compared / "rec.csv", ["--tm", repr(3.0 * DOWN)]),
            (compared / "cut.csv", ["--offset", repr(-1e-12)])]
    for path, argv in runs:
        out = _compare(capsys, path, *argv)
        assert out["samples"] == 4001, argv
        for key in ("rms_measured", "rms_simulated", "rms_difference"):
            assert out[key] == pytest.approx(base[key], rel=1e-9), (argv, key)
        assert out["bias"] == pytest.approx(base["bias"], abs=1e-9 * base["rms_measured"]), argv


def test_calibration_from_records_keeps_their_windows(tmp_path):
    """records.toml's ``window = "3.5:8"`` with its ends 1e-12 off fits the same masses and damping."""
    from taperarm.study.record_calibration import calibrate_from_records

    poses = {"FF": "90,0", "FS": "S", "FR": "R"}
    for case in poses:
        synthetic_record(case=case, perturbation={"elbow_mass": 0.9, "tip_mass": 1.15, "rayleigh_beta": 1.3}) \
            .write_csv(tmp_path / f"rec_{case}.csv")
    fitted = []
    for a, b in ((3.5, 8.0), (3.5 * UP, 8.0 * DOWN)):
        path = tmp_path / "records.toml"
        path.write_text("".join(f'[[records]]\nfile = "rec_{c}.csv"\npose = "{p}"\nwindow = "{a!r}:{b!r}"\n'
                                for c, p in poses.items()))
        fitted.append(calibrate_from_records("sy1", path, ["m2", "m3", "rayleigh_beta"], model="stepped").fitted)
    for name, value in fitted[0].items():
        assert fitted[1][name] == pytest.approx(value, rel=1e-9), name
