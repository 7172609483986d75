"""Compare two report folders (``taperarm reproduce`` outputs): what moved, and by how much.

::

    python -m taperarm.study.report.compare docs/report reproduce/

For every CSV in both folders: the largest relative difference of its numeric cells, where it is (row, column),
and the number of cells that differ at all; wall-time columns (a solve or search time in s) are left out, they
move from run to run by design.  Files in only one folder are listed.  Used to show that a refactoring moved no
number, or that a rerun on another machine reproduces the committed report.
"""
from __future__ import annotations

import csv
import sys
from dataclasses import dataclass
from pathlib import Path

#: columns holding wall times, which no rerun reproduces
TIMING_WORDS = ("solve (s)", "search (s)", "time (s)")


@dataclass(frozen=True)
class FileDifference:
    name: str
    cells: int  #: cells compared (numbers by value, text by equality; timings left out)
    differing: int  #: of them, not bit-identical
    worst: float  #: largest relative difference
    where: str  #: "row i, column name" of the worst, or "" (also for a shape mismatch: "rows a vs b")


def _is_timing(header: str) -> bool:
    return any(word in header for word in TIMING_WORDS)


def compare_csv(a: Path, b: Path) -> FileDifference:
    """The :class:`FileDifference` of two CSV files of the same table."""
    ra, rb = (list(csv.reader(p.open())) for p in (a, b))
    if len(ra) != len(rb) or (ra and rb and ra[0] != rb[0]):
        return FileDifference(a.name, 0, 0, float("inf"), f"shape or header differs: rows {len(ra)} vs {len(rb)}")
    header = ra[0] if ra else []
    cells = differing = 0
    worst, where = 0.0, ""
    for i, (x, y) in enumerate(zip(ra[1:], rb[1:]), 1):
        for j, (u, v) in enumerate(zip(x, y)):
            name = header[j] if j < len(header) else str(j)
            if _is_timing(name):
                continue
            try:
                fu, fv = float(u), float(v)
            except ValueError:
                cells += 1
                if u != v:
                    differing += 1
                    worst, where = float("inf"), f"row {i}, column {name}: {u!r} vs {v!r}"
                continue
            cells += 1
            if fu == fv or (fu != fu and fv != fv):
                continue
            differing += 1
            d = abs(fu - fv) / max(abs(fu), abs(fv))
            if d > worst:
                worst, where = d, f"row {i}, column {name}"
    return FileDifference(a.name, cells, differing, worst, where)


def compare_folders(a: Path, b: Path) -> tuple[list[FileDifference], list[str], list[str]]:
    """(differences of the CSVs in both, names only in ``a``, names only in ``b``)."""
    na, nb = ({p.name for p in Path(d).glob("*.csv")} for d in (a, b))
    diffs = [compare_csv(Path(a) / n, Path(b) / n) for n in sorted(na & nb)]
    return diffs, sorted(na - nb), sorted(nb - na)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2 or not all(Path(x).is_dir() for x in argv):
        print("usage: python -m taperarm.study.report.compare FOLDER_A FOLDER_B (two report folders)", file=sys.stderr)
        return 2
    diffs, only_a, only_b = compare_folders(Path(argv[0]), Path(argv[1]))
    width = max((len(d.name) for d in diffs), default=10)
    for d in diffs:
        verdict = "identical" if d.differing == 0 else f"max rel diff {d.worst:.2e} at {d.where}"
        print(f"{d.name:<{width}}  {d.differing:>5} of {d.cells:>5} cells differ  {verdict}")
    for name in only_a:
        print(f"{name:<{width}}  only in {argv[0]}")
    for name in only_b:
        print(f"{name:<{width}}  only in {argv[1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
