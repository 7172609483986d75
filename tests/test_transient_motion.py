"""simulate_motion (any joint motion), saved profiles and their replay (taperarm simulate --profile)."""
import json

import numpy as np
import pytest

import taperarm.transient.simulation as transient
from taperarm.cli import main
from taperarm.core.errors import TaperarmError
from taperarm.modal.analysis import first_natural_frequency
from taperarm.model.arm import build_model
from taperarm.model.poses import load_case
from taperarm.thesis.published import modal_f1
from taperarm.transient.motion_file import COLUMNS, read_profile, save_motion, write_profile
from taperarm.transient.motions import poly7_motion, trapezoid_motion
from taperarm.transient.simulation import simulate, simulate_motion


@pytest.fixture(scope="module")
def arm():
    return build_model("sy1", model="stepped")


def test_simulate_is_simulate_motion_of_its_trapezoid(arm):
    r = simulate("sy1", arm=arm, case="FR", k=2, tres=1.0)
    q = simulate_motion(arm, trapezoid_motion(r.profile, r.case.move), r.case.start, 1.0, f1=r.f1_target_hz,
                        case=r.case, profile=r.profile)
    assert np.array_equal(q.signal, r.signal) and q.rms_residual == r.rms_residual
    assert q.peak_speeds == r.peak_speeds and r.tm == r.profile.tm
    w0 = r.profile.peak_speed(r.case.move[1])
    assert r.peak_accels[1] == pytest.approx(w0 / min(r.profile.tacc, r.profile.tdec), rel=1e-15)


def test_non_trapezoidal_motion(arm, tmp_path):
    """A 7th-order polynomial move: no profile, peaks from the samples, fast path = dense reference."""
    tm, move = 0.6, np.deg2rad([40.0, -60.0])
    m = poly7_motion(tm, move)
    r = simulate_motion(arm, m, (0.0, 0.0), tres=0.3)
    assert r.profile is None and r.tm == tm and r.case.name == "poly7"
    assert r.case.move_deg == pytest.approx((40.0, -60.0), abs=1e-12)
    # s' = 140 tau^3 (1 - tau)^3 peaks at tau = 1/2 (a sample): 35/16 Phi/tm
    assert r.peak_speeds == pytest.approx(tuple(35 / 16 * move / tm), rel=1e-12)
    # s'' peaks at tau* = (1 - 1/sqrt 5)/2 with 84 sqrt(5)/25 Phi/tm^2; the nearest sample is within
    # dtau = dt/(2 tm), so relatively off by at most |s''''(tau*)| dtau^2 / (2 s''(tau*)) = 1.1e-4
    acc = 84 * np.sqrt(5) / 25 * np.abs(move) / tm**2
    assert np.all(np.array(r.peak_accels) <= acc * (1 + 1e-12))
    assert r.peak_accels == pytest.approx(tuple(acc), rel=1.1e-4)
    assert r.f1_target_hz == first_natural_frequency(arm, *np.deg2rad([40.0, -60.0]))
    s = r.summary()
    assert s["tm"] == tm and "tacc" not in s and s["motion"] == "poly7"
    ref = simulate_motion(arm, m, (0.0, 0.0), tres=0.3, backend="reference")
    assert abs(r.rms_residual - ref.rms_residual) <= 1e-8 * ref.rms_residual  # the oracle's round-off
    from taperarm.plots.figures import plot_signal

    plot_signal(r, tmp_path / "p.png")
    assert (tmp_path / "p.png").stat().st_size > 1000
    nm = simulate_motion(arm, m, (0.0, 0.0), tres=0.3, scheme="newmark")
    th = simulate_motion(arm, m, (0.0, 0.0), tres=0.3, thesis=True)  # the listings' loads, from rest
    assert th.window == (nm.window[0] - 1, nm.window[1] - 1) and abs(th.rms_residual / nm.rms_residual - 1) > 1e-6


def test_target_f1_is_cached_per_model_and_pose(arm, monkeypatch):
    case = load_case("FS")
    f = transient.target_f1(arm, case)
    assert f == first_natural_frequency(arm, *case.target)  # the cache changes no digit
    import taperarm.modal.analysis

    monkeypatch.setattr(taperarm.modal.analysis, "first_natural_frequency", lambda *a: pytest.fail("not cached"))
    assert transient.target_f1(arm, case) == f
    assert transient.target_f1(arm, case, thesis=True) == modal_f1("sy1")["M1"]["S"]  # the listing's typed value (A1, pose S)


# ------------------------------------------------------------------------------------------------ files
def test_profile_round_trip(tmp_path):
    """The file round trip is exact; the motion's angle is the integral of its linear speed, which these
    samples are consistent with (theta2: 7 deg/s peak over 0.25 s gives 0.875 deg)."""
    t = np.array([0.0, 0.1, 0.25])
    omega = np.array([[0.0, 7.0, 0.0], [0.0, np.pi, 0.0]])
    pose = np.array([[10.0, 10.35, 10.875], [-20.0, -20.0 + 0.05 * np.pi, -20.0 + 0.125 * np.pi]])
    write_profile(tmp_path / "p.csv", t, pose, omega)
    assert (tmp_path / "p.csv").read_text().splitlines()[0] == ",".join(COLUMNS)
    p = read_profile(tmp_path / "p.csv")
    assert np.array_equal(p.t, t) and np.array_equal(p.pose_deg, pose) and np.array_equal(p.omega_deg, omega)
    assert p.start == (np.deg2rad(10.0), np.deg2rad(-20.0)) and p.motion.tm == 0.25
    phi, w, _ = p.motion.sample(t)
    assert np.allclose(phi, np.deg2rad(pose - pose[:, :1]), rtol=0, atol=1e-15)
    assert np.allclose(w, np.deg2rad(omega), rtol=0, atol=1e-15)


def test_replay_of_a_saved_trapezoid_matches_it(arm, tmp_path):
    """Saved at dt/8 and replayed, the trapezoid FF k = 1 gives the same RMS to 1e-5 relative.

    A saved profile's speed is linear between its samples, so each kink of the trapezoid's speed (tacc,
    tacc + tcon) is rounded off over one sample interval: the motion changes by O((dt/8)^2) there, and the
    residual with it (measured: 1.1e-6 relative at dt/8 and 1.8e-7 at dt/32 for FF k = 1, 7e-6 for SR k = 2).
    Between the kinks the replayed speeds and accelerations are the trapezoid's; the angle after a kink is off by
    the area cut from the corner (4e-8 rad)."""
    # what is tested is the replay of a saved motion, the same with or without the geometric stiffening
    r = simulate("sy1", arm=arm, case="FF", k=1, stiffening=False)
    path = tmp_path / "ff.csv"
    save_motion(path, r.joint_motion, r.case.start, arm.system.dt / 8)
    saved = read_profile(path)
    q = simulate_motion(arm, saved.motion, saved.start, stiffening=False)
    t = np.linspace(0.0, r.tm, 997)
    far = np.min(np.abs(t[:, None] - np.array([r.profile.tacc, r.profile.tacc + r.profile.tcon])[None, :]),
                 axis=1) > arm.system.dt / 8
    (pa, wa, aa), (pb, wb, ab) = saved.motion.sample(t), r.joint_motion.sample(t)
    for a, b in ((wa, wb), (aa, ab)):
        assert np.max(np.abs(a - b)[:, far]) <= 1e-12 * np.max(np.abs(b))
    assert np.max(np.abs(pa - pb)) <= 1e-7
    assert q.f1_target_hz == pytest.approx(r.f1_target_hz, rel=1e-8)  # at the replay's own final pose
    assert abs(q.rms_residual - r.rms_residual) <= 1e-5 * r.rms_residual
    # and from the command line
    assert main(["simulate", "--profile", str(path), "--json"]) == 0


def test_cli_profile_json(tmp_path, capsys, arm):
    # the CLI's replay of a saved profile (the geometric stiffening off: it does not change what is tested)
    r = simulate("sy1", arm=arm, case="SR", k=2, tres=0.5, stiffening=False)
    path = tmp_path / "sr.csv"
    save_motion(path, r.joint_motion, r.case.start, arm.system.dt / 8)
    capsys.readouterr()
    assert main(["simulate", "--profile", str(path), "--tres", "0.5", "--no-stiffening", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    saved = read_profile(path)
    q = simulate_motion(arm, saved.motion, saved.start, 0.5, stiffening=False)
    assert out["rms_residual"] == q.rms_residual and out["start_deg"] == [45.0, 90.0]
    assert out["move_deg"] == pytest.approx([45.0, 80.0], abs=1e-12) and out["tm"] == 3.0
    assert out["f1_target_hz"] == r.f1_target_hz and "tacc" not in out
    assert out["peak_speed_2"] == pytest.approx(r.peak_speeds[0], rel=1e-12)
    assert main(["simulate", "--profile", str(path), "--tres", "0.5", "--no-stiffening"]) == 0
    assert "profile sr.csv" in capsys.readouterr().out


GOOD = "t,theta2,theta3,omega2,omega3\n0,0,0,0,0\n0.5,10,5,40,20\n1,20,10,0,0\n"


@pytest.mark.parametrize("text, message", [
    ("", "empty profile"),
    ("t,theta2,theta3,omega2\n0,0,0,0\n1,1,1,0\n", "missing column(s) omega3"),
    ("t,theta2,theta3,omega2,omega3,t\n0,0,0,0,0,0\n1,1,1,0,0,1\n", "duplicate column(s) t"),
    (GOOD.replace("0.5,", "1.5,"), "t must increase strictly: line 4"),
    (GOOD.replace("0.5,10", "0.5,nan"), "line 3, column theta2: nan is not a finite number"),
    (GOOD.replace("0.5,10", "0.5,ten"), "line 3, column theta2: not a number: 'ten'"),
    (GOOD.replace("0.5,10,5,40,20", "0.5,10,5,40"), "line 3 has 4 values, the header 5"),
    (GOOD.replace("0.5,10,5,40,20", "0.5,10,5,0,0"), "profile speeds do not integrate to its poses: at t = 1 s omega2"),
    (GOOD.replace("0,0,0,0,0", "0.1,0,0,0,0"), "the first row must be t = 0 s"),
    (GOOD.replace("1,20,10,0,0", "1,20,10,0,2"), "must end at rest, but omega3 = 2 deg/s"),
    ("t,theta2,theta3,omega2,omega3\n0,0,0,0,0\n", "at least two rows"),
])
def test_bad_profiles(tmp_path, capsys, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(TaperarmError, match=None) as exc:
        read_profile(path)
    assert message in str(exc.value) and "\n" not in str(exc.value)
    assert main(["simulate", "--profile", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


def test_profile_cli_errors(tmp_path, capsys):
    assert main(["simulate", "--profile", str(tmp_path / "none.csv")]) == 2
    assert "cannot read profile" in capsys.readouterr().err
    (tmp_path / "ok.csv").write_text(GOOD)
    assert main(["simulate", "--profile", str(tmp_path / "ok.csv"), "--case", "FF", "--tm", "2"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot be combined with --case, --tm" in err


def test_simulate_motion_bad_input(arm):
    m = poly7_motion(1.0, (0.1, 0.2))
    with pytest.raises(TaperarmError, match="start pose must be two finite angles"):
        simulate_motion(arm, m, (0.0, np.nan))
    with pytest.raises(TaperarmError, match="tres must be > 0"):
        simulate_motion(arm, m, (0.0, 0.0), tres=0.0)
    with pytest.raises(TaperarmError, match="unknown backend"):
        simulate_motion(arm, m, (0.0, 0.0), backend="gpu")
