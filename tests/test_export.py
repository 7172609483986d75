"""--export: a motion sampled at a controller's rate (CSV with units, ROS 2 JointTrajectory JSON); replayed
at 1 kHz through the sampled-motion machinery it leaves the residual vibration of the motion it came from."""
from __future__ import annotations

import json

import numpy as np
import pytest

from taperarm.cli import main
from taperarm.transient.export import CSV_COLUMNS, read_export_csv
from taperarm.model.arm import build_model
from taperarm.transient.motions import sampled_motion
from taperarm.transient.simulation import simulate_motion


def _replay_rms(path, system, model, tres=5.0) -> float:
    tr = read_export_csv(path)
    motion = sampled_motion(tr.t, tr.position - tr.position[:, :1], tr.velocity, name="export")
    arm = build_model(system, model=model)
    start = (float(tr.position[0, 0]), float(tr.position[1, 0]))
    return simulate_motion(arm, motion, start, tres).rms_residual


@pytest.fixture(scope="module")
def optimum(tmp_path_factory):
    d = tmp_path_factory.mktemp("export")
    argv = ["optimize", "--system", "sy1", "--model", "exact", "--case", "FR", "--tm", "3", "--intervals", "40"]
    assert main([*argv, "--export", str(d / "traj.csv"), "--json"]) == 0
    return d


def test_optimum_export_replays_its_rms_within_3_percent(optimum, capsys):
    tr = read_export_csv(optimum / "traj.csv")
    assert np.allclose(np.diff(tr.t), 1e-3) and tr.t[-1] == pytest.approx(3.0)
    assert np.all(tr.velocity[:, [0, -1]] == 0)
    assert main(["optimize", "--system", "sy1", "--model", "exact", "--case", "FR", "--tm", "3", "--intervals", "40",
                 "--export", str(optimum / "traj.json"), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    rms = next(c["rms_residual"] for c in s["candidates"] if c["name"] == "optimal")
    replay = _replay_rms(optimum / "traj.csv", "sy1", "exact")
    assert replay == pytest.approx(rms, rel=0.03)
    doc = json.loads((optimum / "traj.json").read_text())
    assert doc["joint_names"] == ["shoulder", "elbow"] and len(doc["points"]) == tr.t.size
    last = doc["points"][-1]
    assert last["time_from_start"] == {"sec": 3, "nanosec": 0}
    assert np.allclose(last["positions"], tr.position[:, -1]) and last["velocities"] == [0.0, 0.0]
    mid = doc["points"][1234]
    assert mid["time_from_start"] == {"sec": 1, "nanosec": 234_000_000}
    assert np.allclose(mid["accelerations"], tr.acceleration[:, 1234])


def test_trapezoid_export_from_simulate(tmp_path, capsys):
    path = tmp_path / "trap.csv"
    assert main(["simulate", "--case", "FS", "--k", "2", "--export", str(path), "--rate", "1000", "--json"]) == 0
    rms = json.loads(capsys.readouterr().out)["rms_residual"]
    assert path.read_text().splitlines()[0] == ",".join(CSV_COLUMNS)
    tr = read_export_csv(path)
    assert np.allclose(np.rad2deg(tr.position[:, -1] - tr.position[:, 0]), [45.0, 90.0])
    assert _replay_rms(path, "sy1", "stepped") == pytest.approx(rms, rel=0.03)
    # the jerk column is the step's change of acceleration: it sums back to the acceleration (from its start value)
    assert np.allclose(np.cumsum(tr.jerk[:, 1:] * np.diff(tr.t), axis=1), tr.acceleration[:, 1:] - tr.acceleration[:, :1], atol=1e-9)


@pytest.mark.parametrize("argv, words", [
    (["--export", "x.txt"], "must end in .csv or .json"),
    (["--export", "x.csv", "--rate", "0"], "--rate must be a finite number > 0"),
    (["--export", "x.csv", "--rate", "1e12"], "exceeds the cap"),
])
def test_bad_exports_are_refused_before_any_work(tmp_path, capsys, argv, words, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", *argv]) == 2
    out, err = capsys.readouterr()
    assert out == "" and words in err and err.count("\n") == 1
    assert not any(tmp_path.iterdir())


def test_the_last_point_is_never_a_rounding_error_after_the_previous():
    from taperarm.transient.export import TICK_SNAP, sample_trajectory
    from taperarm.transient.motions import trapezoid_motion
    from taperarm.transient.profiles import explicit_profile

    for tm in (1.0, 1.0000000004, 0.9999999996, 1.0004):
        motion = trapezoid_motion(explicit_profile(0.3, None, 0.3, tm=tm), (np.pi / 2, 0.0))
        t = sample_trajectory(motion, (0.0, 0.0), 1000.0).t
        # no step a rounding error long (the ROS points of 1.0000000004 s were 0 ns apart): a tm within
        # TICK_SNAP of a tick moves that tick, a later one (1.0004 s) gets its own point
        assert t[-1] == tm and np.diff(t).min() > TICK_SNAP / 1000.0, tm
        assert t.size == (1002 if tm == 1.0004 else 1001)


@pytest.mark.parametrize("start", [(np.nan, 0.0), (0.5,)])
def test_an_export_refuses_a_bad_start_pose(start):
    from taperarm.core.errors import TaperarmError
    from taperarm.transient.export import sample_trajectory
    from taperarm.transient.motions import trapezoid_motion
    from taperarm.transient.profiles import explicit_profile

    motion = trapezoid_motion(explicit_profile(0.3, 0.4, 0.3), (np.pi / 2, 0.0))
    with pytest.raises(TaperarmError, match="start pose must be 2 finite joint angles"):
        sample_trajectory(motion, start, 1000.0)
