"""taperarm compare: a measured record against the simulated move."""
import json

import pytest

from taperarm.cli import main
from taperarm.measured.synthetic import synthetic_record


@pytest.fixture(scope="module")
def records(tmp_path_factory):
    folder = tmp_path_factory.mktemp("records")
    out = {}
    for name, perturbation in (("nominal", {}), ("perturbed", None)):
        rec = synthetic_record("sy1", case="FS", k=2, tres=4.0, perturbation=perturbation)
        rec.write_csv(folder / f"{name}.csv")
        out[name] = (folder / f"{name}.csv", rec)
    return out


def _compare(capsys, *argv):
    capsys.readouterr()
    assert main(["compare", *map(str, argv), "--case", "FS", "--k", "2", "--tres", "4", "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_a_record_of_the_model_itself_differs_by_its_noise(records, capsys):
    """The record of the unperturbed arm (40 dB noise, bias, 12 bits) against the same model: the RMS agree to
    1 % and their difference is the record's noise (+-20 %: quantisation adds a little)."""
    path, rec = records["nominal"]
    out = _compare(capsys, path)
    assert out["window_s"] == [3.0, 7.0] and out["samples"] == 4001
    assert abs(out["rms_measured"] / out["rms_simulated"] - 1) < 0.01
    assert abs(out["rms_difference"] / rec.noise_rms - 1) < 0.2
    assert abs(out["bias"] - rec.bias) < 0.02


def test_a_perturbed_arm_shows(records, capsys, tmp_path):
    """The perturbed arm (masses, joint stiffness and damping changed) leaves a difference far above the noise,
    and the plot is written."""
    path, rec = records["perturbed"]
    out = _compare(capsys, path, "--plot", tmp_path / "c.png")
    assert out["rms_difference"] > 20 * rec.noise_rms and out["rms_measured"] < 0.8 * out["rms_simulated"]
    assert (tmp_path / "c.png").stat().st_size > 10000


@pytest.mark.parametrize("extra, message", [
    (["--offset", "6"], "before the stop at 9 s"),
    (["--offset", "nan"], "--offset must be a finite time"),
    (["--profile", "p.csv", "--k", "2"], "--profile gives the move; it cannot be combined with --case, --k"),
])
def test_bad_comparisons(records, capsys, extra, message):
    path, _ = records["nominal"]
    capsys.readouterr()
    assert main(["compare", str(path), "--case", "FS", *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err
