"""Benchmarks of model updating (registered in :mod:`taperarm.bench.harness`).

* ``sensitivity_ms``: the exact Jacobian of :mod:`taperarm.modal.sensitivity` — f1 and df1/dp for all ten parameters
  at F, S, R of sy1 (exact model, 20 + 40 elements): 3 modal analyses with shapes and 30 matrix derivatives;
* ``sensitivity_fd_ref_ms``: the same Jacobian by central differences of the eigenvalues (20 models built, 60
  modal analyses) — what the fit would cost without the exact derivatives (and less accurate: see the tests);
* ``sensitivity_speedup``: their ratio.
"""
from __future__ import annotations

import math

from taperarm.modal.analysis import first_natural_frequency
from taperarm.modal.sensitivity import frequency_sensitivities, supported_parameters
from taperarm.model.arm import build_model
from taperarm.model.system import load_system
from taperarm.model.system_edit import parameter_value, with_parameters
from .harness import median_time, register


POSES = ((0.0, 0.0), (math.radians(45), math.radians(90)), (math.radians(90), math.radians(170)))


@register
def calibration_benchmarks(quick: bool) -> dict:

    system = load_system("sy1")
    names = supported_parameters()

    def exact():
        return frequency_sensitivities(build_model(system, "exact"), names, POSES)

    def central():
        out = []
        for n in names:
            p0 = parameter_value(system, n)
            arms = [build_model(with_parameters(system, {n: p0 * (1 + d)}), "exact") for d in (1e-3, -1e-3)]
            out.append([(first_natural_frequency(arms[0], *p) - first_natural_frequency(arms[1], *p)) / (2e-3 * p0)
                        for p in POSES])
        return out

    t_exact = median_time(exact, repeat=3 if quick else 9)
    t_fd = median_time(central, repeat=3 if quick else 9)
    return {"sensitivity_ms": 1e3 * t_exact, "sensitivity_fd_ref_ms": 1e3 * t_fd, "sensitivity_speedup": t_fd / t_exact}
