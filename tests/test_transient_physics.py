"""Physics checks of the transient analysis."""
import dataclasses

import numpy as np
import pytest

from taperarm.model.arm import build_model
from taperarm.modal.analysis import first_natural_frequency
from taperarm.model.system import load_system
from taperarm.transient.simulation import simulate


def test_free_vibration_conserves_energy_without_damping():
    s = dataclasses.replace(load_system("sy1"), rayleigh_alpha=0.0, rayleigh_beta=0.0, newmark_gamma=0.0)
    arm = build_model(s, "stepped")
    r = simulate(s, "stepped", "FS", 1, tres=5.0, arm=arm, full_history=True)
    th2, th3 = r.case.target
    M, K, _ = arm.matrices(th2, th3)
    first = r.window[0]
    u, v = r.history.u[first:], r.history.v[first:]
    energy = 0.5 * np.einsum("ti,ij,tj->t", v, M, v) + 0.5 * np.einsum("ti,ij,tj->t", u, K, u)
    assert energy[0] > 0
    assert np.abs(energy - energy[0]).max() <= 1e-6 * energy[0]


@pytest.fixture(scope="module")
def ff_k1():
    return simulate("sy1", "stepped", "FF", 1)


def test_halving_dt_changes_rms_within_the_error_estimate(ff_k1):
    r = simulate("sy1", "stepped", "FF", 1, dt=0.00125, arm=ff_k1.model)
    assert abs(r.rms_residual - ff_k1.rms_residual) <= ff_k1.time_error_estimate
    assert ff_k1.time_error_estimate < 1e-5 * ff_k1.rms_residual


def test_doubling_elements_changes_rms_below_1_percent(ff_k1):
    r = simulate("sy1", "stepped", "FF", 1, elements=(40, 80))
    assert abs(r.rms_residual - ff_k1.rms_residual) < 0.01 * ff_k1.rms_residual


def test_stiff_limit_has_no_residual_vibration():
    """A smooth move (poly7: acceleration continuous, zero at both ends) of an arm 100 times stiffer in
    frequency leaves a residual at least ten thousand times smaller (quasi-static following; measured: 6e-6 of
    the flexible arm's 0.0213 m/s^2).  (A trapezoid is no stiff-limit check: its acceleration jump at
    tm excites a free decay whose amplitude is the jump itself, whatever the stiffness.)"""
    from taperarm.transient.motions import poly7_motion
    from taperarm.model.poses import load_case
    from taperarm.transient.simulation import simulate_motion

    base = load_system("sy1")
    stiff = dataclasses.replace(base, E=base.E * 1e4, kmot2=base.kmot2 * 1e4, kmot3=base.kmot3 * 1e4)
    case = load_case("FF")
    flexible, rigid = (simulate_motion(build_model(s, "stepped"), poly7_motion(3.0, case.move), case.start)
                       for s in (base, stiff))
    assert rigid.rms_residual < 1e-4 * flexible.rms_residual


@pytest.mark.parametrize("case", ["FF", "FR"])
def test_free_vibration_at_target_f1(case):
    r = simulate("sy1", "exact", case, 1, tres=20.0)
    first = r.window[0]
    y = r.signal[first:] * np.hanning(r.signal.size - first)
    dt = 1.0 / r.sample_rate
    nfft = 1 << 20
    spec = np.abs(np.fft.rfft(y, nfft))
    freqs = np.fft.rfftfreq(nfft, dt)
    peak = freqs[np.argmax(spec)]
    f1 = first_natural_frequency(r.model, *r.case.target)
    assert abs(peak - f1) < 0.01 * f1
