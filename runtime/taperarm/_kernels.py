"""Load the generated kernels: compile generated/*.c once into a cached shared library and load it
with ``casadi.external``; without a working C compiler fall back to the serialized in-process CasADi
functions (slower) and say so once.

Cache: ``$TAPERARM_CACHE`` or ``~/.cache/taperarm``; the library's file name carries a hash of the C
source, the compiler and its flags (``casadi.external`` does not reload a library rebuilt at the same
path in one process).  ``TAPERARM_NO_COMPILE=1`` forces the fallback.
"""
from __future__ import annotations

import functools
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
from importlib import resources
from pathlib import Path

import casadi as ca

CFLAGS = ["-O2", "-fPIC", "-shared"]
_warned = False


def _generated():
    return resources.files("taperarm._generated")


@functools.lru_cache(maxsize=None)
def manifest() -> dict:
    return json.loads(_generated().joinpath("manifest.json").read_text())


def cache_dir() -> Path:
    return Path(os.environ.get("TAPERARM_CACHE") or Path.home() / ".cache" / "taperarm")


def compiler() -> str | None:
    """The C compiler to use: $CC, else gcc, else cc (None: none found)."""
    return os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")


def compile_library(c_source: bytes, file_name: str, cc: str, flags: list[str]) -> Path:
    """The shared library of the C source ``c_source`` (written as ``file_name``), compiled once with ``cc``
    and ``flags`` into the cache: ``lib<stem>_<hash>.so``, the hash over the source, the compiler, its version
    and the flags (the one compile cache of the package: the generated kernels and the Newmark step loop)."""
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


def _warn_once(reason: str) -> None:
    global _warned
    if not _warned:
        print(f"taperarm: {reason}; using the in-process CasADi functions (slower)", file=sys.stderr)
        _warned = True


@functools.lru_cache(maxsize=None)
def backend() -> tuple[str, dict[str, ca.Function]]:
    """("compiled" | "in-process", {function name: casadi.Function})."""
    names = [f["name"] for f in manifest()["functions"]]
    reason = None
    if os.environ.get("TAPERARM_NO_COMPILE") == "1":
        reason = "TAPERARM_NO_COMPILE=1"
    else:
        cc = compiler()
        if cc is None:
            reason = "no C compiler found"
        else:
            try:
                c_file = manifest()["c_file"]
                lib = compile_library(_generated().joinpath(c_file).read_bytes(), c_file, cc, CFLAGS)
                return "compiled", {n: ca.external(n, str(lib)) for n in names}
            except (OSError, subprocess.CalledProcessError, RuntimeError) as exc:
                reason = f"compiling the generated C failed ({type(exc).__name__})"
    _warn_once(reason)
    text = _generated().joinpath(manifest()["serialized_file"]).read_text()
    fns = ca.StringDeserializer(text).unpack()
    return "in-process", {f.name(): f for f in fns}


def function(name: str) -> ca.Function:
    return backend()[1][name]


@functools.lru_cache(maxsize=256)
def mapped(name: str, n: int) -> ca.Function:
    """``function(name)`` evaluated over n columns (inputs stacked horizontally)."""
    return function(name).map(n)
