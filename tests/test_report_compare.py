"""python -m taperarm.study.report.compare: what moved between two report folders."""
from taperarm.study.report.compare import compare_folders, main


def _write(folder, name, text):
    folder.mkdir(exist_ok=True)
    (folder / name).write_text(text)


def test_reports_what_moved_and_ignores_wall_times(tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    _write(a, "t.csv", "case,rms,solve (s)\nFF,1.0,3.2\nFR,2.0,4.0\n")
    _write(b, "t.csv", "case,rms,solve (s)\nFF,1.0,9.9\nFR,2.000002,1.0\n")
    _write(a, "same.csv", "x\n1\n")
    _write(b, "same.csv", "x\n1\n")
    _write(a, "old.csv", "x\n1\n")
    diffs, only_a, only_b = compare_folders(a, b)
    t = next(d for d in diffs if d.name == "t.csv")
    assert t.cells == 4 and t.differing == 1 and abs(t.worst - 1e-6) < 1e-9 and t.where == "row 2, column rms"  # 2 names, 2 rms
    assert next(d for d in diffs if d.name == "same.csv").differing == 0
    assert only_a == ["old.csv"] and only_b == []
    assert main([str(a), str(b)]) == 0
    out = capsys.readouterr().out
    assert "identical" in out and "only in" in out and "1.00e-06" in out
