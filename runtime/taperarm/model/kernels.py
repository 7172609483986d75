"""The generated element kernels (``generated/``, shipped as ``taperarm._generated``): the C compiled once
through the package's compile cache (:mod:`taperarm.core.jit`) and loaded with ``casadi.external``; without a
working C compiler (or with ``TAPERARM_NO_COMPILE=1``) the serialized in-process CasADi functions (slower),
said once on stderr.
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


@functools.lru_cache(maxsize=None)
def backend() -> tuple[str, dict[str, ca.Function]]:
    """("compiled" | "in-process", {function name: casadi.Function})."""
    names = [f["name"] for f in manifest()["functions"]]
    reason = None
    cc = compiler()
    if cc is None:
        reason = "TAPERARM_NO_COMPILE=1" if os.environ.get("TAPERARM_NO_COMPILE") == "1" else "no C compiler found"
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
