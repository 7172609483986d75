"""CLI: taperarm simulate / table."""
import json
import subprocess
import sys

from taperarm.cli import main
from taperarm.thesis.published import modal_f1


def test_simulate_json_csv_plot(tmp_path, capsys):
    csv, png = tmp_path / "s.csv", tmp_path / "s.png"
    assert main(["simulate", "--model", "exact", "--case", "FS", "--k", "2", "--thesis", "--tres", "1",
                 "--json", "--csv", str(csv), "--plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("rms_residual", "f1_target_hz", "t1h", "tacc", "tcon", "tdec", "peak_speed_2", "peak_speed_3"):
        assert key in out
    assert out["f1_target_hz"] == modal_f1("sy1")["M2"]["S"] and out["tdec"] == 2 * out["t1h"]
    lines = csv.read_text().splitlines()
    assert lines[0].startswith("t_s,sensor_acc") and len(lines) == 1 + round(4.0 / 0.0025) + 1
    assert png.stat().st_size > 1000


def test_table_json(capsys, tmp_path):
    assert main(["table", "--model", "exact", "--thesis", "--tres", "0.5", "--json",
                 "--plot", str(tmp_path / "t.png")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out["cases"]) == {"FF", "FS", "FR", "SR"} and all(len(v) == 4 for v in out["cases"].values())
    assert out["stiffening"] is False  # --thesis: the thesis formulation, no stiffening (and no error)


def test_table_json_stiffening(capsys):
    """The table's JSON names the mode: the stiffening by default, "stiffening": false with --no-stiffening (a
    coarse mesh: only the flag and its effect are checked)."""
    argv = ["table", "--model", "exact", "--elements", "4,8", "--tres", "0.5", "--json"]
    assert main(argv) == 0
    on = json.loads(capsys.readouterr().out)
    assert main(argv + ["--no-stiffening"]) == 0
    off = json.loads(capsys.readouterr().out)
    assert on["stiffening"] is True and off["stiffening"] is False and on["cases"] != off["cases"]


def test_custom_move_and_infeasible_profile():
    ok = subprocess.run([sys.executable, "-m", "taperarm.cli", "simulate", "--from", "0,0", "--move", "30,20",
                         "--tres", "0.5", "--json"], capture_output=True, text=True)
    assert ok.returncode == 0 and json.loads(ok.stdout)["move_deg"] == [30.0, 20.0]
    bad = subprocess.run([sys.executable, "-m", "taperarm.cli", "simulate", "--k", "20"],
                         capture_output=True, text=True)
    assert bad.returncode == 2
    assert bad.stderr.count("\n") == 1 and "tacc" in bad.stderr and "<= 0" in bad.stderr
