"""CLI: modal, map, converge; plots; bad input is one line and exit 2; the modal benchmark keys."""
import json
import re
from pathlib import Path

import numpy as np
import pytest

from taperarm.cli import main
from taperarm.thesis.published import modal_f1


def _run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_modal_json(capsys):
    code, out, _ = _run(capsys, "modal", "--system", "sy1", "--model", "stepped", "--pose", "45,90", "--json")
    assert code == 0
    data = json.loads(out)
    assert set(data) == {"system", "model", "thesis", "pose_deg", "elements", "frequencies_hz"}
    assert data["system"] == "sy1" and data["model"] == "stepped" and data["thesis"] is False
    assert data["pose_deg"] == [45.0, 90.0] and data["elements"] == [20, 40]
    assert len(data["frequencies_hz"]) == 5 and abs(data["frequencies_hz"][0] - modal_f1("sy1")["M1"]["S"]) <= 5e-5


def test_modal_thesis_elements_modes(capsys):
    code, out, _ = _run(capsys, "modal", "--model", "exact", "--thesis", "--pose", "R", "--modes", "2",
                        "--elements", "10,20", "--json")
    data = json.loads(out)
    assert code == 0 and data["thesis"] is True and data["elements"] == [10, 20]
    assert len(data["frequencies_hz"]) == 2 and data["pose_deg"] == [90.0, 170.0]


def test_modal_text_and_plot(tmp_path, capsys):
    plot = tmp_path / "modes.png"
    code, out, _ = _run(capsys, "modal", "--pose", "F", "--modes", "3", "--plot", str(plot))
    assert code == 0 and "f1 = 2.846126 Hz" in out
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*"))  # atomic write leaves no temporary file


def test_map_json_csv_plot(tmp_path, capsys):
    csv, plot = tmp_path / "map.csv", tmp_path / "f1map.png"
    code, out, _ = _run(capsys, "map", "--system", "sy1", "--model", "exact", "--step", "5", "--json",
                        "--csv", str(csv), "--plot", str(plot))
    assert code == 0
    data = json.loads(out)
    assert len(data["theta3_deg"]) == len(data["f1_hz"]) == len(data["f2_hz"]) == 73
    assert data["theta3_deg"][0] == -180 and data["theta3_deg"][-1] == 180
    assert all(a < b for a, b in zip(data["f1_hz"], data["f2_hz"]))
    rows = csv.read_text().splitlines()
    assert rows[0] == "theta3_deg,f1_hz,f2_hz" and len(rows) == 74
    assert plot.stat().st_size > 1000


def test_map_theta2_gives_the_same_numbers(capsys):
    _, a, _ = _run(capsys, "map", "--step", "30", "--json")
    _, b, _ = _run(capsys, "map", "--step", "30", "--theta2", "63", "--json")
    fa, fb = json.loads(a)["f1_hz"], json.loads(b)["f1_hz"]
    assert all(abs(x / y - 1) < 1e-8 for x, y in zip(fa, fb))


def test_converge_table(capsys):
    code, out, _ = _run(capsys, "converge", "--counts", "2,20", "--json")
    data = json.loads(out)["f1_hz"]
    assert code == 0 and set(data) == {"stepped", "exact"} and set(data["exact"]) == {"2", "20"}
    assert abs(data["exact"]["2"]["F"] / data["exact"]["20"]["F"] - 1) < 1e-4


@pytest.mark.parametrize("argv, fragment", [
    (["modal", "--pose", "10"], "'10'"),
    (["modal", "--pose", "a,b"], "'a,b'"),
    (["modal", "--modes", "0"], "got 0"),
    (["modal", "--elements", "0,3"], "ne2"),
    (["modal", "--elements", "3"], "'3'"),
    (["modal", "--system", "nosuch"], "'nosuch'"),
    (["modal", "--plot", "modes.jpg"], "'modes.jpg'"),
    (["map", "--step", "7"], "7"),
    (["map", "--step", "-5"], "-5"),
    (["map", "--csv", "out.txt"], "'out.txt'"),
    (["converge", "--counts", "1,x"], "'1,x'"),
])
def test_bad_cli_input_one_line_exit_2(capsys, argv, fragment):
    code, out, err = _run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and fragment in err and "Traceback" not in err


def test_argparse_errors_exit_2(capsys):
    with pytest.raises(SystemExit) as info:
        main(["modal", "--model", "beam"])
    assert info.value.code == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_modal_benchmark_keys():
    from taperarm.bench.modal import modal_benchmarks

    result = modal_benchmarks(quick=True)
    assert set(result) == {"modal_pose_ms", "modal_pose_ref_ms", "modal_pose_speedup", "map_ms", "map_independent_ms",
                           "map_speedup", "map_iterations", "modal_nlink_ms", "modal_nlink_per_dof_ratio"}
    assert abs(result["modal_pose_speedup"] - result["modal_pose_ref_ms"] / result["modal_pose_ms"]) < 1e-9
    assert abs(result["map_speedup"] - result["map_independent_ms"] / result["map_ms"]) < 1e-9
    # what the banded path is for: faster than dense eigh of the full (M, K) (measured 4.6x)
    assert result["modal_pose_speedup"] > 1.5


def test_a_two_link_map_with_a_pose_keeps_the_thesis_names(tmp_path, capsys):
    """--pose on two links names the mapped angle theta3 (--joint 2) or theta2 (--joint 1), as every two-link
    output does; q2 would be another joint in the thesis's numbering."""
    assert main(["map", "--system", "sy1", "--step", "90", "--pose", "0,0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["joint"] == 2 and out["theta3_deg"] == [-180.0, -90.0, 0.0, 90.0, 180.0] and "q2_deg" not in out
    csv = tmp_path / "m.csv"
    assert main(["map", "--system", "sy1", "--step", "90", "--pose", "0,0", "--joint", "1", "--csv", str(csv)]) == 0
    assert csv.read_text().splitlines()[0] == "theta2_deg,f1_hz,f2_hz"


# ------------------------------------------------------------------------------------------ the spinning arm

@pytest.mark.parametrize("speed, words", [
    ("0,1e9", ("(0, 1e+09 deg/s)", "link 2", "exceeds the cap of 3600", "TAPERARM_MAX_ANGLE_DEG")),
    ("1e9,0", ("(1e+09, 0 deg/s)", "link 1", "exceeds the cap of 3600")),
    ("-1e5,0", ("(-100000, 0 deg/s)", "exceeds the cap of 3600")),
])
def test_an_absurd_spin_is_refused_by_the_cap(fails, speed, words):
    """w3 = 1e9 deg/s printed f1 = 4621.66 Hz: the arm turned 3.5e8 degrees during one period of its first mode.
    A link may turn at most ten turns (MAX_ANGLE_DEG) in one period of the first mode at rest."""
    fails(["modal", f"--speed={speed}"], *words)


def test_a_spin_within_the_cap_still_gives_its_modes(capsys):
    code, out, _ = _run(capsys, "modal", "--speed", "1000,0", "--modes", "1", "--json")
    assert code == 0 and 2.85 < json.loads(out)["frequencies_hz"][0] < 3.2  # stiffened above 2.846 Hz at rest


def test_a_spin_softening_beyond_the_stiffness_is_refused(fails):
    """sy1 folded at theta3 = 90 deg spinning at 5730 deg/s without the stiffening: K - M Ω² is indefinite, yet the
    frozen equations' eigenvalues came out imaginary (gyroscopic), printed as f1 = f2 = 6.196 Hz."""
    fails(["modal", "--no-stiffening", "--pose", "0,90", "--speed", "5730,0"], "unstable", "(5730, 0 deg/s)",
          "not positive definite")


def test_the_spinning_arm_api_refuses_an_indefinite_stiffness():
    from taperarm import TaperarmError, build_model
    from taperarm.modal.analysis import rotating_modes

    with pytest.raises(TaperarmError, match=r"unstable at this pose: the spin softening"):
        rotating_modes(build_model("sy1"), 0.0, np.pi / 2, (100.0, 0.0), 2, stiffening=False)


# ------------------------------------------------------------------------------------------ extreme joint springs

SY1 = (Path(__file__).parents[1] / "runtime" / "taperarm" / "data" / "systems" / "sy1.toml").read_text()
ARM3 = (Path(__file__).parents[1] / "runtime" / "taperarm" / "data" / "systems" / "arm3.toml").read_text()


def _spring(tmp_path, key: str, value: str, text: str = SY1, count: int = 1) -> str:
    path = tmp_path / "arm.toml"
    new, n = re.subn(rf"(?m)^{re.escape(key)} = [0-9.e+]+", f"{key} = {value}", text, count=count)
    assert n == count
    path.write_text(new)
    return str(path)


@pytest.mark.parametrize("key, value, words", [
    ("kmot2", "1e-30", ("kmot2 = 1e-30 N m/rad", "too soft", "not positive definite")),
    ("kmot3", "1e-30", ("kmot3 = 1e-30 N m/rad", "too soft")),
    ("kmot3", "1e30", ("kmot3 = 1e+30 N m/rad", "too stiff", "at most 4.5e+13 times")),
    ("kmot3", "1e100", ("kmot3 = 1e+100 N m/rad", "too stiff")),  # printed f1 = 7.02 Hz (the limit: 2.85 Hz)
    ("kmot3", "1e17", ("kmot3 = 1e+17 N m/rad", "round-off", "too stiff")),
])
def test_an_extreme_joint_spring_is_one_line_naming_it(tmp_path, fails, key, value, words):
    """Ran into the banded Cholesky's failure (exit 1, "numerical failure", no name) or, for a stiff elbow,
    printed the frequencies of the arm with a clamped elbow."""
    fails(["modal", "--system", _spring(tmp_path, key, value)], *words)


def test_an_extreme_spring_of_an_n_link_arm_is_named(tmp_path, fails):
    path = _spring(tmp_path, "joint_stiffness", "1e30", ARM3, count=2)  # links[1] and links[2]
    fails(["modal", "--system", path], "links[2].joint_stiffness = 1e+30 N m/rad", "too stiff")


def test_a_stiff_spring_to_the_ground_is_a_clamp(tmp_path, capsys):
    """A shoulder spring only adds to one diagonal entry of K: 1e30 N m/rad is the clamped shoulder, exactly."""
    f = []
    for value in ("1e12", "1e30"):
        code, out, err = _run(capsys, "modal", "--system", _spring(tmp_path, "kmot2", value), "--json")
        assert code == 0, err
        f.append(json.loads(out)["frequencies_hz"])
    assert np.allclose(f[0], f[1], rtol=1e-9)
