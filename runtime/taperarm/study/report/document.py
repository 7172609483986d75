"""A Markdown report with a CSV per table and PNG figures, built in a staging directory and moved into place
only when complete: a failed or interrupted run leaves the previous report (or nothing) — never half of one."""
from __future__ import annotations

import contextlib
import hashlib
import csv
import io
import math
import os
import shutil
import tempfile
from pathlib import Path
import json

from taperarm.core.errors import TaperarmError
from taperarm.core import signals
from taperarm.core.files import (check_output_path, exchange_paths, folder_lock, lock_scratch, new_dir_mode,
                                 new_file_mode, release_scratch, remove_stale_scratch, scratch_prefix)
from taperarm.plots.figures import pyplot


def fmt(value, digits: int = 4) -> str:
    """A table cell: numbers to ``digits`` decimals, missing values as an en dash."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def _formatted(value, spec: str) -> str:
    """A table cell with a format spec: numbers by ``spec``, text as is, missing/empty/non-finite as –."""
    if value is None or value == "" or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return format(value, spec)
    return str(value)


class Report:
    def __init__(self, directory: Path, title: str):
        self.dir = Path(directory)
        self.parts: list[str] = [f"# {title}\n"]
        self.files: list[str] = []

    def text(self, markdown: str) -> None:
        self.parts.append(markdown.rstrip() + "\n")

    def heading(self, title: str, level: int = 2) -> None:
        self.parts.append(f"{'#' * level} {title}\n")

    def csv(self, name: str, header: list[str], rows: list[list]) -> str:
        """``<name>.csv`` with full precision; returns its file name."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(header)
        for r in rows:
            w.writerow(["" if v is None else (repr(float(v)) if isinstance(v, float) else v) for v in r])
        self._write(f"{name}.csv", buf.getvalue())
        return f"{name}.csv"

    def table(self, name: str, header: list[str], rows: list[list], digits: int = 4, caption: str = "",
              formats: list[str] | None = None) -> None:
        """A Markdown table in the report and ``<name>.csv`` with full precision.  Cells: :func:`fmt` with
        ``digits``, or with ``formats`` a format spec per column (``""``: text, left-aligned; missing,
        empty or non-finite cells: an en dash)."""
        self.csv(name, header, rows)
        if formats is None:
            align = ["---"] + ["---:"] * (len(header) - 1)
            cells = [[fmt(v, digits) for v in r] for r in rows]
        else:
            align = ["---" if not f else "---:" for f in formats]
            cells = [[_formatted(v, f) for v, f in zip(r, formats)] for r in rows]
        md = ["| " + " | ".join(header) + " |", "|" + "|".join(align) + "|"]
        md += ["| " + " | ".join(r) + " |" for r in cells]
        self.parts.append("\n".join(md) + f"\n\n{caption + ' ' if caption else ''}(CSV: [{name}.csv]({name}.csv))\n")

    def figure(self, name: str, caption: str) -> Path:
        """Reserve ``<name>.png`` (the caller draws it) and reference it in the report."""
        self.files.append(f"{name}.png")
        self.parts.append(f"![{caption}]({name}.png)\n\n*{caption}*\n")
        return self.dir / f"{name}.png"

    def signal_figure(self, name: str, caption: str, curves, tm: float, title: str) -> None:
        """A sensor-acceleration figure: one line per (t, signal, label), the stop at ``tm`` dashed."""
        plt = pyplot()
        fig, ax = plt.subplots(figsize=(8, 3.2))
        for t, sig, label in curves:
            ax.plot(t, sig, lw=0.8, label=label)
        ax.axvline(tm, color="k", ls="--", lw=1)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("acceleration (m/s²)")
        ax.set_title(title)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(self.figure(name, caption), dpi=100)
        plt.close(fig)

    def _write(self, relname: str, text: str) -> None:
        (self.dir / relname).write_text(text)
        self.files.append(relname)

    def save(self) -> None:
        self._write("report.md", "\n".join(self.parts))


#: the stamp taperarm writes into every report folder: what it wrote, and whether every item succeeded
MANIFEST = ".taperarm-report.json"


def read_manifest(directory) -> dict | None:
    """The stamp of a report folder, or None if ``directory`` holds none (or an unreadable one)."""

    try:
        data = json.loads((Path(directory) / MANIFEST).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or not isinstance(data.get("files"), list):
        return None
    return data


def check_output_directory(out, locked: bool = False) -> dict | None:
    """Refuse an output that is a file, or a directory holding anything but a report taperarm wrote.

    Allowed: an absent or empty directory (returns None), or a report folder: its stamp (:data:`MANIFEST`)
    lists every file in it (returns the stamp).  Anything else -- a folder without the stamp, a stamped folder
    with a file the stamp does not list -- is refused naming what was found, so ``--out .`` can never replace a
    working directory.  The folder is read under the lock of its parent that :func:`staged_directory` replaces
    it under (``locked``: the caller holds it), so a report being replaced by another run is never read half
    old, half new."""

    out = check_output_path(out, "output directory", directory=True)
    if locked:
        return _check_report_folder(out)
    with folder_lock(out.absolute().parent, timeout=None):
        return _check_report_folder(out)


def _check_report_folder(out: Path) -> dict | None:
    """:func:`check_output_directory` of the checked path ``out``."""
    if not out.is_dir():
        return None
    try:
        found = sorted(p.name for p in out.iterdir())
    except OSError as exc:
        raise TaperarmError(f"cannot read output directory {str(out)!r}: {exc.strerror or exc}") from None
    if not found:
        return None
    manifest = read_manifest(out)
    known = set(manifest["files"]) | {MANIFEST} if manifest else set()
    foreign = [name for name in found if name not in known]
    what = "holds files taperarm did not write" if manifest else "is not a taperarm report folder"
    if not foreign and manifest:
        foreign = _changed_files(out, manifest)
        what = "holds files changed since taperarm wrote them"
    if foreign:
        shown = ", ".join(foreign[:3]) + (f" and {len(foreign) - 3} more" if len(foreign) > 3 else "")
        raise TaperarmError(f"output directory {str(out)!r} {what} ({shown}): refusing to replace it "
                            "(choose a new directory, or a previous report's)")
    return manifest


def _file_sha256(path: Path) -> str | None:
    """The sha256 of the file ``path``, None if it is not a readable regular file."""
    try:
        if not path.is_file():
            return None
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None


def _changed_files(out: Path, manifest: dict) -> list[str]:
    """The files of a report folder whose content is not the one its stamp records (a report.md edited by
    hand is the user's now: a rerun must not replace it).  A stamp without digests vouches by name alone."""
    digests = manifest.get("sha256")
    if not isinstance(digests, dict):
        return []
    return [name for name in manifest["files"] if (out / name).exists()
            and _file_sha256(out / name) != digests.get(name)]


@contextlib.contextmanager
def staged_directory(out, manifest: dict | None = None):
    """Yield an empty staging directory next to ``out``; on success it replaces ``out``.

    ``out`` must pass :func:`check_output_directory` (checked again here, before the first byte is written, and
    once more just before the replacement: a folder filled by someone else during the run is never replaced).
    ``manifest`` (a dict, e.g. {"complete": bool, "failed": [...]}) is completed with the list of files and
    written as the folder's stamp, last, so a folder is a report only once everything else is in it.

    The staging folder is a scratch of ``out`` (:mod:`taperarm.core.files`: locked while it is filled, removed on
    any exception, Ctrl-C and SIGTERM included; one that a killed run left is removed by the next).  The
    replacement is one step where the system has one (:func:`taperarm.core.files.exchange_paths`: ``out`` is
    never missing), else two renames with the signals held back; it runs under a lock of the parent folder, so
    two runs into one ``out`` end with the complete report of one of them, never an error or a mix."""

    out = Path(out).resolve()
    check_output_directory(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage, lock = None, None
    try:
        with folder_lock(out.parent) as held:
            if held:
                remove_stale_scratch(out, "stage")
                if out.exists():  # the old report of a two-rename replacement that was killed: out is complete
                    remove_stale_scratch(out, "old")
            stage = Path(tempfile.mkdtemp(prefix=scratch_prefix(out, "stage"), dir=out.parent))
            lock = lock_scratch(stage)
        yield stage
        files = sorted(p.name for p in stage.iterdir())
        stamp = {**(manifest or {}), "files": files,
                 "sha256": {name: _file_sha256(stage / name) for name in files if (stage / name).is_file()}}
        (stage / MANIFEST).write_text(json.dumps(stamp, indent=1) + "\n")
        for name in files + [MANIFEST]:
            path = stage / name
            if path.is_file():
                os.chmod(path, new_file_mode())
        os.chmod(stage, new_dir_mode())
        garbage = _replace_folder(stage, out)
    except BaseException:
        if stage is not None:
            shutil.rmtree(stage, ignore_errors=True)
        raise
    finally:
        if lock is not None:
            release_scratch(lock)
    if garbage is not None:
        shutil.rmtree(garbage, ignore_errors=True)


def _replace_folder(stage: Path, out: Path) -> Path | None:
    """Put the complete folder ``stage`` at ``out`` (under the parent folder's lock, after a last
    :func:`check_output_directory`); returns the folder now holding the previous report (to remove), if any."""
    with folder_lock(out.parent, timeout=None):
        check_output_directory(out, locked=True)
        if not out.exists():
            os.rename(stage, out)
            return None
        if exchange_paths(stage, out):
            return stage
        old = Path(tempfile.mkdtemp(prefix=scratch_prefix(out, "old"), dir=out.parent))
        with signals.deferred():
            os.rename(out, old / out.name)
            try:
                os.rename(stage, out)
            except BaseException:
                os.rename(old / out.name, out)
                raise
        return old
