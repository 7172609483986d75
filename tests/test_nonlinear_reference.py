"""taperarm against the independent geometrically nonlinear Exudyn reference (validation/exudyn_arm.py).

Cheap settings of the reference (a few seconds in all); the tolerances come from the measured convergence of
the reference and the measured differences on the converged settings (validation/README.md).
"""
import numpy as np
import pytest

pytest.importorskip("exudyn")

from taperarm import build_model, load_system  # noqa: E402
from taperarm.modal import natural_modes  # noqa: E402
from taperarm.transient import simulate  # noqa: E402
from validation import exudyn_arm as ea  # noqa: E402

COARSE = dict(elements=(16, 20), dt=1.25e-3)  #: reference setting of the transient tests


@pytest.fixture(scope="module")
def sy1():
    return load_system("sy1")


@pytest.mark.parametrize("pose", [(0.0, 0.0), (45.0, 90.0), (90.0, 170.0)], ids=["F", "S", "R"])
def test_frequencies_at_rest(sy1, pose):
    """f1..f3 of the linearised reference against taperarm's exact model.  Measured (README): with 32 + 40
    elements within 3.4e-6 / 2.6e-4 / 4.9e-4 (f1 / f2 / f3; the linear beam elements converge O(h^2)), the
    extrapolation from 32 + 40 and 64 + 80 within 2.7e-5 of taperarm for all three (what remains is the rotary
    inertia rho I the Euler-Bernoulli model leaves out)."""
    rad = np.deg2rad(pose)
    ta = natural_modes(build_model(sy1, model="exact"), *rad, n_modes=3).frequencies_hz
    a = ea.frequencies(ea.build(sy1, (32, 40), rad), 3)
    b = ea.frequencies(ea.build(sy1, (64, 80), rad), 3)
    assert np.all(np.abs(a / ta - 1) < [2e-5, 5e-4, 1e-3]), a / ta - 1
    assert np.all(np.abs((b + (b - a) / 3) / ta - 1) < 1e-4), (b + (b - a) / 3) / ta - 1


def test_ff_k1_cell(sy1):
    """Table 5.10, FF k = 1 (RMS 7.23 m/s²): converged reference 7.22390, taperarm 7.22804 (-0.057 %); the
    coarse reference setting is within 3e-5 of its converged value (README), so 1e-3 relative is a bound with
    margin that still fails for an error in the joints, masses, damping or sensor (each moves it by > 1 %)."""
    r = simulate("sy1", model="exact", case="FF", k=1)
    e = ea.simulate(sy1, r.case.start, r.case.move, tm=3.0, k=1, tres=5.0, f1=r.f1_target_hz, **COARSE)
    assert e.t[0] == pytest.approx(3.0) and e.t[-1] == pytest.approx(8.0) and e.t.size == r.window[1] - r.window[0] + 1
    assert abs(e.rms / r.rms_residual - 1) < 1e-3, (e.rms, r.rms_residual)


def test_amplitude_scaling_slope(sy1):
    """taperarm's formulation without the stiffening (``stiffening=False``, the thesis formulation) is linear in the elastic deformation about the rigid motion: it lacks the
    geometric (centrifugal) stiffening, which is second order in the joint speeds, i.e. in the size a of the
    move at a fixed tm.  So its relative difference to the nonlinear reference must fall as a^2 — measured: the
    log-log slope is 2.0 here and on the converged reference (README); a slope near 1 would mean a first-order
    (kinematic) disagreement such as a wrong sensor projection or a missing Coriolis term.
    FF k = 2 (a cell with a large difference, 2.6 %) with the move x 1, 1/2, 1/4: with r(a) = E(a)/T(a), the
    discretisation error of the coarse reference is the same at every a to first order and cancels in the
    differences: log2((r(1) - r(1/2)) / (r(1/2) - r(1/4))) is the slope (measured 1.97 on this setting)."""
    f1 = simulate("sy1", model="exact", case="FF", k=2, stiffening=False).f1_target_hz
    ratios = []
    for a in (1.0, 0.5, 0.25):
        t = simulate("sy1", model="exact", case="FF", k=2, move=(90.0 * a, 0.0), stiffening=False)
        e = ea.simulate(sy1, t.case.start, t.case.move, tm=3.0, k=2, tres=5.0, f1=f1, **COARSE)
        ratios.append(e.rms / t.rms_residual)
    d1, d2 = ratios[0] - ratios[1], ratios[1] - ratios[2]
    slope = np.log2(d1 / d2)
    assert 1.8 < slope < 2.2, (ratios, slope)


def test_replay_of_a_joint_motion(sy1):
    """simulate_joint_motion (any taperarm JointMotion, sampled with its breakpoints) replays a trapezoid
    exactly: measured 9e-9 relative against the closed-form trapezoid on FS k = 1."""
    r = simulate("sy1", model="exact", case="FS", k=1)
    kw = dict(elements=(8, 10), dt=2.5e-3)
    a = ea.simulate(sy1, r.case.start, r.case.move, tm=3.0, k=1, f1=r.f1_target_hz, **kw)
    b = ea.simulate_joint_motion(sy1, r.joint_motion, r.case.start, **kw)
    assert b.rms == pytest.approx(a.rms, rel=1e-6)


def test_table_5_10_with_stiffening_against_the_stored_reference(gate):
    """taperarm with the geometric stiffening (fast path) against the Exudyn cells of validation/results.json
    (``python -m validation.compare table``): k = 1, 3 within 0.5 %, k = 2, 4 within 5 % (the targets).  Measured
    (``python -m validation.compare stiffened``): 0.034 % and 1.04 % (FS k = 2); without the stiffening 1.19 %
    (FR k = 3) and 6.0 % (FF k = 4)."""
    from pathlib import Path

    from validation.compare import stiffened_table

    rows = stiffened_table(str(Path(__file__).resolve().parents[1] / "validation" / "results.json"))
    assert len(rows) == 16
    odd = max(abs(r["rel_diff_stiffened"]) for r in rows if r["k"] in (1, 3))
    even = max(abs(r["rel_diff_stiffened"]) for r in rows if r["k"] in (2, 4))
    assert odd <= 0.005 and even <= 0.05, rows
    gate("stiffened Table 5.10 vs Exudyn, k = 1, 3", odd, 0.0007)
    gate("stiffened Table 5.10 vs Exudyn, k = 2, 4", even, 0.021)


def test_the_default_fr_1p5_optimum_holds_on_the_nonlinear_arm(sy1, gate):
    """The hardest of the four profiles of docs/validation.md: FR at tm = 1.5 s, optimised by the default model
    (stiffened, robust to the move's amplitude), replayed in the reference at its default setting (32 + 40, 0.625
    ms: converged to about 2 % on this case, README).  Targets: at most 1 % of the best within-limit trapezoid there
    and at most 3 times what taperarm predicts.  Measured (``python -m validation.compare profiles``): 0.15 % and
    1.36x (the nominal optimum, ``--robust-amplitude 0``: 0.20 % and 4.09x)."""
    import taperarm.optimal as optimal
    from taperarm.model.poses import load_case

    case = load_case("FR")
    res = optimal.optimize_case(build_model(sy1, model="exact"), case.start, case.move, 1.5, baselines=False)
    predicted = res.candidate("optimal").rms_residual
    replay = ea.simulate_joint_motion(sy1, res.solution.motion, case.start, tres=5.0).rms
    best = ea.simulate(sy1, case.start, case.move, tm=1.5, k=4, tres=5.0).rms  # k4: the best trapezoid there
    assert replay <= 0.01 * best and replay <= 3.0 * predicted, (replay, predicted, best)
    gate("FR 1.5 s default optimum in the reference / best trapezoid there", replay / best, 0.003)
    gate("FR 1.5 s default optimum in the reference / taperarm's prediction", replay / predicted, 2.7)
