"""File output: atomic writes (a failed run never leaves a half-written file behind), the permissions the
umask gives (0644 files, 0755 folders under umask 022), and the checks every command runs on its output paths
before it computes anything (:func:`check_output_path`).

**Files taperarm wrote.**  An existing file at an output path is replaced only when taperarm wrote it: every
atomic write is recorded (its resolved path and the sha256 of its content) in a small journal,
``written.json`` in the state folder (``$TAPERARM_STATE_DIR``, else ``$XDG_STATE_HOME/taperarm``, else
``~/.local/state/taperarm``), and a file whose content is not the recorded one — a user's own file, or one of
ours edited since — is refused, so a rerun replaces its own outputs and nothing else.  The formats stay as
they are (no mark inside a CSV a controller reads); a file written where the journal cannot be kept (no state
folder: none of the variables set and no home directory) is refused on the next run, which says so.

**Scratch next to an output.**  A file is written as ``.<name>.taperarm-tmp.<random><suffix>`` and renamed onto
``<name>``; a report is staged in ``.<name>.taperarm-stage.<random>`` (:mod:`taperarm.study.report.document`).
The process that writes one holds a lock on it (``flock`` on its descriptor) until it is renamed or removed, and
removes it on any exception, Ctrl-C and SIGTERM included.  Only ``kill -9`` (or a crash) leaves one behind: the
next write of the same output removes the scratch of that output whose lock is free -- its writer has ended --
and that belongs to this user (:func:`remove_stale_scratch`, under a lock of the folder, so that a scratch
being made is never taken for a stale one).  Nothing else in the folder is touched."""
from __future__ import annotations

import contextlib
import csv
import ctypes
import errno
import fcntl
import hashlib
import json
import os
import io
import math
import re
import shutil
import stat
import sys
import tempfile
import threading
import time
from pathlib import Path
import tomllib

import numpy as np

from . import signals
from .errors import TaperarmError, counted
from .limits import check_cap


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def new_file_mode() -> int:
    """The mode ``open()`` gives a new file: 0o666 less the umask."""
    return 0o666 & ~_umask()


def new_dir_mode() -> int:
    """The mode ``mkdir()`` gives a new folder: 0o777 less the umask."""
    return 0o777 & ~_umask()


def same_file(a: Path, b: Path) -> bool:
    """``a`` and ``b`` name one file (the same resolved path, or an existing file under two names)."""
    try:
        return a.resolve() == b.resolve() or (a.exists() and b.exists() and os.path.samefile(a, b))
    except OSError:
        return False


#: entries kept in the journal of written files (the oldest are dropped first)
JOURNAL_ENTRIES = 10_000
#: a file larger than this is never taken for one of ours (its digest is not computed)
JOURNAL_MAX_BYTES = 1 << 30


def _state_dir() -> Path | None:
    """The state folder (module docstring); None when no variable names one and there is no home directory
    (``~`` not expandable: a folder named ``~`` in the working directory is never made)."""
    if os.environ.get("TAPERARM_STATE_DIR"):
        return Path(os.environ["TAPERARM_STATE_DIR"])
    if os.environ.get("XDG_STATE_HOME"):
        return Path(os.environ["XDG_STATE_HOME"]) / "taperarm"
    home = home_folder()
    return None if home is None else home / ".local" / "state" / "taperarm"


def home_folder() -> Path | None:
    """The user's home folder, or None when there is none (``~`` not expandable: a folder named ``~`` in the
    working directory is never made in its place)."""
    home = os.path.expanduser("~")
    return Path(home) if os.path.isabs(home) else None


def _digest(path: Path) -> str | None:
    try:
        if path.stat().st_size > JOURNAL_MAX_BYTES:
            return None
        h = hashlib.sha256()
        with open(path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
        return h.hexdigest()
    except OSError:
        return None


@contextlib.contextmanager
def _journal(update: bool):
    """The journal's entries {resolved path: sha256} (module docstring), under an exclusive lock; with ``update``
    the dict as left by the block is written back (atomically).  An unusable state folder gives an empty,
    unsaved journal."""
    folder = _state_dir()
    try:
        if folder is None:
            raise FileNotFoundError("no state folder")
        folder.mkdir(parents=True, exist_ok=True)
        lock = open(folder / "written.lock", "a")
    except OSError:
        yield {}
        return
    with lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        path = folder / "written.json"
        try:
            entries = json.loads(path.read_text())
            entries = entries if isinstance(entries, dict) else {}
        except (OSError, ValueError):
            entries = {}
        yield entries
        if update:
            keep = dict(list(entries.items())[-JOURNAL_ENTRIES:])
            for stale in folder.glob(".written.*"):  # under the lock: left by a writer killed in mid-write
                with contextlib.suppress(OSError):
                    stale.unlink()
            with contextlib.suppress(OSError):
                fd, tmp = tempfile.mkstemp(dir=folder, prefix=".written.")
                with os.fdopen(fd, "w") as fh:
                    json.dump(keep, fh)
                os.replace(tmp, path)


def record_written(path) -> None:
    """Note ``path`` (just written) as a file of taperarm's: a later run may replace it."""
    path = Path(path).resolve()
    digest = _digest(path)
    if digest is None:
        return
    with _journal(update=True) as entries:
        entries.pop(str(path), None)  # re-inserted last: the newest entries are kept
        entries[str(path)] = digest


def written_by_taperarm(path) -> bool:
    """True if the file ``path`` holds what taperarm last wrote there (:func:`record_written`)."""
    path = Path(path).resolve()
    with _journal(update=False) as entries:
        recorded = entries.get(str(path))
    return recorded is not None and recorded == _digest(path)


def check_output_path(path, what: str = "output", inputs=(), suffixes=None, directory: bool = False,
                      foreign: bool = True) -> Path:
    """Refuse, before any work, an output path that cannot be written: one line naming the path.

    ``path`` must not be an existing directory (unless ``directory``: then it must not be a file), its nearest
    existing parent must be a writable directory (a parent that is a file, /proc, a read-only place are refused),
    it must not be one of ``inputs`` (the command's own input files: an output never overwrites them), with
    ``suffixes`` must end in one of them, and an existing file there must be one taperarm wrote (module
    docstring; ``foreign=False``: the caller has its own rule, as a sweep's results file).  Nothing is created."""
    text = str(path)
    path = Path(text)
    if suffixes and path.suffix.lower() not in suffixes:
        raise TaperarmError(f"{what} {text!r} must end in {' or '.join(suffixes)}")
    if not directory and (path.is_dir() or text.endswith(os.sep)):
        raise TaperarmError(f"{what} {text!r} is a directory, not a file")
    if directory and path.exists() and not path.is_dir():
        raise TaperarmError(f"{what} {text!r} exists and is not a directory")
    for item in inputs:
        if item is not None and same_file(path, Path(str(item))):
            raise TaperarmError(f"{what} {text!r} is an input of this command: refusing to overwrite it")
    if foreign and not directory and path.is_file() and not written_by_taperarm(path):
        unkept = " (no record of taperarm's files is kept: no home directory; set TAPERARM_STATE_DIR)" \
            if _state_dir() is None else ""
        raise TaperarmError(f"{what} {text!r} exists and was not written by taperarm (or was changed since): "
                            f"refusing to replace it; remove it or choose another path{unkept}")
    parent = path.absolute().parent
    while not parent.exists():
        if parent.is_symlink():
            raise TaperarmError(f"{what} {text!r}: {parent} is a broken link")
        parent = parent.parent
    if not parent.is_dir():
        raise TaperarmError(f"{what} {text!r}: {parent} is a file, not a directory")
    try:
        _probe_writable(parent)
    except OSError as exc:
        raise TaperarmError(f"{what} {text!r}: cannot write in {parent}: {exc.strerror or exc}") from None
    return path


def _probe_writable(folder: Path) -> None:
    """Raise the OSError of a file that cannot be made in ``folder``.  The probe is an unnamed file (O_TMPFILE)
    where the system has them, so that no kill leaves it behind; elsewhere a named one, removed at once."""
    if hasattr(os, "O_TMPFILE"):
        try:
            os.close(os.open(folder, os.O_TMPFILE | os.O_WRONLY, 0o600))
            return
        except OSError as exc:
            if exc.errno not in (errno.EOPNOTSUPP, errno.EISDIR, errno.EINVAL):
                raise
    fd, probe = tempfile.mkstemp(dir=folder, prefix=".taperarm-probe.")
    os.close(fd)
    os.unlink(probe)


#: the mark of taperarm's scratch next to an output (module docstring)
SCRATCH_MARK = "taperarm-"
#: the random part of a name of ``tempfile.mkstemp`` / ``mkdtemp``
_RANDOM = "[a-z0-9_]{8}"


def scratch_prefix(path: Path, kind: str) -> str:
    """The start of the names of the scratch of ``kind`` ("tmp", "stage", "old") for the output ``path``."""
    return f".{Path(path).name}.{SCRATCH_MARK}{kind}."


@contextlib.contextmanager
def folder_lock(folder: Path, timeout: float | None = 5.0):
    """Hold an exclusive lock of ``folder`` itself (``flock`` on its descriptor: no lock file is added to it);
    yields whether it is held: False where the folder cannot be opened or locked, or when another holder keeps
    it longer than ``timeout`` seconds (None: wait as long as it takes) -- then nothing that needs the lock is
    done.  Re-entrant in one thread: a folder this thread holds already (or a staging folder this process
    holds, :func:`lock_scratch`) is not locked a second time, which would wait for itself."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        yield False
        return
    key = None
    try:
        st = os.fstat(fd)
        here = (st.st_dev, st.st_ino)
        if here in _HELD_SCRATCH.values() or _HELD_FOLDERS.get(here) == threading.get_ident():
            yield True
            return
        held = False
        start = time.monotonic()
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | (0 if timeout is None else fcntl.LOCK_NB))
                held = True
                break
            except BlockingIOError:
                if time.monotonic() - start > timeout:
                    break
                time.sleep(0.01)
            except OSError:
                break
        if held:
            key = here
            _HELD_FOLDERS[key] = threading.get_ident()
        yield held
    finally:
        if key is not None:
            _HELD_FOLDERS.pop(key, None)
        os.close(fd)


#: the folders that :func:`folder_lock` holds in this process: {(device, inode): thread}
_HELD_FOLDERS: dict[tuple[int, int], int] = {}
#: the scratch this process holds the lock of: {descriptor: (device, inode)}.  The lock of a staging folder is
#: the one :func:`folder_lock` takes of it, so the atomic writes into it take no second one (which would wait
#: for this process itself)
_HELD_SCRATCH: dict[int, tuple[int, int]] = {}


def lock_scratch(path) -> int:
    """A descriptor of the new scratch file or folder ``path`` holding its lock (module docstring); give it to
    :func:`release_scratch` when the scratch is renamed or removed."""
    fd = os.open(path, os.O_RDONLY)
    with contextlib.suppress(OSError):  # a file system without locks: the scratch is then never taken for stale
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    st = os.fstat(fd)
    _HELD_SCRATCH[fd] = (st.st_dev, st.st_ino)
    return fd


def release_scratch(fd: int) -> None:
    """Release the lock of :func:`lock_scratch`'s descriptor ``fd`` (and close it)."""
    _HELD_SCRATCH.pop(fd, None)
    os.close(fd)


def remove_stale_scratch(path: Path, kind: str, suffix: str = "") -> list[str]:
    """Remove the scratch of ``kind`` of the output ``path`` (``.<name>.taperarm-<kind>.<random><suffix>``) that
    its writer left: a regular file (a folder, for "stage" and "old") of this user whose lock is free.  Call it
    holding :func:`folder_lock` of the folder.  Returns the names removed."""
    path = Path(path)
    folder = path.parent
    pattern = re.compile(re.escape(scratch_prefix(path, kind)) + _RANDOM + re.escape(suffix))
    directory = kind != "tmp"
    removed = []
    try:
        entries = [e.name for e in os.scandir(folder) if pattern.fullmatch(e.name)]
    except OSError:
        return removed
    for name in entries:
        try:
            fd = os.open(folder / name, os.O_RDONLY | os.O_NOFOLLOW)
        except OSError:
            continue
        try:
            st = os.fstat(fd)
            kind_ok = stat.S_ISDIR(st.st_mode) if directory else stat.S_ISREG(st.st_mode)
            if not kind_ok or st.st_uid != os.getuid():
                continue
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                continue  # its writer runs (or the file system has no locks: then it is kept)
            if directory:
                shutil.rmtree(folder / name, ignore_errors=True)
            else:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(folder / name)
            removed.append(name)
        finally:
            os.close(fd)
    return removed


#: renameat2's flag that swaps two paths (linux/fs.h), and the "current folder" of the *at calls
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def exchange_paths(a, b) -> bool:
    """Swap the files or folders ``a`` and ``b`` in one step (Linux ``renameat2(RENAME_EXCHANGE)``): there is
    no moment at which either name is missing.  False where the system or the file system has no such call
    (then nothing is changed); another failure is its OSError."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        call = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return False
    call.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    call.restype = ctypes.c_int
    if call(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.ENOSYS, errno.EINVAL, errno.EOPNOTSUPP):
        return False
    raise OSError(code, os.strerror(code), str(a))


def _new_scratch(path: Path, suffix: str) -> tuple[str, int]:
    """(name, descriptor holding its lock) of a new scratch file ``.<name>.taperarm-tmp.<random><suffix>`` next
    to the output ``path`` (module docstring), the scratch of ``path`` that a killed run left removed first."""
    with folder_lock(path.parent) as held:
        if held:
            remove_stale_scratch(path, "tmp", suffix)
        made, tmp = tempfile.mkstemp(dir=path.parent, prefix=scratch_prefix(path, "tmp"), suffix=suffix)
        os.close(made)
        try:
            return tmp, lock_scratch(tmp)
        except BaseException:
            os.unlink(tmp)
            raise


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike):
    """Yield a temporary path next to ``path``; on success it is renamed onto ``path``.

    Use for writers that want a file name (``savefig``, ``np.savetxt``).  On any exception the
    temporary file is removed and ``path`` is left as it was.  The file gets the umask's mode (see
    :func:`new_file_mode`), not the 0600 of a temporary file; an OSError is one line naming ``path``.  The
    temporary file is a scratch of ``path`` (module docstring): locked while it is written, and the scratch of
    ``path`` that a killed run left is removed first."""
    path = Path(path)
    suffix = path.suffix or ".tmp"
    tmp, fd = None, None
    try:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp, fd = _new_scratch(path, suffix)
        except OSError as exc:
            raise TaperarmError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
        yield Path(tmp)
        os.chmod(tmp, new_file_mode())
        with signals.deferred():  # a file in place is in the journal too: else the next run would refuse it
            os.replace(tmp, path)
            tmp = None
            with contextlib.suppress(OSError):  # an unusable journal: the file is still written (module docstring)
                record_written(path)
    except BaseException as exc:
        if tmp is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
        if isinstance(exc, OSError) and not isinstance(exc, TaperarmError):
            raise TaperarmError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
        raise
    finally:
        if fd is not None:
            release_scratch(fd)  # the scratch's lock, held until it is renamed or removed


def write_text_atomic(path: str | os.PathLike, text: str) -> None:
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text)


def create_text_file(path: str | os.PathLike, text: str) -> bool:
    """Make the new file ``path`` holding ``text`` whole in one step, as :func:`write_text_atomic` does, but
    never over a file that is there: False, nothing changed, when one is (made by another process meanwhile:
    two processes that both found no file get one file, the first one's, not one each).  The file is a hard link
    of the written scratch; where the file system has none, it is made exclusively and then written."""
    path = Path(path)
    suffix = path.suffix or ".tmp"
    tmp, fd = None, None
    try:
        tmp, fd = _new_scratch(path, suffix)
        Path(tmp).write_text(text)
        os.chmod(tmp, new_file_mode())
        try:
            os.link(tmp, path)
        except FileExistsError:
            return False
        except OSError:  # no hard links here
            try:
                out = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            except FileExistsError:
                return False
            with os.fdopen(out, "w") as fh:
                fh.write(text)
        with contextlib.suppress(OSError):
            record_written(path)
        return True
    except OSError as exc:
        raise TaperarmError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
    finally:
        if tmp is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
        if fd is not None:
            release_scratch(fd)


def read_capped_text(path: Path, what: str, cap_name: str) -> str:
    """The text of the input file ``path`` (a ``what``: "profile", "record"), refused in one line when it is
    not a regular text file or exceeds the caps ``<cap_name>_BYTES`` and ``<cap_name>_SAMPLES`` (its rows below the
    header line)."""

    path = Path(path)
    try:
        if path.exists() and not path.is_file():
            raise TaperarmError(f"cannot read {what} {str(path)!r}: not a regular file")
        check_cap(f"{cap_name}_BYTES", path.stat().st_size, f"{path}: size in bytes")
        text = path.read_text(encoding="utf-8-sig")  # a byte-order mark (Excel's "CSV UTF-8") is not text
    except OSError as exc:
        raise TaperarmError(f"cannot read {what} {str(path)!r}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise TaperarmError(f"{path}: not a text (CSV) file") from None
    lines = text.count("\n") + (1 if text and not text.endswith("\n") else 0)
    check_cap(f"{cap_name}_SAMPLES", max(0, lines - 1), f"{path}: rows of the {what}")  # the header not counted
    return text


def read_csv_columns(path: Path, text: str, choose, not_finite: str = ""):
    """(header, chosen names, (m, k) floats) of the CSV ``text`` of the file ``path``, or None when it has no row.

    The first row is the header; ``choose(header)`` returns the names and indices of the k columns to keep (and
    refuses a header without them).  The rows are read one at a time into one float array, so a file of many
    columns is never held as one Python string per field.  Blank rows at the end are no rows; any other row must
    have the header's number of values, each kept value a finite number (``not_finite``: advice added to that
    refusal).  Every problem is one :class:`TaperarmError` naming the line (the header is line 1)."""
    reader = csv.reader(io.StringIO(text))
    header, names, idx = None, (), []
    data = np.empty((0, 0))
    m, blank = 0, None  # rows kept; the first blank row not yet followed by a row of values: (line, its values)
    try:
        for line, row in enumerate(reader, start=1):
            if header is None:
                header = [c.strip() for c in row]
                names, idx = choose(header)
                data = np.empty((text.count("\n") + 1, len(names)))  # an upper bound of the rows
                continue
            if not any(c.strip() for c in row):
                blank = blank or (line, len(row))
                continue
            if blank is not None or len(row) != len(header):
                where, values = blank or (line, len(row))
                raise TaperarmError(f"{path}: line {where} has {counted(values, 'value')}, the header {len(header)}")
            for j, (name, i) in enumerate(zip(names, idx)):
                try:
                    x = float(row[i])
                except ValueError:
                    raise TaperarmError(f"{path}: line {line}, column {name}: not a number: {row[i].strip()!r}") \
                        from None
                if not math.isfinite(x):
                    raise TaperarmError(f"{path}: line {line}, column {name}: {row[i].strip()} is not a finite "
                                        f"number{not_finite}")
                data[m, j] = x
            m += 1
    except csv.Error as exc:
        raise TaperarmError(f"{path}: line {reader.line_num}: not a CSV row ({exc})") from None
    return None if header is None else (header, tuple(names), data[:m])


def load_toml_file(path, what: str) -> dict:
    """The tables of the TOML input file ``path`` (a ``what``: "grid file", "records file"), refused in one line
    when it is missing or not valid TOML."""

    path = Path(path)
    if not path.is_file():
        raise TaperarmError(f"{what} not found: {path}")
    try:
        return tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise TaperarmError(f"{path}: invalid TOML: {str(exc).splitlines()[0]}") from None
