"""Results of a sweep, streamed as rows finish and resumable after a kill.

* ``.csv``: each finished row is appended to the output file itself as one complete line (one ``write`` of the
  whole line, flushed and fsync'ed), so a killed sweep leaves every finished row readable; a partial last line
  (a kill in the middle of a write) is cut off at the restart.
* ``.parquet``: Parquet files are only valid once their footer is written, so rows stream into a journal
  ``<out>.partial.csv`` (as above) and the Parquet file is written atomically (:mod:`taperarm.core.files`) from it when
  the sweep completes; the journal is then removed.

Next to the output, ``<out>.sweep.json`` records the digests of the grid (settings and axes) and of the resolved
system's content, the taperarm version and the columns: restarting with all of them the same skips the rows
already present; a different grid, an edited system file or another taperarm version is refused naming which
changed (one line, no file touched), since the rows present would not be the rows this run computes.  The rows
present are checked too: a ``row`` that is not an index of the grid, a row twice or a line of another length than
the header is refused, and the journal is locked while a sweep appends to it (a second sweep into one ``--out``
would append every missing row again).  A new journal starts as its header line, made whole in one step and never
over another sweep's (:func:`taperarm.core.files.create_text_file`, which notes it as taperarm's) before the
record: a sweep stopped in between leaves that line alone, which the next run takes as its own.

The record also lists the views drawn from the results (``taperarm sweep --plot``, :func:`record_views`): a run
that appends rows removes them first (:meth:`ResultStore.drop_views`), since they would show fewer rows than the
file; ``--plot`` draws them again once the run is complete.
"""
from __future__ import annotations

import contextlib
import csv
import fcntl
import io
import json
import math
import numbers
import os
from pathlib import Path
import hashlib

import taperarm
from taperarm.core.errors import TaperarmError
from taperarm.core.files import atomic_path, create_text_file, write_text_atomic, written_by_taperarm
from taperarm.core.limits import file_path
from taperarm.model.system import System
from .grid import Grid
from taperarm.model.system_edit import system_to_dict


FORMATS = (".csv", ".parquet")


def _format_value(v) -> str:
    if isinstance(v, numbers.Integral) and not isinstance(v, bool):
        return str(int(v))
    if isinstance(v, numbers.Real) and not isinstance(v, bool):
        return "nan" if math.isnan(v) else repr(float(v))
    return str(v)


def _parse_value(text: str):
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    return text


def read_csv_rows(path: Path) -> list[dict]:
    """The rows of a results CSV as dicts, refused in one line when it is not text or a row has another number of
    fields than the header (a file of another program, or one edited by hand)."""
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            rows = []
            for r in reader:
                if None in r or None in r.values():
                    raise TaperarmError(f"{path}: line {reader.line_num} has another number of fields than the "
                                        f"header ({len(reader.fieldnames)}): not a results file of taperarm sweep")
                rows.append({k: _parse_value(v) for k, v in r.items()})
            return rows
    except UnicodeDecodeError:
        raise TaperarmError(f"{path}: not a text (CSV) file") from None
    except csv.Error as exc:
        raise TaperarmError(f"{path}: not a CSV file ({exc})") from None


def _read_parquet(path: Path) -> list[dict]:
    try:  # the optional extra taperarm[sweep]
        import pyarrow
        import pyarrow.parquet as pq
    except ImportError:
        raise TaperarmError("reading .parquet needs pyarrow: pip install 'taperarm[sweep]'") from None
    try:
        return pq.read_table(path).to_pylist()
    except (pyarrow.ArrowException, OSError) as exc:
        raise TaperarmError(f"{path}: not a readable Parquet file ({str(exc).splitlines()[0]})") from None


def read_results(path) -> list[dict]:
    """Rows of a results file (.csv or .parquet) as dicts; a file without the ``row`` and ``status`` columns of a
    sweep's results, or with a ``row`` that is not an index, is refused in one line."""
    path = file_path("results file", path)
    if not path.is_file():
        raise TaperarmError(f"results file not found: {path}")
    rows = _read_parquet(path) if path.suffix == ".parquet" else read_csv_rows(path)
    for i, r in enumerate(rows, start=1):
        missing = [c for c in ("row", "status") if c not in r]
        if missing:
            raise TaperarmError(f"{path}: no column {missing[0]!r}: not a results file of taperarm sweep")
        if isinstance(r["row"], bool) or not isinstance(r["row"], int) or r["row"] < 0:
            raise TaperarmError(f"{path}: result {i}: row must be an index >= 0 of the grid, got {r['row']!r}")
    return rows


#: the descriptors of the locked journals of this process
_LOCKED: set[int] = set()


def _close_inherited_locks() -> None:
    """In a forked worker: drop the copies of the journals' descriptors, so that a worker outliving a killed
    sweep does not keep its journal locked."""
    for fd in _LOCKED:
        with contextlib.suppress(OSError):
            os.close(fd)
    _LOCKED.clear()


os.register_at_fork(after_in_child=_close_inherited_locks)


def _open_locked(path: Path) -> int:
    """A descriptor appending to ``path`` (created if absent) under an exclusive lock: two sweeps into one
    results file would each compute and append every missing row.  A second sweep is refused in one line."""
    fd = os.open(path, os.O_RDWR | os.O_APPEND | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise TaperarmError(f"{path}: another taperarm sweep is writing into it; wait for it to finish or choose "
                            "another --out") from None
    try:
        same = os.path.samestat(os.fstat(fd), os.stat(path))
    except FileNotFoundError:
        same = False
    if not same:  # removed or replaced between the open and the lock: a sweep of this --out has just finished
        os.close(fd)
        raise TaperarmError(f"{path}: replaced by another taperarm sweep while this one opened it; run again")
    _LOCKED.add(fd)
    return fd


def _csv_line(values) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(values)
    return buf.getvalue()


def _started_here(path: Path, columns: list[str]) -> bool:
    """True if ``path`` is the results file (or journal) of a sweep of these ``columns`` stopped before its
    record was written: the header line alone, as taperarm wrote it.  It holds no row, so the sweep takes it."""
    try:
        return path.read_text() == _csv_line(columns) and written_by_taperarm(path)
    except (OSError, UnicodeDecodeError):
        return False


class _CsvAppender:
    def __init__(self, path: Path, columns: list[str]):
        self.path, self.columns = path, columns
        if not path.exists():  # made whole, never over another sweep's, noted as taperarm's: see _started_here
            create_text_file(path, _csv_line(columns))
        self.fd = _open_locked(path)
        try:  # the header is checked before anything is changed
            with open(path, newline="") as fh:
                header = next(csv.reader(fh), None)
            if header is not None and header != columns:
                raise TaperarmError(f"{path}: columns differ from this grid's; remove it or choose another --out")
            self._cut_partial_line()
            if os.fstat(self.fd).st_size == 0:
                self._write(columns)
        except BaseException:
            self.close()
            raise

    def _cut_partial_line(self) -> None:
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            os.ftruncate(self.fd, data.rfind(b"\n") + 1)

    def _write(self, values) -> None:
        os.write(self.fd, _csv_line(values).encode())
        os.fsync(self.fd)

    def done_rows(self) -> list[dict]:
        return read_results(self.path)

    def append(self, row: dict) -> None:
        self._write([_format_value(row[c]) for c in self.columns])

    def close(self) -> None:
        if self.fd is not None:
            _LOCKED.discard(self.fd)
            os.close(self.fd)
            self.fd = None


def done_rows(rows: list[dict], n_rows: int, path) -> set[int]:
    """The row indices of the results ``rows`` of ``path``, refused in one line when one is not a row of this
    grid (``0 .. n_rows - 1``) or appears twice: the file holds rows this run would not compute."""
    done: set[int] = set()
    for r in rows:
        i = r["row"]
        if i >= n_rows:
            raise TaperarmError(f"{path}: row {i} is not a row of this grid (0 .. {n_rows - 1}); remove it or "
                                "choose another --out")
        if i in done:
            raise TaperarmError(f"{path}: row {i} appears twice; remove it or choose another --out")
        done.add(i)
    return done


def _meta_path(out: Path) -> Path:
    """The record of the results file ``out``: ``<out>.sweep.json``."""
    return out.with_name(out.name + ".sweep.json")


def record_views(out, paths) -> None:
    """Note the views ``paths`` just drawn from the results file ``out`` in its record, so that a sweep that
    appends rows to it later removes them before the first row (:meth:`ResultStore.drop_views`).  Results
    without a record (not a sweep's) keep none."""
    meta_path = _meta_path(file_path("results file", out))
    try:
        meta = json.loads(meta_path.read_text())
    except (OSError, ValueError):
        return
    if not isinstance(meta, dict):
        return
    views = meta.get("views")
    views = [v for v in views if isinstance(v, str)] if isinstance(views, list) else []
    for path in paths:
        name = str(Path(path).resolve())
        if name not in views:
            views.append(name)
    write_text_atomic(meta_path, json.dumps({**meta, "views": views}, indent=1) + "\n")


def system_digest(system) -> str:
    """sha256 of a system's content (every value, as the model reads it): a results file belongs to one."""


    return hashlib.sha256(json.dumps(system_to_dict(system), sort_keys=True).encode()).hexdigest()


class ResultStore:
    """``store = ResultStore(out, grid)``; ``store.done`` (row indices present); ``store.append(row)``;
    ``store.finish()`` when every row is in (writes the Parquet file); ``store.close()``."""

    def __init__(self, out, grid, system):
        self.out = file_path("results file", out)
        if not isinstance(grid, Grid):
            raise TaperarmError(f"grid must be a Grid (taperarm.study.sweep.grid.load_grid), got {grid!r}")
        if not isinstance(system, System):
            raise TaperarmError(f"system must be the grid's System (grid.base_system()), got {system!r}")
        if self.out.suffix not in FORMATS:
            raise TaperarmError(f"results file must end in .csv or .parquet, got {str(out)!r}")
        if self.out.suffix == ".parquet":
            try:  # the optional extra taperarm[sweep]: refuse before any row is computed
                import pyarrow  # noqa: F401
            except ImportError:
                raise TaperarmError("writing .parquet needs pyarrow: pip install 'taperarm[sweep]' (or use .csv)") \
                    from None
        self.columns = grid.columns()
        self.meta_path = _meta_path(self.out)
        meta = {"grid_sha256": grid.digest(), "system_sha256": system_digest(system),
                "taperarm": taperarm.__version__,
                "grid": grid.source, "system": system.source, "rows": len(grid), "columns": self.columns}
        self.journal = self.out if self.out.suffix == ".csv" else self.out.with_name(self.out.name + ".partial.csv")
        if self.meta_path.exists():
            try:
                old = json.loads(self.meta_path.read_text())
            except (OSError, ValueError):
                raise TaperarmError(f"{self.meta_path}: unreadable; remove it with {self.out} or choose another "
                                    "--out") from None
            if not isinstance(old, dict) or not {"grid_sha256", "system_sha256", "taperarm"} <= old.keys():
                raise TaperarmError(f"{self.meta_path} exists but was not written by taperarm sweep; choose another "
                                    "--out")
            for key, what in (("grid_sha256", f"another grid ({old.get('grid')})"),
                              ("system_sha256", f"another content of the system {old.get('system') or grid.system} "
                                                "(the system file changed since)"),
                              ("taperarm", f"taperarm {old.get('taperarm') or 'of an earlier version'}, this is "
                                           f"{taperarm.__version__}")):
                if old.get(key) != meta[key]:
                    raise TaperarmError(f"{self.out} holds the results of {what}: its rows would not be this "
                                        "run's; remove it or choose another --out")
            views = old.get("views", [])
            meta["views"] = [v for v in views if isinstance(v, str)] if isinstance(views, list) else []
        else:
            for path in {self.out, self.journal}:
                if path.exists() and not (path == self.journal and _started_here(path, self.columns)):
                    raise TaperarmError(f"{path} exists but was not written by taperarm sweep; choose another --out")
        self.out.parent.mkdir(parents=True, exist_ok=True)
        if self.out.suffix == ".parquet" and self.out.exists():  # complete: written only at the end
            self._appender = None
            self.done = done_rows(read_results(self.out), len(grid), self.out)
        else:  # its checks come before the record of this run is written
            self._appender = _CsvAppender(self.journal, self.columns)
        try:  # a failure or Ctrl-C from here on releases the journal's lock (a rerun in this process may take it)
            if self._appender is not None:
                self.done = done_rows(self._appender.done_rows(), len(grid), self.journal)
            self._meta = meta
            write_text_atomic(self.meta_path, json.dumps(meta, indent=1) + "\n")
        except BaseException:
            self.close()
            raise

    def drop_views(self) -> None:
        """Remove the views drawn from these results (:func:`record_views`) before rows are appended: each
        would show fewer rows than the file.  The files are removed before the record forgets them (a kill in
        between leaves names of missing files, never a view left behind); a file that taperarm did not write
        there (put in its place since) is kept."""
        views = self._meta.get("views") or []
        for view in views:
            if written_by_taperarm(view):
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(view)
        if views:
            self._meta = {**self._meta, "views": []}
            write_text_atomic(self.meta_path, json.dumps(self._meta, indent=1) + "\n")

    def append(self, row: dict) -> None:
        self._appender.append(row)
        self.done.add(int(row["row"]))

    def finish(self) -> None:
        """All rows are in: for Parquet, write the file (rows in grid order) and drop the journal."""
        if self.out.suffix != ".parquet" or self._appender is None:
            return
        import pyarrow as pa  # the optional extra, checked in __init__
        import pyarrow.parquet as pq

        rows = sorted(read_csv_rows(self.journal), key=lambda r: int(r["row"]))
        table = pa.table({c: [r[c] if c != "status" else str(r[c]) for r in rows] for c in self.columns})
        with atomic_path(self.out) as tmp:
            pq.write_table(table, tmp)
        self.journal.unlink()  # under the lock: a sweep waiting for it sees the journal gone
        self.close()

    def close(self) -> None:
        if self._appender is not None:
            self._appender.close()
