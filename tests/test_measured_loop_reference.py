"""Identification and calibration on records of an arm taperarm has not seen: the Exudyn reference
(validation/exudyn_arm.py) of sy1 with a hidden perturbation (validation/measured_loop.py).  The full loop with
the replay of the optimal profile: ``PYTHONPATH=runtime:. python -m validation.measured_loop``."""
import pytest

pytest.importorskip("exudyn")

from validation import measured_loop as ml  # noqa: E402

#: a coarser reference than the script's (its f1 moves by ~3e-5 against the script's mesh: tests/test_nonlinear_reference)
ELEMENTS = (16, 20)


@pytest.fixture(scope="module")
def rows():
    return ml.identified_against_truth(ml.real_arm(), elements=ELEMENTS)


def test_identified_f1_and_zeta1_of_the_unseen_arm(rows, gate):
    for r in rows:
        assert abs(r["f1_error"]) <= 0.003, r      # the target: f1 within 0.3 %
        assert abs(r["zeta1_error"]) <= 0.25, r    # zeta1 within 25 %
    # measured (python -m validation.measured_loop --no-replay): |f1 error| <= 4.0e-5, |zeta1 error| <= 0.1 %
    gate("unseen arm: worst f1 error", max(abs(r["f1_error"]) for r in rows), 1e-4)
    gate("unseen arm: worst zeta1 error", max(abs(r["zeta1_error"]) for r in rows), 0.01)


@pytest.fixture(scope="module")
def calibration(rows):
    return ml.calibrated(rows)


def test_calibration_from_the_unseen_arms_records(calibration, gate):
    cal = calibration
    true = ml.real_arm()
    errors = {"m2": cal.fitted["m2"] / true.elbow.mass - 1, "m3": cal.fitted["m3"] / true.tip.mass - 1,
              "rayleigh_beta": cal.fitted["rayleigh_beta"] / true.rayleigh_beta - 1}
    assert abs(errors["m2"]) <= 0.03 and abs(errors["m3"]) <= 0.03 and abs(errors["rayleigh_beta"]) <= 0.2, errors
    # measured: m2 -8e-4, m3 +9e-5, beta +4e-5 (the joint stiffnesses, also perturbed, are not fitted)
    gate("unseen arm: worst mass error", max(abs(errors["m2"]), abs(errors["m3"])), 0.004)


def test_the_calibrated_stiffened_optimum_holds_on_the_unseen_arm(calibration, gate):
    """FR at tm = 1.5 s optimised on the calibrated model with the geometric stiffening, replayed on the real arm:
    at most 3 % of the best trapezoid there (the target)."""
    rows = ml.replay(ml.real_arm(), calibration.system, stiffening=True, models=("calibrated",), elements=ELEMENTS)
    ratio = rows[0]["of_best_trapezoid"]
    assert ratio <= 0.03, rows
    # measured here (16 + 20 elements): 0.30 %; with the script's 32 + 40 (measured_loop, stiffened): 0.23 %
    gate("unseen arm: calibrated stiffened optimum / best trapezoid", ratio, 0.006)
