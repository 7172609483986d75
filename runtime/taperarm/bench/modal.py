"""Benchmarks of modal analysis (registered in :mod:`taperarm.bench.harness`).

* ``modal_pose_ms`` — one 5-mode analysis (frequencies and mode shapes, assembly included) of sy1
  ``exact`` 20 + 40 elements at pose S, the compiled subspace iteration started from the model's stretched-pose
  modes (computed once per model, during the warm-up call);
* ``modal_pose_ref_ms`` — the same pose by dense ``scipy.linalg.eigh`` of the full (M, K) in the same run;
* ``modal_pose_speedup`` — ref / ours;
* ``map_ms`` — the 73-pose workspace map (theta3 = -180..180 step 5 deg, f1 and f2), by continuation from the
  neighbouring poses;
* ``map_independent_ms`` — the same 73 poses solved independently (each from the stretched pose's modes);
* ``map_speedup`` — independent / continuation;
* ``map_iterations`` — the continuation's mean iterations per pose (beside the time, so that a map that got
  fast by iterating less than it should would show);
* ``modal_nlink_ms`` — the same 5-mode analysis of the three-link example ``arm3`` (exact, 20 + 20 + 20 elements)
  at q = 30, 60, -45 deg;
* ``modal_nlink_per_dof_ratio`` — its time per DOF over ``modal_pose_ms``'s (the N-link path costs what its size
  costs).
"""
from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from taperarm.modal.analysis import continued_frequency_map, frequency_map, natural_frequencies, natural_modes
from taperarm.model.arm import build_model
from .harness import median_time, register


@register
def modal_benchmarks(quick: bool) -> dict:
    model = build_model("sy1", model="exact")
    t2, t3 = math.radians(45.0), math.radians(90.0)
    repeat = 3 if quick else 15
    number = 5 if quick else 50

    def ours():
        return natural_modes(model, t2, t3, 5)

    def reference():
        M, K, _ = model.matrices(t2, t3)
        return scipy.linalg.eigh(K, M)

    ours_s = median_time(ours, repeat=repeat, number=number)
    ref_s = median_time(reference, repeat=repeat, number=max(1, number // 5))
    grid = np.radians(np.linspace(-180.0, 180.0, 73))
    map_s = median_time(lambda: frequency_map(model, grid, n_modes=2), repeat=3 if quick else 7)
    independent_s = median_time(lambda: [natural_frequencies(model, 0.0, t3, 2) for t3 in grid],
                                repeat=3 if quick else 7)
    arm3 = build_model("arm3", model="exact")
    pose3 = tuple(math.radians(q) for q in (30.0, 60.0, -45.0))
    nlink_s = median_time(lambda: natural_modes(arm3, pose3, n_modes=5), repeat=repeat, number=number)
    return {
        "modal_pose_ms": ours_s * 1e3,
        "modal_pose_ref_ms": ref_s * 1e3,
        "modal_pose_speedup": ref_s / ours_s,
        "map_ms": map_s * 1e3,
        "map_independent_ms": independent_s * 1e3,
        "map_speedup": independent_s / map_s,
        "map_iterations": float(np.mean(continued_frequency_map(model, grid, n_modes=2)[1])),
        "modal_nlink_ms": nlink_s * 1e3,
        "modal_nlink_per_dof_ratio": (nlink_s / arm3.n_dofs) / (ours_s / model.n_dofs),
    }
