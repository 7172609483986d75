"""Report section: the measured-data loop on synthetic records — identify, calibrate, optimise, replay.

The "real arm" is sy1 perturbed (:data:`taperarm.measured.synthetic.PERTURBATION`: payload and elbow motor
masses, joint stiffnesses and damping changed); its records are taperarm's own simulation of it, measured as a
sensor would (white noise, bias, quantisation; the seed in ``reproduce.toml``).  From the records alone:
:func:`taperarm.measured.identify.identify_record` gives the modes, :func:`taperarm.study.record_calibration.calibrate_from_records`
the updated model, :func:`taperarm.optimal.studies.optimize_case` the profile on it, which is then replayed on the real
arm — against the profile optimised on the nominal model and the trapezoids, all replayed there.
"""
from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from taperarm.measured.records import Record
from taperarm.measured.synthetic import PERTURBATION, perturbed_system, synthetic_record
from taperarm.model.arm import build_model
from taperarm.model.system import load_system
from taperarm.model.system_edit import parameter_value
from taperarm.plots.figures import plot_identification
from taperarm.study.record_calibration import calibrate_from_records
from taperarm.model.poses import load_case
from taperarm.transient.simulation import simulate, simulate_motion
import taperarm.optimal as optimal
from taperarm.modal.analysis import first_natural_frequency


def compute(cfg: dict) -> dict:
    st = cfg.get("stiffening", True)  # the geometric stiffening of every model (off only to test the report fast)

    nominal = load_system(cfg["system"])
    truth = perturbed_system(nominal, **PERTURBATION)
    records, lines = [], []
    with tempfile.TemporaryDirectory() as folder:
        for i, name in enumerate(cfg["record_cases"]):
            case = load_case(name)
            rec = synthetic_record(nominal, case=name, k=1.0, tm=3.0, seed=cfg["seed"] + i, model=cfg["model"],
                                   stiffening=st)
            path = Path(folder) / f"{name}.csv"
            rec.write_csv(path)
            records.append((name, case.target_deg, rec))
            lines += ["[[records]]", f'file = "{path.name}"', f'pose = "{case.target_deg[0]:g},{case.target_deg[1]:g}"']
        (Path(folder) / "records.toml").write_text("\n".join(lines) + "\n")
        cal = calibrate_from_records(nominal, Path(folder) / "records.toml", cfg["fit"], model=cfg["model"])
    identified = []
    for (name, pose, rec), r in zip(records, cal.records):
        for mode in r.identification.modes:
            j = int(np.argmin(np.abs(rec.frequencies_hz - mode.frequency_hz)))
            identified.append([name, f"{pose[0]:g}, {pose[1]:g}", mode.frequency_hz, rec.frequencies_hz[j],
                               mode.damping_ratio, rec.damping_ratios[j]])
    parameters = []
    for n in cfg["fit"]:
        parameters.append([n, cal.initial[n], cal.fitted[n], parameter_value(truth, n)])
    case = load_case(cfg["case"])
    tm, tres = cfg["tm"], cfg["tres"]
    true_arm = build_model(truth, cfg["model"])
    replay = []
    for label, system in (("nominal model", nominal), ("calibrated model", cal.system)):
        arm = build_model(system, cfg["model"])
        result = optimal.optimize_case(arm, case.start, case.move, tm, tres=tres, baselines=False,
                                       settings=optimal.OcpSettings(stiffening=st))
        own = result.candidates[0].rms_residual
        real = simulate_motion(true_arm, result.solution.motion, case.start, tres, stiffening=st).rms_residual
        replay.append([f"optimal on the {label}", own, real])
    f1_cal = first_natural_frequency(build_model(cal.system, cfg["model"]), *case.target)
    for k in (1, 2, 3, 4):
        try:
            r = simulate(truth, cfg["model"], cfg["case"], k, tm=tm, tres=tres, f1=f1_cal, arm=true_arm, stiffening=st)
            replay.append([f"trapezoid k = {k} (T1h of the calibrated model)", None, r.rms_residual])
        except Exception as exc:  # noqa: BLE001 - an infeasible trapezoid is a row, not a failure
            replay.append([f"trapezoid k = {k}: {exc}", None, None])
    return {"identified": identified, "parameters": parameters, "replay": replay, "cfg": cfg,
            "record": (records[-1][0], records[-1][2].t, records[-1][2].acceleration, cal.records[-1].identification)}


def render(report, data: dict) -> None:
    cfg = data["cfg"]
    report.heading("The measured-data loop on synthetic records")
    report.text(f"The real arm: {cfg['system']} with the payload ×1.15, the elbow motor ×0.95, the joint stiffnesses "
                "×0.9 / ×1.1 and more damping (β ×1.3, α + 0.05 /s); its records: taperarm's own simulation of it "
                "(moves " + ", ".join(cfg["record_cases"]) + ", k = 1, tm = 3 s) sampled at 1 kHz with white noise "
                f"(40 dB), a 0.05 m/s² bias and 12-bit quantisation (seed {cfg['seed']}).  From the records alone: "
                "`taperarm identify` (the modes), `taperarm calibrate --records` (the model, fitting "
                f"{', '.join(cfg['fit'])}), `taperarm optimize` on the calibrated model, replayed on the real arm.")
    report.table("loop_identified", ["record", "pose (deg)", "identified f (Hz)", "true f (Hz)", "identified ζ",
                                     "true ζ"], data["identified"], formats=["", "", ".4f", ".4f", ".4f", ".4f"])
    report.table("loop_parameters", ["parameter", "nominal", "calibrated", "true"], data["parameters"],
                 formats=["", ".6g", ".6g", ".6g"])
    rows = data["replay"]
    best_trap = min((r[2] for r in rows if r[0].startswith("trapezoid") and r[2] is not None), default=None)
    shown = [[r[0], r[1], r[2], (100 * r[2] / best_trap) if (best_trap and r[2] is not None) else None] for r in rows]
    report.text(f"Case {cfg['case']}, tm = {cfg['tm']:g} s, every profile replayed on the real arm (the full model in the "
                "converged scheme); the optimal profiles under the default limits of their own model's trapezoids.")
    report.table("loop_replay", ["profile", "RMS on its own model (m/s²)", "RMS on the real arm (m/s²)",
                                 "of the best trapezoid (%)"], shown, formats=["", ".5f", ".5f", ".2f"])
    name, t, a, ident = data["record"]

    path = report.figure("loop_record", f"record {name}: the free vibration identified, and its spectrum")
    plot_identification(Record(f"synthetic {name}", "a", t, a), ident, path)
