"""Trapezoidal profiles (Table 2.2, Eqs. 2.18-2.19), the deceleration-time rule and Eq. 2.17."""
import numpy as np
import pytest

from taperarm import TaperarmError
from taperarm.transient.kinematics import link1_point_acceleration, link2_point_acceleration
from taperarm.transient.motions import rigid_motion
from taperarm.transient.profiles import TrapezoidalProfile, deceleration_time_profile, explicit_profile, profile_state


def test_rule_times_and_area():
    p = deceleration_time_profile(3.0, 2.8706, 2)
    t1h = 0.5 / 2.8706
    assert p.tcon == pytest.approx(t1h) and p.tdec == pytest.approx(2 * t1h)
    assert p.tacc == pytest.approx(3.0 - 3 * t1h) and p.tm == pytest.approx(3.0)
    t = np.linspace(0, 3.5, 350001)
    th, w, al = profile_state(p, np.pi / 2, t)
    # the angle is the integral of the speed, the move is reached and held
    assert np.trapezoid(w, t) == pytest.approx(np.pi / 2, rel=1e-6)
    assert th[-1] == pytest.approx(np.pi / 2) and w[-1] == 0 and al[-1] == 0
    assert np.max(w) == pytest.approx(p.peak_speed(np.pi / 2), rel=1e-9)
    # continuity of angle and speed
    assert np.max(np.abs(np.diff(th))) < 1e-4 and np.max(np.abs(np.diff(w))) < 1e-4


def test_velti_boundaries():
    p = TrapezoidalProfile(1.0, 0.5, 0.5)
    w0 = p.peak_speed(1.0)
    _, w, al = profile_state(p, 1.0, np.array([1.0, 1.5, 2.0, 0.999999]))
    assert al[0] == 0 and w[0] == pytest.approx(w0)  # t = tacc: constant-speed phase (not t < tacc)
    assert al[1] == 0  # t = tm - tdec belongs to the constant phase (t <= td - tdecel)
    assert al[2] == 0 and w[2] == 0  # t = tm: at rest (t < td fails)
    assert al[3] == pytest.approx(w0 / 1.0)


def test_triangular_and_explicit():
    p = deceleration_time_profile(3.0, 3.0, 1, triangular=True)
    assert p.tcon == 0 and p.tacc == pytest.approx(3.0 - 1 / 6)
    q = explicit_profile(1.0, None, 0.5, tm=2.0)
    assert q.tcon == pytest.approx(0.5)


@pytest.mark.parametrize("args", [(3.0, 2.8, 20), (0.2, 2.8, 1)])
def test_infeasible_profile_names_the_value(args):
    with pytest.raises(TaperarmError, match=r"tacc = .* <= 0"):
        deceleration_time_profile(*args)


def test_eq_2_17_against_finite_differences():
    p = deceleration_time_profile(3.0, 3.0, 1)
    t = np.array([0.7, 2.95])
    h = 1e-5
    m = [rigid_motion(p, (0.2, 0.4), (1.5, 2.0), t + d) for d in (-h, 0.0, h)]
    l2, x = 0.4635, np.array([0.1, 0.3])
    pos1 = [np.stack([x * np.cos(mm.theta2[:, None]), x * np.sin(mm.theta2[:, None])]) for mm in m]
    acc1 = (pos1[0] - 2 * pos1[1] + pos1[2]) / h**2
    ax, ay = link1_point_acceleration(m[1], x)
    assert np.allclose(acc1, np.stack([ax, ay]), atol=1e-4)
    pos2 = [np.stack([l2 * np.cos(mm.theta2[:, None]) + x * np.cos(mm.link2_angle[:, None]),
                      l2 * np.sin(mm.theta2[:, None]) + x * np.sin(mm.link2_angle[:, None])]) for mm in m]
    acc2 = (pos2[0] - 2 * pos2[1] + pos2[2]) / h**2
    bx, by = link2_point_acceleration(m[1], l2, x)
    assert np.allclose(acc2, np.stack([bx, by]), atol=1e-4)
