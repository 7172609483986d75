"""Hostile inputs, as a new user (or an attacker) would try them: each row is an argv, the exit code it must
give, a text the one-line message must contain (naming the value), and no traceback, no file left behind or
changed.  The oversized requests are also measured: refused in under a second, allocating under 200 MB.

Rows run in-process (``taperarm.cli.main``) in a scratch directory holding the files they refer to; the
ones that need a real process (a closed pipe, Ctrl-C) run ``python -m taperarm.cli``."""
import math
import os
import signal
import stat
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import pytest

from taperarm.cli import main

SY1_FILE = Path(__file__).parents[1] / "runtime" / "taperarm" / "data" / "systems" / "sy1.toml"
SY1 = SY1_FILE.read_text()


def _system(**changes) -> str:
    """sy1.toml with ``key = value`` lines replaced (key as in the file, e.g. E, rho, gamma, dt, elements)."""
    lines = []
    for line in SY1.splitlines():
        key = line.split("=")[0].strip()
        if key in changes:
            value = changes[key]
            if isinstance(value, list):  # a per-link value: the first occurrence only
                value = changes[key].pop(0) if changes[key] else line.split("=", 1)[1].split("#")[0].strip()
            line = f"{key} = {value}"
        lines.append(line)
    return "\n".join(lines) + "\n"


def _profile(rows) -> str:
    return "t,theta2,theta3,omega2,omega3\n" + "\n".join(",".join(f"{x:g}" for x in r) for r in rows) + "\n"


# zero speeds while theta2 turns 90 deg; angles of 1e9 deg; a move that lasts 1e6 s
STILL_SPEEDS = _profile([(0, 0, 0, 0, 0), (1, 45, 0, 0, 0), (2, 90, 0, 0, 0)])
HUGE_ANGLES = _profile([(0, 0, 0, 0, 0), (1, 5e8, 0, 1e9, 0), (2, 1e9, 0, 0, 0)])
LONG_PROFILE = _profile([(0, 0, 0, 0, 0), (5e5, 45, 0, 1.8e-4, 0), (1e6, 90, 0, 0, 0)])
GOOD_PROFILE = _profile([(0, 0, 0, 0, 0), (1, 45, 0, 90, 0), (2, 90, 0, 0, 0)])
#: 20 000 rows of a smooth 90 deg move in 3 s: four steps a row in the converged scheme's finest run
MANY_ROWS = _profile([(3 * i / 19999, 90 * (10 * (i / 19999) ** 3 - 15 * (i / 19999) ** 4 + 6 * (i / 19999) ** 5),
                       0, 30 * ((i / 19999) ** 2 - 2 * (i / 19999) ** 3 + (i / 19999) ** 4) * 90 / 3, 0)
                      for i in range(20000)])
TINY_STEPS = "t,theta2,theta3,omega2,omega3\n0,0,0,0,0\n1e-200,45,0,9e201,0\n2e-200,90,0,0,0\n"
#: a free vibration recorded at 500 Hz for 4 s (t, a)
RECORD = "t,a\n" + "\n".join(f"{i / 500:.6f},{2.0 * 0.99 ** i * math.sin(0.04 * i):.9g}" for i in range(2000)) + "\n"

GRID = 'system = "sy1"\nmodel = "stepped"\n{top}\n[axes]\ncase = ["FF"]\n{axes}\n'
BIG_AXIS = "[" + ", ".join(str(1 + i) for i in range(1000)) + "]"

FILES = {
    "afile": "not a folder\n",
    "x.toml": SY1,
    "e_huge.toml": _system(E="1e300"),
    "rho_tiny.toml": _system(rho="1e-300"),
    "dt_nano.toml": _system(dt="1e-9"),
    "dt_half.toml": _system(dt="0.5"),
    "dt_coarse.toml": _system(dt="0.05"),
    "gamma.toml": _system(gamma="1e6"),
    "alpha.toml": _system(rayleigh_alpha="1e9"),
    "elements.toml": _system(elements=["1000000"]),
    "still.csv": STILL_SPEEDS,
    "huge_angles.csv": HUGE_ANGLES,
    "long.csv": LONG_PROFILE,
    "good.csv": GOOD_PROFILE,
    "grid_tres.toml": GRID.format(top="tres = 1e7", axes=""),
    "grid_rows.toml": GRID.format(top="", axes=f"k = {BIG_AXIS}\ntm = {BIG_AXIS}\ntaper2 = {BIG_AXIS}"),
    "grid_elements.toml": GRID.format(top="", axes='"link1.elements" = [1.5]'),
    "grid_gamma.toml": GRID.format(top="", axes='"newmark.gamma" = [1e6]'),
    "grid_inf.toml": GRID.format(top="tres = inf", axes=""),
    "width_tiny.toml": _system(width=["1e-300"]),
    "name_lines.toml": _system(name='"sy1\\nINJECT"'),
    "tiny.csv": TINY_STEPS,
    "many_rows.csv": MANY_ROWS,
    "rec.csv": RECORD,
    "rec.png": RECORD,
    "mine.csv": "my own data, not taperarm's\n1,2,3\n",
    "j.parquet.partial.csv": "my,important\ndata,1\nlast line without a newline",
    "grid_f1.toml": GRID.format(top='outputs = ["f1"]', axes=""),
    "grid_f1_elements.toml": GRID.format(top='outputs = ["f1"]', axes='"link1.elements" = [100000]'),
    "grid_thin.toml": GRID.format(top='outputs = ["f1"]', axes="thickness = [1e-120]"),
    "grid_thesis.toml": GRID.format(top='thesis = true\nscheme = "converged"', axes=""),
    "grid_reduced.toml": GRID.format(top='engine = "reduced"\nbackend = "reference"', axes=""),
    "cfg_missing.toml": '[transient]\nsignal_system = "sy1"\nsignal_k = [1]\n',
    "cfg_unknown.toml": '[errata]\ncolour = "red"\n',
    "cfg_step.toml": '[modal]\nsystems = ["sy1"]\ncontinuum_elements = [4, 4]\nmap_system = "sy1"\nmap_step_deg = 7.0\n',
    "cfg_system.toml": '[modal]\nsystems = ["sy9"]\ncontinuum_elements = [4, 4]\nmap_system = "sy1"\nmap_step_deg = 5.0\n',
    "cfg_kind.toml": '[transient]\nsignal_system = "sy1"\nsignal_model = "exact"\nsignal_k = [1, "2"]\nstiffening = true\n',
    "cfg_calibration.toml": '[[calibration]]\nsystem = "sy1"\nfit = ["m2"]\n',
}

#: (argv, exit code, text the message contains); every row: one line on stderr, no traceback, no file changed.
#: 3. resource limits: also refused in under a second and 200 MB (test_oversized_request_is_refused_fast_and_small)
OVERSIZED = [
    (["simulate", "--tres", "1e6"], 2, "TAPERARM_MAX_STEPS"),
    (["simulate", "--tm", "1e5"], 2, "(100000 + 5) / 0.0025"),
    (["simulate", "--system", "dt_nano.toml"], 2, "newmark.dt must be in [1e-07, 0.1]"),
    (["optimize", "--intervals", "100000"], 2, "--intervals = 100000 exceeds the cap of 2000"),
    (["simulate", "--profile", "long.csv"], 2, "(1e+06 + 5) / 0.0025"),
    (["sweep", "grid_tres.toml", "--out", "r.csv", "--quiet"], 2, "(3 + 1e+07) / 0.0025"),
    (["sweep", "grid_rows.toml", "--out", "r.csv", "--quiet"], 2, "rows of the grid (1 x 1000 x 1000 x 1000)"),
    (["modal", "--system", "elements.toml"], 2, "link1.elements = 1000000 exceeds the cap"),
    (["modal", "--elements", "100000,100000"], 2, "link1.elements = 100000 exceeds the cap of 500"),
    (["map", "--step", "1e-4"], 2, "step = 0.0001 deg"),
    (["converge", "--counts", "200000"], 2, "200000 exceeds the cap"),
    (["table", "--tres", "1e7"], 2, "TAPERARM_MAX_STEPS"),
    (["simulate", "--sample-rate", "1e308"], 2, "residual samples tres x sample rate = 5 x 1e+308"),
    (["sweep", "grid_f1_elements.toml", "--out", "r.csv", "--quiet"], 2, "elements on link 1 = 100000 exceeds"),
]
ROWS = OVERSIZED + [
    (["modal", "--modes", "100000"], 2, "100000"),
    (["reproduce", "--out", "rep", "--workers", "100000"], 2, "--workers = 100000 exceeds the cap of 64"),
    (["reproduce", "--out", "rep", "--config", "cfg_missing.toml"], 2, "[transient]: missing key 'signal_model'"),
    (["reproduce", "--out", "rep", "--config", "cfg_unknown.toml"], 2, "[errata]: unknown key 'colour'"),
    (["reproduce", "--out", "rep", "--config", "cfg_step.toml"], 2, "map_step_deg: step must divide 360 degrees"),
    (["reproduce", "--out", "rep", "--config", "cfg_system.toml"], 2, "[modal]: systems: unknown system 'sy9'"),
    (["reproduce", "--out", "rep", "--config", "cfg_kind.toml"], 2,
     "[transient]: signal_k must be a finite number > 0 (each), got [1, '2']"),
    (["reproduce", "--out", "rep", "--config", "cfg_calibration.toml"], 2,
     "[[calibration]] entry 1: missing key 'measured'"),
    (["sweep", "grid_tres.toml", "--out", "r.csv", "--workers", "100000"], 2, "--workers = 100000 exceeds the cap"),
    # 4. output paths
    (["simulate", "--csv", "."], 2, "'.'"),
    (["simulate", "--csv", "/proc/x.csv"], 2, "/proc"),
    (["simulate", "--csv", "afile/x.csv"], 2, "afile is a file"),
    (["map", "--csv", "afile/x.csv"], 2, "afile is a file"),
    (["table", "--plot", "afile/x.png"], 2, "afile is a file"),
    (["modal", "--plot", "afile/x.png"], 2, "afile is a file"),
    (["optimize", "--save", "afile/p.csv"], 2, "afile is a file"),
    (["calibrate", "--measured", "F=2.9", "--fit", "m2", "--out", "afile/x.toml"], 2, "afile is a file"),
    (["sweep", "grid_tres.toml", "--out", "afile/r.csv"], 2, "afile is a file"),
    (["reproduce", "--out", "afile/rep"], 2, "afile is a file"),
    (["simulate", "--profile", "good.csv", "--csv", "good.csv"], 2, "is an input of this command"),
    (["simulate", "--system", "x.toml", "--csv", "./x.toml"], 2, "must end in .csv"),
    (["calibrate", "--system", "x.toml", "--measured", "F=2.9", "--fit", "m2", "--out", "./x.toml"], 2,
     "is an input of this command"),
    (["reproduce", "--out", "."], 2, "is not a taperarm report folder"),
    (["map", "--csv", "mine.csv"], 2, "'mine.csv' exists and was not written by taperarm"),
    (["calibrate", "--measured", "F=2.9374", "--fit", "m2", "--out", str(SY1_FILE)], 2,
     "is an input of this command"),  # the packaged system the command reads
    (["identify", "rec.png", "--plot", "./rec.png"], 2, "is an input of this command"),  # a record named .png
    (["simulate", "--csv", "e.csv", "--export", "e.csv"], 2, "--export trajectory 'e.csv' is also the csv file"),
    (["optimize", "--save", "p.csv", "--export", "./p.csv"], 2, "is also the --save profile"),
    (["sweep", "grid_f1.toml", "--out", "j.parquet", "--quiet"], 2,
     "j.parquet.partial.csv exists but was not written by taperarm sweep"),
    # 5. garbage with exit 0
    (["simulate", "--profile", "still.csv"], 2, "profile speeds do not integrate to its poses"),
    (["simulate", "--move", "1e9,0"], 2, "1000000000 exceeds the cap of 3600"),
    (["simulate", "--profile", "huge_angles.csv"], 2, "exceeds the cap of 3600"),
    (["simulate", "--system", "gamma.toml"], 2, "newmark.gamma must be in [0, 0.5]"),
    (["simulate", "--system", "alpha.toml"], 2, "damping.rayleigh_alpha must be in [0, 100]"),
    (["simulate", "--system", "dt_half.toml"], 2, "newmark.dt must be in [1e-07, 0.1]"),
    (["simulate", "--system", "dt_coarse.toml"], 2, "dt = 0.05 s is too long for the first mode"),
    (["simulate", "--thesis", "--tacc", "0.001", "--tcon", "1", "--tdec", "1.999"], 2,
     "too long for the acceleration phase"),  # the fixed-step scheme; the default steps onto the switches
    (["calibrate", "--measured", "F=2.9374", "--fit", "E", "--bounds", "E=-1e9:1e9"], 2,
     "lower bound of E must be > 0, got -1000000000.0"),
    (["calibrate", "--measured", "F=2.9374", "--fit", "m2", "--bounds", "m2=-1:5"], 2,
     "lower bound of m2 must be >= 0, got -1.0"),
    (["sweep", "grid_elements.toml", "--out", "r.csv"], 2, "axes.link1.elements must be an integer >= 1, got 1.5"),
    (["sweep", "grid_gamma.toml", "--out", "r.csv"], 2, "axes.newmark.gamma must be in [0, 0.5]"),
    (["sweep", "grid_inf.toml", "--out", "r.csv"], 2, "tres must be > 0 s, got inf"),
    (["map", "--theta2", "1e9"], 2, "--theta2"),
    (["modal", "--pose", "1e9,0"], 2, "pose '1e9,0': |angle| in degrees = 1000000000 exceeds the cap"),
    (["calibrate", "--measured", "1e9:0=2.9", "--fit", "m2"], 2, "pose '1e9:0'"),
    (["simulate", "--profile", "/dev/zero"], 2, "cannot read profile '/dev/zero': not a regular file"),
    (["simulate", "--tres", "nan"], 2, "got nan"),
    (["simulate", "--sample-rate", "1e-3"], 2, "--sample-rate must be at least twice f1"),
    (["simulate", "--profile", "tiny.csv"], 2, "rows must be at least 1e-09 s apart"),
    (["simulate", "--profile", "many_rows.csv"], 2, "steps of the converged scheme's finest run x DOFs = 79996"),
    (["simulate", "--tacc", "0.2", "--tdec", "0.2", "--tm", "nan"], 2, "--tm must be > 0 s, got nan"),
    # 6. options that would be silently ignored
    (["simulate", "--thesis", "--scheme", "converged"], 2, "cannot be combined with --scheme converged"),
    (["simulate", "--tacc", "0.2", "--tcon", "0.2", "--tdec", "0.2", "--k", "4"], 2, "--k shapes the trapezoid"),
    (["simulate", "--tacc", "0.3", "--tdec", "0.2", "--tm", "0.6", "--triangular"], 2, "--triangular shapes"),
    (["simulate", "--engine", "reduced", "--backend", "reference"], 2, "--backend reference selects the full"),
    (["simulate", "--rate", "500"], 2, "--rate is the controller rate of --export"),
    (["optimize", "--rate", "500"], 2, "--rate is the controller rate of --export"),
    (["compare", "rec.csv", "--sample-rate", "50"], 2, "--sample-rate cannot be given"),
    (["compare", "rec.csv", "--profile", "good.csv", "--triangular"], 2, "cannot be combined with --triangular"),
    (["map", "--joint", "1", "--theta2", "30"], 2, "which --joint 1 maps"),
    (["simulate", "--case", "SR", "--from", "10,10", "--move", "30,40"], 2, "--case SR gives a start pose and a move"),
    (["optimize", "--case", "SR", "--from", "10,10", "--move", "30,40"], 2, "--case SR gives a start pose and a move"),
    (["simulate", "--tm", "1", "--tres", "1e-9"], 2, "--tres = 1e-09 s is shorter than T1h = 0.1757 s"),
    (["simulate", "--elements", "5_0,5"], 2, "elements must be two integers"),
    (["modal", "--system", "name_lines.toml"], 2, "name must be printable on one line"),
    (["sweep", "grid_thin.toml", "--out", "r.csv"], 2, "axes.thickness must be in [1e-06, 1000]"),
    (["sweep", "grid_thesis.toml", "--out", "r.csv"], 2, 'thesis = true runs the thesis\'s Newmark scheme'),
    (["sweep", "grid_reduced.toml", "--out", "r.csv"], 2, "backend = 'reference' selects the full engine"),
    # 8. tracebacks in ordinary use
    (["optimize", "--from", "0,0", "--move", "0,0"], 2, "--move must rotate at least one joint, got 0,0"),
    (["modal", "--system", "e_huge.toml"], 2, "material.E must be in [1e+06, 1e+13] (its physical range), got 1e+300"),
    (["modal", "--system", "rho_tiny.toml"], 2, "material.rho must be in [10, 100000]"),
    (["modal", "--system", "nosuch"], 2, "unknown system 'nosuch'"),
    (["modal", "--system", "./nosuch"], 2, "system file not found: ./nosuch"),
    (["modal", "--speed", "1e308,0"], 2, "(1e+308, 0 deg/s): the turn of link 1 during one period of the first "
                                          "mode at rest"),
    (["modal", "--system", "width_tiny.toml"], 2, "link1.width must be in [1e-06, 1000] (its physical range)"),
]

def _tree(root: Path) -> dict:
    return {str(p.relative_to(root)): (p.read_bytes() if p.is_file() else None) for p in sorted(root.rglob("*"))}


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    for name, text in FILES.items():
        (tmp_path / name).write_text(text)
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("TAPERARM_MAX_STEPS", raising=False)
    return tmp_path


@pytest.fixture(scope="module", autouse=True)
def _imported():
    """Import what the commands import, once, so the timing below is the command's, not the imports'."""
    import taperarm.optimal  # noqa: F401
    import taperarm.study.reproduce  # noqa: F401
    import taperarm.study.sweep.run  # noqa: F401


def _run(capsys, argv):
    code = main(argv)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


@pytest.mark.parametrize("argv,code,text", ROWS, ids=[" ".join(r[0])[:60] for r in ROWS])
def test_hostile_input_is_one_line_and_touches_nothing(scratch, capsys, argv, code, text):
    before = _tree(scratch)
    got, out, err = _run(capsys, argv)
    assert got == code, err
    assert text in err, err
    assert err.startswith("taperarm") and err.count("\n") == 1 and "Traceback" not in err
    assert out == ""
    assert _tree(scratch) == before


@pytest.mark.parametrize("argv,code,text", OVERSIZED, ids=[" ".join(r[0])[:60] for r in OVERSIZED])
def test_oversized_request_is_refused_fast_and_small(scratch, capsys, argv, code, text):
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        got = main(argv)
        seconds = time.perf_counter() - t0
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert got == code and text in capsys.readouterr().err
    assert seconds < 1.0, f"{seconds:.2f} s"
    assert peak < 200e6, f"{peak / 1e6:.0f} MB"


def test_a_cap_can_be_raised_for_one_run(scratch, capsys, monkeypatch):
    monkeypatch.setenv("TAPERARM_MAX_ANGLE_DEG", "1e10")
    # without the stiffening (the test is about the cap): past the cap the move runs, and its infinite RMS is
    # refused by the next check, never printed
    code, out, err = _run(capsys, ["simulate", "--move", "1e9,0", "--no-stiffening"])
    assert code == 2 and "is not a finite number" in err and err.count("\n") == 1 and out == ""
    # with it (the default) the stiffened step's iteration cannot converge at such speeds: one line too
    code, out, err = _run(capsys, ["simulate", "--move", "1e9,0"])
    assert code == 2 and "did not converge" in err and err.count("\n") == 1 and out == ""


def test_a_spin_past_the_raised_cap_is_still_refused_when_it_overflows(scratch, capsys, monkeypatch):
    monkeypatch.setenv("TAPERARM_MAX_ANGLE_DEG", "inf")
    code, out, err = _run(capsys, ["modal", "--speed", "1e308,0"])
    assert code == 2 and "their centrifugal stiffness overflows" in err and err.count("\n") == 1 and out == ""


def test_an_output_replaces_only_a_file_taperarm_wrote(scratch, capsys):
    argv = ["map", "--step", "90", "--csv", "m.csv"]
    assert _run(capsys, argv)[0] == 0
    code, _, err = _run(capsys, argv)  # a rerun replaces its own output
    assert code == 0, err
    mine = (scratch / "m.csv").read_text() + "my note\n"
    (scratch / "m.csv").write_text(mine)  # changed by the user since: theirs now
    code, out, err = _run(capsys, argv)
    assert code == 2 and "was not written by taperarm (or was changed since)" in err and out == ""
    assert (scratch / "m.csv").read_text() == mine


def test_a_profile_of_many_rows_is_refused_by_the_reduced_engine_too(scratch, capsys):
    rows = 60000
    s = [i / (rows - 1) for i in range(rows)]
    (scratch / "rows.csv").write_text(_profile([(3 * x, 90 * (10 * x**3 - 15 * x**4 + 6 * x**5), 0,
                                                 900 * (x**2 - 2 * x**3 + x**4), 0) for x in s]))
    code, out, err = _run(capsys, ["simulate", "--profile", "rows.csv", "--engine", "reduced"])
    assert code == 2 and "steps of the reduced engine's finest run x DOFs = 59999 x 182" in err and out == ""


def test_the_packaged_report_settings_pass_their_own_checks(tmp_path):
    from taperarm.study.reproduce import load_config

    copy = tmp_path / "reproduce.toml"
    copy.write_text((SY1_FILE.parents[1] / "reproduce.toml").read_text())
    assert load_config(copy) == load_config()


def test_explicit_phase_times_need_no_tm(scratch, capsys):
    code, out, err = _run(capsys, ["simulate", "--tacc", "0.2", "--tcon", "0.2", "--tdec", "0.2", "--tres", "0.5"])
    assert code == 0 and "case FF explicit times" in out and "tacc = 0.20000 s" in out, err


def test_a_custom_move_is_not_named_after_a_case(scratch, capsys):
    code, out, err = _run(capsys, ["simulate", "--move", "10,10", "--tm", "1", "--tres", "0.5", "--json"])
    assert code == 0 and '"case": "custom"' in out, err


def test_calibrating_to_an_absurd_frequency_warns(scratch, capsys):
    code, out, err = _run(capsys, ["calibrate", "--measured", "F=1e9", "--fit", "m2"])
    assert code == 0 and "warning: F: residual -1e+09 Hz" in err and "the fit does not explain it" in err


def test_a_file_named_like_a_packaged_system_does_not_hijack_it(scratch, capsys):
    (scratch / "sy1").write_text("garbage")
    (scratch / "sy2").mkdir()
    for name in ("sy1", "sy2"):
        code, out, err = _run(capsys, ["modal", "--system", name, "--json"])
        assert code == 0 and f'"system": "{name}"' in out, err


def test_negative_numbers_in_comma_lists(scratch, capsys):
    code, out, err = _run(capsys, ["modal", "--pose", "-123,90"])
    assert code == 0 and "theta2 = -123 deg" in out, err
    code, out, err = _run(capsys, ["simulate", "--move", "-90,45", "--from", "-10,5", "--json"])
    assert code == 0 and '"move_deg": [-90.0, 45.0]' in out and '"start_deg": [-10.0, 5.0]' in out, err


def test_outputs_get_the_umask_modes(scratch, capsys):
    code, _, err = _run(capsys, ["simulate", "--csv", "out/s.csv", "--tres", "1"])
    assert code == 0, err
    mask = os.umask(0o022)
    os.umask(mask)
    assert stat.S_IMODE((scratch / "out" / "s.csv").stat().st_mode) == 0o666 & ~mask
    assert stat.S_IMODE((scratch / "out").stat().st_mode) == 0o777 & ~mask


def test_a_sweep_refuses_to_resume_after_the_system_changed(scratch, capsys, monkeypatch):
    (scratch / "arm.toml").write_text(SY1)
    (scratch / "g.toml").write_text('system = "arm.toml"\nmodel = "stepped"\noutputs = ["f1"]\n'
                                    "[axes]\ntarget = [[0.0, 0.0], [0.0, 90.0]]\n")
    code, out, err = _run(capsys, ["sweep", "g.toml", "--out", "r.csv", "--workers", "1", "--quiet"])
    assert code == 0 and "2 computed" in out, err
    (scratch / "arm.toml").write_text(SY1.replace("mass = 0.", "mass = 1.", 1))
    before = _tree(scratch)
    code, out, err = _run(capsys, ["sweep", "g.toml", "--out", "r.csv", "--workers", "1", "--quiet"])
    assert code == 2 and "the system file changed since" in err and out == ""
    assert _tree(scratch) == before
    (scratch / "arm.toml").write_text(SY1)  # the system as it was: the rows are this run's again ...
    code, out, err = _run(capsys, ["sweep", "g.toml", "--out", "r.csv", "--workers", "1", "--quiet"])
    assert code == 0 and "2 already present, 0 computed" in out, err
    import taperarm

    recorded = taperarm.__version__
    monkeypatch.setattr(taperarm, "__version__", "99.0")  # ... but not another version's
    code, out, err = _run(capsys, ["sweep", "g.toml", "--out", "r.csv", "--workers", "1", "--quiet"])
    assert code == 2 and f"taperarm {recorded}, this is 99.0" in err


def _default_signals() -> None:
    """A child as a shell starts it: SIGINT and SIGPIPE at their defaults (a pytest-xdist worker ignores
    SIGINT, and an ignored signal stays ignored across exec)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)


def _cli(*argv, **kw):
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    return subprocess.Popen([sys.executable, "-m", "taperarm.cli", *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env, preexec_fn=_default_signals, **kw)


def test_a_closed_pipe_is_quiet(tmp_path):
    proc = _cli("map", "--json", cwd=tmp_path)
    proc.stdout.close()  # the reader went away before the first byte (| head -c 0)
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 141 and err == ""


def test_ctrl_c_is_one_line_and_exit_130(tmp_path):
    # the transient tables: one item of ~10 s, interrupted while a worker computes it
    (tmp_path / "cfg.toml").write_text('[transient]\nsignal_system = "sy1"\nsignal_model = "exact"\nsignal_k = [1, 2]\nstiffening = true\n')
    proc = _cli("reproduce", "--out", "rep", "--config", "cfg.toml", "--workers", "2", cwd=tmp_path)
    time.sleep(2.5)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    lines = [line for line in err.decode().splitlines() if not line.startswith("reproduce: ")]
    assert proc.returncode == 130, err.decode()
    assert lines == ["taperarm: interrupted"], err.decode()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cfg.toml"]


@pytest.mark.parametrize("dt,scheme,words", [(0.05, "newmark", "too long for the first mode"),
                                             (1e-7, "converged", "TAPERARM_MAX_STEPS"),
                                             (1e-9, "converged", r"dt must be in \[1e-07, 0.1\]")])
def test_the_api_checks_the_step_before_it_runs(dt, scheme, words):
    from taperarm import simulate
    from taperarm.core.errors import TaperarmError

    with pytest.raises(TaperarmError, match=words):
        simulate("sy1", dt=dt, tm=1.0, tres=0.5, scheme=scheme)
