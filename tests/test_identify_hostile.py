"""taperarm identify on hostile records and arguments: coloured noise, noise-free and absolute-time records,
extreme amplitudes, bad arrays and arguments of identify_record, and small CLI defects (BOM, constant records)."""
from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.signal

from taperarm.core.errors import TaperarmError
from taperarm.measured.identify import identify_record

RATE, F, SIGMA = 500.0, 3.3, 0.2
T = np.arange(2000) / RATE  # 4 s
DECAY = np.exp(-SIGMA * T) * np.sin(2 * np.pi * F * T)  # one mode: f = 3.30015 Hz, zeta = 0.009645
F_TRUE = np.hypot(2 * np.pi * F, SIGMA) / (2 * np.pi)


def _csv(tmp_path, t, a, name="rec.csv", tfmt="{:.6f}", afmt="{:.9g}", prefix=""):
    p = tmp_path / name
    p.write_text(prefix + "t,a\n" + "\n".join(f"{tfmt.format(x)},{afmt.format(y)}" for x, y in zip(t, a)) + "\n",
                 encoding="utf-8")
    return str(p)


def _lowpass_noise(seed):
    b, a = scipy.signal.butter(2, 20 / (RATE / 2))
    rng = np.random.default_rng(seed)
    rng.standard_normal(T.size)  # (the first draw is discarded: these seeds gave a confident mode before)
    return scipy.signal.lfilter(b, a, rng.standard_normal(T.size))


@pytest.mark.parametrize("seed", [101, 102, 104, 105])
def test_coloured_noise_is_not_a_free_vibration(seed, tmp_path, fails):
    # white noise low-passed at 20 Hz: its spectrum has peaks far above its median, but no damped sinusoid
    # explains much of it
    fails(["identify", _csv(tmp_path, T, _lowpass_noise(seed))], "no free vibration found", "% of its variance")


def test_noise_free_record_gives_its_one_mode_only(tmp_path, capsys):
    wn, z = 2 * np.pi * 2.8, 0.5
    clean = np.exp(-z * wn * T) * np.sin(wn * np.sqrt(1 - z * z) * T)
    from taperarm.cli import main

    assert main(["identify", _csv(tmp_path, T, clean, afmt="{:.17g}"), "--json"]) == 0
    modes = json.loads(capsys.readouterr().out)["modes"]
    assert len(modes) == 1
    assert modes[0]["frequency_hz"] == pytest.approx(2.8, rel=1e-9)
    assert modes[0]["damping_ratio"] == pytest.approx(0.5, rel=1e-9)
    assert modes[0]["frequency_std_hz"] > 0


def test_undetermined_parameters_get_an_infinite_variance_not_zero():
    from taperarm.measured.identify import _parameter_covariance

    s = np.arange(200) / 100.0
    J = np.column_stack([np.ones_like(s), s, 2 * s, np.cos(s), np.zeros_like(s)])  # s and 2s: one direction
    cov = _parameter_covariance(J)
    assert np.isinf(np.diag(cov)[[1, 2, 4]]).all()
    assert np.isfinite(np.diag(cov)[[0, 3]]).all() and (np.diag(cov)[[0, 3]] > 0).all()


def test_absolute_epoch_times_identify_as_the_relative_record(tmp_path, capsys):
    from taperarm.cli import main

    assert main(["identify", _csv(tmp_path, T, DECAY, "rel.csv"), "--json"]) == 0
    rel = json.loads(capsys.readouterr().out)
    assert main(["identify", _csv(tmp_path, T + 1.7e9, DECAY, "abs.csv"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["modes"]) == 1 and out["modes"][0]["frequency_std_hz"] > 0
    assert out["modes"][0]["frequency_hz"] == pytest.approx(rel["modes"][0]["frequency_hz"], rel=1e-9)
    assert out["modes"][0]["frequency_hz"] == pytest.approx(F_TRUE, rel=1e-8)
    assert out["window_s"][0] - 1.7e9 == pytest.approx(rel["window_s"][0], abs=1e-6)
    assert main(["identify", str(tmp_path / "abs.csv")]) == 0
    assert f"free vibration {1.7e9 + rel['window_s'][0]:.13g} to" in capsys.readouterr().out


@pytest.mark.parametrize("scale", [1e-300, 1e153, 4e153, 1e155, 1e160, 1e300])
def test_results_do_not_depend_on_the_amplitude(scale):
    ref = identify_record(T, DECAY).modes
    r = identify_record(T, DECAY * scale)
    assert len(r.modes) == 1
    assert r.modes[0].frequency_hz == pytest.approx(ref[0].frequency_hz, rel=1e-12)
    assert r.modes[0].damping_ratio == pytest.approx(ref[0].damping_ratio, rel=1e-9)
    assert r.modes[0].frequency_std_hz == pytest.approx(ref[0].frequency_std_hz, rel=1e-6)
    assert r.modes[0].amplitude == pytest.approx(ref[0].amplitude * scale, rel=1e-9)


GAP = T + np.where(np.arange(T.size) >= 1000, 0.5, 0.0)


@pytest.mark.parametrize("args, words", [
    ((T, DECAY[:-5]), "2000 samples and signal 1995"),
    ((T, np.where(T > 1, np.nan, DECAY)), "signal[501] = nan"),
    ((np.array([]), np.array([])), "0 samples"),
    ((np.array([0.0, 1.0]), np.array([1.0, 2.0])), "2 samples"),
    ((GAP, DECAY), "non-uniform sampling: sample 1000"),
    ((T**1.1, DECAY), "non-uniform sampling"),
    ((T[::-1], DECAY), "t must increase strictly"),
    ((np.zeros((4, 5)), np.zeros((4, 5))), "1-D"),
])
def test_bad_arrays_are_one_line_errors(args, words):
    with pytest.raises(TaperarmError) as e:
        identify_record(*args, after=0.5)
    assert words in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize("kwargs, words", [
    ({"window": "1:3"}, "'1:3'"),
    ({"window": (3.0, 1.0)}, "A < B"),
    ({"window": (1.0, float("nan"))}, "finite"),
    ({"after": float("inf")}, "after must be a finite time"),
    ({"lowest_hz": 0.0}, "lowest_hz must be a finite number > 0, got 0.0"),
    ({"fmax": float("nan")}, "fmax must be a finite number > 0, got nan"),
    ({"max_modes": 0}, "max_modes must be an integer 1 to 8, got 0"),
    ({"max_modes": 2.5}, "got 2.5"),
])
def test_bad_arguments_are_one_line_errors(kwargs, words):
    with pytest.raises(TaperarmError) as e:
        identify_record(T, DECAY, **kwargs)
    assert words in str(e.value)


def test_small_fmax_is_refused_without_a_numpy_warning(tmp_path, fails):
    with np.errstate(all="raise"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("error")
            fails(["identify", _csv(tmp_path, T, DECAY), "--fmax", "0.1"], "0.1 Hz", "frequency resolution")


@pytest.mark.parametrize("value", [0.0, 1.5])
def test_constant_record_is_said_constant_not_clipped(value, tmp_path, fails):
    path = _csv(tmp_path, T, np.full(T.size, value))
    fails(["identify", path], "constant", "no vibration")
    fails(["identify", path, "--window", "1:3"], "constant", "no vibration")


def test_a_byte_order_mark_before_the_header_is_accepted(tmp_path, capsys):
    from taperarm.cli import main

    assert main(["identify", _csv(tmp_path, T, DECAY, prefix="\ufeff"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["modes"][0]["frequency_hz"] == pytest.approx(F_TRUE, rel=1e-6)


def test_a_lowest_mode_above_nyquist_is_refused_naming_both():
    with pytest.raises(TaperarmError) as e:
        identify_record(T, DECAY, lowest_hz=300.0)  # RATE 500 Hz: Nyquist 250 Hz
    assert "lowest_hz = 300 Hz" in str(e.value) and "Nyquist frequency 250 Hz" in str(e.value)
    assert "\n" not in str(e.value)
    assert identify_record(T, DECAY, lowest_hz=3.0).modes[0].frequency_hz == pytest.approx(F_TRUE, rel=1e-6)


def test_a_model_mode_above_the_record_s_nyquist_is_refused_by_the_cli(tmp_path, fails):
    # 5 Hz sampling: Nyquist 2.5 Hz, below sy1's first natural frequency at F (2.846 Hz, stepped model)
    t = np.arange(40) / 5.0
    path = _csv(tmp_path, t, np.exp(-0.1 * t) * np.sin(2 * np.pi * 2.0 * t))
    fails(["identify", path, "--system", "sy1", "--pose", "F"], "first natural frequency at --pose F = 2.846",
          "Nyquist frequency 2.5 Hz")
