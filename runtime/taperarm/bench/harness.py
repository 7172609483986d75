"""Benchmarks (``make bench`` = ``taperarm bench``).  Speed is always reported as a ratio against a
reference computation timed in the same process, never as an absolute threshold in a unit test.

Each feature adds a function to ``BENCHMARKS``: it takes ``quick: bool`` and returns a dict of
JSON-serialisable numbers (times in ms or s, as its key names say)."""
from __future__ import annotations

import statistics
import time
from typing import Callable
import importlib

BENCHMARKS: list[Callable[[bool], dict]] = []


def register(fn: Callable[[bool], dict]) -> Callable[[bool], dict]:
    BENCHMARKS.append(fn)
    return fn


def median_time(fn: Callable[[], object], repeat: int = 7, number: int = 1) -> float:
    """Median wall time of ``number`` calls of ``fn`` over ``repeat`` runs, in seconds per call."""
    fn()  # warm-up (compilation, caches)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t0) / number)
    return statistics.median(times)


def run_all(quick: bool = False) -> dict:

    for module in BENCH_MODULES:
        importlib.import_module(module)
    out: dict = {}
    for fn in BENCHMARKS:
        out.update(fn(quick))
    return out


#: modules whose import registers benchmarks
BENCH_MODULES: list[str] = [
    "taperarm.bench.transient",
    "taperarm.bench.modal",
    "taperarm.bench.optimal",
    "taperarm.bench.calibration",
]
