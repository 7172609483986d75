"""Report section: Tables 5.10, 5.11 and 5.13 side by side (published, --thesis readings, default models,
calibrated models), RMS against k (Figs. 5.21-5.22) and one sensor-signal figure per case (thesis §5.3)."""
from __future__ import annotations

import numpy as np

from taperarm.model.arm import build_model
from taperarm.plots.figures import pyplot
from taperarm.thesis.published import modal_f1, table_5_10, table_5_11, table_5_13
from taperarm.model.poses import CASE_NAMES, load_case, pose_name
from taperarm.transient.simulation import residual_results, residual_table, simulate


K = (1, 2, 3, 4)


def _runs(system, tm: float = 3.0, cases=CASE_NAMES, stiffening: bool = True) -> dict:
    """The --thesis readings (never stiffened: the thesis formulation) and the default models."""
    out = {}
    for label, model, thesis in (("exact --thesis", "exact", True), ("stepped --thesis", "stepped", True),
                                 ("stepped", "stepped", False), ("exact", "exact", False)):
        out[label] = residual_table(system, model=model, thesis=thesis, tm=tm, cases=cases,
                                    **({} if thesis else {"stiffening": stiffening}))
    return out


def _table_with_f1(system, f1_by_pose: dict, tm: float, cases, stiffening: bool = True) -> dict:
    """residual_table of the exact model, but each profile timed with the given f1 of its target pose (T1h =
    0.5/f1, Table 2.2) instead of the model's own: how a calibrated arm responds to the thesis's profiles."""

    arm = build_model(system, "exact")
    out = {}
    for case in cases:
        pose = pose_name(load_case(case).target_deg)
        out[case] = [simulate(arm.system, "exact", case, k, tm=tm, f1=f1_by_pose[pose], arm=arm,
                              stiffening=stiffening).rms_residual for k in K]
    return out


def _schemes(system: str = "sy1", stiffening: bool = True) -> dict:
    """The default models' Table 5.10 in both time schemes: {model: {case: [(converged, its error estimate,
    newmark scheme), k = 1..4]}}."""
    out = {}
    for model in ("stepped", "exact"):
        conv = residual_results(system, model=model, stiffening=stiffening)
        newm = residual_table(system, model=model, scheme="newmark", stiffening=stiffening)
        out[model] = {case: [(r.rms_residual, r.time_error_estimate, newm[case][i]) for i, r in enumerate(row)]
                      for case, row in conv.items()}
    return out


def compute(cfg: dict, calibrated: dict) -> dict:
    st = cfg.get("stiffening", True)  # the default models' geometric stiffening (off only to test the report fast)
    data = {"t510": _runs("sy1", stiffening=st), "t510_sy2": _runs("sy2", stiffening=st),
            "t511": _runs("sy1", 2.0, ("FR",), st), "t513": _runs("sy3", 3.0, ("FF",), st),
            "schemes": _schemes(stiffening=st)}
    timing = {"sy1": ("Sim1-M1", modal_f1("sy1")["M1"]), "sy3": ("Sim3-M2", modal_f1("sy3")["M2"])}
    for name, keys, tm, cases in (("sy1", ("t510", "t511"), None, None), ("sy3", ("t513",), 3.0, ("FF",))):
        sim, f1 = timing[name]
        for label, system in calibrated.get(name, {}).items():
            for key in keys:
                t, c = (2.0, ("FR",)) if key == "t511" else (tm or 3.0, cases or CASE_NAMES)
                data[key][label] = residual_table(system, model="exact", tm=t, cases=c, stiffening=st)
                data[key][f"{label}, {sim} f1 timing"] = _table_with_f1(system, f1, t, c, st)
    signals = {}
    for case in CASE_NAMES:
        signals[case] = {}
        for k in cfg["signal_k"]:
            r = simulate(cfg["signal_system"], model=cfg["signal_model"], case=case, k=k, stiffening=st)
            signals[case][k] = (r.t, r.signal, r.rms_residual, r.profile.tm, r.window)
    data["signals"] = signals
    data["signal_label"] = f"{cfg['signal_system']} {cfg['signal_model']}"
    return data


def _side_by_side(published: dict, runs: dict, cases, pub_cols, exp_col):
    header = ["case", "k"] + [f"published {c}" for c in pub_cols] + list(runs)
    rows = []
    for case in cases:
        for i, k in enumerate(K):
            rows.append([case, k] + [published[case][c][i] for c in pub_cols] + [runs[m][case][i] for m in runs])
    dev = None
    if exp_col is not None:
        dev = []
        columns = [(f"published {c}", [published[case][c] for case in cases]) for c in pub_cols if c != exp_col]
        columns += [(m, [runs[m][case] for case in cases]) for m in runs]
        exp = np.array([published[case][exp_col] for case in cases], float).ravel()
        for name, values in columns:
            v = np.array(values, float).ravel()
            dev.append([name, float(np.sqrt(np.mean((v - exp) ** 2))), float(np.mean(np.abs(v / exp - 1.0)) * 100)])
    return header, rows, dev


def _deviation(report, name: str, dev, exp_col: str) -> None:
    report.table(name, ["column", f"RMS of (column − {exp_col}) (m/s²)", f"mean abs(column / {exp_col} − 1) (%)"], dev,
                 digits=3)


def _f1_text(system: str, column: str) -> str:
    """The published f1 at F, S, R of ``system``'s ``column`` (Tables 5.1-5.3), as "a / b / c"."""
    return " / ".join(f"{f:g}" for f in modal_f1(system)[column].values())


def render(report, data: dict) -> None:

    t510, t511, t513 = table_5_10(), table_5_11(), table_5_13()
    report.heading("Table 5.10: sy1, tm = 3 s, RMS residual acceleration (m/s²)")
    report.text("published: the thesis's columns; `--thesis`: the appendix listings read literally (A2 = exact, A1 = "
                "stepped; no geometric stiffening, as in the thesis formulation); stepped / exact: the corrected models, with "
                "the geometric stiffening of the rigid motion's axial forces (the default); cal. n: the exact model of fit n of the "
                "calibration section, with profiles timed by its own f1 (T1h = 0.5/f1) or — ', Sim1-M1 f1 timing' — by "
                f"the thesis's simulated f1 ({_f1_text('sy1', 'M1')} Hz), i.e. the thesis's profiles played on the "
                "calibrated arm.  If the experiments used profiles timed with the simulated f1 (the thesis computes "
                "T1h from its models), this last column is the one to compare with Exp1.")
    header, rows, dev = _side_by_side(t510, data["t510"], CASE_NAMES, ["Sim1_M2", "Sim1_M1", "Exp1"], "Exp1")
    report.table("table_5_10", header, rows)
    report.text("Distance of each column from the experiment Exp-1 (16 values):")
    _deviation(report, "table_5_10_vs_exp1", dev, "Exp1")
    report.heading("Table 5.10, sy2 columns (uniform links; the thesis prints no code for sy2)")
    header, rows, dev = _side_by_side(t510, data["t510_sy2"], CASE_NAMES, ["Sim2", "Exp2"], "Exp2")
    report.table("table_5_10_sy2", header, rows)
    _deviation(report, "table_5_10_sy2_vs_exp2", dev, "Exp2")
    report.heading("Table 5.11: sy1, FR, tm = 2 s")
    header, rows, dev = _side_by_side(t511, data["t511"], ("FR",), ["Sim1_M2", "Exp1"], "Exp1")
    report.table("table_5_11", header, rows)
    _deviation(report, "table_5_11_vs_exp1", dev, "Exp1")
    report.heading("Table 5.13: sy3 without payload, FF, tm = 3 s")
    report.text("sy3 runs use the shipped file (nominal lengths and masses); cal. n: the exact model of sy3 fit n, profiles timed by its own f1 or by the thesis's Sim3-M2 f1 "
                f"({modal_f1('sy3')['M2']['F']:g} Hz at F).")
    header, rows, dev = _side_by_side(t513, data["t513"], ("FF",), ["Sim3_M2", "Exp3"], "Exp3")
    report.table("table_5_13", header, rows)
    _deviation(report, "table_5_13_vs_exp3", dev, "Exp3")

    report.heading("Table 5.10, default models: the converged scheme against the thesis scheme")
    change = {k: [100 * (v[2] / v[0] - 1) for m in ("stepped", "exact") for case in CASE_NAMES
                  for v in [data["schemes"][m][case][K.index(k)]]] for k in K}
    odd, even = (change[1] + change[3]), (change[2] + change[4])
    worst = max(e for m in ("stepped", "exact") for case in CASE_NAMES for _, e, _ in data["schemes"][m][case])
    report.text("The default columns above are the time-converged answer of each model: steps landing on the "
                "trapezoid's switching instants, Richardson-extrapolated from the steps dt and dt/2, the residual in "
                "closed form, the sensor at its stated distance from the tip (85 mm); the estimate is the difference "
                f"the same extrapolation from 1.25 dt and dt makes (largest {worst:.1e} m/s²).  `newmark`: the same models, loads and profiles in the "
                "thesis's time scheme — Newmark with the system file's gamma = 0.005 and dt = 2.5 ms, the sensor at "
                "the nearest node (86.25 mm).  The difference is that scheme's error: for k = 1, 3 "
                f"{min(odd):+.2f} … {max(odd):+.2f} % (numerical damping, first-order accuracy), for k = 2, 4 — "
                "small residuals left after two large responses cancel — "
                f"{min(even):+.2f} … {max(even):+.2f} %.  The newmark scheme also flips with the last bit of tm "
                "(a sample on the stop is moving or at rest) unless the stop sample is decided by step index, as "
                "it is here.")
    rows = []
    for case in CASE_NAMES:
        for i, k in enumerate(K):
            row = [case, k]
            for model in ("stepped", "exact"):
                conv, err, newm = data["schemes"][model][case][i]
                row += [conv, err, newm, 100 * (newm / conv - 1)]
            rows.append(row)
    header = ["case", "k"] + [f"{m} {c}" for m in ("stepped", "exact")
                              for c in ("converged", "estimate", "newmark", "newmark − converged (%)")]
    report.table("table_5_10_schemes", header, rows,
                 formats=["", "g"] + [".4f", ".1e", ".4f", "+.2f"] * 2)

    report.heading("RMS against k (like Figs. 5.21–5.22)")
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    for ax, case in zip(axes.ravel(), CASE_NAMES):
        for label, values, style in (("published Sim1-M2", t510[case]["Sim1_M2"], "k--"),
                                     ("published Exp1", t510[case]["Exp1"], "r-"),
                                     ("exact --thesis", data["t510"]["exact --thesis"][case], "C0o"),
                                     ("exact", data["t510"]["exact"][case], "C2-"),
                                     *((lab, data["t510"][lab][case], "-.") for lab in data["t510"]
                                       if lab.startswith("cal.") and lab.endswith("timing"))):
            if values is not None:
                ax.plot(K, values, style, label=label, **({} if style.endswith("o") else {"marker": "o"}))
        ax.set_title(f"sy1, {case}, tm = 3 s")
        ax.set_xticks(K)
        ax.set_xlabel("k (tdec = k T1h)")
        ax.set_ylabel("RMS residual (m/s²)")
        ax.legend(fontsize=7)
    fig.tight_layout()
    path = report.figure("rms_vs_k", "RMS residual against k for the four moves: published, --thesis, corrected, calibrated (cal. n)")
    fig.savefig(path, dpi=100)
    plt.close(fig)

    report.heading("Sensor signals, one figure per case")
    for case, runs in data["signals"].items():
        curves = [(t, sig, f"k = {k}: RMS residual {rms:.4f} m/s²") for k, (t, sig, rms, _, _) in runs.items()]
        tm = next(iter(runs.values()))[3]
        report.signal_figure(f"signal_{case}", f"case {case}: the sensor signal for tdec = k T1h", curves, tm,
                             f"{data['signal_label']}, case {case}: sensor acceleration (stop at tm = {tm:g} s)")
