"""The optimal profiles' acceptance (sy1, both models): the optimal profile against every baseline, verified with the
full model, and the minimum motion time of FR."""
import numpy as np
import pytest

import taperarm.optimal as optimal
from taperarm.modal.analysis import first_natural_frequency
from taperarm.transient.simulation import simulate_motion
from taperarm.model.arm import build_model
from taperarm.model.poses import CASE_NAMES, load_case

#: regression gates of RMS(optimal) / RMS(best baseline) beside the 10 % target, per (case, tm), both models: about
#: twice the measured ratio of the default optimum, robust to the move's amplitude (OcpSettings.robust_amplitude =
#: 0.03: in the linear model it leaves more than the nominal optimum, on a nonlinear arm less; docs/validation.md)
#: (exact / stepped, in %: FF 1.03 / 1.04 at 3 s, 1.87 / 1.87 at 1.5 s; FS 1.39 / 1.39, 0.217 / 0.217; FR 2.47 /
#: 2.47, 0.338 / 0.338; SR 2.87 / 2.88, 0.114 / 0.114 — the best baseline is poly7 in every case).  Measure:
#: ``pytest tests/test_optimal_acceptance.py -rP | grep "gate "``.
RATIO_GATES = {("FF", 3.0): 0.021, ("FF", 1.5): 0.037, ("FS", 3.0): 0.028, ("FS", 1.5): 0.0043,
               ("FR", 3.0): 0.049, ("FR", 1.5): 0.0068, ("SR", 3.0): 0.058, ("SR", 1.5): 0.0023}


@pytest.fixture(scope="module")
def arms():
    return {m: build_model("sy1", m) for m in ("exact", "stepped")}


def _case(name):
    c = load_case(name)
    return np.deg2rad(c.start_deg), np.deg2rad(c.move_deg)


@pytest.mark.parametrize("tm", [3.0, 1.5])
@pytest.mark.parametrize("case", CASE_NAMES)
@pytest.mark.parametrize("model", ["exact", "stepped"])
def test_optimal_profile_leaves_at_most_a_tenth_of_the_best_baselines_vibration(arms, gate, model, case, tm):
    """Default limits (the trapezoids' largest peaks): RMS(optimal) <= 10% of the best baseline — of all
    of them, including the 7th-order polynomial and the shapers, which exceed those limits — and the
    sampled optimal profile respects the limits."""
    start, move = _case(case)
    result = optimal.optimize_case(arms[model], start, move, tm)
    assert result.solution.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    best = result.best_baseline()
    opt = result.candidate("optimal")
    assert opt.rms_residual <= 0.1 * best.rms_residual, (opt.rms_residual, best.name, best.rms_residual)
    gate(f"optimal / {best.name} RMS, {model} {case} tm = {tm:g} s", opt.rms_residual / best.rms_residual,
         RATIO_GATES[case, tm])
    speed, accel = result.solution.motion.peaks(1e-4)
    assert np.all(speed <= np.asarray(result.limits.speed) * (1 + 1e-9)), (speed, result.limits.speed)
    assert np.all(accel <= np.asarray(result.limits.accel) * (1 + 1e-9)), (accel, result.limits.accel)
    assert {c.name for c in result.candidates} >= {"trapezoid_k1", "trapezoid_k4", "poly7", "zv", "zvd", "ei"}


def _frequencies_scaled(factor):
    from taperarm.model.system import load_system, with_frequencies_scaled

    return build_model(with_frequencies_scaled(load_system("sy1"), factor), "exact")


class TestStudies:
    """The minimum-time and robustness studies: a class of their own, so that ``--dist loadscope`` runs them on
    another worker than the sixteen acceptance cases above (each group takes about a minute)."""

    def test_minimum_time_of_fr_is_at_least_35_percent_shorter_than_3_s(self, arms):
        """Under the limits of the tm = 3 s trapezoids, the shortest tm whose verified RMS is at most the k = 2
        trapezoid's at 3 s (same model, exact)."""
        arm = arms["exact"]
        start, move = _case("FR")
        f1 = first_natural_frequency(arm, *(start + move))
        base = optimal.baseline_motions(arm, tuple(start), move, 3.0, f1)
        limits = optimal.default_limits(base)
        bound = simulate_motion(arm, base["trapezoid_k2"], tuple(start)).rms_residual
        # the bisection brackets the target itself (a profile must meet the bound by 2 s, 0.65 x 3 s = 1.95 s
        # with the resolution): five solves instead of eight (measured tm = 1.859 s at 0.02 s resolution)
        tm, result = optimal.minimum_time(arm, start, move, bound, limits, tm_high=2.0, tolerance=0.05)
        assert tm <= 0.65 * 3.0, tm
        assert result.candidate("optimal").rms_residual <= bound
        speed, accel = result.solution.motion.peaks(1e-4)
        assert np.all(speed <= np.asarray(limits.speed) * (1 + 1e-9)) and np.all(accel <= np.asarray(limits.accel) * (1 + 1e-9))

    def test_robust_profile_tolerates_a_ten_percent_frequency_error(self, arms, gate):
        """FR, tm = 3 s: the profile optimised for frequencies known to ±10% (OcpSettings.robust = 0.1), on full
        models with every frequency x 0.9 and x 1.1, leaves at most a tenth of the nominal optimum's worst RMS
        there (measured: worst 0.00462 against 0.231 m/s², 2.0 %), and stays within 10% of the best
        baseline on the nominal model (measured 1.11 %).  Gates at about twice those."""
        start, move = _case("FR")
        off = [_frequencies_scaled(f) for f in (0.9, 1.1)]
        worst = {}
        for delta in (0.0, 0.1):
            result = optimal.optimize_case(arms["exact"], start, move, 3.0, settings=optimal.OcpSettings(robust=delta),
                                           baselines=delta == 0.1)
            m = result.solution.motion
            worst[delta] = max(simulate_motion(a, m, tuple(start)).rms_residual for a in off)
            if delta == 0.1:
                nominal = result.candidate("optimal").rms_residual / result.best_baseline().rms_residual
                assert nominal <= 0.1
        assert worst[0.1] <= 0.1 * worst[0.0], worst
        gate("robust optimum / best baseline RMS, nominal model", nominal, 0.025)
        gate("robust / nominal optimum, worst RMS at f x 0.9, x 1.1", worst[0.1] / worst[0.0], 0.04)
