"""The measurement behind the converged scheme's steps (:data:`taperarm.transient.converged.SCHEDULES`; the table
of ``docs/performance.md``, section "The converged scheme's steps").

For every cell of Table 5.10 (and, on sy1, Table 5.11) each candidate schedule runs the whole default
:func:`taperarm.transient.simulation.simulate` (its three runs, extrapolation and estimate), and its RMS is
compared with the dt -> 0 limit, taken as the default scheme at dt/8 (its reported pair at most dt/8 and dt/16:
about 8^-4 of the default's error).  Per candidate: the largest error and estimate as fractions of the promise
(1e-3 relative + 1e-4 m/s^2), whether the estimate bounds the error in every cell, and the smallest estimate /
error.  Not part of ``make bench`` (about a second per cell and candidate)::

    python -m taperarm.bench.converged_steps --system sy1 --system sy2
    python -m taperarm.bench.converged_steps --system sy1 --no-stiffening
"""
from __future__ import annotations

import argparse
import contextlib

from taperarm.model.arm import build_model
from taperarm.model.poses import load_case
from taperarm.transient import converged
from taperarm.transient.profiles import deceleration_time_profile
from taperarm.transient.simulation import simulate, target_f1

#: the candidates, as :data:`taperarm.transient.converged.SCHEDULES` entries (levels, unit in steps dt), by name
CANDIDATES = {
    "dt (dt/2, dt/4)": ((1, 2, 4), 1),
    "1.5 dt (0.75 dt, 0.375 dt)": ((1, 2, 4), 1.5),
    "2 dt (dt, dt/2)": ((1, 2, 4), 2),
    "1.5 dt (dt, dt/2)": ((2, 3, 6), 3),
    "1.25 dt (dt, dt/2)": ((4, 5, 10), 5),
}
RTOL, ATOL = 1e-3, 1e-4


@contextlib.contextmanager
def only(entry):
    """The converged scheme with the one schedule ``entry`` inside the block."""
    saved = converged.SCHEDULES
    converged.SCHEDULES = (entry,)
    try:
        yield
    finally:
        converged.SCHEDULES = saved


def cells(system: str) -> list[tuple]:
    """(model, case, k, tm) of Table 5.10, and on sy1 Table 5.11 (FR at tm = 2 s)."""
    out = [(m, c, k, 3.0) for m in ("stepped", "exact") for c in ("FF", "FS", "FR", "SR") for k in (1, 2, 3, 4)]
    if system == "sy1":
        out += [(m, "FR", k, 2.0) for m in ("stepped", "exact") for k in (1, 2, 3, 4)]
    return out


def measure(system: str, stiffening: bool = True, candidates=CANDIDATES) -> dict:
    """{candidate: {"error": max error / promise, "estimate": max estimate / promise, "bounded": [cells where the
    estimate falls short], "sharpness": (min estimate / error, its cell)}} over :func:`cells`."""
    arms = {m: build_model(system, model=m) for m in ("stepped", "exact")}
    out = {name: {"error": 0.0, "estimate": 0.0, "unbounded": [], "sharpness": (float("inf"), None)}
           for name in candidates}
    for cell in cells(system):
        model, case, k, tm = cell
        arm = arms[model]
        run = dict(arm=arm, case=case, k=k, stiffening=stiffening,
                   profile=deceleration_time_profile(tm, target_f1(arm, load_case(case)), k))
        limit = simulate(system, dt=arm.system.dt / 8, **run).rms_residual
        promise = RTOL * limit + ATOL
        for name, entry in candidates.items():
            with only(entry):
                r = simulate(system, **run)
            error, row = abs(r.rms_residual - limit), out[name]
            row["error"] = max(row["error"], error / promise)
            row["estimate"] = max(row["estimate"], r.time_error_estimate / promise)
            if error > r.time_error_estimate:
                row["unbounded"].append(cell)
            row["sharpness"] = min(row["sharpness"], (r.time_error_estimate / error, cell))
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--system", action="append", help="sy1 (default), sy2, ...")
    p.add_argument("--no-stiffening", action="store_true")
    a = p.parse_args(argv)
    for system in a.system or ["sy1"]:
        for name, row in measure(system, not a.no_stiffening).items():
            ratio, cell = row["sharpness"]
            print(f"{system} {name}: max error / promise {row['error']:.3f}, max estimate / promise "
                  f"{row['estimate']:.3f}, not bounded in {row['unbounded'] or 'no cell'}, min estimate / error "
                  f"{ratio:.2f} {cell}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
