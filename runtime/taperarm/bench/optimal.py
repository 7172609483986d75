"""Benchmark of the optimal-control solve (registered in :mod:`taperarm.bench.harness`).

* ``ocp_case_s``: sy1 exact, case FR, tm = 3 s, default limits and :class:`taperarm.optimal.problem.OcpSettings`:
  the time of :func:`taperarm.optimal.problem.solve_ocp` (reduced model, minimum-jerk start, energy-optimal solve).
  ``--quick``: case FF instead (under a second).
* ``ocp_case_rms``: that profile's residual RMS verified with the full model (m/s²), beside the time so that
  a fast but useless solve is visible.
* ``ocp_ref_gn_s`` / ``ocp_case_ref_s`` / ``ocp_speedup`` (not with ``--quick``): the reference, in the same
  process, on case FF (its limited-memory solve takes seconds; FR's took minutes, more than the whole bench may
  take): the Gauss-Newton solve, the same problem with IPOPT's limited-memory quasi-Newton Hessian, and their
  ratio (``ocp_case_ref_rms``: the reference profile's verified RMS).
"""
from __future__ import annotations

import numpy as np

from taperarm.model.arm import build_model
from taperarm.transient.simulation import simulate_motion
import taperarm.optimal as optimal
from taperarm.modal.analysis import first_natural_frequency
from .harness import register


def _case(arm, move_deg):

    move = np.deg2rad(move_deg)
    start = (0.0, 0.0)
    target = (start[0] + move[0], start[1] + move[1])
    base = optimal.baseline_motions(arm, start, move, 3.0, first_natural_frequency(arm, *target))
    return start, move, optimal.default_limits(base)


@register
def optimal_benchmarks(quick: bool) -> dict:

    arm = build_model("sy1", model="exact")
    start, move, limits = _case(arm, [90.0, 0.0] if quick else [90.0, 170.0])
    sol = optimal.solve_ocp(arm, start, move, 3.0, limits)
    out = {"ocp_case_s": sol.solve_time_s, "ocp_case_rms": simulate_motion(arm, sol.motion, start).rms_residual,
           "ocp_case": "FF" if quick else "FR"}
    if not quick:
        start, move, limits = _case(arm, [90.0, 0.0])
        gn = optimal.solve_ocp(arm, start, move, 3.0, limits)
        ref = optimal.solve_ocp(arm, start, move, 3.0, limits, optimal.OcpSettings(hessian="limited-memory"))
        out.update(ocp_ref_case="FF", ocp_ref_gn_s=gn.solve_time_s, ocp_case_ref_s=ref.solve_time_s,
                   ocp_speedup=ref.solve_time_s / gn.solve_time_s,
                   ocp_case_ref_rms=simulate_motion(arm, ref.motion, start).rms_residual)
    return out
