"""CLI: taperarm optimize.

Most tests exercise the plumbing (argument checks, unit conversion, JSON, plot, save, --min-time) with the OCP
replaced by a stand-in whose "optimal" profile is the 7th-order polynomial, simulated with the real full model;
one test runs a real (small) OCP solve end to end and replays the saved profile with ``taperarm simulate``."""
import json
import subprocess
import sys
import time

import numpy as np
import pytest

import taperarm.optimal as optimal
from taperarm.cli import main
from taperarm.commands.optimize import parse_limits
from taperarm.core.errors import TaperarmError
from taperarm.model.arm import build_model
from taperarm.modal.analysis import first_natural_frequency
from taperarm.model.poses import load_case
from taperarm.transient.simulation import simulate_motion


# ------------------------------------------------------------------------------------------------ parsing
def test_parse_limits_values_and_per_joint():
    assert parse_limits("speed=60,accel=600") == {"speed": (60.0, 60.0), "accel": (600.0, 600.0)}
    assert parse_limits(" speed = 60:120 , accel=500:900, jerk=1e4") == {
        "speed": (60.0, 120.0), "accel": (500.0, 900.0), "jerk": (1e4, 1e4)}
    assert parse_limits("accel=0:300") == {"accel": (0.0, 300.0)}


@pytest.mark.parametrize("text, words", [
    ("", "speed=V"), ("speed=1,", "speed=V"), ("speed", "key=value"), ("speed=abc", "not a number"),
    ("speed=-1", ">= 0"), ("accel=5:-2", ">= 0"), ("speed=inf", "finite"), ("speed=nan", "finite"),
    ("speed=1:2:3", "two"), ("torque=3", "unknown key"), ("speed=1,speed=2", "twice"),
])
def test_parse_limits_errors(text, words):
    with pytest.raises(TaperarmError, match=words):
        parse_limits(text)


# ------------------------------------------------------------------------------------------------ bad input
def _one_line_error(capsys, argv, words):
    assert main(["optimize", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("taperarm: ") and err.count("\n") == 1, err
    for w in words:
        assert w in err, (w, err)


@pytest.mark.parametrize("argv, words", [
    (["--thesis"], ["--thesis", "not support"]),
    (["--stiffening", "--thesis"], ["--stiffening", "--thesis"]),
    (["--case", "XX"], ["unknown case", "XX"]),
    (["--limits", "speed=2,accel"], ["key=value"]),
    (["--limits", "speed=-2,accel=20"], ["speed", "-2"]),
    (["--tm", "0"], ["--tm", "> 0"]),
    (["--tm", "-1.5"], ["--tm", "-1.5"]),
    (["--tres", "0"], ["--tres"]),
    (["--min-time"], ["--min-time needs --rms"]),
    (["--rms", "0.3"], ["--min-time"]),
    (["--min-time", "--rms", "-0.3"], ["--rms", "> 0"]),
    (["--intervals", "10"], ["multiple of 4"]),
    (["--robust", "0.7"], ["--robust", "0.7"]),
    (["--robust", "-0.1"], ["--robust", "-0.1"]),
    (["--robust", "nan"], ["--robust", "nan"]),
    (["--robust-amplitude", "0.5"], ["--robust-amplitude", "0.5"]),
    (["--robust-amplitude", "-0.01"], ["--robust-amplitude", "-0.01"]),
    (["--robust-amplitude", "inf"], ["--robust-amplitude", "inf"]),
    (["--plot", "out.txt"], [".png"]),
    (["--move", "90,x"], ["move"]),
    # a rigid arm needs 2*sqrt(90/10) = 6 s for joint 2's 90 deg at 10 deg/s^2: refused before any solve
    (["--case", "FF", "--limits", "speed=100,accel=10"], ["joint 2", "90 deg", "tm = 3 s", "6 s"]),
    (["--case", "FR", "--limits", "speed=60:0,accel=600"], ["joint 3", "is 0"]),
])
def test_bad_input_is_one_line_exit_2(capsys, argv, words):
    _one_line_error(capsys, argv, words)


def test_bad_input_no_traceback_subprocess():
    bad = subprocess.run([sys.executable, "-m", "taperarm.cli", "optimize", "--case", "FR", "--limits", "speed=x"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.count("\n") == 1 and "Traceback" not in bad.stderr and "speed" in bad.stderr


def test_solver_failures_are_one_line(monkeypatch, capsys):
    def infeasible(*a, **k):
        raise TaperarmError("IPOPT failed: Infeasible_Problem_Detected")

    monkeypatch.setattr(optimal, "optimize_case", infeasible)
    _one_line_error(capsys, ["--case", "FF", "--limits", "speed=60,accel=600"], ["IPOPT failed", "Infeasible"])

    def crash(*a, **k):
        raise RuntimeError("Error in Function::call for 'min_energy' [IpoptInterface] at .../nlpsol.cpp:1\n"
                           "ipopt: NaN in the Hessian")

    monkeypatch.setattr(optimal, "optimize_case", crash)
    _one_line_error(capsys, ["--case", "FF", "--limits", "speed=60,accel=600"],
                    ["optimal-control solve failed", "NaN in the Hessian"])


# ------------------------------------------------------------------------------------------------ plumbing
SYSTEM, MODEL, ELEMENTS = "sy1", "stepped", "4,8"  # a coarse model: the plumbing tests simulate ~10 moves each


def _arm():
    return build_model(SYSTEM, MODEL, elements=(4, 8))


def _stand_in(calls):
    """optimize_case with the OCP replaced by the 7th-order polynomial (named "optimal"); baselines real."""
    def fake(arm, start, move, tm=3.0, limits=None, tres=5.0, settings=optimal.OcpSettings(), baselines=True,
             backend="fast", stiffening=None):
        calls.append({"start": start, "move": move, "tm": tm, "limits": limits, "tres": tres, "settings": settings})
        from taperarm.transient.motions import poly7_motion

        m = poly7_motion(tm, move, name="optimal")
        sol = optimal.OcpSolution(m, "Solve_Succeeded", 1.25, 0.0, 1.0, 7)
        res = optimal.CaseResult(tm, limits, sol)
        res.candidates.append(optimal.Candidate("optimal", simulate_motion(arm, m, start, tres, backend=backend,
                                                                             stiffening=stiffening)))
        if baselines:
            f1 = first_natural_frequency(arm, start[0] + move[0], start[1] + move[1])
            for name, bm in optimal.baseline_motions(arm, start, move, tm, f1).items():
                res.candidates.append(optimal.Candidate(name, simulate_motion(arm, bm, start, tres, backend=backend,
                                                                                 stiffening=stiffening)))
        return res

    return fake


def test_limits_converted_to_rad_and_json_in_degrees(monkeypatch, capsys, tmp_path):
    calls = []
    monkeypatch.setattr(optimal, "optimize_case", _stand_in(calls))
    png = tmp_path / "opt.png"
    assert main(["optimize", "--system", SYSTEM, "--model", MODEL, "--elements", ELEMENTS, "--case", "FR",
                 "--tm", "2.5", "--tres", "2", "--intervals", "20", "--limits", "speed=60:120,accel=600,jerk=9000",
                 "--robust", "0.1", "--json", "--plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    (call,) = calls
    lim = call["limits"]
    assert lim.speed == pytest.approx(np.deg2rad([60, 120]), rel=1e-15)
    assert lim.accel == pytest.approx(np.deg2rad([600, 600]), rel=1e-15)
    assert lim.jerk == pytest.approx(np.deg2rad([9000, 9000]), rel=1e-15)
    assert call["tm"] == 2.5 and call["tres"] == 2.0 and call["settings"].intervals == 20
    assert call["settings"].robust == 0.1 and out["robust"] == 0.1
    # --robust-amplitude not given: the solver's default, named in the help and in the JSON
    default = optimal.OcpSettings().robust_amplitude
    assert call["settings"].robust_amplitude == default and out["robust_amplitude"] == default
    with pytest.raises(SystemExit):
        main(["optimize", "--help"])
    assert f"OcpSettings.robust_amplitude, {default:g};" in " ".join(capsys.readouterr().out.split())
    case = load_case("FR")
    assert call["start"] == pytest.approx(case.start) and call["move"] == pytest.approx(case.move)
    assert out["limits"]["speed"] == pytest.approx([60, 120]) and out["limits"]["accel"] == pytest.approx([600, 600])
    assert out["limits"]["jerk"] == pytest.approx([9000, 9000]) and out["limits"]["default"] == []
    assert out["tm"] == 2.5 and out["solver_status"] == "Solve_Succeeded" and out["solve_time_s"] == 1.25
    assert "min_time" not in out
    names = [c["name"] for c in out["candidates"]]
    assert names[0] == "optimal" and {"trapezoid_k1", "poly7", "zv"} <= set(names)
    # peaks in degrees: the poly7 "optimal" peaks at 35/16 move/tm (speed) and 7.51319 move/tm^2 (accel)
    opt = out["candidates"][0]
    assert opt["peak_speed"] == pytest.approx([2.1875 * 90 / 2.5, 2.1875 * 170 / 2.5], rel=1e-3)
    assert opt["peak_accel"] == pytest.approx([7.51319 * 90 / 2.5**2, 7.51319 * 170 / 2.5**2], rel=1e-3)
    # within_limits is a real comparison: poly7 at 2.5 s needs 148.75 deg/s on joint 3 > 120
    assert opt["within_limits"] is False
    assert png.stat().st_size > 5000 and png.read_bytes()[:4] == b"\x89PNG"
    assert not list(tmp_path.glob(".*"))  # no temporary file left by the atomic write


def test_default_limits_printed_in_degrees(monkeypatch, capsys):
    calls = []
    monkeypatch.setattr(optimal, "optimize_case", _stand_in(calls))
    assert main(["optimize", "--system", SYSTEM, "--model", MODEL, "--elements", ELEMENTS, "--case", "FR",
                 "--tres", "1", "--limits", "speed=80"]) == 0
    text = capsys.readouterr().out
    arm, case = _arm(), load_case("FR")
    f1 = first_natural_frequency(arm, *case.target)
    default = optimal.default_limits(optimal.baseline_motions(arm, case.start, case.move, 3.0, f1))
    lim = calls[0]["limits"]
    assert lim.speed == pytest.approx(np.deg2rad([80, 80])) and lim.accel == pytest.approx(default.accel, rel=1e-12)
    assert lim.jerk is None
    a2, a3 = np.rad2deg(default.accel)
    assert f"limits: speed 80, 80 deg/s; accel {a2:.4g}, {a3:.4g} deg/s^2; jerk none (accel: default" in text
    assert "optimal" in text and "trapezoid_k1" in text and "exceeds limits" in text


def test_save_replays_and_min_time_plumbing(monkeypatch, capsys, tmp_path):
    """--min-time hands the bound, --tm (upper end) and the limits to optimal.minimum_time, reports the result and
    adds the baselines at the minimum time; --save writes the returned optimal profile."""
    calls, seen = [], {}
    fake_case = _stand_in(calls)

    def fake_min_time(arm, start, move, rms_bound, limits, tm_high, tm_low=None, tolerance=0.02, tres=5.0,
                      settings=optimal.OcpSettings(), backend=None, stiffening=None):
        seen.update(rms_bound=rms_bound, tm_high=tm_high, limits=limits, tres=tres, backend=backend,
                    stiffening=stiffening)
        return 2.125, fake_case(arm, start, move, 2.125, limits, tres, settings, baselines=False)

    monkeypatch.setattr(optimal, "minimum_time", fake_min_time)
    prof = tmp_path / "p.csv"
    assert main(["optimize", "--system", SYSTEM, "--model", MODEL, "--elements", ELEMENTS, "--case", "FF",
                 "--tres", "1", "--min-time", "--rms", "0.3", "--tm", "2.75", "--save", str(prof), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert seen["rms_bound"] == 0.3 and seen["tm_high"] == 2.75 and seen["tres"] == 1.0
    assert seen["backend"] == "fast" and seen["stiffening"] is True  # the verification's, as without --min-time
    assert out["min_time"] == {"rms_bound": 0.3, "tm": 2.125, "tolerance_s": 0.02} and out["tm"] == 2.125
    # the default limits are the trapezoid peaks at the upper end --tm
    arm, case = _arm(), load_case("FF")
    f1 = first_natural_frequency(arm, *case.target)
    default = optimal.default_limits(optimal.baseline_motions(arm, case.start, case.move, 2.75, f1))
    assert seen["limits"].speed == pytest.approx(default.speed, rel=1e-12)
    assert out["limits"]["default"] == ["speed", "accel"]
    names = [c["name"] for c in out["candidates"]]
    assert names[0] == "optimal" and "trapezoid_k1" in names and len(names) > 2
    # the baselines are simulated at the minimum time: trapezoid k=1's peak speed w0 = 2 phi/(tm + tcon) (tcon = T1h)
    # is higher at 2.125 s than at 2.75 s, where it set the default speed limit
    k1 = next(c for c in out["candidates"] if c["name"] == "trapezoid_k1")
    assert k1["peak_speed"][0] > np.rad2deg(default.speed[0])
    # the saved profile: header, absolute pose in degrees, t at dt/8, replayable
    lines = prof.read_text().splitlines()
    assert lines[0] == "t,theta2,theta3,omega2,omega3"
    t = np.array([float(r.split(",")[0]) for r in lines[1:]])
    assert t[-1] == 2.125 and np.diff(t)[:-1] == pytest.approx(arm.system.dt / 8, rel=1e-9)
    last = [float(x) for x in lines[-1].split(",")]
    assert last[1:3] == pytest.approx(case.target_deg, abs=1e-9) and last[3:] == [0.0, 0.0]
    assert main(["simulate", "--profile", str(prof), "--system", SYSTEM, "--model", MODEL, "--elements", ELEMENTS,
                 "--tres", "1", "--json"]) == 0
    replay = json.loads(capsys.readouterr().out)
    # poly7 saved at dt/8 (speed linear between samples, O(h^2)): measured 5.2e-6 relative; saved at dt it is
    # 3.3e-4, so 5e-5 both leaves a 10x margin and fails if --save samples at dt instead of dt/8
    assert replay["rms_residual"] == pytest.approx(out["candidates"][0]["rms_residual"], rel=5e-5)


# ------------------------------------------------------------------------------------------------ one real solve
#: |replayed - optimize's optimal RMS| allowed (m/s^2).  The saved profile's speed is linear between samples at
#: dt/8 and its acceleration a central difference: exact for the optimiser's piecewise-linear acceleration except
#: at the jerk jumps, so the replay error is first order in the sample step and absolute (set by the motion, not
#: by how small the residual is).  Measured (sy1 exact, tm = 3 s, 40 intervals) at dt/8: 2.9e-7 (FF), 6.4e-6
#: (FR); saved at dt: 1.5e-6 and 5.1e-5.  3e-5 passes FR at dt/8 with a 4.7x margin and fails FR saved at dt.
REPLAY_ABS = 3e-5


def test_real_solve_json_save_replay(capsys, tmp_path, gate):
    """One small OCP (sy1 exact FR, tm = 3 s, 40 Radau intervals; ~3 s): JSON, plot, save, replay."""
    prof, png = tmp_path / "opt.csv", tmp_path / "opt.png"
    argv = ["--system", "sy1", "--model", "exact", "--case", "FR", "--tm", "3", "--intervals", "40"]
    t0 = time.perf_counter()
    assert main(["optimize", *argv, "--json", "--save", str(prof), "--plot", str(png)]) == 0
    wall = time.perf_counter() - t0
    out = json.loads(capsys.readouterr().out)
    c = {x["name"]: x for x in out["candidates"]}
    assert out["solver_status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    assert 0 < out["solve_time_s"] < wall  # in seconds, and the solve is only part of the command
    assert out["limits"]["default"] == ["speed", "accel"] and out["limits"]["jerk"] is None
    # the default limits: every trapezoid has the same peak speed 2 phi/(tm + T1h); k = 1 the largest accel
    assert out["limits"]["speed"] == pytest.approx(c["trapezoid_k1"]["peak_speed"], rel=1e-12)
    assert out["limits"]["accel"] == pytest.approx(c["trapezoid_k1"]["peak_accel"], rel=1e-3)
    assert c["optimal"]["within_limits"] is True and c["trapezoid_k4"]["within_limits"] is True
    assert c["optimal"]["rms_residual"] < 0.1 * c["trapezoid_k1"]["rms_residual"]
    assert png.stat().st_size > 5000
    assert main(["simulate", "--profile", str(prof), "--system", "sy1", "--model", "exact", "--json"]) == 0
    replay = json.loads(capsys.readouterr().out)
    assert replay["tm"] == out["tm"]
    # the end conditions are linear equality constraints of the OCP, met to IPOPT's tolerance
    assert replay["start_deg"] == pytest.approx([0, 0], abs=1e-9)
    assert replay["move_deg"] == pytest.approx([90, 170], abs=1e-9)
    assert replay["rms_residual"] == pytest.approx(c["optimal"]["rms_residual"], abs=REPLAY_ABS)
    # beside the 10 % above: measured 0.24 % (0.01365 / 5.674 m/s^2)
    ratio = c["optimal"]["rms_residual"] / c["trapezoid_k1"]["rms_residual"]
    gate("optimal / trapezoid_k1 RMS, FR 3 s, 40 intervals", ratio, 0.005)


def test_stiffening_reaches_the_ocp_and_the_verification(monkeypatch, capsys):
    """The default: OcpSettings(stiffening=True) and a verification with the stiffened full model (on the fast
    backend, the default); --no-stiffening: neither; --stiffening (the opt-in flag of earlier releases, kept as
    an alias) is the default (the stand-in simulates on the fast backend either way, only what the command
    hands over is checked here)."""
    seen = []

    def fake(arm, start, move, tm=3.0, limits=None, tres=5.0, settings=optimal.OcpSettings(), baselines=True,
             **verify):
        seen.append((settings, verify))
        from taperarm.transient.motions import poly7_motion

        m = poly7_motion(tm, move, name="optimal")
        res = optimal.CaseResult(tm, limits, optimal.OcpSolution(m, "Solve_Succeeded", 1.0, 0.0, 1.0, 3))
        res.candidates.append(optimal.Candidate("optimal", simulate_motion(arm, m, start, tres, stiffening=False)))
        return res

    monkeypatch.setattr(optimal, "optimize_case", fake)
    argv = ["optimize", "--system", SYSTEM, "--model", MODEL, "--elements", ELEMENTS, "--case", "FF", "--tres", "1",
            "--limits", "speed=60,accel=600"]
    assert main(argv + ["--json"]) == 0
    assert json.loads(capsys.readouterr().out)["stiffening"] is True
    assert main(argv + ["--stiffening"]) == 0
    assert "no-stiffening" not in capsys.readouterr().out
    assert main(argv + ["--no-stiffening", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["stiffening"] is False
    assert main(argv + ["--no-stiffening"]) == 0
    assert "--no-stiffening: no geometric stiffening in the OCP's reduced model nor in the verification" in \
        capsys.readouterr().out
    (s1, v1), (s2, v2), (s3, v3), (s4, v4) = seen
    assert s1.stiffening and s2.stiffening and not s3.stiffening and not s4.stiffening
    assert v1 == v2 == {"backend": "fast", "stiffening": True}
    assert v3 == v4 == {"backend": "fast", "stiffening": False}


def test_verification_options_follow_the_ocp():
    from taperarm.optimal.studies import verification_options

    stiff, plain = optimal.OcpSettings(), optimal.OcpSettings(stiffening=False)
    assert stiff.stiffening  # the default
    assert verification_options(stiff) == {"backend": "fast", "stiffening": True}
    assert verification_options(plain) == {"backend": "fast", "stiffening": False}
    # the unstiffened OCP's profile judged by the stiffened full model, and the other way round
    assert verification_options(plain, stiffening=True) == {"backend": "fast", "stiffening": True}
    assert verification_options(stiff, backend="reference") == {"backend": "reference", "stiffening": True}
    assert verification_options(stiff, stiffening=False) == {"backend": "fast", "stiffening": False}
    assert verification_options(plain, backend="reference") == {"backend": "reference", "stiffening": False}
