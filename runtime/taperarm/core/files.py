"""File output: atomic writes (a failed run never leaves a half-written file behind), the permissions the
umask gives (0644 files, 0755 folders under umask 022), and the checks every command runs on its output paths
before it computes anything (:func:`check_output_path`)."""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
import tomllib

from .errors import TaperarmError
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


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve() or (a.exists() and b.exists() and os.path.samefile(a, b))
    except OSError:
        return False


def check_output_path(path, what: str = "output", inputs=(), suffixes=None, directory: bool = False) -> Path:
    """Refuse, before any work, an output path that cannot be written: one line naming the path.

    ``path`` must not be an existing directory (unless ``directory``: then it must not be a file), its nearest
    existing parent must be a writable directory (a parent that is a file, /proc, a read-only place are refused),
    it must not be one of ``inputs`` (the command's own input files: an output never overwrites them) and, with
    ``suffixes``, must end in one of them.  Nothing is created."""
    text = str(path)
    path = Path(text)
    if suffixes and path.suffix.lower() not in suffixes:
        raise TaperarmError(f"{what} {text!r} must end in {' or '.join(suffixes)}")
    if not directory and (path.is_dir() or text.endswith(os.sep)):
        raise TaperarmError(f"{what} {text!r} is a directory, not a file")
    if directory and path.exists() and not path.is_dir():
        raise TaperarmError(f"{what} {text!r} exists and is not a directory")
    for item in inputs:
        if item is not None and _same_file(path, Path(str(item))):
            raise TaperarmError(f"{what} {text!r} is an input of this command: refusing to overwrite it")
    parent = path.absolute().parent
    while not parent.exists():
        if parent.is_symlink():
            raise TaperarmError(f"{what} {text!r}: {parent} is a broken link")
        parent = parent.parent
    if not parent.is_dir():
        raise TaperarmError(f"{what} {text!r}: {parent} is a file, not a directory")
    try:
        fd, probe = tempfile.mkstemp(dir=parent, prefix=".taperarm-probe.")
    except OSError as exc:
        raise TaperarmError(f"{what} {text!r}: cannot write in {parent}: {exc.strerror or exc}") from None
    os.close(fd)
    os.unlink(probe)
    return path


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike):
    """Yield a temporary path next to ``path``; on success it is renamed onto ``path``.

    Use for writers that want a file name (``savefig``, ``np.savetxt``).  On any exception the
    temporary file is removed and ``path`` is left as it was.  The file gets the umask's mode (see
    :func:`new_file_mode`), not the 0600 of a temporary file; an OSError is one line naming ``path``."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix or ".tmp")
    except OSError as exc:
        raise TaperarmError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, new_file_mode())
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(exc, OSError) and not isinstance(exc, TaperarmError):
            raise TaperarmError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from None
        raise


def write_text_atomic(path: str | os.PathLike, text: str) -> None:
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text)


def read_capped_text(path: Path, what: str, cap_name: str) -> str:
    """The text of the input file ``path`` (a ``what``: "profile", "record"), refused in one line when it is
    not a regular text file or exceeds the caps ``<cap_name>_BYTES`` and ``<cap_name>_SAMPLES`` (its rows)."""

    path = Path(path)
    try:
        if path.exists() and not path.is_file():
            raise TaperarmError(f"cannot read {what} {str(path)!r}: not a regular file")
        check_cap(f"{cap_name}_BYTES", path.stat().st_size, f"{path}: size in bytes")
        text = path.read_text()
    except OSError as exc:
        raise TaperarmError(f"cannot read {what} {str(path)!r}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise TaperarmError(f"{path}: not a text (CSV) file") from None
    check_cap(f"{cap_name}_SAMPLES", text.count("\n"), f"{path}: rows of the {what}")
    return text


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
