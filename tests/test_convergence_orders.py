"""Convergence orders fitted as log-log slopes: what each discretisation promises, measured.

* the converged time scheme: fourth order in dt after the Richardson extrapolation (the trapezoidal rule's
  error is even in dt on grids that land on every switching instant);
* the trapezoidal rule itself (Newmark gamma = 0) on a smooth move: second order;
* the stepped model's f1 in the element size: second order (a uniform element per step of a linear taper);
* the residual RMS of a move in the element size: second order for the stepped model, and the exact model's
  converged at the system file's mesh;
* the OCP's transcription (:mod:`taperarm.optimal.shooting`: Radau IIA collocation of degree 3 on the reduced
  model): order 2d - 1 = 5 in the interval length, for the elastic state at tm.
"""
import casadi as ca
import numpy as np
import pytest

import taperarm.model.reduced as reduced
import taperarm.optimal.shooting as shooting
from taperarm.model.arm import build_model
from taperarm.modal.analysis import first_natural_frequency
from taperarm.transient.motions import poly7_motion
from taperarm.model.poses import load_case
from taperarm.transient.simulation import simulate_motion


def _slope(h, errors) -> float:
    return float(np.polyfit(np.log(h), np.log(errors), 1)[0])


@pytest.fixture(scope="module")
def arm():
    return build_model("sy1", "stepped")


def test_converged_scheme_is_fourth_order(arm):
    """A poly7 FR move in 1.5 s (one piece: dt = tm/N halves every step exactly) at N = 75, 150, 300 against
    N = 1200 (measured slope 3.98).  (On a trapezoid each phase gets ceil(T/dt) steps, so successive runs do not
    halve every step and the sequence of errors is not clean.)"""
    case = load_case("FR")
    motion = poly7_motion(1.5, case.move)
    ref = simulate_motion(arm, motion, case.start, tres=2.0, dt=1.5 / 1200).rms_residual
    counts = [75, 150, 300]
    rms = [simulate_motion(arm, motion, case.start, tres=2.0, dt=1.5 / n).rms_residual for n in counts]
    slope = _slope([1.0 / n for n in counts], [abs(r - ref) for r in rms])
    assert 3.5 < slope < 4.5, slope


def test_trapezoidal_rule_is_second_order_on_a_smooth_move(arm):
    """The thesis's fixed-step scheme with gamma = 0 on the same smooth move (no kinks: the fixed grid costs no
    order) at dt = 5, 2.5, 1.25 ms against dt = 0.156 ms of the same scheme (measured slope 2.0)."""
    case = load_case("FR")
    motion = poly7_motion(1.5, case.move)

    def rms(dt):
        return simulate_motion(arm, motion, case.start, tres=2.0, scheme="newmark", gamma=0.0, dt=dt).rms_residual

    ref = rms(0.00015625)
    steps = [0.005, 0.0025, 0.00125]
    slope = _slope(steps, [abs(rms(dt) - ref) for dt in steps])
    assert 1.7 < slope < 2.3, slope


def test_stepped_f1_is_second_order_in_the_element_size():
    """f1 at pose F with (n, 2n) elements, n = 2, 4, 8, against the exact model at 100 + 200 (the continuum
    value to 1e-7)."""
    ref = first_natural_frequency(build_model("sy1", "exact", elements=(100, 200)), 0.0, 0.0)
    counts = [2, 4, 8]
    f1 = [first_natural_frequency(build_model("sy1", "stepped", elements=(n, 2 * n)), 0.0, 0.0) for n in counts]
    slope = _slope([1.0 / n for n in counts], [abs(f - ref) for f in f1])
    assert 1.7 < slope < 2.3, slope


def test_residual_rms_converges_in_the_element_size():
    """FF k = 4 (tm = 3 s, the default scheme and stiffening), the Table 5.10 cell that moves most with the mesh:
    the stepped model at (n, 2n) elements, n = 10, 20, 40, against the exact model at 80 + 160 is second order
    (measured slope 1.98); the exact model at the system file's 20 + 40 is within 1e-4 of its 80 + 160 value
    (measured 1.6e-6)."""
    from taperarm.transient.simulation import simulate

    def rms(model, n):
        return simulate("sy1", arm=build_model("sy1", model, elements=(n, 2 * n)), case="FF", k=4).rms_residual

    ref = rms("exact", 80)
    counts = [10, 20, 40]
    slope = _slope([1.0 / n for n in counts], [abs(rms("stepped", n) - ref) for n in counts])
    assert 1.8 < slope < 2.2, slope
    assert abs(rms("exact", 20) / ref - 1) < 1e-4


def test_radau_transcription_is_fifth_order_in_the_elastic_state():
    """The reduced model (sy1 exact, 3-pose basis of FR) driven by the rest-to-rest FR move of constant jerks
    (+, -, -, + on the quarters of tm = 3 s, 20 control intervals), integrated by the OCP's degree-3 Radau
    collocation on N = 160, 320, 640 intervals against N = 2560: the relative error of (eta, eta') at tm
    (measured slope 5.11, errors 1.1e-3, 3.1e-5, 9.2e-7; ~0.5 s).  (The OCP's default N = 80 leaves 4.3 % here,
    a factor 39 above N = 160: the order is already clean there.)"""
    arm = build_model("sy1", "exact")
    move, tm, controls = np.deg2rad([90.0, 170.0]), 3.0, 20
    red = reduced.reduce(arm, 0.0, move[1], 3, stiffening=False)  # the transcription's order (measured so)
    jerks = np.outer(move, np.repeat([1.0, -1.0, -1.0, 1.0], controls // 4)) * 32 / tm**3

    def end_state(n):
        eta, rate = shooting.elastic_end_state(red, shooting.Grid(tm, n, n // controls, 3), 0.0, ca.DM(jerks))
        return np.concatenate([np.asarray(eta).ravel(), np.asarray(rate).ravel()])

    ref = end_state(2560)
    counts = [160, 320, 640]
    errors = [np.linalg.norm(end_state(n) - ref) / np.linalg.norm(ref) for n in counts]
    slope = _slope([1.0 / n for n in counts], errors)
    assert 4.5 < slope < 5.5, (slope, errors)
