"""Benchmark of the optimal-control solve (registered in :mod:`taperarm.bench`).

* ``ocp_case_s``: sy1 exact, case FR, tm = 3 s, default limits and :class:`taperarm.optimal.OcpSettings`:
  the time of :func:`taperarm.optimal.solve_ocp` (reduced model, minimum-jerk start, energy-optimal solve);
  issue 5's target is <= 10 s.  ``--quick``: case FF instead (a few seconds).
* ``ocp_case_rms``: that profile's residual RMS verified with the full model (m/s²), beside the time so that
  a fast but useless solve is visible.
* ``ocp_case_ref_s`` / ``ocp_speedup`` (not with ``--quick``): the same problem solved with IPOPT's
  limited-memory quasi-Newton Hessian instead of the Gauss-Newton one, in the same process, and the ratio
  (``ocp_case_ref_rms``: that profile's verified RMS).
"""
from __future__ import annotations

import numpy as np

from .bench import register


@register
def optimal_benchmarks(quick: bool) -> dict:
    from . import optimal
    from .model import build_model
    from .transient import simulate_motion

    arm = build_model("sy1", model="exact")
    move = np.deg2rad([90.0, 0.0] if quick else [90.0, 170.0])
    start = (0.0, 0.0)
    target = (start[0] + move[0], start[1] + move[1])
    base = optimal.baseline_motions(arm, start, move, 3.0, optimal.first_natural_frequency(arm, *target))
    limits = optimal.default_limits(base)
    sol = optimal.solve_ocp(arm, start, move, 3.0, limits)
    out = {"ocp_case_s": sol.solve_time_s, "ocp_case_rms": simulate_motion(arm, sol.motion, start).rms_residual,
           "ocp_case": "FF" if quick else "FR"}
    if not quick:
        ref = optimal.solve_ocp(arm, start, move, 3.0, limits, optimal.OcpSettings(hessian="limited-memory"))
        out.update(ocp_case_ref_s=ref.solve_time_s, ocp_speedup=ref.solve_time_s / sol.solve_time_s,
                   ocp_case_ref_rms=simulate_motion(arm, ref.motion, start).rms_residual)
    return out
