"""Report section: the optimal rest-to-rest profiles of :mod:`taperarm.optimal.problem` against the trapezoids
(k = 1..4), the 7th-order polynomial and the ZV / ZVD / EI input shapers, every candidate verified with the full
model (residual RMS, peak joint speed and acceleration), and the minimum motion time of one move for an RMS bound.

Work items (:func:`tasks`, settings from ``reproduce.toml [optimal]``): one per (model, case, tm) through
``optimal.optimize_case`` with the default limits (the largest trapezoid peaks at that tm), and one
``optimal.minimum_time`` search.  :mod:`taperarm.study.reproduce` runs them on its optimal-profile pool in the order
given and hands :func:`render` the results in the same order, an exception in place of a result for an item that
raised: :func:`render` pairs them with :func:`tasks` again and reports every failure with
its message (a failed item is a row marked FAILED, never left out)."""
from __future__ import annotations

import time

import numpy as np
import dataclasses

from taperarm.core.errors import TaperarmError
from taperarm.modal.analysis import first_natural_frequency
from taperarm.model.arm import build_model
from taperarm.model.system import with_frequencies_scaled
from taperarm.model.poses import load_case
from taperarm.transient.simulation import simulate_motion
import taperarm.optimal as optimal
from taperarm.optimal.studies import verification_options


def _label(tm: float) -> str:
    return f"{tm:g}".replace(".", "p")


def task_label(task: dict) -> str:
    """'exact FR tm=3' (a case) or 'minimum time exact FR' (the search): for progress and failure lines."""
    where = f"{task['model']} {task['case']}"
    if task["kind"] == "min_time":
        return f"minimum time {where}"
    return f"{where} tm={task['tm']:g}" + (f" robust {task['delta']:g}" if task["kind"] == "robust" else "")


def tasks(cfg: dict) -> list[dict]:
    """The minimum-time search first (the longest item), then every (model, case, tm) of the table."""
    settings = dict(cfg.get("settings", {}))
    out = []
    mt = cfg.get("min_time")
    if mt:
        out.append({"kind": "min_time", "system": cfg["system"], "model": mt["model"], "case": mt["case"],
                    "tm": float(mt["limits_tm"]), "rms_of": mt["rms_of"], "tolerance": float(mt["tolerance_s"]),
                    "tres": float(cfg["tres"]), "settings": settings})
    rb = cfg.get("robust")
    if rb:
        for case in rb["cases"]:
            out.append({"kind": "robust", "system": cfg["system"], "model": rb["model"], "case": case,
                        "tm": float(rb["tm"]), "delta": float(rb["delta"]), "tres": float(cfg["tres"]),
                        "settings": settings})
    figures = {(m, float(t)) for m in cfg["figure_models"] for t in cfg["figure_tm"]}
    for model in cfg["models"]:
        for tm in cfg["tm"]:
            for case in cfg["cases"]:
                out.append({"kind": "case", "system": cfg["system"], "model": model, "case": case,
                            "tm": float(tm), "tres": float(cfg["tres"]), "settings": settings,
                            "signals": (model, float(tm)) in figures})
    return out


def compute_case(task: dict) -> dict:
    """One work item, reduced to plain data for the report (an optimize_case or a minimum_time)."""

    t0 = time.perf_counter()
    arm = build_model(task["system"], task["model"])
    case = load_case(task["case"])
    settings = optimal.OcpSettings(**task["settings"])
    if task["kind"] == "min_time":
        return _min_time(task, arm, case, settings, t0)
    if task["kind"] == "robust":
        return _robust(task, arm, case, settings, t0)
    result = optimal.optimize_case(arm, case.start, case.move, task["tm"], tres=task["tres"], settings=settings)
    cands = []
    for c in result.candidates:
        d = {"name": c.name, "rms": float(c.rms_residual), "peak_speed": [float(x) for x in c.peak_speed],
             "peak_accel": [float(x) for x in c.peak_accel], "within_limits": result.limits.admit(c.peak_speed, c.peak_accel)}
        if task.get("signals"):
            d["t"], d["signal"] = np.asarray(c.t), np.asarray(c.signal)
        cands.append(d)
    return {"kind": "case", "model": task["model"], "case": task["case"], "tm": task["tm"],
            "label": f"{task['system']} {task['model']}", "status": str(result.solution.status),
            "solve_s": float(result.solution.solve_time_s), "seconds": time.perf_counter() - t0,
            "limits": {"speed": list(result.limits.speed), "accel": list(result.limits.accel)}, "candidates": cands}


def _min_time(task, arm, case, settings, t0) -> dict:
    """Limits of the trapezoids at ``task['tm']``, RMS bound = the full-model RMS of the baseline
    ``task['rms_of']`` at that tm, then ``optimal.minimum_time`` between the rigid-body bound and that tm."""

    tm = task["tm"]
    base = optimal.baseline_motions(arm, case.start, case.move, tm, first_natural_frequency(arm, *case.target))
    if task["rms_of"] not in base:
        raise TaperarmError(f"minimum time: no baseline {task['rms_of']!r} at tm = {tm:g} s (have {sorted(base)})")
    limits = optimal.default_limits(base)
    bound = float(simulate_motion(arm, base[task["rms_of"]], case.start, task["tres"],
                                  **verification_options(settings)).rms_residual)
    t1 = time.perf_counter()
    tm_min, res = optimal.minimum_time(arm, case.start, case.move, bound, limits, tm_high=tm,
                                       tolerance=task["tolerance"], tres=task["tres"], settings=settings)
    opt = res.candidate("optimal")
    return {"kind": "min_time", "model": task["model"], "case": task["case"], "tm": tm,
            "label": f"{task['system']} {task['model']}", "rms_of": task["rms_of"], "rms_bound": bound,
            "tolerance": task["tolerance"], "tm_min": float(tm_min), "rms_at_tm_min": float(opt.rms_residual),
            "status": str(res.solution.status), "search_s": time.perf_counter() - t1,
            "seconds": time.perf_counter() - t0,
            "limits": {"speed": list(limits.speed), "accel": list(limits.accel)}}


def _robust(task, arm, case, settings, t0) -> dict:
    """The nominal optimum, the robust optimum (``OcpSettings.robust`` = δ) and the baselines, each simulated
    with the full model at frequencies x (1-δ, 1, 1+δ) (:func:`taperarm.model.system.with_frequencies_scaled`)."""


    delta, tm = task["delta"], task["tm"]
    base = optimal.baseline_motions(arm, case.start, case.move, tm, first_natural_frequency(arm, *case.target))
    limits = optimal.default_limits(base)
    nominal = optimal.solve_ocp(arm, case.start, case.move, tm, limits, settings)
    robust = optimal.solve_ocp(arm, case.start, case.move, tm, limits, dataclasses.replace(settings, robust=delta))
    profiles = {"optimal": nominal.motion, f"optimal_robust_{delta:g}": robust.motion, **base}
    factors = (1 - delta, 1.0, 1 + delta)
    arms = [arm if f == 1 else build_model(with_frequencies_scaled(arm.system, f), arm.model) for f in factors]
    rms = {name: [float(simulate_motion(a, m, case.start, task["tres"], **verification_options(settings)).rms_residual)
                  for a in arms] for name, m in profiles.items()}
    within = {name: limits.admit(*m.peaks(1e-4)) for name, m in profiles.items()}
    return {"kind": "robust", "model": task["model"], "case": task["case"], "tm": tm, "delta": delta,
            "label": f"{task['system']} {task['model']}", "factors": list(factors), "rms": rms, "within": within,
            "status": [str(nominal.status), str(robust.status)],
            "solve_s": [float(nominal.solve_time_s), float(robust.solve_time_s)], "seconds": time.perf_counter() - t0}


def _render_robust(report, pairs) -> None:
    items = [(t, r) for t, r in pairs if t["kind"] == "robust"]
    if not items:
        return
    t0 = items[0][0]
    report.heading("Robustness to a frequency error", level=3)
    report.text(f"The profile optimised for the nominal model and the one optimised for frequencies known to "
                f"±{100 * t0['delta']:g}% (`taperarm optimize --robust {t0['delta']:g}`: the mean residual energy of "
                "the reduced models with every frequency x (1-δ, 1, 1+δ)), with the baselines, each simulated with "
                "the full model whose frequencies are all scaled (Young's modulus and joint stiffnesses x factor²; "
                f"{t0['system']} {t0['model']}, tm = {t0['tm']:g} s, the default limits).  RMS residual (m/s²).")
    rows = []
    for t, r in items:
        if isinstance(r, BaseException):
            rows.append([t["case"], None, None, None, None, None, f"FAILED: {_message(r)}"])
            continue
        for name, values in r["rms"].items():
            rows.append([t["case"], name, *values, max(values), "yes" if r["within"][name] else "no"])
    f = items[0][0]["delta"]
    report.table("optimal_robust",
              ["case", "profile", f"RMS at f x {1 - f:g}", "RMS at f x 1", f"RMS at f x {1 + f:g}", "worst",
               "within limits"], rows, formats=["", "", ".4f", ".4f", ".4f", ".4f", ""])
    done = [r for _, r in items if not isinstance(r, BaseException)]
    if done:
        report.text("Solve times (nominal, robust): " + "; ".join(
            f"{r['case']} {r['solve_s'][0]:.1f} s, {r['solve_s'][1]:.1f} s" for r in done) + ".")


def _message(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def render(report, cfg: dict, results: list) -> None:
    items = tasks(cfg)
    if len(items) != len(results):
        raise TaperarmError(f"optimal section: {len(results)} results for {len(items)} work items")
    pairs = list(zip(items, results))
    cases = [(t, r) for t, r in pairs if t["kind"] == "case"]
    report.heading("Optimal motion profiles against trapezoids and input shapers")
    report.text(f"`taperarm.optimal.studies.optimize_case` for {cfg['system']}, models {' and '.join(cfg['models'])}, cases "
                f"{', '.join(cfg['cases'])}, tm = {' and '.join(f'{t:g}' for t in cfg['tm'])} s: the optimal-control "
                "profile (minimum residual elastic energy under joint speed and acceleration limits) and the baselines "
                "(trapezoids k = 1…4, poly7, ZV / ZVD / EI-shaped trapezoids), every one simulated with the full model "
                f"({'with' if optimal.OcpSettings(**cfg.get('settings', {})).stiffening else 'without'} the geometric "
                "stiffening, as the OCP's reduced model); the OCP is robust to the move's amplitude "
                f"(`OcpSettings.robust_amplitude` = {optimal.OcpSettings(**cfg.get('settings', {})).robust_amplitude:g}: "
                "the mean residual energy of the move scaled by 1 ± that, so that the profile holds on a nonlinear "
                "arm, docs/validation.md; 0 would be the move alone); "
                f"RMS residual over the {cfg['tres']:g} s after the stop (m/s²).  Limits: the defaults of `taperarm "
                "optimize`, the largest peak joint speed and acceleration of the trapezoids at the same tm; the "
                "optimal profile is held to them, the baselines are not — *within limits* is the best baseline whose "
                "peaks respect them (in practice a trapezoid), *all* the best of every baseline (poly7 and the shapers "
                "exceed the limits).  Ratios in %.  Solve: IPOPT wall time of the two OCP stages (shared machine).")
    rows, detail, failed = [], [], []
    for t, r in cases:
        key = [t["model"], t["case"], t["tm"]]
        if isinstance(r, BaseException):
            failed.append((t, _message(r)))
            rows.append(key + [None] * 8 + [f"FAILED: {_message(r)}"])
            continue
        by = {c["name"]: c for c in r["candidates"]}
        opt = by.get("optimal")
        base = [c for c in r["candidates"] if c["name"] != "optimal"]
        if opt is None or not base:
            raise TaperarmError(f"{t['model']} {t['case']} tm = {t['tm']:g}: no optimal profile or no baseline")
        within = [c for c in base if c["within_limits"]]
        best_in = min(within, key=lambda c: c["rms"]) if within else None
        best_all = min(base, key=lambda c: c["rms"])
        rows.append(key + [opt["rms"], best_in["name"] if best_in else None, best_in["rms"] if best_in else None,
                           100 * opt["rms"] / best_in["rms"] if best_in else None, best_all["name"], best_all["rms"],
                           100 * opt["rms"] / best_all["rms"], r["solve_s"], r["status"]])
        for c in r["candidates"]:
            detail.append(key + [c["name"], c["rms"], *c["peak_speed"], *c["peak_accel"], c["within_limits"]])
    if failed:
        report.text(f"**FAILED: {len(failed)} of {len(cases)} case(s)** — `optimal.optimize_case` raised: "
                    + "; ".join(f"{t['model']} {t['case']} tm = {t['tm']:g} s: `{m}`"
                                                     for t, m in failed))
    report.table("optimal_profiles",
              ["model", "case", "tm (s)", "optimal RMS", "best within limits", "RMS", "optimal / within (%)",
               "best of all", "RMS", "optimal / all (%)", "solve (s)", "solver status"], rows,
              formats=["", "", "g", ".5f", "", ".4f", ".2f", "", ".4f", ".1f", ".1f", ""])
    if detail:
        name = report.csv("optimal_candidates", ["model", "case", "tm", "profile", "RMS residual (m/s^2)",
                                                 "peak speed 2 (rad/s)", "peak speed 3 (rad/s)",
                                                 "peak accel 2 (rad/s^2)", "peak accel 3 (rad/s^2)", "within limits"],
                          detail)
        report.text(f"Every candidate's RMS and peak joint speeds / accelerations (rad/s, rad/s²): [{name}]({name}).")
    for t, r in pairs:
        if t["kind"] == "min_time":
            _render_min_time(report, t, r)
    _render_robust(report, pairs)
    for t, r in cases:
        if isinstance(r, BaseException) or not t["signals"]:
            continue
        by = {c["name"]: c for c in r["candidates"]}
        base = [c for c in r["candidates"] if c["name"] != "optimal"]
        within = [c for c in base if c["within_limits"]]
        shown = [min(within, key=lambda c: c["rms"])] if within else []
        best_all = min(base, key=lambda c: c["rms"])
        if best_all not in shown:
            shown.append(best_all)
        curves = [(c["t"], c["signal"], f"{c['name']}: RMS {c['rms']:.4g} m/s²") for c in shown + [by["optimal"]]]
        report.signal_figure(f"optimal_{t['model']}_{t['case']}_tm{_label(t['tm'])}",
                             f"{r['label']}, case {t['case']}, tm = {t['tm']:g} s: sensor signal, optimal vs the best "
                             "baselines", curves, t["tm"],
                             f"{r['label']} {t['case']}, tm = {t['tm']:g} s: optimal vs best baselines")
    done = [r for _, r in cases if not isinstance(r, BaseException)]
    if done:
        report.text(f"Solver: {len(done)} of {len(cases)} cases solved, IPOPT time {sum(r['solve_s'] for r in done):.1f} s "
                    f"in all (per case {min(r['solve_s'] for r in done):.1f}–{max(r['solve_s'] for r in done):.1f} s; "
                    f"with model, reduction and the verification of 9 candidates "
                    f"{min(r['seconds'] for r in done):.1f}–{max(r['seconds'] for r in done):.1f} s per case).")


def _render_min_time(report, t: dict, r) -> None:
    report.heading("Minimum motion time for an RMS bound", level=3)
    what = (f"`optimal.minimum_time` for {t['system']} {t['model']}, case {t['case']}: the shortest tm (bisection to "
            f"{t['tolerance']:g} s, between the rigid-body bound and {t['tm']:g} s) whose optimal profile, verified with "
            f"the full model, leaves RMS <= the bound, under the limits of the tm = {t['tm']:g} s trapezoids; the "
            f"bound is the full-model RMS of {t['rms_of']} at tm = {t['tm']:g} s in the same model.")
    if isinstance(r, BaseException):
        report.text(what + f"\n\n**FAILED**: `{_message(r)}`")
        return
    sp, ac = (float(x) for x in np.rad2deg(r["limits"]["speed"])), (float(x) for x in np.rad2deg(r["limits"]["accel"]))
    report.text(what)
    report.table("optimal_min_time",
              ["model", "case", "limits of tm (s)", "speed limit 2 (deg/s)", "speed limit 3 (deg/s)",
               "accel limit 2 (deg/s²)", "accel limit 3 (deg/s²)", "bound from", "RMS bound", "tm_min (s)",
               "reduction vs tm (%)", "RMS at tm_min", "solver status", "search (s)"],
              [[t["model"], t["case"], t["tm"], *sp, *ac, r["rms_of"], r["rms_bound"], r["tm_min"],
                100 * (1 - r["tm_min"] / t["tm"]), r["rms_at_tm_min"], r["status"], r["search_s"]]],
              formats=["", "", "g", ".2f", ".2f", ".2f", ".2f", "", ".4f", ".3f", ".1f", ".4f", "", ".1f"])
