"""The report's section on the nonlinear reference: the four optimal profiles before and after, written into a
report folder of ``taperarm reproduce`` (``make reproduce`` runs it after the report).

    PYTHONPATH=runtime:. python -m validation.report_section reproduce/

*Before*: the thesis formulation's optimum (the OCP without the geometric stiffening, on the move alone) with its
own model's prediction (``--no-stiffening``).  *After*: the default optimum (stiffened, robust to the move's
amplitude) with the default model's prediction.  Both replayed in the Exudyn reference (validation/exudyn_arm.py,
its default 32 + 40 elements and 0.625 ms), beside the trapezoids k = 1..4 replayed there.  The section is added
to ``report.md`` before its footer and its numbers to ``nonlinear_profiles.csv``; the folder is restaged
atomically with the package's own report writer (its stamp lists the new file).  Without Exudyn (the dev extra)
nothing is written and one line says so.
"""
from __future__ import annotations

import csv
import io
import shutil
import sys
from pathlib import Path

CSV = "nonlinear_profiles.csv"
HEADING = "## The optimal profiles on a nonlinear arm (an independent reference)"
COLUMNS = ["case", "tm (s)", "before: taperarm (m/s²)", "before: nonlinear (m/s²)", "after: taperarm (m/s²)",
           "after: nonlinear (m/s²)", "best trapezoid (nonlinear)", "its RMS (m/s²)", "after / best (%)",
           "after / predicted"]


def rows() -> list[list]:
    from .compare import profiles

    trapezoids = {}  # replayed once, for both
    before = profiles(stiffening=False, robust_amplitude=0.0, verify_stiffened=False, trapezoids=trapezoids)
    after = profiles(trapezoids=trapezoids)
    out = []
    for b, a in zip(before, after):
        out.append([a["case"], a["tm"], b["taperarm_predicted"], b["exudyn"], a["taperarm_predicted"], a["exudyn"],
                    a["best_trapezoid"], a["best_trapezoid_exudyn"], 100 * a["of_best"], a["of_predicted"]])
    return out


def section(table: list[list]) -> str:
    fmt = ["", "g", ".5f", ".5f", ".5f", ".5f", "", ".4f", ".2f", ".2f"]
    lines = [HEADING, "",
             "`python -m validation.report_section` (run by `make reproduce`; needs the dev extra's Exudyn): sy1 "
             "exact, default limits. *Before*: the thesis formulation's optimum (no geometric stiffening, the move "
             "alone) and its own model's prediction. *After*: the default optimum (stiffened, robust to the move's "
             "amplitude) and the default model's prediction. Both replayed in a geometrically nonlinear model of "
             "the same arm (Exudyn, `validation/exudyn_arm.py`), beside the trapezoids k = 1..4 replayed there "
             "(the best of them: the best within-limit baseline). Targets: after / best ≤ 1 %, after / predicted "
             "≤ 3.", "",
             "| " + " | ".join(COLUMNS) + " |", "|" + "|".join("---" if f == "" else "---:" for f in fmt) + "|"]
    for row in table:
        lines.append("| " + " | ".join(format(v, f) for v, f in zip(row, fmt)) + " |")
    lines += ["", f"(CSV: [{CSV}]({CSV}))", ""]
    return "\n".join(lines)


def add_to_report(folder, table: list[list]) -> None:
    from taperarm.study.report.document import check_output_directory, read_manifest, staged_directory

    folder = Path(folder)
    manifest = check_output_directory(folder)
    if manifest is None or "report.md" not in manifest["files"]:
        raise SystemExit(f"validation.report_section: {str(folder)!r} is not a taperarm report folder")
    text = (folder / "report.md").read_text()
    if HEADING in text:  # a second run replaces its own section
        start = text.index(HEADING)
        text = text[:start] + text[text.index("\n---\n", start) + 1:]
    footer = text.rindex("\n---\n")
    text = text[:footer] + "\n" + section(table) + text[footer:]
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows([COLUMNS, *table])
    stamp = {k: v for k, v in (read_manifest(folder) or {}).items() if k != "files"}
    with staged_directory(folder, stamp) as stage:
        for name in manifest["files"]:
            if name not in ("report.md", CSV):
                shutil.copy2(folder / name, stage / name)
        (stage / "report.md").write_text(text)
        (stage / CSV).write_text(buf.getvalue())


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m validation.report_section REPORT_FOLDER", file=sys.stderr)
        return 2
    try:
        import exudyn  # noqa: F401 - only whether the dev extra is there
    except ImportError:
        print("validation.report_section: exudyn is not installed (the dev extra); the report has no nonlinear "
              "reference section", file=sys.stderr)
        return 0
    add_to_report(argv[0], rows())
    return 0


if __name__ == "__main__":
    sys.exit(main())
