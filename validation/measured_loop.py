"""The measured-data loop on an arm taperarm has not seen: the Exudyn reference (validation/exudyn_arm.py) of sy1
with a hidden perturbation is the "real arm".  Its records (free vibrations after three moves, measured as a
sensor would: 1 kHz, white noise at 40 dB, a bias, 12-bit quantisation) go through taperarm alone:
identify -> calibrate -> optimise on the calibrated model -> replay the profile on the real arm.

    PYTHONPATH=runtime:. python -m validation.measured_loop [--json out.json] [--no-stiffening]

Truth of the real arm: its frequencies linearised at rest at each record's final pose (Exudyn), and the Rayleigh
damping ratio zeta = beta omega / 2 of each (the reference's damping is the beta K of taperarm's model).
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from taperarm import load_system
from taperarm.measured.identify import identify_record
from taperarm.measured.synthetic import perturbed_system, sensor_reading
from taperarm.model.arm import build_model
from taperarm.model.poses import load_case
from taperarm.modal.analysis import first_natural_frequency
from taperarm.study.record_calibration import calibrate_from_records
import taperarm.optimal as optimal

from . import exudyn_arm as ea

#: the perturbation taperarm is not told: a different one from taperarm.measured.synthetic.PERTURBATION
#: (the reference refuses Rayleigh alpha, so only beta changes)
HIDDEN = {"tip_mass": 1.12, "elbow_mass": 0.93, "kmot2": 0.94, "kmot3": 1.07, "rayleigh_beta": 1.25}
RECORD_CASES = ("FF", "FS", "FR")
FIT = ("m2", "m3", "rayleigh_beta")
SAMPLE_RATE = 1000.0
RECORD_DT = 5e-4  #: s: two reference steps per sample, so the record needs no interpolation
ELEMENTS = ea.DEFAULT_ELEMENTS
SEED = 27


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def real_arm():
    return perturbed_system(load_system("sy1"), **HIDDEN)


def truth(system, pose_rad, n: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """(frequencies Hz, Rayleigh damping ratios) of the real arm linearised at rest at ``pose_rad``."""
    f = ea.frequencies(ea.build(system, ELEMENTS, start=pose_rad, damping=False), n)
    w = 2 * np.pi * np.asarray(f)
    return np.asarray(f), system.rayleigh_alpha / (2 * w) + system.rayleigh_beta * w / 2


def record(system, case_name: str, seed: int, elements=ELEMENTS, dt: float = RECORD_DT, tres: float = 5.0):
    """(t, reading) of the sensor during the free vibration after the move ``case_name`` (k = 1, tm = 3 s,
    the trapezoid of the *nominal* model's f1 — the operator does not know the real arm)."""
    case = load_case(case_name)
    f1 = first_natural_frequency(build_model(load_system("sy1"), "exact"), *case.target)
    r = ea.simulate(system, case.start, case.move, tm=3.0, k=1.0, tres=tres, f1=f1, elements=elements, dt=dt,
                    sample_rate=SAMPLE_RATE)
    reading, _, _ = sensor_reading(r.signal, r.rms, seed=seed)
    return r.t, reading


def identified_against_truth(system, elements=ELEMENTS, dt: float = RECORD_DT, cases=RECORD_CASES) -> list[dict]:
    """Per record: the identified modes beside the real arm's, and the records for calibration."""
    rows = []
    for i, name in enumerate(cases):
        t0 = time.perf_counter()
        t, a = record(system, name, SEED + i, elements, dt)
        ident = identify_record(t, a, window=(float(t[0]), float(t[-1])))
        f_true, z_true = truth(system, load_case(name).target)
        m1 = min(ident.modes, key=lambda m: abs(m.frequency_hz - f_true[0]))
        rows.append({"case": name, "t": t, "a": a, "f1": m1.frequency_hz, "f1_true": float(f_true[0]),
                     "zeta1": m1.damping_ratio, "zeta1_true": float(z_true[0]),
                     "f1_error": m1.frequency_hz / f_true[0] - 1, "zeta1_error": m1.damping_ratio / z_true[0] - 1})
        _log(f"record {name}: f1 {m1.frequency_hz:.5f} Hz (true {f_true[0]:.5f}, {rows[-1]['f1_error']:+.2e}), "
             f"zeta1 {m1.damping_ratio:.5f} (true {z_true[0]:.5f}, {rows[-1]['zeta1_error']:+.1%}) "
             f"[{time.perf_counter() - t0:.0f} s]")
    return rows


def calibrated(rows) -> object:
    """``calibrate --records`` on the records (written as CSV files with a records.toml)."""
    with tempfile.TemporaryDirectory() as folder:
        lines = []
        for r in rows:
            path = Path(folder) / f"{r['case']}.csv"
            path.write_text("t,a\n" + "\n".join(f"{t:.17g},{a:.17g}" for t, a in zip(r["t"], r["a"])) + "\n")
            pose = load_case(r["case"]).target_deg
            lines += ["[[records]]", f'file = "{path.name}"', f'pose = "{pose[0]:g},{pose[1]:g}"',
                      f'window = "{r["t"][0]:.6f}:{r["t"][-1]:.6f}"']
        (Path(folder) / "records.toml").write_text("\n".join(lines) + "\n")
        return calibrate_from_records(load_system("sy1"), Path(folder) / "records.toml", list(FIT), model="exact")


def replay(system, cal_system, case_name: str = "FR", tm: float = 1.5, stiffening: bool = True,
           models=("nominal", "calibrated"), elements=ELEMENTS) -> list[dict]:
    """The optimal profile of the calibrated (and of the nominal) model and the trapezoids k = 1..4 of the
    calibrated model's f1, each replayed on the real arm (the reference on ``elements``)."""
    case = load_case(case_name)
    out = []
    settings = optimal.OcpSettings(stiffening=stiffening)
    chosen = {"nominal": load_system("sy1"), "calibrated": cal_system}
    for label, sysm in ((m, chosen[m]) for m in models):
        arm = build_model(sysm, "exact")
        sol = optimal.solve_ocp(arm, case.start, case.move, tm, optimal.default_limits(
            optimal.baseline_motions(arm, case.start, case.move, tm, first_natural_frequency(arm, *case.target))),
            settings)
        r = ea.simulate_joint_motion(system, sol.motion, case.start, tres=5.0, elements=elements)
        out.append({"profile": f"optimal on the {label} model", "rms_real": r.rms})
        _log(f"{out[-1]['profile']}: {r.rms:.5f} m/s^2 on the real arm")
    f1_cal = first_natural_frequency(build_model(cal_system, "exact"), *case.target)
    for k in (1, 2, 3, 4):
        try:
            r = ea.simulate(system, case.start, case.move, tm=tm, k=k, tres=5.0, f1=f1_cal, elements=elements)
        except Exception as exc:  # noqa: BLE001 - an infeasible trapezoid is a row
            out.append({"profile": f"trapezoid k = {k}", "rms_real": None, "error": str(exc)})
            continue
        out.append({"profile": f"trapezoid k = {k}", "rms_real": r.rms})
        _log(f"trapezoid k = {k}: {r.rms:.5f} m/s^2 on the real arm")
    best = min(x["rms_real"] for x in out if x["profile"].startswith("trapezoid") and x["rms_real"] is not None)
    for x in out:
        x["of_best_trapezoid"] = None if x["rms_real"] is None else x["rms_real"] / best
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json")
    ap.add_argument("--no-stiffening", dest="stiffening", action="store_false",
                    help="optimise on the reduced model without the geometric stiffening (taperarm's default has it)")
    ap.add_argument("--no-replay", action="store_true")
    args = ap.parse_args(argv)
    system = real_arm()
    rows = identified_against_truth(system)
    cal = calibrated(rows)
    fitted = {n: cal.fitted[n] for n in FIT}
    true = {"m2": system.elbow.mass, "m3": system.tip.mass, "rayleigh_beta": system.rayleigh_beta}
    _log("calibrated: " + ", ".join(f"{n} = {fitted[n]:.6g} (true {true[n]:.6g})" for n in FIT))
    out = {"hidden": HIDDEN, "records": [{k: v for k, v in r.items() if k not in ("t", "a")} for r in rows],
           "fitted": fitted, "true": true}
    if not args.no_replay:
        out["replay"] = replay(system, cal.system, stiffening=args.stiffening)
    text = json.dumps(out, indent=1)
    if args.json:
        Path(args.json).write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
