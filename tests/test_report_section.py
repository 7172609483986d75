"""validation.report_section adds its section to a report folder atomically, once, listed in the folder's stamp,
and refuses a folder taperarm did not write (the Exudyn rows themselves: tests/test_nonlinear_reference.py)."""
import json

import pytest

from taperarm.study.report.document import MANIFEST, staged_directory
from validation import report_section

TABLE = [["FR", 1.5, 0.00118, 0.10176, 0.00257, 0.00348, "k4", 2.2525, 0.15, 1.36]]


@pytest.fixture
def folder(tmp_path):
    out = tmp_path / "rep"
    with staged_directory(out, {"complete": True, "failed": []}) as stage:
        (stage / "report.md").write_text("# Report\n\n## A section\n\ntext\n\n---\nWall time 1.0 s.\n")
        (stage / "a.csv").write_text("x\n1\n")
    return out


def test_the_section_goes_before_the_footer_once(folder):
    for _ in range(2):  # a second run replaces its own section
        report_section.add_to_report(folder, TABLE)
    text = (folder / "report.md").read_text()
    assert text.count(report_section.HEADING) == 1
    assert text.index("## A section") < text.index(report_section.HEADING) < text.index("\n---\nWall time")
    assert "| FR | 1.5 | 0.00118 | 0.10176 | 0.00257 | 0.00348 | k4 | 2.2525 | 0.15 | 1.36 |" in text
    stamp = json.loads((folder / MANIFEST).read_text())
    assert sorted(stamp["files"]) == ["a.csv", "nonlinear_profiles.csv", "report.md"] and stamp["complete"]
    assert (folder / "a.csv").read_text() == "x\n1\n"
    assert (folder / report_section.CSV).read_text().splitlines()[1].startswith("FR,1.5,0.00118")


def test_a_foreign_folder_is_refused(tmp_path):
    other = tmp_path / "mine"
    other.mkdir()
    (other / "notes.txt").write_text("keep")
    with pytest.raises(Exception, match="not a taperarm report folder"):
        report_section.add_to_report(other, TABLE)
    assert (other / "notes.txt").read_text() == "keep"
