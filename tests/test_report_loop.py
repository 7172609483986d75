"""The report's measured-data loop (taperarm.study.report.loop): synthetic records of a perturbed sy1, identified,
calibrated, and the FR profile at 1.5 s optimised on the calibrated model replayed on the perturbed arm."""
import pytest

from taperarm.study.reproduce import load_config
from taperarm.study.report.loop import compute


@pytest.fixture(scope="module")
def loop():
    return compute(load_config()["loop"])


def test_identified_modes_match_the_truth(loop, gate):
    """Beside the targets, gates at ~2x the measured worst (records FF, FS, FR): mode 1 relative f error 5.2e-6,
    zeta 5.3e-4; mode 2 zeta 1.34e-2 (its f error, 1.06e-3 on FF, is within 2x of its target: no gate).
    Measure: ``pytest tests/test_report_loop.py -rP | grep "gate "``."""
    seen = []
    for name, pose, f, f_true, zeta, zeta_true in loop["identified"]:
        assert abs(f / f_true - 1) < 0.002, (name, f, f_true)
        assert abs(zeta / zeta_true - 1) < 0.2, (name, zeta, zeta_true)
        mode = seen.count(name)  # a record's modes come lowest first
        seen.append(name)
        if mode == 0:
            gate(f"|f error| {name} mode 1", abs(f / f_true - 1), 1.1e-5)
        if mode < 2:
            gate(f"|zeta error| {name} mode {mode + 1}", abs(zeta / zeta_true - 1), (1.1e-3, 0.027)[mode])


def test_calibrated_masses_are_within_3_percent(loop, gate):
    """Gates beside the 3 %: ~2x the measured -0.27 % (m2) and +0.51 % (m3)."""
    fitted = {name: (calibrated, true) for name, _, calibrated, true in loop["parameters"]}
    for name, bound in (("m2", 0.006), ("m3", 0.01)):
        calibrated, true = fitted[name]
        assert abs(calibrated / true - 1) < 0.03, name
        gate(f"|{name} error|", abs(calibrated / true - 1), bound)


def test_the_calibrated_optimum_holds_on_the_real_arm(loop, gate):
    """Measured: 0.18 % of the best trapezoid on the real arm, against 8.1 % for the nominal model's optimum
    (calibrated / nominal: 2.3 %); gates at about twice those beside the 3 % and 20 % targets."""
    rows = {r[0]: r[2] for r in loop["replay"]}
    best_trapezoid = min(v for k, v in rows.items() if k.startswith("trapezoid") and v is not None)
    calibrated, nominal = rows["optimal on the calibrated model"], rows["optimal on the nominal model"]
    assert calibrated <= 0.03 * best_trapezoid
    assert calibrated < 0.2 * nominal
    gate("calibrated optimum / best trapezoid RMS on the real arm", calibrated / best_trapezoid, 0.004)
    gate("calibrated / nominal optimum RMS on the real arm", calibrated / nominal, 0.05)
