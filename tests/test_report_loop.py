"""The report's measured-data loop (taperarm.study.report.loop): synthetic records of a perturbed sy1, identified,
calibrated, and the FR profile at 1.5 s optimised on the calibrated model replayed on the perturbed arm."""
import pytest

from taperarm.study.reproduce import load_config
from taperarm.study.report.loop import compute


@pytest.fixture(scope="module")
def loop():
    return compute(load_config()["loop"])


def test_identified_modes_match_the_truth(loop):
    for name, pose, f, f_true, zeta, zeta_true in loop["identified"]:
        assert abs(f / f_true - 1) < 0.002, (name, f, f_true)
        assert abs(zeta / zeta_true - 1) < 0.2, (name, zeta, zeta_true)


def test_calibrated_masses_are_within_3_percent(loop):
    fitted = {name: (calibrated, true) for name, _, calibrated, true in loop["parameters"]}
    for name in ("m2", "m3"):
        calibrated, true = fitted[name]
        assert abs(calibrated / true - 1) < 0.03, name


def test_the_calibrated_optimum_holds_on_the_real_arm(loop):
    """Measured: 0.71 % of the best trapezoid on the real arm, against 14.7 % for the nominal model's optimum."""
    rows = {r[0]: r[2] for r in loop["replay"]}
    best_trapezoid = min(v for k, v in rows.items() if k.startswith("trapezoid") and v is not None)
    calibrated, nominal = rows["optimal on the calibrated model"], rows["optimal on the nominal model"]
    assert calibrated <= 0.03 * best_trapezoid
    assert calibrated < 0.2 * nominal
