"""Benchmarks of the transient analysis (registered in :mod:`taperarm.bench.harness`).

* ``transient_case_ms``: median time of one sy1 transient case in the default (converged) scheme — 60
  elements, the exact model, case FR (both joints move, so the link-2 coupling changes every step), k = 1,
  tm = 3 s, tres = 4 s, without the geometric stiffening (``stiffening=False``): the motion phase in the three runs of
  :func:`taperarm.transient.converged.schedule` (steps of at most 1.25 dt, dt and dt/2: 4,560 steps in all), the
  residual in closed form; the whole :func:`taperarm.transient.simulation.simulate` call with the model already built and f1 at the
  target pose cached (:func:`taperarm.transient.simulation.target_f1`) after the warm-up call, as in a table or a sweep.
  The three runs go on the machine's cores (:func:`taperarm.core.pools.thread_map`): a wall time, like every
  converged row below; the references are single-threaded.
  ``transient_case_error_estimate`` is the run's own time-error estimate (m/s^2), beside it so that a fast but
  unconverged run would show.
* ``transient_case_uncached_ms``: the same with the f1 cache emptied before every call (one modal analysis
  of the target pose included).
* ``transient_stiffening_ms``: the same case with the geometric stiffening (the default: the compiled
  loop's fixed-point iteration, about 3 solves per step, and the axial forces of every step time);
  ``transient_stiffening_ratio`` is its ratio to ``transient_case_ms``.
* ``transient_strain_rate_ms``: the same case with the stiffening and the strain-rate damping
  (``damping="strain-rate"``, :mod:`taperarm.transient.strain_rate`: K_D beside K_G in the fixed-point iteration,
  about 4 solves per step); ``transient_strain_rate_ratio`` is its ratio to ``transient_stiffening_ms`` (the
  default it would replace, same run).
* ``transient_newmark_ms``: the same case in the thesis scheme (Newmark, gamma and dt of the system file,
  2,800 steps; first order, not converged).
* ``transient_case_ref_ms``: the dense reference (rebuild and dense solve at every step) timed per step on a
  short run and scaled to the converged run's steps: the same accuracy; ``transient_speedup`` is the ratio.
* ``transient_reduced_us``: the same case (``CASE``) with ``engine="reduced"``
  (:mod:`taperarm.transient.reduced_engine`: one compiled Radau run of the reported basis, the residual RMS in
  closed form; the samples and the error estimate are computed on first access, not here; reduced models and
  the closed form's matrix of the pose cached after the warm-up call); ``reduced_speedup`` is
  ``transient_case_ms`` over it (same run).  ``transient_reduced_estimate_us``: the same call with its
  ``reduction_error_estimate`` read (two more runs: the step-halving and the check basis), what the CLI and
  ``summary()`` report.  ``transient_reduced_error`` its ``reduction_error_estimate`` (m/s^2) and
  ``transient_reduced_deviation`` its |RMS - full RMS| (m/s^2).
* ``table_5_10_reduced_ms``: the 32 cells of Table 5.10 with the reduced engine (their RMS, as ``residual_table``
  returns), models (full and reduced) already built and cached by a first pass, as a table of a sweep over tm
  or k would see them.
* ``transient_nlink_ms``: one move of the shipped three-link example ``arm3`` (exact, 20 + 20 + 20 elements,
  0,0,0 by 60,90,45 deg, k = 1, tm = 3 s, tres = 4 s, without the stiffening like ``CASE``) in the converged
  scheme on the compiled step loop (the default backend for any number of links), timed as
  ``transient_case_ms`` is: the model built and f1 at the target cached after a warm-up call;
  ``transient_nlink_element_step_ratio`` its cost per element and step over ``transient_case_ms``'s (sy1's 60
  elements, same run; the target is 1.5).
* ``transient_nlink_reduced_ms``: the same move with ``engine="reduced"`` (the reduced model of the move cached
  after a warm-up call, as ``transient_reduced_us``; on N links the model is evaluated by
  :func:`taperarm.model.reduced.terms_at_joints`, the steps compiled); ``nlink_reduced_speedup`` is
  ``transient_nlink_ms`` over it.
* ``table_5_10_s``: the whole Table 5.10 in the default scheme (16 cases x both models = 32 runs), models
  built inside the timing; ``table_5_10_thesis_s`` the same with ``--thesis``.
"""
from __future__ import annotations

import time

import numpy as np

from taperarm.model.arm import build_model
from taperarm.transient.converged import schedule, step_counts
from taperarm.transient.newmark_fast import backend_name
from taperarm.transient.simulation import residual_table, simulate
from .harness import median_time, register


#: without the geometric stiffening (the default runs with it: ``transient_stiffening_ms``), so that the
#: timings stay comparable with the earlier measurements
CASE = dict(model="exact", case="FR", k=1, tm=3.0, tres=4.0, stiffening=False)
#: the three-link example's move (degrees), on the compiled step loop like ``CASE``
NLINK_CASE = dict(model="exact", case=None, start=(0.0, 0.0, 0.0), move=(60.0, 90.0, 45.0), k=1, tm=3.0, tres=4.0,
                  stiffening=False)


def converged_steps(arm, result) -> int:
    """The steps of the converged scheme's three runs over the motion of ``result``."""
    motion = result.joint_motion
    lengths = np.diff([0.0, *motion.breakpoints, motion.tm])
    plan = schedule(lengths, arm.system.dt)
    return sum(plan.levels) * int(step_counts(lengths, plan.unit).sum())


@register
def transient_benchmarks(quick: bool) -> dict:

    arm = build_model("sy1", model=CASE["model"])
    result = simulate("sy1", arm=arm, **CASE)
    fast = median_time(lambda: simulate("sy1", arm=arm, **CASE), repeat=3 if quick else 11)

    def uncached():
        arm.forget("target_f1")
        return simulate("sy1", arm=arm, **CASE)

    cold = median_time(uncached, repeat=3 if quick else 11)
    simulate("sy1", arm=arm, **dict(CASE, stiffening=True))
    stiff = median_time(lambda: simulate("sy1", arm=arm, **dict(CASE, stiffening=True)), repeat=3 if quick else 11)
    strain = dict(CASE, stiffening=True, damping="strain-rate")
    simulate("sy1", arm=arm, **strain)
    strain_s = median_time(lambda: simulate("sy1", arm=arm, **strain), repeat=3 if quick else 11)
    newmark = median_time(lambda: simulate("sy1", arm=arm, scheme="newmark", **CASE), repeat=3 if quick else 11)
    steps = converged_steps(arm, result)  # the converged scheme's steps over the motion
    t0 = time.perf_counter()
    r = simulate("sy1", arm=arm, backend="reference", scheme="newmark", **dict(CASE, tm=0.5, tres=0.25))
    ref = (time.perf_counter() - t0) / (r.t.size - 1) * steps
    out = {"transient_case_ms": fast * 1e3, "transient_case_error_estimate": result.time_error_estimate,
           "transient_case_uncached_ms": cold * 1e3, "transient_newmark_ms": newmark * 1e3,
           "transient_stiffening_ms": stiff * 1e3, "transient_stiffening_ratio": stiff / fast,
           "transient_strain_rate_ms": strain_s * 1e3, "transient_strain_rate_ratio": strain_s / stiff,
           "transient_case_ref_ms": ref * 1e3, "transient_speedup": ref / fast,
           "transient_backend": backend_name()}
    red = simulate("sy1", arm=arm, engine="reduced", **CASE)
    reduced_s = median_time(lambda: simulate("sy1", arm=arm, engine="reduced", **CASE), repeat=5 if quick else 21)
    estimated_s = median_time(lambda: simulate("sy1", arm=arm, engine="reduced", **CASE).reduction_error_estimate,
                              repeat=5 if quick else 21)
    out.update(transient_reduced_us=reduced_s * 1e6, reduced_speedup=fast / reduced_s,
               transient_reduced_estimate_us=estimated_s * 1e6,
               transient_reduced_error=red.reduction_error_estimate,
               transient_reduced_deviation=abs(red.rms_residual - result.rms_residual))
    arms = {model: build_model("sy1", model=model) for model in ("stepped", "exact")}

    def reduced_table():
        for model in ("stepped", "exact"):
            residual_table("sy1", model=model, engine="reduced", arm=arms[model])

    out["table_5_10_reduced_ms"] = median_time(reduced_table, repeat=1 if quick else 3) * 1e3
    arm3 = build_model("arm3", model="exact")
    nlink = dict(NLINK_CASE, arm=arm3)
    r3 = simulate("arm3", **nlink)
    nlink_s = median_time(lambda: simulate("arm3", **nlink), repeat=3 if quick else 11)
    # the motion phase's reported steps (the same multiple of the three runs' steps in both)
    steps3, steps1 = (int((x.t <= x.tm).sum()) - 1 for x in (r3, result))
    out["transient_nlink_ms"] = nlink_s * 1e3
    out["transient_nlink_element_step_ratio"] = ((nlink_s / (arm3.elements.count * steps3))
                                                 / (fast / (arm.elements.count * steps1)))
    red3 = dict(nlink, engine="reduced")
    simulate("arm3", **red3).rms_residual  # builds and caches the reduced model of the move
    out["transient_nlink_reduced_ms"] = median_time(lambda: simulate("arm3", **red3).rms_residual,
                                                    repeat=3 if quick else 11) * 1e3
    out["nlink_reduced_speedup"] = nlink_s * 1e3 / out["transient_nlink_reduced_ms"]
    for key, thesis in (("table_5_10_s", False), ("table_5_10_thesis_s", True)):
        t0 = time.perf_counter()
        for model in ("stepped", "exact"):
            residual_table("sy1", model=model, thesis=thesis)
        out[key] = time.perf_counter() - t0
    return out
