"""The one compile cache of the package: C source in, a cached shared library out.

Used by the generated element kernels (:mod:`taperarm.model.kernels`) and, through :func:`load_library`, by the
compiled loops: the Newmark step loop (:mod:`taperarm.transient.newmark_fast`), the reduced engine
(:mod:`taperarm.transient.reduced_engine`) and the subspace iteration (:mod:`taperarm.modal.subspace`).  Cache: ``$TAPERARM_CACHE`` or ``~/.cache/taperarm``; a library's file
name carries a hash of the C source, the compiler, its version and the flags, because ``casadi.external`` and
``ctypes`` do not reload a library rebuilt at the same path in one process.  ``TAPERARM_NO_COMPILE=1`` makes
:func:`compiler` answer None, so every user falls back to its in-process path.
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from importlib import resources
from pathlib import Path

CFLAGS = ["-O2", "-fPIC", "-shared"]


def cache_dir() -> Path:
    return Path(os.environ.get("TAPERARM_CACHE") or Path.home() / ".cache" / "taperarm")


def compiler() -> str | None:
    """The C compiler to use: $CC, else gcc, else cc; None when there is none or ``TAPERARM_NO_COMPILE=1``."""
    if os.environ.get("TAPERARM_NO_COMPILE") == "1":
        return None
    return os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")


def compile_library(c_source: bytes, file_name: str, cc: str, flags: list[str] = CFLAGS) -> Path:
    """The shared library of the C source ``c_source`` (written as ``file_name``), compiled once with ``cc``
    and ``flags`` into the cache as ``lib<stem>_<hash>.so``."""
    version = subprocess.run([cc, "--version"], capture_output=True, text=True, check=True).stdout
    key = hashlib.sha256(c_source + b"\0" + " ".join([cc, *flags]).encode() + b"\0" + version.encode())
    lib = cache_dir() / f"lib{file_name.removesuffix('.c')}_{key.hexdigest()[:12]}.so"
    if lib.exists():
        return lib
    lib.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
        src = Path(tmp) / file_name
        src.write_bytes(c_source)
        out = Path(tmp) / lib.name
        subprocess.run([cc, *flags, str(src), "-o", str(out), "-lm"], check=True, capture_output=True)
        os.replace(out, lib)  # atomic: concurrent processes never see a half-written library
    return lib


def load_library(package: str, c_file: str, flags: list[str] = CFLAGS, fallback: str = "the numpy loop"):
    """ctypes handle of the package resource ``c_file`` compiled by :func:`compile_library`, or None when there
    is no compiler (``TAPERARM_NO_COMPILE=1``) or the compilation fails — then one line on stderr says that
    ``fallback`` runs instead.  The caller declares the functions' signatures and caches the result."""
    cc = compiler()
    if cc is None:
        return None
    src = resources.files(package).joinpath(c_file).read_bytes()
    try:
        return ctypes.CDLL(str(compile_library(src, c_file, cc, flags)))
    except (OSError, subprocess.CalledProcessError) as exc:
        print(f"taperarm: compiling {c_file} failed ({type(exc).__name__}); using {fallback}", file=sys.stderr)
        return None
