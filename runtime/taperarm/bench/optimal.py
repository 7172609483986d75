"""Benchmark of the optimal-control solve (registered in :mod:`taperarm.bench.harness`).

* ``ocp_case_s``: sy1 exact, case FR, tm = 3 s, default limits and :class:`taperarm.optimal.problem.OcpSettings`:
  the median over 3 solves of :func:`taperarm.optimal.problem.solve_ocp`'s time (minimum-jerk start and
  energy-optimal solve on the reduced model; the model's reduction, done once, excluded).  ``--quick``: case FF.
* ``ocp_case_rms``: that profile's residual RMS verified with the full model (m/s²), beside the time so that
  a fast but useless solve is visible.
* ``ocp_case_monotone_s`` (not with ``--quick``): the same FR solve with IPOPT's own monotone barrier update
  (``OcpSettings(mu_strategy="monotone")``), the alternative to the default adaptive one.
* ``ocp_case_nominal_s`` / ``ocp_case_nominal_rms`` (not with ``--quick``): the same FR solve on the move alone
  (``OcpSettings(robust_amplitude=0)``: one reduced simulation per evaluation instead of the default's three).
* ``ocp_cases_max_s`` / ``ocp_cases_median_s`` (not with ``--quick``): the longest and the median solve of the
  16 acceptance cases of ``tests/test_optimal_acceptance.py`` (sy1 exact and stepped, FF / FS / FR / SR,
  tm = 3 and 1.5 s, default limits), one solve each.
* ``ocp_ref_gn_s`` / ``ocp_case_ref_s`` / ``ocp_speedup`` (not with ``--quick``): the reference, in the same
  process, on case FF (its limited-memory solve takes seconds; FR's took minutes, more than the whole bench may
  take): the Gauss-Newton solve, the same problem with IPOPT's limited-memory quasi-Newton Hessian, and their
  ratio (``ocp_case_ref_rms``: the reference profile's verified RMS).
"""
from __future__ import annotations

import statistics

import numpy as np

from taperarm.model.arm import build_model
from taperarm.model.poses import CASE_NAMES, load_case
from taperarm.transient.simulation import simulate_motion
import taperarm.optimal as optimal
from taperarm.optimal.problem import reduced_model
from taperarm.modal.analysis import first_natural_frequency
from .harness import register


def _case(arm, move_deg, start_deg=(0.0, 0.0), tm: float = 3.0):

    move = np.deg2rad(move_deg)
    start = tuple(np.deg2rad(start_deg))
    target = (start[0] + move[0], start[1] + move[1])
    base = optimal.baseline_motions(arm, start, move, tm, first_natural_frequency(arm, *target))
    return start, move, optimal.default_limits(base)


def _solve_time(arm, start, move, tm, limits, settings=optimal.OcpSettings(), repeat: int = 1):
    red = reduced_model(arm, start, move, settings)
    sols = [optimal.solve_ocp(arm, start, move, tm, limits, settings, red=red) for _ in range(repeat)]
    return statistics.median(s.solve_time_s for s in sols), sols[-1]


@register
def optimal_benchmarks(quick: bool) -> dict:

    arm = build_model("sy1", model="exact")
    start, move, limits = _case(arm, [90.0, 0.0] if quick else [90.0, 170.0])
    t, sol = _solve_time(arm, start, move, 3.0, limits, repeat=3)
    out = {"ocp_case_s": t, "ocp_case_rms": simulate_motion(arm, sol.motion, start).rms_residual,
           "ocp_case": "FF" if quick else "FR"}
    if quick:
        return out
    out["ocp_case_monotone_s"] = _solve_time(arm, start, move, 3.0, limits, optimal.OcpSettings(mu_strategy="monotone"))[0]
    # the move alone (robust_amplitude = 0): one reduced simulation per evaluation instead of three
    t, sol = _solve_time(arm, start, move, 3.0, limits, optimal.OcpSettings(robust_amplitude=0.0), repeat=3)
    out.update(ocp_case_nominal_s=t, ocp_case_nominal_rms=simulate_motion(arm, sol.motion, start).rms_residual)
    times = []
    for model in ("exact", "stepped"):
        m = build_model("sy1", model=model)
        for name in CASE_NAMES:
            c = load_case(name)
            for tm in (3.0, 1.5):
                s, mv, limits = _case(m, c.move_deg, c.start_deg, tm)
                times.append(_solve_time(m, s, mv, tm, limits)[0])
    out.update(ocp_cases_max_s=max(times), ocp_cases_median_s=statistics.median(times))
    start, move, limits = _case(arm, [90.0, 0.0])
    gn = optimal.solve_ocp(arm, start, move, 3.0, limits)
    ref = optimal.solve_ocp(arm, start, move, 3.0, limits, optimal.OcpSettings(hessian="limited-memory"))
    out.update(ocp_ref_case="FF", ocp_ref_gn_s=gn.solve_time_s, ocp_case_ref_s=ref.solve_time_s,
               ocp_speedup=ref.solve_time_s / gn.solve_time_s,
               ocp_case_ref_rms=simulate_motion(arm, ref.motion, start).rms_residual)
    return out
