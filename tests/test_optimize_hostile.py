"""taperarm optimize on hostile input: tiny moves, jerk limits, dropped baselines, coarse grids, refusals before
any solve, limits between the grid points, and --backend under --min-time.

The real solves are small (sy1 stepped, the CLI's default elements, tm <= 1.1 s, 40 Radau intervals: ~2 s each);
the plumbing tests replace the OCP with the stand-in of ``tests/test_optimize_cli.py``."""
import json

import numpy as np
import pytest

import taperarm.optimal as optimal
import taperarm.optimal.studies as studies
from taperarm.cli import main
from taperarm.core.errors import TaperarmError
from taperarm.model.arm import build_model
from taperarm.optimal.baselines import peak_jerk
from taperarm.optimal.problem import MIN_INTERVALS, OcpSettings, check_rest_to_rest, solve_ocp
from taperarm.transient import motions
from taperarm.transient.profiles import deceleration_time_profile

from test_optimize_cli import ELEMENTS, MODEL, SYSTEM, _stand_in

FAST = ["--tres", "0.5", "--intervals", "40"]


def _run(capsys, argv):
    code = main(["optimize", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def _refused(capsys, argv, words):
    code, out, err = _run(capsys, argv)
    assert code == 2 and out == "", (code, out, err)
    assert err.startswith("taperarm: ") and err.count("\n") == 1, err
    for w in words:
        assert w in err, (w, err)


def _no_solve(monkeypatch):
    """Make any OCP solve fail the test: a refusal must come before it."""
    def solve(*a, **k):
        raise AssertionError("the OCP was solved before the refusal")

    monkeypatch.setattr(optimal, "optimize_case", solve)
    monkeypatch.setattr(optimal, "minimum_time", solve)
    monkeypatch.setattr(studies, "solve_ocp", solve)


# ------------------------------------------------------------------------------------------------ 1. tiny moves
@pytest.mark.parametrize("phi", [1e-6, 1e-9])
def test_a_tiny_move_is_solved_and_reaches_its_target(capsys, tmp_path, phi):
    """IPOPT's absolute tolerances once met a 1e-6 deg move at zero jerk: a profile that did not move, exit 0.
    The NLP is scaled by the move's amplitude, so the optimum makes the move, as any other move's does."""
    prof = tmp_path / "tiny.csv"
    code, out, err = _run(capsys, ["--tm", "1", *FAST, "--move", f"{phi:g},0", "--save", str(prof), "--json"])
    assert code == 0 and err == "", err
    s = json.loads(out)
    c = {x["name"]: x for x in s["candidates"]}
    opt = c["optimal"]
    assert opt["within_limits"] is True
    assert opt["peak_speed"][0] > 0.5 * c["trapezoid_k1"]["peak_speed"][0]
    assert opt["peak_accel"][0] > 0 and opt["rms_residual"] > 0
    # well below every baseline, as for an ordinary move
    assert opt["rms_residual"] < 0.1 * min(x["rms_residual"] for n, x in c.items() if n != "optimal")
    last = [float(x) for x in prof.read_text().splitlines()[-1].split(",")]
    assert last[0] == 1.0 and last[1] == pytest.approx(phi, rel=1e-6) and last[2:] == [0.0, 0.0, 0.0]


def test_an_optimum_that_does_not_reach_the_target_is_refused():
    """The verification of the optimum: rest at the target to REST_TOLERANCE of the move."""
    nodes = np.linspace(0.0, 1.0, 5)
    zeros = np.zeros((2, 5))
    still = motions.piecewise_jerk_motion(nodes, zeros, zeros, zeros, np.zeros((2, 4)))
    with pytest.raises(TaperarmError, match=r"does not end at rest at the target: joint 2's rotation .*1e-06 deg"):
        check_rest_to_rest(still, np.deg2rad([1e-6, 0.0]), 1.0)
    # a profile that makes the move passes; one that stops short by 1e-5 of it is refused
    move = np.deg2rad([1e-6, 0.5e-6])
    check_rest_to_rest(motions.poly7_motion(1.0, move), move, 1.0)
    with pytest.raises(TaperarmError, match="joint 2's rotation"):
        check_rest_to_rest(motions.poly7_motion(1.0, move * (1 - 1e-5)), move, 1.0)


# ------------------------------------------------------------------------------------------------ 2. jerk limits
def test_peak_jerk_of_the_baselines():
    move = np.array([1.0, 2.0])
    trap = motions.trapezoid_motion(deceleration_time_profile(1.0, 3.0, 1), move)
    assert np.all(np.isinf(peak_jerk(trap)))  # the acceleration steps
    # s''' of the 7th-order polynomial peaks at tau = 1/2: 52.5 move / tm^3
    assert peak_jerk(motions.poly7_motion(2.0, move)) == pytest.approx(52.5 * move / 8, rel=1e-5)
    # a joint that does not move has no jerk, whatever the shape
    assert peak_jerk(motions.trapezoid_motion(deceleration_time_profile(1.0, 3.0, 1), [1.0, 0.0]))[1] == 0.0
    lim = optimal.Limits((10.0, 10.0), (100.0, 100.0), (30.0, 30.0))
    assert lim.admit([1, 1], [1, 1], [29, 29]) and not lim.admit([1, 1], [1, 1], [31, 1])
    assert not lim.admit([1, 1], [1, 1], [np.inf, 1]) and not lim.admit([1, 1], [1, 1])  # jerk unknown: not
    assert optimal.Limits((10.0, 10.0), (100.0, 100.0)).admit([1, 1], [1, 1])  # no jerk limit: as before


def test_within_limits_counts_the_jerk(monkeypatch, capsys):
    """A trapezoid's acceleration steps: with a jerk limit it is never within the limits; poly7's finite peak
    jerk (the stand-in's "optimal") is compared with it."""
    monkeypatch.setattr(optimal, "optimize_case", _stand_in([]))
    base = ["--system", SYSTEM, "--model", MODEL, "--elements", ELEMENTS, "--case", "FR", "--tm", "3",
            "--tres", "0.5", "--limits", "speed=1000,accel=10000,jerk=30000"]
    code, out, err = _run(capsys, base + ["--json"])
    assert code == 0 and err == ""
    c = {x["name"]: x for x in json.loads(out)["candidates"]}
    for name in ("trapezoid_k1", "trapezoid_k4", "zv", "zvd", "ei"):
        assert c[name]["within_limits"] is False and c[name]["peak_jerk"] == [None, None], name
    # poly7 over 3 s: 52.5 x 170 / 27 = 330.6 deg/s^3 on joint 3
    assert c["poly7"]["peak_jerk"] == pytest.approx([52.5 * 90 / 27, 52.5 * 170 / 27], rel=1e-5)
    assert c["poly7"]["within_limits"] is True and c["optimal"]["within_limits"] is True
    code, out, _ = _run(capsys, base)
    assert "peak jerk 2, 3 (deg/s^3)" in out
    assert [ln for ln in out.splitlines() if ln.startswith("trapezoid_k1")][0].count("inf") == 2


# ------------------------------------------------------------------------------------------------ 3. --backend
def test_minimum_time_verifies_on_the_backend_given(monkeypatch):
    seen = []

    def fake(arm, start, move, tm, limits, tres, settings, baselines=True, backend=None, stiffening=None):
        seen.append((backend, stiffening))
        raise TaperarmError("infeasible")

    monkeypatch.setattr(studies, "optimize_case", fake)
    arm = build_model(SYSTEM, MODEL, elements=(4, 8))
    lim = optimal.Limits((1.0, 1.0), (10.0, 10.0))
    with pytest.raises(TaperarmError, match="even at tm = 3 s"):
        optimal.minimum_time(arm, (0, 0), (1.0, 1.0), 0.3, lim, 3.0, backend="reference", stiffening=False)
    assert seen == [("reference", False)]


# ------------------------------------------------------------------------------------------------ 4. dropped
def test_a_dropped_baseline_is_reported(monkeypatch, capsys):
    monkeypatch.setattr(optimal, "optimize_case", _stand_in([]))
    base = ["--system", SYSTEM, "--model", MODEL, "--elements", ELEMENTS, "--case", "FR", "--tm", "0.5",
            "--tres", "0.5"]
    code, out, err = _run(capsys, base + ["--json"])
    s = json.loads(out)
    names = {c["name"] for c in s["candidates"]}
    assert code == 0 and set(s["dropped"]) == {"trapezoid_k4"} and "trapezoid_k4" not in names
    assert "tm - tcon - tdec" in s["dropped"]["trapezoid_k4"] and "k = 4" in s["dropped"]["trapezoid_k4"]
    assert err.count("\n") == 1 and err.startswith("taperarm: warning: baseline trapezoid_k4 dropped: "), err
    code, out, err = _run(capsys, base)
    assert code == 0 and "trapezoid_k4: dropped (infeasible" in out and "trapezoid_k4" in err
    # none dropped: an empty object, no warning
    code, out, err = _run(capsys, base[:-4] + ["--tm", "3", "--tres", "0.5", "--json"])
    assert json.loads(out)["dropped"] == {} and err == ""


def test_optimize_case_reports_its_dropped_baselines(monkeypatch):
    from taperarm.transient.motions import poly7_motion

    def fake_solve(arm, start, move, tm, limits, settings):
        return optimal.OcpSolution(poly7_motion(tm, move, name="optimal"), "Solve_Succeeded", 0.0, 0.0, 1.0, 0)

    monkeypatch.setattr(studies, "solve_ocp", fake_solve)
    arm = build_model(SYSTEM, MODEL, elements=(4, 8))
    res = optimal.optimize_case(arm, (0.0, 0.0), (1.0, 2.0), 0.5, tres=0.2)
    assert "trapezoid_k4" in res.dropped and "trapezoid_k4" not in {c.name for c in res.candidates}
    assert res.as_dict()["dropped"] == res.dropped


def test_baselines_dropped_at_the_minimum_time_are_reported(monkeypatch, capsys):
    fake_case = _stand_in([])

    def fake_min_time(arm, start, move, rms_bound, limits, tm_high, tm_low=None, tolerance=0.02, tres=5.0,
                      settings=optimal.OcpSettings(), backend=None, stiffening=None):
        return 0.5, fake_case(arm, start, move, 0.5, limits, tres, settings, baselines=False)

    monkeypatch.setattr(optimal, "minimum_time", fake_min_time)
    code, out, err = _run(capsys, ["--system", SYSTEM, "--model", MODEL, "--elements", ELEMENTS, "--case", "FR",
                                   "--tres", "0.5", "--min-time", "--rms", "1", "--json"])
    assert code == 0 and set(json.loads(out)["dropped"]) == {"trapezoid_k4"} and "trapezoid_k4" in err


# ------------------------------------------------------------------------------------------------ 5. coarse grids
@pytest.mark.parametrize("n", [4, 8, 16])
def test_too_few_intervals_are_refused_before_solving(monkeypatch, capsys, n):
    _no_solve(monkeypatch)
    _refused(capsys, ["--tm", "1", "--tres", "0.5", "--intervals", str(n)],
             ["--intervals", f"at least {MIN_INTERVALS}", f"got {n}"])


def test_casadi_warnings_stay_off_stderr(capsys):
    """An overconstrained grid (the API does not refuse it): the failure is the one exception, no CasADi line."""
    arm = build_model(SYSTEM, MODEL, elements=(4, 8))
    lim = optimal.Limits((2.0, 4.0), (20.0, 40.0))
    with pytest.raises(TaperarmError, match="IPOPT failed"):
        solve_ocp(arm, (0.0, 0.0), (1.0, 2.0), 1.0, lim, OcpSettings(intervals=4))
    assert capsys.readouterr().err == ""


def test_the_smallest_grid_solves():
    arm = build_model(SYSTEM, MODEL, elements=(4, 8))
    lim = optimal.Limits((2.0, 4.0), (20.0, 40.0))
    sol = solve_ocp(arm, (0.0, 0.0), (1.0, 2.0), 1.5, lim, OcpSettings(intervals=MIN_INTERVALS))
    assert sol.motion.final_rotation == pytest.approx([1.0, 2.0], rel=1e-9)


# ------------------------------------------------------------------------------------------------ 6. refusals
@pytest.mark.parametrize("argv, words", [
    # the verification's converged scheme would exceed LOAD_STEP_DOFS: refused before both solves
    (["--tm", "100", *FAST], ["LOAD_STEP_DOFS", "tm = 100 s"]),
    # a rest-to-rest move of 90 deg under a jerk of 1e-9 deg/s^3 needs (32 x 90 / 1e-9)^(1/3) s
    (["--tm", "1", *FAST, "--limits", "jerk=1e-9"], ["joint 2", "jerk 1e-09 deg/s^3", "1.423e+04 s"]),
    (["--tm", "1e-9", *FAST], ["no feasible trapezoid", "tm = 1e-09 s"]),
    (["--tm", "1e-9", *FAST, "--limits", "speed=100,accel=100"], ["tm = 1e-09 s"]),
    (["--tm", "100", *FAST, "--min-time", "--rms", "0.3"], ["LOAD_STEP_DOFS"]),
])
def test_refused_before_solving(monkeypatch, capsys, argv, words):
    _no_solve(monkeypatch)
    _refused(capsys, argv, words)


@pytest.mark.parametrize("name,limits", [("FF", "speed=100,accel=10"), ("FF", "speed=60,accel=600,jerk=0:1000"),
                                         ("FR", "speed=60:0,accel=600"), ("FR", "speed=60,accel=600,jerk=1e-3")])
def test_the_rigid_motion_refusal_is_the_librarys(monkeypatch, capsys, name, limits):
    """The command line refuses a move its limits cannot make in --tm with the library's one check
    (optimal.check_feasible, which solve_ocp, optimize_case and minimum_time make too): the same line."""
    from taperarm.commands.optimize import parse_limits
    from taperarm.model.poses import make_case

    _no_solve(monkeypatch)
    case = make_case(name, None, None)
    rad = {k: tuple(np.deg2rad(v)) for k, v in parse_limits(limits).items()}
    with pytest.raises(TaperarmError) as exc:
        optimal.check_feasible(optimal.Limits(rad["speed"], rad["accel"], rad.get("jerk")), case.move, 3.0)
    code, out, err = _run(capsys, ["--case", name, "--tm", "3", *FAST, "--limits", limits])
    assert code == 2 and out == "" and err == f"taperarm: {exc.value}\n", err


def test_a_zero_jerk_limit_on_a_moving_joint_is_named():
    with pytest.raises(TaperarmError, match="joint 2 must move 90 deg but its jerk limit is 0"):
        optimal.check_feasible(optimal.Limits((1.0, 1.0), (10.0, 10.0), (0.0, 5.0)), (np.pi / 2, 0.0), 3.0)


def test_rigid_min_time_with_a_jerk_limit():
    # the jerk alone: 32 move / T^3 = jerk
    assert optimal.rigid_min_time(2.0, 1e9, 1e9, 4.0) == pytest.approx((32 * 2.0 / 4.0) ** (1 / 3), rel=1e-9)
    # a jerk limit that never binds leaves the bang-coast-bang time
    assert optimal.rigid_min_time(4.0, 1.0, 1.0, 1e12) == pytest.approx(5.0, rel=1e-9)
    # never slower without a jerk limit, never faster with one
    for args in ((1.0, 2.0, 1.0), (4.0, 1.0, 1.0), (0.3, 0.5, 3.0)):
        assert optimal.rigid_min_time(*args, 2.0) >= optimal.rigid_min_time(*args)


# ------------------------------------------------------------------------------------------------ 7. between points
def test_a_limit_exceeded_between_grid_points_is_flagged(capsys):
    """The speed limit holds at the nodes and collocation points (0.1 % inside); between them the verified
    speed may peak slightly higher (docs/guide/optimize.md, "Limits").  The output says so rather than calling
    the profile within the limits: measured 111.478 deg/s against 111.45 on this coarse grid."""
    limits = "speed=111.45:210.52,accel=968.76:1829.88"
    code, out, err = _run(capsys, ["--case", "FR", "--tm", "1.1", *FAST, "--json", "--limits", limits])
    assert code == 0 and err == ""
    opt = json.loads(out)["candidates"][0]
    assert opt["name"] == "optimal"
    over = max(p / v for p, v in zip(opt["peak_speed"], (111.45, 210.52)))
    assert 1 < over < 1.001 and opt["within_limits"] is False  # a small excess, flagged
    assert max(a / v for a, v in zip(opt["peak_accel"], (968.76, 1829.88))) <= 1  # linear: bounded everywhere


def test_a_first_mode_damped_beyond_the_ei_fit_drops_the_ei_baseline():
    """zeta1 above the EI shaper's curve fit (0.3): the EI baseline is dropped with the reason, the other
    shapers and the trapezoids stay."""
    from taperarm.model.system import load_system
    from taperarm.model.system_edit import with_parameters
    from taperarm.optimal.baselines import baseline_motions, mode1_damping_ratio

    f1 = 2.0
    alpha = 0.4 * 2 * (2 * np.pi * f1)  # zeta1 = alpha / (2 omega1) = 0.4 (beta adds a little)
    arm = build_model(with_parameters(load_system(SYSTEM), {"rayleigh_alpha": alpha}), MODEL, elements=(4, 8))
    assert mode1_damping_ratio(arm, f1) > 0.3
    dropped = {}
    out = baseline_motions(arm, (0.0, 0.0), np.array([1.0, 2.0]), 3.0, f1, dropped)
    assert set(dropped) == {"ei"} and "0.3" in dropped["ei"]
    assert {"zv", "zvd", "trapezoid_k1", "poly7"} <= set(out) and "ei" not in out
