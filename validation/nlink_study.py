"""The N-link reference's own convergence on the three-link test arm (the packaged example arm3.toml): measured, never tuned.

    PYTHONPATH=. python -m validation.nlink_study frequencies   # f1..f3 at three poses, extrapolated (~5 s)
    PYTHONPATH=. python -m validation.nlink_study transient     # the move, k = 1..4: series and extrapolation
    PYTHONPATH=. python -m validation.nlink_study all --json validation/results_nlink.json

Frequencies: Richardson from E and 2E elements per link, its error estimated by the change from the
extrapolation one level coarser (``exudyn_nlink.extrapolated_frequencies``), for the physical beam (rotary
inertia rho I, GA = 10 EA) and for its Euler-Bernoulli limit (rho I = 0, GA = 100 EA: the model taperarm solves).
Transient: the trapezoid on every joint (the deceleration-time rule with the reference's own f1 at the target
pose), RMS over [tm, tm + 5 s] at 400 Hz; Richardson in the mesh and dt from the base level (E, dt) and, as its
error estimate, the change to the extrapolation from the level (2E, dt/2).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from . import exudyn_nlink as en

ARM_FILE = Path(__file__).resolve().parents[1] / "runtime" / "taperarm" / "data" / "systems" / "arm3.toml"  #: the packaged example
POSES = {"zero": (0.0, 0.0, 0.0), "bent": (30.0, 60.0, -45.0), "folded": (90.0, 90.0, 90.0)}  #: degrees
BASE_ELEMENTS = 24  #: per link, the frequencies' coarsest level (then 48, 96); a multiple of L3 / d = 6, so
#: the sensor splits the last link at a node of every level (nested meshes)
EULER_BERNOULLI = dict(rotary_inertia=0.0, shear_factor=100.0)  #: taperarm's beam model, in the reference
MOVE = dict(start=(0.0, 0.0, 0.0), move=(60.0, 90.0, 45.0), tm=3.0, tres=5.0)  #: degrees, s
TRANSIENT_ELEMENTS = (24, 24, 24)  #: the transient's Richardson base mesh (then 48 per link)
TRANSIENT_DT = 6.25e-4  #: s, its base step (then dt / 2)
SERIES_ELEMENTS = (12, 24, 48, 96)  #: per link, at TRANSIENT_DT
SERIES_DT = (2.5e-3, 1.25e-3, 6.25e-4, 3.125e-4)  #: at TRANSIENT_ELEMENTS
NEWTON_ABS = 1e-4  #: N, the absolute Newton tolerance: exudyn_arm's; 5e-5 does not converge at 96 per link (README)


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def frequencies(arm_file=ARM_FILE) -> dict:
    arm = en.load_arm(arm_file)
    out = {}
    for name, pose in POSES.items():
        phys = en.extrapolated_frequencies(arm, pose, BASE_ELEMENTS)
        eb = en.extrapolated_frequencies(arm, pose, BASE_ELEMENTS, **EULER_BERNOULLI)
        out[name] = {"pose_deg": list(pose), "physical": phys, "euler_bernoulli": eb,
                     "rel_diff_euler_bernoulli": list(np.asarray(eb["extrapolated"]) / phys["extrapolated"] - 1)}
        _log(f"  {name} {pose}: {phys['extrapolated']} (rel. error {max(phys['rel_error']):.1e}); "
             f"Euler-Bernoulli {eb['extrapolated']} (rel. error {max(eb['rel_error']):.1e})")
    return out


def target_f1(arm) -> float:
    """The reference's own f1 (Hz) at the move's target pose, extrapolated (the deceleration-time rule's input)."""
    target = np.add(MOVE["start"], MOVE["move"])
    return en.extrapolated_frequencies(arm, target, BASE_ELEMENTS)["extrapolated"][0]


def transient(arm_file=ARM_FILE, ks=(1, 2, 3, 4)) -> dict:
    arm = en.load_arm(arm_file)
    f1 = target_f1(arm)
    cache = {}

    def run(k, ne, dt):
        key = (k, tuple(ne), dt)
        if key not in cache:
            r = en.simulate(arm, MOVE["start"], MOVE["move"], tm=MOVE["tm"], k=k, tres=MOVE["tres"], f1=f1,
                            elements=ne, dt=dt, newton_abs=NEWTON_ABS)
            cache[key] = r.rms
            _log(f"  k={k:g} elements {ne} dt {dt:g}: {r.rms:.8g} ({r.seconds:.1f} s)")
        return cache[key]

    cells = []
    for k in ks:
        t0 = time.perf_counter()
        by_mesh = {str(n): run(k, (n,) * 3, TRANSIENT_DT) for n in SERIES_ELEMENTS}
        by_dt = {str(h): run(k, TRANSIENT_ELEMENTS, h) for h in SERIES_DT}
        base = en.extrapolated(lambda ne, h: run(k, ne, h), TRANSIENT_ELEMENTS, TRANSIENT_DT)
        finer = en.extrapolated(lambda ne, h: run(k, ne, h), tuple(2 * n for n in TRANSIENT_ELEMENTS),
                                TRANSIENT_DT / 2)
        cells.append({"k": k, "rms": base["rms"], "extrapolation": base, "extrapolation_finer": finer,
                      "error": abs(finer["rms"] - base["rms"]), "rel_error": abs(finer["rms"] / base["rms"] - 1),
                      "by_mesh": by_mesh, "by_dt": by_dt, "seconds": time.perf_counter() - t0})
        _log(f"k={k:g}: {base['rms']:.8g} (finer level {finer['rms']:.8g}, {cells[-1]['rel_error']:.1e})")
    return {"move": MOVE, "f1_target_hz": f1, "elements": TRANSIENT_ELEMENTS, "dt": TRANSIENT_DT, "cells": cells}


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m validation.nlink_study")
    p.add_argument("what", choices=["frequencies", "transient", "all"])
    p.add_argument("--json", help="write the results to this file")
    a = p.parse_args(argv)
    out = {"system": str(ARM_FILE.name)}
    if a.what in ("frequencies", "all"):
        out["frequencies"] = fr = frequencies()
        print("| pose (deg) | mode | Exudyn extrapolated (Hz) | est. rel. error | order | Euler-Bernoulli limit "
              "| rel. diff |")
        print("|---|---:|---:|---:|---:|---:|---:|")
        for d in fr.values():
            ph, eb = d["physical"], d["euler_bernoulli"]
            for i in range(3):
                print(f"| {','.join(f'{q:g}' for q in d['pose_deg'])} | {i + 1} | {ph['extrapolated'][i]:.7f} | "
                      f"{ph['rel_error'][i]:.1e} | {ph['order'][i]:.2f} | {eb['extrapolated'][i]:.7f} | "
                      f"{d['rel_diff_euler_bernoulli'][i]:+.1e} |")
    if a.what in ("transient", "all"):
        out["transient"] = tr = transient()
        print(f"f1 at the target pose: {tr['f1_target_hz']:.7f} Hz")
        print("| k | RMS (m/s²) | mesh correction | dt correction | finer level | est. rel. error |")
        print("|---:|---:|---:|---:|---:|---:|")
        for c in tr["cells"]:
            e = c["extrapolation"]
            print(f"| {c['k']:g} | {c['rms']:.6f} | {e['mesh_correction']:+.2e} | {e['dt_correction']:+.2e} | "
                  f"{c['extrapolation_finer']['rms']:.6f} | {c['rel_error']:.1e} |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1, default=float)


if __name__ == "__main__":
    main()
