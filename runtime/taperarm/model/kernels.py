"""The generated element kernels (``generated/``, shipped as ``taperarm._generated``): the C compiled once
through the package's compile cache (:mod:`taperarm.core.jit`) and loaded with ``casadi.external``; without a
working C compiler (or with ``TAPERARM_NO_COMPILE=1``) the serialized in-process CasADi functions (slower),
said once on stderr.

The manifest names the libraries: the kernels of the one-parameter section laws (its top-level ``c_file`` and
``functions``) and the further ``libraries`` (the height-and-width taper); each is compiled when one of its
functions is first asked for, so a model that never uses a library never compiles it.
"""
from __future__ import annotations

import functools
import json
import os
import subprocess
import sys
from importlib import resources

import casadi as ca

from taperarm.core.jit import CFLAGS, compile_library, compiler


_warned = False


def _generated():
    return resources.files("taperarm._generated")


@functools.lru_cache(maxsize=None)
def manifest() -> dict:
    return json.loads(_generated().joinpath("manifest.json").read_text())


def _warn_once(reason: str) -> None:
    global _warned
    if not _warned:
        print(f"taperarm: {reason}; using the in-process CasADi functions (slower)", file=sys.stderr)
        _warned = True


def _libraries() -> list[dict]:
    """The manifest entries of the kernel libraries (``c_file``, ``serialized_file``, ``functions``), main first."""
    return [manifest(), *manifest().get("libraries", [])]


@functools.lru_cache(maxsize=None)
def _library_of(name: str) -> int:
    for i, lib in enumerate(_libraries()):
        if any(f["name"] == name for f in lib["functions"]):
            return i
    raise KeyError(f"no generated kernel named {name!r}")


@functools.lru_cache(maxsize=None)
def _load(index: int) -> tuple[str, dict[str, ca.Function]]:
    """("compiled" | "in-process", {function name: casadi.Function}) of library ``index`` of :func:`_libraries`."""
    lib = _libraries()[index]
    names = [f["name"] for f in lib["functions"]]
    reason = None
    cc = compiler()
    if cc is None:
        reason = "TAPERARM_NO_COMPILE=1" if os.environ.get("TAPERARM_NO_COMPILE") == "1" else "no C compiler found"
    else:
        try:
            c_file = lib["c_file"]
            path = compile_library(_generated().joinpath(c_file).read_bytes(), c_file, cc, CFLAGS)
            return "compiled", {n: ca.external(n, str(path)) for n in names}
        except (OSError, subprocess.CalledProcessError, RuntimeError) as exc:
            reason = f"compiling the generated C failed ({type(exc).__name__})"
    _warn_once(reason)
    text = _generated().joinpath(lib["serialized_file"]).read_text()
    fns = ca.StringDeserializer(text).unpack()
    return "in-process", {f.name(): f for f in fns}


def backend() -> tuple[str, dict[str, ca.Function]]:
    """("compiled" | "in-process", {function name: casadi.Function}) of the main library."""
    return _load(0)


def function(name: str) -> ca.Function:
    return _load(_library_of(name))[1][name]


@functools.lru_cache(maxsize=256)
def mapped(name: str, n: int) -> ca.Function:
    """``function(name)`` evaluated over n columns (inputs stacked horizontally)."""
    return function(name).map(n)
