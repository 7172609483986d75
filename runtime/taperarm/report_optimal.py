"""Report section: the optimal rest-to-rest profiles of :mod:`taperarm.optimal` against the trapezoids
(k = 1..4), the 7th-order polynomial and the ZV / ZVD / EI input shapers, every candidate verified with the full
model (residual RMS, peak joint speed and acceleration), one case per task so the cases run in parallel."""
from __future__ import annotations

import time

import numpy as np

from .errors import TaperarmError


def tasks(cfg: dict) -> list[dict]:
    return [{"system": cfg["system"], "model": cfg["model"], "case": c, "tm": float(cfg["tm"]),
             "settings": dict(cfg.get("settings", {}))} for c in cfg["cases"]]


def compute_case(task: dict) -> dict:
    """One move: ``optimal.optimize_case`` on the task's arm, reduced to plain data for the report."""
    from . import optimal
    from .model import build_model
    from .transient import load_case

    t0 = time.perf_counter()
    arm = build_model(task["system"], task["model"])
    case = load_case(task["case"])
    kw = {"settings": optimal.OcpSettings(**task["settings"])} if task.get("settings") else {}
    result = optimal.optimize_case(arm, case.start, case.move, task["tm"], **kw)
    cands = []
    for c in result.candidates:
        cands.append({"name": c.name, "rms": float(c.rms_residual), "peak_speed": [float(x) for x in c.peak_speed],
                      "peak_accel": [float(x) for x in c.peak_accel], "t": np.asarray(c.t), "signal": np.asarray(c.signal)})
    return {"case": task["case"], "tm": task["tm"], "label": f"{task['system']} {task['model']}",
            "status": getattr(result.solution, "status", ""), "solve_s": float(getattr(result.solution, "solve_time_s",
                                                                                         float("nan"))),
            "seconds": time.perf_counter() - t0, "candidates": cands}


def render(report, cfg: dict, results: list) -> None:
    report.heading("Optimal motion profiles against trapezoids and input shapers")
    report.text(f"`taperarm.optimal.optimize_case` for {cfg['system']} {cfg['model']}, tm = {cfg['tm']:g} s: the "
                "optimal-control profile (minimum residual elastic energy under the trapezoids' peak joint speed and "
                "acceleration) and the baselines, each simulated with the full model; RMS residual over the 5 s after "
                "the stop (m/s²), peak speeds (rad/s) and accelerations (rad/s²) of joints 2 / 3.")
    rows, failed = [], []
    for res in results:
        if isinstance(res, BaseException):
            failed.append(str(res).splitlines()[0] if str(res) else type(res).__name__)
            continue
        for c in res["candidates"]:
            rows.append([res["case"], c["name"], c["rms"], c["peak_speed"][0], c["peak_speed"][1], c["peak_accel"][0],
                         c["peak_accel"][1]])
    if failed:
        report.text(f"**Not computed** for {len(failed)} of {len(results)} case(s) — `optimal.optimize_case` raised "
                    "or overran the budget: " + "; ".join(f"`{m}`" for m in failed))
    if not rows:
        return
    report.table("optimal_profiles", ["case", "profile", "RMS residual", "peak speed 2", "peak speed 3",
                                      "peak accel 2", "peak accel 3"], rows, digits=4)
    for res in results:
        if isinstance(res, BaseException):
            continue
        by = {c["name"]: c for c in res["candidates"]}
        others = [c for c in res["candidates"] if c["name"] != "optimal"]
        if "optimal" not in by or not others:
            raise TaperarmError(f"case {res['case']}: no optimal profile or no baseline among the candidates")
        best = min(others, key=lambda c: c["rms"])
        curves = [(c["t"], c["signal"], f"{c['name']}: RMS {c['rms']:.4f} m/s²")
                  for c in (by.get("trapezoid_k1"), best, by["optimal"]) if c is not None]
        report.signal_figure(f"optimal_{res['case']}", f"case {res['case']}: sensor signal, optimal vs baselines",
                             curves, res["tm"],
                             f"{res['label']}, case {res['case']}: optimal profile vs the best baseline ({best['name']})")
    report.text("Solver: " + "; ".join(f"{r['case']} {r['status']} ({r['seconds']:.1f} s)" for r in results
                                       if not isinstance(r, BaseException)))
