"""The one compile cache of the package: C source in, a cached shared library out.

Used by the generated element kernels (:mod:`taperarm.model.kernels`) and, through :func:`load_library`, by the
compiled loops: the Newmark step loop (:mod:`taperarm.transient.newmark_fast`), the reduced engine
(:mod:`taperarm.transient.reduced_engine`) and the subspace iteration (:mod:`taperarm.modal.subspace`).  Cache: ``$TAPERARM_CACHE`` or ``~/.cache/taperarm``; a library's file
name carries a hash of the C source, the compiler, its version and the flags, because ``casadi.external`` and
``ctypes`` do not reload a library rebuilt at the same path in one process.  ``TAPERARM_NO_COMPILE=1`` makes
:func:`compiler` answer None, so every user falls back to its in-process path.

**A cached library vouches for itself.**  Each ends in a trailer, :data:`TRAILER_MARK` and the sha256 of the
bytes before it (the dynamic loader ignores bytes after the ELF's own), written before the library is renamed
into place.  A library whose trailer is missing or wrong -- truncated by a full disk, overwritten, left by a
killed copy -- is never loaded (a truncated one would crash the process with SIGBUS on first use): it is
compiled again and replaced.  Processes that compile one library at the same time each rename a complete
library into place, so every one loads a complete library.  A cache folder that cannot be written (read-only,
no home directory and no ``$TAPERARM_CACHE``) is an OSError: the callers fall back to their in-process path in
one line on stderr.
"""
from __future__ import annotations

import contextlib
import ctypes
import errno
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import time
from importlib import resources
from pathlib import Path

from .files import home_folder

CFLAGS = ["-O2", "-fPIC", "-shared"]

#: what precedes the sha256 (32 bytes) at the end of a cached library
TRAILER_MARK = b"\0taperarm-jit-sha256\0"
#: the build folders (``.build-<random>``) in the cache older than this (seconds) were left by a killed build
STALE_BUILD_SECONDS = 3600


def cache_dir() -> Path:
    """``$TAPERARM_CACHE``, else ``~/.cache/taperarm``; an OSError when neither names a folder (no home)."""
    if os.environ.get("TAPERARM_CACHE"):
        return Path(os.environ["TAPERARM_CACHE"])
    home = home_folder()
    if home is None:
        raise OSError(errno.ENOENT, "no compile cache: no home directory (set TAPERARM_CACHE)")
    return home / ".cache" / "taperarm"


def compiler() -> str | None:
    """The C compiler to use: $CC, else gcc, else cc; None when there is none or ``TAPERARM_NO_COMPILE=1``."""
    if os.environ.get("TAPERARM_NO_COMPILE") == "1":
        return None
    return os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")


def verified(lib: Path) -> bool:
    """True if the cached library ``lib`` ends in its trailer (module docstring) and the bytes before it are the
    ones it names."""
    try:
        data = lib.read_bytes()
    except OSError:
        return False
    size = len(TRAILER_MARK) + 32
    if len(data) <= size or data[-size:-32] != TRAILER_MARK:
        return False
    return hashlib.sha256(data[:-size]).digest() == data[-32:]


def _remove_stale_builds(folder: Path) -> None:
    """Remove the build folders of the cache that a killed build left (older than :data:`STALE_BUILD_SECONDS`)."""
    now = time.time()
    with contextlib.suppress(OSError):
        for entry in os.scandir(folder):
            if entry.name.startswith(".build-") and entry.is_dir(follow_symlinks=False):
                with contextlib.suppress(OSError):
                    if now - entry.stat(follow_symlinks=False).st_mtime > STALE_BUILD_SECONDS:
                        shutil.rmtree(entry.path, ignore_errors=True)


def compile_library(c_source: bytes, file_name: str, cc: str, flags: list[str] = CFLAGS) -> Path:
    """The shared library of the C source ``c_source`` (written as ``file_name``), compiled once with ``cc``
    and ``flags`` into the cache as ``lib<stem>_<hash>.so``; a cached one that is not intact is compiled
    again (module docstring)."""
    version = subprocess.run([cc, "--version"], capture_output=True, text=True, check=True).stdout
    key = hashlib.sha256(c_source + b"\0" + " ".join([cc, *flags]).encode() + b"\0" + version.encode())
    lib = cache_dir() / f"lib{file_name.removesuffix('.c')}_{key.hexdigest()[:12]}.so"
    if verified(lib):
        return lib
    lib.parent.mkdir(parents=True, exist_ok=True)
    _remove_stale_builds(lib.parent)
    with tempfile.TemporaryDirectory(dir=lib.parent, prefix=".build-") as tmp:
        src = Path(tmp) / file_name
        src.write_bytes(c_source)
        out = Path(tmp) / lib.name
        subprocess.run([cc, *flags, str(src), "-o", str(out), "-lm"], check=True, capture_output=True)
        data = out.read_bytes()
        with open(out, "ab") as fh:
            fh.write(TRAILER_MARK + hashlib.sha256(data).digest())
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(out, lib)  # atomic: concurrent processes never see a half-written library
    return lib


def load_library(package: str, c_file: str, flags: list[str] = CFLAGS, fallback: str = "the numpy loop"):
    """ctypes handle of the package resource ``c_file`` compiled by :func:`compile_library`, or None when there
    is no compiler (``TAPERARM_NO_COMPILE=1``) or the compilation fails -- then one line on stderr says that
    ``fallback`` runs instead.  The caller declares the functions' signatures and caches the result."""
    cc = compiler()
    if cc is None:
        return None
    src = resources.files(package).joinpath(c_file).read_bytes()
    try:
        return ctypes.CDLL(str(compile_library(src, c_file, cc, flags)))
    except (OSError, subprocess.CalledProcessError) as exc:
        why = f": {exc.strerror}" if isinstance(exc, OSError) and exc.strerror else ""
        print(f"taperarm: compiling {c_file} failed ({type(exc).__name__}{why}); using {fallback}", file=sys.stderr)
        return None
