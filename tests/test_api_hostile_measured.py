"""Hostile calls of the measured-data, study and parameter-editing API, as a script would make them: each is
refused with a one-line TaperarmError naming the value, or gives the right answer — never a raw exception, a NaN,
an ignored argument or an allocation out of proportion to the input."""
import math

import numpy as np
import pytest

from taperarm import build_model, load_system, simulate
from taperarm.core.errors import TaperarmError
from taperarm.measured.compare import compare_record
from taperarm.measured.identify import Mode, check_sample_rate, check_window_length, clipped_samples, \
    dominant_frequency, find_free_vibration, identify_modes, identify_record, sample_rate, welch_spectrum
from taperarm.measured.records import Record, read_record
from taperarm.measured.synthetic import perturbed_system, sensor_reading, synthetic_record
from taperarm.model.system_edit import parameter_value, parse_parameter, system_to_toml, with_parameters
from taperarm.study.calibration import Measurement, calibrate, parse_bounds, parse_measurements, \
    relative_precision
from taperarm.study.record_calibration import calibrate_from_records, fit_rayleigh, identify_records, \
    load_records_file, match_modes, measurements_of
from taperarm.study.reproduce import load_config, reproduce
from taperarm.study.sweep.grid import Grid, grid_from_dict, load_grid
from taperarm.study.sweep.run import run_sweep
from taperarm.study.sweep.store import ResultStore, read_results


RATE = 200.0
T = np.arange(2000) / RATE
Y = np.exp(-0.05 * T) * np.sin(2 * np.pi * 3 * T) + 1e-3 * np.random.default_rng(0).standard_normal(T.size)
SY1 = load_system("sy1")
MEASURED = parse_measurements("F=2.9374,S=3.6152,R=4.7450")
SMALL = {"model": "stepped", "elements": (4, 4)}
MODE = Mode(3.0, 0.01, 1e-4, 1e-4, 1.0)


def one_line(exc_info) -> str:
    text = str(exc_info.value)
    assert "\n" not in text
    return text


# ----------------------------------------------------------------------------------------- identify

def test_a_complex_signal_is_refused_not_cut_to_its_real_part():
    with pytest.raises(TaperarmError, match="signal must be real numbers"):
        identify_modes(T, Y + 1j)


@pytest.mark.parametrize("zeta", [math.nan, "x", -1.0, 5.0])
def test_the_starting_damping_ratio_is_checked(zeta):
    with pytest.raises(TaperarmError, match=r"initial_zeta must be a damping ratio") as e:
        identify_modes(T, Y, initial_zeta=zeta)
    one_line(e)


@pytest.mark.parametrize("keep", [np.arange(T.size) % 3, np.ones((T.size, 1), bool), "abc"])
def test_keep_is_a_boolean_mask_one_per_sample(keep):
    # 0/1/2 weights or indices would be read as another mask
    with pytest.raises(TaperarmError, match="keep must be a mask of 2000 booleans"):
        identify_modes(T, Y, keep=keep)


def test_after_is_a_time_not_a_flag():
    with pytest.raises(TaperarmError, match="after must be a finite time"):
        identify_record(T, Y, after=True)


def test_the_record_sample_cap_applies_to_arrays(monkeypatch):
    monkeypatch.setenv("TAPERARM_MAX_RECORD_SAMPLES", "1000")
    with pytest.raises(TaperarmError, match="samples of t = 2000 exceeds the cap of 1000"):
        identify_modes(T, Y)


@pytest.mark.parametrize("call,words", [
    (lambda: find_free_vibration(T[:2], Y[:2]), "2 samples: a record needs at least 16"),
    (lambda: find_free_vibration(T, 0 * T), "the record is constant"),
    (lambda: dominant_frequency(Y, 0), "sample_rate must be a finite number > 0"),
    (lambda: dominant_frequency(Y[:1], RATE), "at least 2 finite numbers"),
    (lambda: check_window_length((0.0, 1.0), 0), "lowest_hz must be a finite number > 0"),
    (lambda: check_sample_rate(math.nan, 3.0, "--fmax"), "sampling rate must be a finite number > 0"),
    (lambda: sample_rate(np.array([1.0])), "at least 2 sample times"),
])
def test_the_helpers_of_identify_check_their_arguments(call, words):
    with pytest.raises(TaperarmError, match=words):
        call()


def test_no_clipping_in_an_empty_signal():
    assert clipped_samples(np.array([])).size == 0


@pytest.mark.parametrize("call,words", [
    (lambda: sample_rate(np.array([1.0, 1.0, 1.0])), "t must increase strictly"),  # was inf
    (lambda: sample_rate(np.array([3.0, 2.0, 1.0])), "t must increase strictly"),  # was -1 Hz
    (lambda: sample_rate(["a", "b"]), "at least 2 sample times"),
    (lambda: clipped_samples("abc"), "signal must be a 1-D array of numbers"),
    (lambda: clipped_samples(None), "signal must be a 1-D array of numbers"),
    (lambda: clipped_samples(np.ones((3, 3))), "signal must be a 1-D array of numbers"),
    (lambda: welch_spectrum("abc", RATE), "signal must be a 1-D array"),
    (lambda: welch_spectrum(Y, math.nan), "sample_rate must be a finite number > 0"),
    (lambda: identify_record(T, Y, after="1"), "after must be a finite time"),
    (lambda: identify_record(T, Y, window=("1", "5")), "window must be two finite times"),
    (lambda: identify_record(T, Y, window=(False, True)), "window must be two finite times"),
])
def test_the_helpers_of_identify_refuse_what_is_no_array_of_times_or_numbers(call, words):
    with pytest.raises(TaperarmError, match=words) as e:
        call()
    one_line(e)


def test_a_numpy_time_is_a_time():
    assert identify_record(T, Y, after=np.float32(1.0)).window[0] == pytest.approx(1.0)
    assert identify_record(T, Y, window=np.array([1.0, 9.0])).window == (1.0, 9.0)


# ----------------------------------------------------------------------------------------- records

@pytest.mark.parametrize("path", [None, 3])
def test_a_record_path_is_a_path(path):
    with pytest.raises(TaperarmError, match="record must be a file path"):
        read_record(path)


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def _rows(n=50, sep=","):
    return "\n".join(f"{i / 100}{sep}{math.sin(i / 5)}" for i in range(n))


def test_a_field_beyond_the_csv_limit_is_one_line(tmp_path):
    p = _write(tmp_path, "big.csv", "t,a\n" + _rows() + "\n1," + "1" * 200_000 + "\n")
    with pytest.raises(TaperarmError, match=r"line 52: not a CSV row \(field larger than field limit"):
        read_record(p)


def test_a_semicolon_record_says_why_its_header_has_no_t(tmp_path):
    p = _write(tmp_path, "semi.csv", "t;a\n" + _rows(sep=";"))
    with pytest.raises(TaperarmError, match="separated by commas, this header by ';'"):
        read_record(p)


def test_a_record_of_many_channels_is_read_in_proportion_to_its_size(tmp_path, traced_peak):
    # every field of every row as a Python string took ~24 bytes per byte of the file: a 500 MB record
    # (the byte cap) of 20 channels took more than 10 GB
    header = "t,a," + ",".join(f"c{j}" for j in range(98))
    rest = ",".join(["10"] * 98)
    p = _write(tmp_path, "wide.csv", header + "\n" + "".join(f"{i / 1000:.3f},1,{rest}\n" for i in range(5000)))
    size = p.stat().st_size
    r, peak = traced_peak(lambda: read_record(p))
    assert r.t.size == 5000 and r.channel == "a"
    assert peak < 8 * size


def test_blank_lines_at_the_end_are_no_samples_and_in_the_middle_an_error(tmp_path):
    assert read_record(_write(tmp_path, "end.csv", "t,a\n" + _rows() + "\n\n\n")).t.size == 50
    with pytest.raises(TaperarmError, match="line 12 has 0 values, the header 2"):
        read_record(_write(tmp_path, "mid.csv", "t,a\n" + _rows().replace("\n0.1,", "\n\n0.1,", 1)))


@pytest.mark.parametrize("path,channel,words", [(5, "a", "path must be a text or a path"),
                                                 ("r", None, "channel must be a column name"),
                                                 ("r", "", "channel must be a column name")])
def test_a_record_names_its_file_and_channel(path, channel, words):
    with pytest.raises(TaperarmError, match=words):
        Record(path, channel, T, Y)


def test_a_record_built_in_python_is_checked_and_copied():
    with pytest.raises(TaperarmError, match=r"signal\[751\] = nan is not a finite number"):
        Record("r", "a", np.arange(1000) * 0.002, np.where(np.arange(1000) > 750, np.nan, 1.0))
    t = np.arange(100) * 0.01
    r = Record("r", "a", t, np.sin(t))
    t[:] = 0.0
    assert r.t[1] == 0.01


# ----------------------------------------------------------------------------------------- compare

@pytest.fixture(scope="module")
def result():
    arm = build_model("sy1", "stepped", elements=(4, 4))
    return simulate("sy1", model="stepped", case="FF", k=1, tm=1.0, tres=1.0, sample_rate=200.0, arm=arm)


@pytest.fixture(scope="module")
def record(result):
    t = np.arange(0, 2.0, 0.002)
    return Record("r.csv", "a", t, np.interp(t, result.t, result.signal))


@pytest.mark.parametrize("offset", ["1", None, math.nan, True])
def test_the_offset_is_a_finite_time(record, result, offset):
    with pytest.raises(TaperarmError, match="--offset must be a finite time"):
        compare_record(record, result, offset=offset)


@pytest.mark.parametrize("args,words", [
    (("rec", "ident"), "record must be a Record"),
    ((None, "ident"), "record must be a Record"),
    (("record", None), "plot_identification takes an Identification"),
    (("record", "ident", "text"), "model_hz must be a list of frequencies"),
    (("record", "ident", [3.0, math.nan]), "model_hz must be frequencies"),
    (("record", "ident", [True]), "model_hz must be frequencies"),
])
def test_plot_identification_takes_a_record_and_its_identification(tmp_path, args, words):
    from taperarm.plots.figures import plot_identification

    record, ident = Record("r", "a", T, Y), identify_record(T, Y, after=1.0)
    args = [record if a == "record" else ident if a == "ident" else a for a in args]
    with pytest.raises(TaperarmError, match=words) as e:
        plot_identification(args[0], args[1], tmp_path / "i.png", *args[2:])
    one_line(e)
    assert not (tmp_path / "i.png").exists()
    plot_identification(record, ident, tmp_path / "i.png", (3.0, 8.0))
    assert (tmp_path / "i.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("which", ["record", "comparison"])
def test_plot_comparison_takes_a_record_and_its_comparison(record, result, tmp_path, which):
    from taperarm.plots.figures import plot_comparison

    c = compare_record(record, result)
    args = ("rec", c) if which == "record" else (record, None)
    with pytest.raises(TaperarmError, match=f"{which} must be a Record|takes a Comparison") as e:
        plot_comparison(*args, tmp_path / "c.png")
    one_line(e)
    plot_comparison(record, c, tmp_path / "c.png")
    assert (tmp_path / "c.png").read_bytes()[:4] == b"\x89PNG"


def test_compare_takes_a_record_and_a_result(record, result):
    with pytest.raises(TaperarmError, match="record must be a Record"):
        compare_record((record.t, record.acceleration), result)
    with pytest.raises(TaperarmError, match="result must be a TransientResult"):
        compare_record(record, None)
    assert compare_record(record, result).rms_difference == 0.0


# ----------------------------------------------------------------------------------------- synthetic

@pytest.mark.parametrize("kwargs,words", [
    ({"snr_db": -math.inf}, "snr_db must be a finite number"),
    ({"snr_db": math.nan}, "snr_db must be a finite number"),
    ({"bias": math.nan}, "bias must be a finite number"),
    ({"bits": 0}, "bits must be an integer >= 1"),
    ({"bits": 1.5}, "bits must be an integer >= 1"),
    ({"bits": 2000}, "bits must be an integer 1 to 52"),
    ({"headroom": 0.0}, "headroom must be a finite number >= 1"),
    ({"headroom": 0.5}, "headroom must be a finite number >= 1"),
    ({"seed": "x"}, "seed must be an integer >= 0"),
    ({"perturbation": {"m9": 1.0}}, "unknown perturbation 'm9'"),
    ({"perturbation": [1, 2]}, "perturbation must be a dict"),
    ({"perturbation": {"tip_mass": -1.0}}, "perturbation tip_mass must be a factor"),
    ({"perturbation": {"kmot2": math.nan}}, "perturbation kmot2 must be a factor"),
    ({"perturbation": {"kmot2": "2"}}, "perturbation kmot2 must be a factor"),
    ({"system": 3}, "unknown system '3'"),
])
def test_a_synthetic_record_checks_its_sensor_and_perturbation(kwargs, words):
    with pytest.raises(TaperarmError, match=words) as e:
        synthetic_record(tm=1.0, tres=1.0, sample_rate=200.0, **kwargs)
    one_line(e)


def test_a_perturbed_system_is_validated_like_a_file():
    with pytest.raises(TaperarmError, match="damping.rayleigh_alpha must be >= 0"):
        perturbed_system(SY1, rayleigh_alpha=-10.0)
    with pytest.raises(TaperarmError, match="two-link arms only"):
        perturbed_system(load_system("arm3"))
    p = perturbed_system(SY1, tip_mass=2.0)
    assert p.tip.mass == 2.0 * SY1.tip.mass and p.tip.inertia == 2.0 * SY1.tip.inertia


@pytest.mark.parametrize("clean,rms,kwargs,words", [
    (np.zeros(5), 1.0, {}, "not all 0"),
    (np.ones(5), math.nan, {}, "window_rms"),
    ("abc", 1.0, {}, "clean must be a 1-D array"),
    (np.ones(5), 1.0, {"snr_db": -1e6}, "not a finite noise"),  # was ZeroDivisionError
    (np.ones(5), 1.0, {"snr_db": -1e4}, "not a finite noise"),  # was OverflowError
    (np.ones(5), 1.0, {"bias": 1e3}, "would clip at the quantiser's range"),  # was every sample at the range
    (np.array([1e308, -1e308]), 1.0, {"headroom": 2.0}, "is not a finite number"),  # was NaN
])
def test_a_sensor_reading_is_never_nan(clean, rms, kwargs, words):
    with pytest.raises(TaperarmError, match=words) as e:
        sensor_reading(clean, rms, **kwargs)
    one_line(e)


def test_a_sensor_reading_at_the_largest_floats_is_no_nan():
    reading = sensor_reading(np.array([1e308, -1e308]), 1.0)[0]
    assert np.all(np.isfinite(reading)) and reading[0] > 9e307


@pytest.mark.parametrize("args,words", [((5,), "record file must be a file path"),
                                        (("r.csv", 5), "column must be a channel name"),
                                        (("r.csv", "t"), "column must be a channel name"),
                                        (("r.csv", "a,b"), "column must be a channel name")])
def test_a_synthetic_record_is_written_to_a_path_under_a_channel_name(tmp_path, monkeypatch, args, words):
    monkeypatch.chdir(tmp_path)
    rec = synthetic_record(tm=1.0, tres=1.0, sample_rate=200.0)
    with pytest.raises(TaperarmError, match=words):
        rec.write_csv(*args)
    assert not (tmp_path / "r.csv").exists()


# ----------------------------------------------------------------------------------------- calibration

def test_calibrate_takes_a_system_name_as_build_model_does():
    named = calibrate("sy1", MEASURED, ["m3"], **SMALL).fitted["m3"]
    assert named == calibrate(SY1, MEASURED, ["m3"], **SMALL).fitted["m3"]


@pytest.mark.parametrize("measurements,words", [
    (None, "measurements must be a list of Measurement objects"),
    (5, "measurements must be a list of Measurement objects"),
    ("F=2.9374", "got the text 'F=2.9374' \\(parse_measurements"),
])
def test_calibrate_measurements_are_measurement_objects(measurements, words):
    with pytest.raises(TaperarmError, match=words):
        calibrate(SY1, measurements, ["m3"], **SMALL)


def test_a_frequency_far_below_any_mode_is_refused_before_the_fit():
    with pytest.raises(TaperarmError, match="x: the measured 1e-300 Hz is .* times off the model's frequency"):
        calibrate(SY1, [Measurement("x", (90.0, 0.0), 1e-300)], ["m3"], **SMALL)


@pytest.mark.parametrize("precision", [math.nan, -1.0, "a", math.inf])
def test_a_measurement_precision_is_checked(precision):
    # a negative one was taken as its magnitude, a NaN one ignored
    with pytest.raises(TaperarmError, match="x: precision_hz must be a finite number >= 0 Hz"):
        calibrate(SY1, [Measurement("x", (90.0, 0.0), 2.9, precision_hz=precision)], ["m3"], **SMALL)


def test_test_conditions_as_a_list_give_the_tuple_s_answer():
    as_list = [Measurement("x", (90.0, 0.0), 2.9, 1, [("m2", 1.0)])]
    as_tuple = [Measurement("x", (90.0, 0.0), 2.9, 1, (("m2", 1.0),))]
    assert calibrate(SY1, as_list, ["m3"], **SMALL).fitted == calibrate(SY1, as_tuple, ["m3"], **SMALL).fitted
    with pytest.raises(TaperarmError, match="test conditions must be a sequence of \\(name, value\\) pairs"):
        calibrate(SY1, [Measurement("x", (90.0, 0.0), 2.9, 1, {"m2": 1.0})], ["m3"], **SMALL)


@pytest.mark.parametrize("bounds", [[("m3", (0, 1))], "m3=0:1"])
def test_calibrate_bounds_are_a_dict(bounds):
    with pytest.raises(TaperarmError, match="bounds must be a dict"):
        calibrate(SY1, MEASURED, ["m3"], bounds=bounds, **SMALL)


@pytest.mark.parametrize("fit", [None, {"m3": 1.0}, {"m3"}])
def test_fit_is_a_name_or_a_list_of_names(fit):
    # a dict's values were ignored
    with pytest.raises(TaperarmError, match="fit must be a parameter name or a list of them"):
        calibrate(SY1, MEASURED, fit, **SMALL)


def test_repeated_is_a_flag():
    with pytest.raises(TaperarmError, match="repeated must be True or False, got 'no'"):
        calibrate(SY1, MEASURED, ["m3"], repeated="no", **SMALL)


@pytest.mark.parametrize("call,words", [
    (lambda: parse_measurements("1:2=2.9", n_links="2"), "n_links must be an integer >= 1, got '2'"),
    (lambda: parse_measurements("F=2.9", n_links=0), "n_links must be an integer >= 1, got 0"),
    (lambda: parse_measurements(None), "measurements must be a text"),
    (lambda: parse_measurements(["F=2.9"]), "measurements must be a text"),
    (lambda: parse_bounds(5), "bounds must be a text"),
    (lambda: relative_precision([1.0, 2.0], [1.0]), "2 values and 1 precisions"),
])
def test_the_parsers_of_calibrate_check_their_arguments(call, words):
    with pytest.raises(TaperarmError, match=words):
        call()


# ----------------------------------------------------------------------------------------- record calibration

@pytest.mark.parametrize("path", [None, 5])
def test_a_records_file_is_a_path(path):
    with pytest.raises(TaperarmError, match="records file must be a file path"):
        calibrate_from_records(SY1, path, ["m3"])


def test_calibrate_from_records_takes_a_system_name(tmp_path):
    p = _write(tmp_path, "r.toml", '[[records]]\nfile = "x.csv"\npose = "F"\n')
    with pytest.raises(TaperarmError, match=r"record 1 \(x.csv\): cannot read record"):
        calibrate_from_records("sy1", p, ["m3"], **SMALL)
    with pytest.raises(TaperarmError, match="n_links must be an integer >= 1"):
        load_records_file(p, n_links="2")


OMEGA, ZETA, STD = np.array([18.0, 23.0]), np.array([0.01, 0.012]), np.array([1e-4, 1e-4])


@pytest.mark.parametrize("args,kwargs,words", [
    ((OMEGA, ZETA[:1], STD), {}, "zeta must be a 1-D array of finite numbers, one per mode"),
    ((OMEGA, np.array([math.nan, 0.01]), STD), {}, "zeta must be a 1-D array of finite numbers"),
    ((np.array([0.0, 23.0]), ZETA, STD), {}, "omega must be > 0 rad/s"),
    ((OMEGA, ZETA, STD), {"names": ["m3"]}, "'m3' is not a Rayleigh damping parameter"),
    ((OMEGA, ZETA, STD), {"bounds": {"rayleigh_beta": (1, 0)}}, "bounds of rayleigh_beta must have low < high"),
])
def test_fit_rayleigh_checks_its_arrays_names_and_bounds(args, kwargs, words):
    kwargs = {"names": ["rayleigh_beta"], **kwargs}
    with pytest.raises(TaperarmError, match=words):
        fit_rayleigh(SY1, *args, **kwargs)


@pytest.mark.parametrize("args,words", [
    (([True, True], ZETA, STD), "omega must be an array of numbers"),
    ((OMEGA, np.array([0.0, 0.0]), np.array([0.0, 0.0])), "zeta must be damping ratios > 0"),  # was NaN
    ((OMEGA, np.array([-0.01, 0.01]), STD), "zeta must be damping ratios > 0"),
])
def test_fit_rayleigh_takes_damping_ratios_and_numbers(args, words):
    with pytest.raises(TaperarmError, match=words):
        fit_rayleigh(SY1, *args, ["rayleigh_beta"])


@pytest.mark.parametrize("call,words", [
    (lambda: match_modes("abc", (3.0, 10.0)), "modes must be a list of identified Mode"),
    (lambda: match_modes([MODE], "ab"), "model_hz must be the model's natural frequencies"),
    (lambda: match_modes([MODE], (0.0, 10.0)), "model_hz must be the model's natural frequencies"),  # was 1/0
    (lambda: match_modes([MODE], (math.nan, 10.0)), "model_hz must be the model's natural frequencies"),
    (lambda: identify_records("abc", SY1), "specs must be a list of RecordSpec"),
    (lambda: measurements_of("abc"), "records must be a list of IdentifiedRecord"),
])
def test_the_record_matching_helpers_check_their_arguments(call, words):
    with pytest.raises(TaperarmError, match=words):
        call()
    assert match_modes([MODE], (3.1, 10.0))[0][0] == 1


def test_fit_rayleigh_takes_lists():
    listed = fit_rayleigh(SY1, list(OMEGA), list(ZETA), list(STD), ["rayleigh_beta"]).fitted
    assert listed == fit_rayleigh(SY1, OMEGA, ZETA, STD, ["rayleigh_beta"]).fitted


# ----------------------------------------------------------------------------------------- system_edit

@pytest.mark.parametrize("value", [np.bool_(True), np.array([0.5]), np.array([0.5, 1.0])])
def test_a_parameter_value_is_one_number(value):
    # numpy's True was taken as 1 kg, an array was a raw TypeError
    with pytest.raises(TaperarmError, match="tip.mass must be a finite number"):
        with_parameters(SY1, {"m3": value})


def test_a_numpy_scalar_or_0d_array_is_a_number():
    assert with_parameters(SY1, {"m3": np.float32(0.5)}).tip.mass == 0.5
    assert with_parameters(SY1, {"m3": np.array(0.5)}).tip.mass == 0.5


@pytest.mark.parametrize("values", [None, "m3", [("m3", 0.5)]])
def test_with_parameters_takes_a_dict(values):
    with pytest.raises(TaperarmError, match="values must be a dict"):
        with_parameters(SY1, values)


def test_with_parameters_name_and_system():
    with pytest.raises(TaperarmError, match="name must be a non-empty text, got ''"):
        with_parameters(SY1, {"m3": 0.5}, name="")  # was silently the file's name
    assert with_parameters("sy1", {"m3": 0.5}).tip.mass == 0.5
    with pytest.raises(TaperarmError, match="a system must be a System"):
        parameter_value(None, "m3")
    with pytest.raises(TaperarmError, match="header must be a text"):
        system_to_toml(SY1, header=5)


@pytest.mark.parametrize("name", ["links[²].length", "links[١].length"])
def test_a_link_number_is_ascii_digits(name):
    with pytest.raises(TaperarmError, match="a link is addressed by its number"):
        parse_parameter(name)


# ----------------------------------------------------------------------------------------- sweep

GRID = {"model": "stepped", "elements": [4, 4], "outputs": ["f1"], "axes": {"case": ["FF"], "m3": [0.5]}}


@pytest.mark.parametrize("call,words", [
    (lambda: load_grid(None), "grid file must be a file path"),
    (lambda: grid_from_dict(None), "a grid is a table of settings"),
    (lambda: grid_from_dict([1, 2]), "a grid is a table of settings"),
    (lambda: read_results(None), "results file must be a file path"),
])
def test_the_grid_and_results_readers_check_their_arguments(call, words):
    with pytest.raises(TaperarmError, match=words):
        call()


def test_a_grid_base_folder_may_be_a_text(tmp_path):
    with pytest.raises(TaperarmError, match="system file not found"):
        grid_from_dict({"system": "x/y.toml", "axes": {"case": ["FF"]}}, base=str(tmp_path))


@pytest.mark.parametrize("kwargs,words", [
    ({"workers": "2"}, "workers must be an integer >= 1, got '2'"),
    ({"workers": 1.5}, "workers must be an integer >= 1, got 1.5"),
    ({"workers": True}, "workers must be an integer >= 1, got True"),
    ({"chunk": "4"}, "chunk must be an integer >= 1"),
    ({"chunk": 2.5}, "chunk must be an integer >= 1"),
    ({"quiet": "no"}, "quiet must be True or False"),
    ({"scheduler": 5}, "scheduler must be tcp://HOST:PORT"),
    ({"out": None}, "results file must be a file path"),
    ({"grid": {"axes": {}}}, "grid must be a Grid"),
])
def test_run_sweep_checks_its_arguments(tmp_path, kwargs, words):
    kwargs = {"grid": grid_from_dict(GRID), "out": tmp_path / "a.csv", "quiet": True, **kwargs}
    with pytest.raises(TaperarmError, match=words):
        run_sweep(**kwargs)
    assert not (tmp_path / "a.csv").exists()


@pytest.mark.parametrize("fields,words", [
    ({"model": "bogus"}, "model must be one of stepped, exact, got 'bogus'"),
    ({"axes": {"case": ["XX"]}}, "axes.case must be a list of FF"),
    ({"tres": -5.0}, "residual window tres must be > 0 s"),
])
def test_a_grid_built_in_python_is_checked_as_a_file(tmp_path, fields, words):
    # a model the file refuses made rows of status "unknown model" instead of an error
    base = {"system": "sy1", "model": "stepped", "thesis": False, "outputs": ("f1",), "tres": 5.0,
            "elements": (4, 4), "axes": {"case": ["FF"]}}
    with pytest.raises(TaperarmError, match=words):
        run_sweep(Grid(**{**base, **fields}), tmp_path / "a.csv", workers=1, quiet=True)
    assert not (tmp_path / "a.csv").exists()


def test_a_result_store_checks_its_arguments(tmp_path):
    grid = grid_from_dict(GRID)
    with pytest.raises(TaperarmError, match="results file must be a file path"):
        ResultStore(None, grid, SY1)
    with pytest.raises(TaperarmError, match="grid must be a Grid"):
        ResultStore(tmp_path / "a.csv", None, SY1)
    with pytest.raises(TaperarmError, match="system must be the grid's System"):
        ResultStore(tmp_path / "a.csv", grid, None)


# ----------------------------------------------------------------------------------------- reproduce

@pytest.mark.parametrize("config,words", [
    ("errata", "the settings must be a dict of tables"),
    ([1], "the settings must be a dict of tables"),
    ({}, "no section to compute"),
    ({"bogus": {}}, r"unknown table \[bogus\]"),
    ({"modal": {"systems": ["nope"]}}, r"\[modal\]: missing key"),
])
def test_a_reproduce_config_is_checked_as_a_settings_file(tmp_path, config, words):
    # each wrote a report of nothing (or of FAILED sections) marked complete
    with pytest.raises(TaperarmError, match=words):
        reproduce(tmp_path / "out", workers=1, quiet=True, config=config)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("kwargs,words", [
    ({"workers": -1}, "workers must be an integer >= 1, got -1"),
    ({"workers": 0}, "workers must be an integer >= 1, got 0"),
    ({"workers": "2"}, "workers must be an integer >= 1"),
    ({"workers": 10_000}, "--workers = 10000 exceeds the cap of 64"),
    ({"quiet": "no"}, "quiet must be True or False"),
    ({"optimal": 1}, "optimal must be True or False"),
])
def test_reproduce_checks_its_arguments(tmp_path, kwargs, words):
    with pytest.raises(TaperarmError, match=words):
        reproduce(tmp_path / "out", **{"quiet": True, "config": {"errata": {}}, **kwargs})
    assert not (tmp_path / "out").exists()


def test_reproduce_paths_are_paths():
    with pytest.raises(TaperarmError, match="output folder must be a file path"):
        reproduce(None, workers=1, quiet=True, config={"errata": {}})
    with pytest.raises(TaperarmError, match="settings file must be a file path"):
        load_config(5)


def test_a_record_of_exactly_the_cap_in_rows_is_read(monkeypatch, tmp_path):
    """The row cap counts the samples below the header line: exactly the cap is read, one more is refused."""
    monkeypatch.setenv("TAPERARM_MAX_RECORD_SAMPLES", "20")
    rows = [f"{i / 100:.2f},{math.sin(i / 3):.6f}" for i in range(21)]
    for count, ok in ((20, True), (21, False)):
        path = tmp_path / f"r{count}.csv"
        path.write_text("t,a\n" + "\n".join(rows[:count]) + "\n")
        if ok:
            assert read_record(path, "a").t.size == 20
        else:
            with pytest.raises(TaperarmError, match="rows of the record = 21 exceeds the cap of 20"):
                read_record(path, "a")
