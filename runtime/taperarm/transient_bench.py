"""Benchmarks of the transient analysis (registered in :mod:`taperarm.bench`).

* ``transient_case_ms``: median time of one sy1 transient case on the fast path — 60 elements, the exact
  model, case FR (both joints move, so the link-2 coupling changes every step), k = 1, tm = 3 s, tres = 4 s:
  2,800 Newmark steps; the whole :func:`taperarm.transient.simulate` call (f1, profile, loads, integration,
  signal, RMS) with the model already built.  f1 at the target pose comes from the per-model cache
  (:func:`taperarm.transient.target_f1`) after the warm-up call, as in a table or a sweep.
* ``transient_case_uncached_ms``: the same with the f1 cache emptied before every call (one modal analysis
  of the target pose included).
* ``transient_case_ref_ms``: the same case with the dense reference (rebuild + dense solve every step).
* ``transient_speedup``: their ratio.
* ``table_5_10_s``: the whole Table 5.10 with ``--thesis`` (16 cases x both models = 32 runs), models
  built inside the timing.
"""
from __future__ import annotations

import time

from .bench import median_time, register

CASE = dict(model="exact", case="FR", k=1, tm=3.0, tres=4.0)


@register
def transient_benchmarks(quick: bool) -> dict:
    from .model import build_model
    from .newmark_fast import backend_name
    from .transient import _F1_CACHE, residual_table, simulate

    arm = build_model("sy1", model=CASE["model"])
    fast = median_time(lambda: simulate("sy1", arm=arm, **CASE), repeat=5 if quick else 21)

    def uncached():
        _F1_CACHE.pop(arm, None)
        return simulate("sy1", arm=arm, **CASE)

    cold = median_time(uncached, repeat=5 if quick else 21)
    t0 = time.perf_counter()
    ref_case = dict(CASE, tres=0.5) if quick else CASE  # quick: a shorter run, scaled per step below
    r = simulate("sy1", arm=arm, backend="reference", **ref_case)
    ref = (time.perf_counter() - t0) * (2800 / (r.t.size - 1))
    t0 = time.perf_counter()
    for model in ("stepped", "exact"):
        residual_table("sy1", model=model, thesis=True)
    table = time.perf_counter() - t0
    return {"transient_case_ms": fast * 1e3, "transient_case_uncached_ms": cold * 1e3,
            "transient_case_ref_ms": ref * 1e3,
            "transient_speedup": ref / fast, "table_5_10_s": table,
            "transient_backend": backend_name()}
