"""taperarm against the Exudyn nonlinear reference (validation/exudyn_arm.py): measured, never tuned.

    PYTHONPATH=runtime:. python -m validation.compare frequencies     # at-rest f1..f3 at F, S, R
    PYTHONPATH=runtime:. python -m validation.compare convergence     # the reference's dt and element series
    PYTHONPATH=runtime:. python -m validation.compare table           # Table 5.10 (sy1 exact, 32 cells)
    PYTHONPATH=runtime:. python -m validation.compare scaling         # FF k = 2 with the move x 1, 1/2, 1/4, 1/8
    PYTHONPATH=runtime:. python -m validation.compare strain-rate     # both dampings against the stored cells
    PYTHONPATH=runtime:. python -m validation.compare second-order    # the second-order correction, stored cells
    PYTHONPATH=runtime:. python -m validation.compare all --json out.json

The reference value of a cell is Richardson-extrapolated in the element count and the time step from three
runs (both errors are measured O(h^2) and O(dt^2), README): A = (E, dt), B = (2E, dt), C = (E, dt/2),
R = A + 4/3 (B - A) + 4/3 (C - A); its error estimate is the size of the two corrections' change one level
finer where measured (README, ``convergence``).
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from taperarm import load_system
from taperarm.transient import simulate as ta_simulate
from taperarm.transient.simulation import load_case

from . import exudyn_arm as ea
from . import exudyn_nlink as en

SYSTEM = "sy1"
BASE_ELEMENTS = (32, 40)  #: Richardson base mesh (E); the finer is (64, 80)
BASE_DT = 6.25e-4  #: Richardson base step (s); the finer is dt/2
POSES = {"F": (0.0, 0.0), "S": (45.0, 90.0), "R": (90.0, 170.0)}


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def extrapolated(run, elements=BASE_ELEMENTS, dt=BASE_DT) -> dict:
    """Richardson in elements and dt of ``run(elements, dt) -> rms`` (``exudyn_nlink.extrapolated``)."""
    return en.extrapolated(run, elements, dt)


def taperarm_cell(case: str, k: float, scale: float = 1.0, model: str = "exact"):
    c = load_case(case)
    move = tuple(scale * m for m in c.move_deg)
    return ta_simulate(SYSTEM, model=model, case=case, k=k, move=move, stiffening=False)  # the plain column


def reference_cell(case: str, k: float, scale: float = 1.0, f1: float | None = None,
                   elements=BASE_ELEMENTS, dt=BASE_DT) -> dict:
    s = load_system(SYSTEM)
    c = load_case(case)
    move = tuple(scale * m for m in c.move)
    if f1 is None:
        f1 = ea.taperarm_target_f1(s, c.start, c.move)
    t0 = time.perf_counter()
    out = extrapolated(lambda ne, h: ea.simulate(s, c.start, move, tm=3.0, k=k, tres=5.0, f1=f1, elements=ne,
                                                  dt=h).rms, elements, dt)
    out["seconds"] = time.perf_counter() - t0
    return out


# ------------------------------------------------------------------------------------------------ studies
def frequencies(elements_list=((16, 20), (32, 40), (64, 80), (128, 160))) -> dict:
    from taperarm import build_model
    from taperarm.modal import natural_modes
    s = load_system(SYSTEM)
    model = build_model(s, model="exact")
    out = {}
    for pose, deg in POSES.items():
        rad = np.deg2rad(deg)
        ta = natural_modes(model, *rad, n_modes=3).frequencies_hz
        ex = {ne: ea.frequencies(ea.build(s, ne, rad), 3) for ne in elements_list}
        a, b = ex[elements_list[-2]], ex[elements_list[-1]]
        rich = b + (b - a) / 3.0
        out[pose] = {"taperarm": list(map(float, ta)), "exudyn": {f"{n[0]},{n[1]}": list(map(float, f))
                                                                 for n, f in ex.items()},
                     "exudyn_extrapolated": list(map(float, rich)),
                     "rel_diff_extrapolated": list(map(float, rich / ta - 1))}
    return out


def convergence(case="FF", k=2.0) -> dict:
    """The reference's own series on one cell: dt at the base mesh, the element count at the base dt."""
    s = load_system(SYSTEM)
    c = load_case(case)
    f1 = ea.taperarm_target_f1(s, c.start, c.move)
    run = lambda ne, h: ea.simulate(s, c.start, c.move, tm=3.0, k=k, tres=5.0, f1=f1, elements=ne, dt=h)  # noqa: E731
    dts = [2.5e-3, 1.25e-3, 6.25e-4, 3.125e-4]
    meshes = [(8, 10), (16, 20), (32, 40), (64, 80), (128, 160)]
    by_dt = {}
    for h in dts:
        r = run(BASE_ELEMENTS, h)
        by_dt[h] = (r.rms, r.seconds)
        _log(f"  {case} k={k:g} elements {BASE_ELEMENTS} dt {h:g}: {r.rms:.8g} ({r.seconds:.1f} s)")
    by_mesh = {}
    for ne in meshes:
        r = run(ne, BASE_DT)
        by_mesh[ne] = (r.rms, r.seconds)
        _log(f"  {case} k={k:g} elements {ne} dt {BASE_DT:g}: {r.rms:.8g} ({r.seconds:.1f} s)")
    # the extrapolation from the base level against one from a level finer in both
    R0 = by_mesh[BASE_ELEMENTS][0] + 4 / 3 * (by_mesh[(64, 80)][0] - by_mesh[BASE_ELEMENTS][0]) \
        + 4 / 3 * (by_dt[BASE_DT / 2][0] - by_dt[BASE_DT][0])
    return {"case": case, "k": k, "by_dt": {str(h): v for h, v in by_dt.items()},
            "by_mesh": {f"{n[0]},{n[1]}": v for n, v in by_mesh.items()}, "extrapolated": R0}


def table(cases=("FF", "FS", "FR", "SR"), ks=(1, 2, 3, 4)) -> list[dict]:
    rows = []
    s = load_system(SYSTEM)
    for case in cases:
        c = load_case(case)
        f1 = ea.taperarm_target_f1(s, c.start, c.move)
        for k in ks:
            ta = taperarm_cell(case, k)
            st = taperarm_cell(case, k, model="stepped")  # Model-I, its own f1 (the thesis's cell)
            ref = reference_cell(case, k, f1=f1)
            rel = ta.rms_residual / ref["rms"] - 1
            rows.append({"case": case, "k": k, "taperarm": ta.rms_residual, "exudyn": ref["rms"], "rel_diff": rel,
                         "taperarm_stepped": st.rms_residual, "rel_diff_stepped": st.rms_residual / ref["rms"] - 1,
                         **{f"exudyn_{key}": v for key, v in ref.items() if key != "rms"}})
            _log(f"{case} k={k}: taperarm {ta.rms_residual:.6g}  exudyn {ref['rms']:.6g}  rel {rel:+.3e}  "
                 f"(mesh corr {ref['mesh_correction'] / ref['rms']:+.1e}, dt corr {ref['dt_correction'] / ref['rms']:+.1e},"
                 f" {ref['seconds']:.0f} s)")
    return rows


def scaling(case="FF", k=2.0, scales=(1.0, 0.5, 0.25, 0.125)) -> dict:
    rows = []
    s = load_system(SYSTEM)
    c = load_case(case)
    f1 = ea.taperarm_target_f1(s, c.start, c.move)
    for a in scales:
        ta = taperarm_cell(case, k, a)
        ref = reference_cell(case, k, a, f1=f1)
        rel = ta.rms_residual / ref["rms"] - 1
        rows.append({"scale": a, "taperarm": ta.rms_residual, "exudyn": ref["rms"], "rel_diff": rel,
                     "exudyn_A": ref["A"]})
        _log(f"{case} k={k:g} x{a:g}: taperarm {ta.rms_residual:.6g} exudyn {ref['rms']:.6g} rel {rel:+.3e}")
    a = np.array([r["scale"] for r in rows])
    d = np.array([r["rel_diff"] for r in rows])
    slope_all = float(np.polyfit(np.log(a), np.log(np.abs(d)), 1)[0])
    slope3 = float(np.polyfit(np.log(a[:3]), np.log(np.abs(d[:3])), 1)[0])  # above the reference's floor
    c2, c1, c0 = (float(x) for x in np.polyfit(a, d, 2))
    return {"case": case, "k": k, "rows": rows, "slope": slope3, "slope_all": slope_all,
            "fit": {"c2": c2, "c1": c1, "c0": c0}}


def _print_table(rows):
    print("| case | k | taperarm exact (m/s²) | Exudyn (m/s²) | rel. diff | taperarm stepped (m/s²) | rel. diff |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['case']} | {r['k']:g} | {r['taperarm']:.5f} | {r['exudyn']:.5f} | {100 * r['rel_diff']:+.3f} % | "
              f"{r['taperarm_stepped']:.5f} | {100 * r['rel_diff_stepped']:+.3f} % |")


def stiffened_table(results: str = "validation/results.json") -> list[dict]:
    """taperarm with the geometric stiffening (fast path, converged scheme) against the stored Exudyn values of
    ``table`` (no Exudyn run: the reference cells of ``results``)."""
    from taperarm import build_model
    arm = build_model(load_system(SYSTEM), model="exact")
    rows = []
    for r in json.loads(open(results).read())["table"]:
        s = ta_simulate(SYSTEM, model="exact", case=r["case"], k=r["k"], arm=arm, stiffening=True).rms_residual
        rows.append({"case": r["case"], "k": r["k"], "plain": r["taperarm"], "stiffened": s, "exudyn": r["exudyn"],
                     "rel_diff_plain": r["taperarm"] / r["exudyn"] - 1, "rel_diff_stiffened": s / r["exudyn"] - 1})
    return rows


def strain_rate_table(results: str = "validation/results.json",
                      nlink: str = "validation/results_nlink.json") -> list[dict]:
    """taperarm's default model (stiffened, fast path, converged scheme) with the thesis's damping and with the
    strain-rate damping (``damping="strain-rate"``) against the stored reference cells (no Exudyn run): sy1's
    Table 5.10 (exact, tm = 3 s) and the three-link example's move (arm3, 20 elements per link, the reference's
    own f1)."""
    from taperarm import build_model
    arm = build_model(load_system(SYSTEM), model="exact")
    rows = []
    for r in json.loads(open(results).read())["table"]:
        got = [ta_simulate(SYSTEM, model="exact", case=r["case"], k=r["k"], arm=arm, damping=d).rms_residual
               for d in ("rayleigh", "strain-rate")]
        rows.append({"arm": SYSTEM, "case": r["case"], "k": r["k"], "rayleigh": got[0], "strain_rate": got[1],
                     "reference": r["exudyn"]})
    move = json.loads(open(nlink).read())["transient"]
    arm3 = build_model("arm3", model="exact")
    for cell in move["cells"]:
        got = [ta_simulate("arm3", arm=arm3, case=None, k=cell["k"], damping=d, f1=move["f1_target_hz"],
                           **move["move"]).rms_residual for d in ("rayleigh", "strain-rate")]
        rows.append({"arm": "arm3", "case": "60,90,45", "k": cell["k"], "rayleigh": got[0], "strain_rate": got[1],
                     "reference": cell["rms"]})
    for row in rows:
        row["rel_diff_rayleigh"] = row["rayleigh"] / row["reference"] - 1
        row["rel_diff_strain_rate"] = row["strain_rate"] / row["reference"] - 1
    return rows


def second_order_table(results: str = "validation/results.json", nlink: str = "validation/results_nlink.json",
                       arms=("arm3", SYSTEM)) -> list[dict]:
    """The second-order (von Kármán) correction (:mod:`taperarm.transient.second_order`) against the stored
    reference cells (no Exudyn run): the three-link example's move (arm3, 20 elements per link, the reference's
    own f1) and sy1's Table 5.10 (exact, tm = 3 s).  Each row: the default model (stiffened, thesis damping),
    the same with the strain-rate damping (the linear part of the correction's dense run) and corrected."""
    from taperarm import build_model
    from taperarm.transient.second_order import second_order_residual
    rows = []

    def row(arm_name, arm, case, k, reference, **kw):
        default = ta_simulate(arm_name, arm=arm, k=k, case=case, **kw)
        linear = ta_simulate(arm_name, arm=arm, k=k, case=case, damping="strain-rate", **kw)
        so = second_order_residual(arm, linear.joint_motion, linear.case.start, 5.0)
        _log(f"{arm_name} {case} k={k:g}: {default.rms_residual:.6f} {so.rms_linear:.6f} {so.rms_residual:.6f} "
             f"(reference {reference:.6f})")
        rows.append({"arm": arm_name, "case": case or "60,90,45", "k": k, "default": default.rms_residual,
                     "strain_rate": linear.rms_residual, "strain_rate_dense": so.rms_linear,
                     "second_order": so.rms_residual, "second_order_time_error": so.time_error_estimate,
                     "reference": reference})
    if "arm3" in arms:
        move = json.loads(open(nlink).read())["transient"]
        arm3 = build_model("arm3", model="exact")
        for cell in move["cells"]:
            row("arm3", arm3, None, cell["k"], cell["rms"], f1=move["f1_target_hz"], **move["move"])
    if SYSTEM in arms:
        arm = build_model(load_system(SYSTEM), model="exact")
        for r in json.loads(open(results).read())["table"]:
            row(SYSTEM, arm, r["case"], r["k"], r["exudyn"])
    for r in rows:
        for key in ("default", "strain_rate", "second_order"):
            r[f"rel_diff_{key}"] = r[key] / r["reference"] - 1
    return rows


def profiles(cases=(("FF", 3.0), ("FR", 3.0), ("FF", 1.5), ("FR", 1.5)), stiffening: bool = True,
             robust_amplitude: float | None = None, verify_stiffened: bool = True,
             trapezoids: dict | None = None, damping: str = "rayleigh") -> list[dict]:
    """The optimal profiles of ``taperarm optimize`` (sy1 exact, default limits; the OCP with or without the
    stiffening) replayed in the reference, beside the trapezoids k = 1..4 replayed there: the optimum's RMS, its
    ratio to the best within-limit baseline there (the trapezoids: they define the limits) and to what taperarm
    (stiffened full model; ``verify_stiffened=False``: the thesis formulation's, the prediction of an OCP without the
    stiffening in its own model) predicts for it.  ``robust_amplitude`` (default: the OCP's) 0 gives the nominal
    optimum.  ``trapezoids`` (a dict, filled here) keeps the trapezoids' replays between calls: they do not depend
    on the OCP.  ``damping`` (``OcpSettings.damping``): the OCP's and the prediction's damping form."""
    import taperarm.optimal as optimal
    from taperarm import build_model
    from taperarm.modal.analysis import first_natural_frequency
    system = load_system(SYSTEM)
    arm = build_model(system, model="exact")
    rows = []
    for name, tm in cases:
        case = load_case(name)
        f1 = first_natural_frequency(arm, *case.target)
        amp = {} if robust_amplitude is None else {"robust_amplitude": robust_amplitude}
        settings = optimal.OcpSettings(stiffening=stiffening, damping=damping, **amp)
        res = optimal.optimize_case(arm, case.start, case.move, tm, settings=settings, baselines=False,
                                    stiffening=verify_stiffened)
        predicted = res.candidate("optimal").rms_residual
        ref = ea.simulate_joint_motion(system, res.solution.motion, case.start, tres=5.0).rms
        traps = {} if trapezoids is None else trapezoids.setdefault((name, tm), {})
        for k in (1, 2, 3, 4):
            if k in traps:
                continue
            try:
                traps[k] = ea.simulate(system, case.start, case.move, tm=tm, k=k, tres=5.0, f1=f1).rms
            except Exception:  # noqa: BLE001 - an infeasible trapezoid is left out
                continue
        kbest = min(traps, key=traps.get)
        rows.append({"case": name, "tm": tm, "stiffened_ocp": stiffening, "stiffened_prediction": verify_stiffened,
                     "damping": damping,
                     "robust_amplitude": settings.robust_amplitude, "taperarm_predicted": predicted,
                     "exudyn": ref, "best_trapezoid": f"k{kbest}", "best_trapezoid_exudyn": traps[kbest],
                     "of_best": ref / traps[kbest], "of_predicted": ref / predicted})
        _log(f"{name} tm={tm:g}: Exudyn {ref:.5g}, predicted {predicted:.5g}, best trapezoid k{kbest} "
             f"{traps[kbest]:.5g} -> {100 * ref / traps[kbest]:.2f} %, {ref / predicted:.2f}x predicted")
    return rows


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m validation.compare")
    p.add_argument("what", choices=["frequencies", "convergence", "table", "scaling", "stiffened", "profiles",
                                    "strain-rate", "second-order", "all"])
    p.add_argument("--arms", default="arm3,sy1", help="second-order: the arms (arm3, sy1)")
    p.add_argument("--plain-ocp", action="store_true", help="profiles: the OCP without the stiffening")
    p.add_argument("--robust-amplitude", type=float, default=None,
                   help="profiles: the OCP's robust_amplitude (default the OCP's; 0: the nominal optimum)")
    p.add_argument("--damping", default="rayleigh", choices=("rayleigh", "strain-rate"),
                   help="profiles: the OCP's and the prediction's damping (default rayleigh, the thesis's)")
    p.add_argument("--json", help="write the results to this file")
    p.add_argument("--cases", default="FF,FS,FR,SR")
    p.add_argument("--ks", default="1,2,3,4")
    a = p.parse_args(argv)
    out = {}
    if a.what in ("frequencies", "all"):
        out["frequencies"] = fr = frequencies()
        print("| pose | mode | taperarm (Hz) | Exudyn extrapolated (Hz) | rel. diff |")
        print("|---|---:|---:|---:|---:|")
        for pose, d in fr.items():
            for i in range(3):
                print(f"| {pose} | {i + 1} | {d['taperarm'][i]:.6f} | {d['exudyn_extrapolated'][i]:.6f} | "
                      f"{d['rel_diff_extrapolated'][i]:+.2e} |")
    if a.what in ("convergence", "all"):
        out["convergence"] = [convergence("FF", 1.0), convergence("FF", 2.0)]
        for cv in out["convergence"]:
            print(f"{cv['case']} k={cv['k']:g}: by dt {cv['by_dt']}; by mesh {cv['by_mesh']}; "
                  f"extrapolated {cv['extrapolated']:.8g}")
    if a.what in ("table", "all"):
        out["table"] = rows = table(a.cases.split(","), [float(x) for x in a.ks.split(",")])
        _print_table(rows)
    if a.what in ("scaling", "all"):
        out["scaling"] = sc = scaling()
        print("| move scale | taperarm | Exudyn | rel. diff |")
        print("|---:|---:|---:|---:|")
        for r in sc["rows"]:
            print(f"| {r['scale']:g} | {r['taperarm']:.6f} | {r['exudyn']:.6f} | {100 * r['rel_diff']:+.4f} % |")
        print(f"log-log slope of |rel. diff| against the move scale: {sc['slope']:.3f} (x1..x1/4), "
              f"{sc['slope_all']:.3f} (all); rel. diff = {sc['fit']['c2']:+.4g} a^2 {sc['fit']['c1']:+.4g} a "
              f"{sc['fit']['c0']:+.3g}")
    if a.what == "profiles":
        out["profiles"] = rows = profiles(stiffening=not a.plain_ocp, robust_amplitude=a.robust_amplitude,
                                          damping=a.damping)
        print("| case | tm (s) | OCP | robust amplitude | Exudyn RMS (m/s²) | taperarm predicts | best trapezoid in Exudyn | of the best "
              "| of the prediction |")
        print("|---|---:|---|---:|---:|---:|---|---:|---:|")
        for r in rows:
            print(f"| {r['case']} | {r['tm']:g} | {'stiffened' if r['stiffened_ocp'] else 'plain'} | "
                  f"{r['robust_amplitude']:g} | {r['exudyn']:.5f} | "
                  f"{r['taperarm_predicted']:.5f} | {r['best_trapezoid']} {r['best_trapezoid_exudyn']:.4f} | "
                  f"{100 * r['of_best']:.2f} % | {r['of_predicted']:.2f}x |")
    if a.what == "stiffened":
        out["stiffened"] = rows = stiffened_table()
        print("| case | k | taperarm (m/s²) | with stiffening | Exudyn | rel. diff | with stiffening |")
        print("|---|---:|---:|---:|---:|---:|---:|")
        for r in rows:
            print(f"| {r['case']} | {r['k']:g} | {r['plain']:.5f} | {r['stiffened']:.5f} | {r['exudyn']:.5f} | "
                  f"{100 * r['rel_diff_plain']:+.3f} % | {100 * r['rel_diff_stiffened']:+.3f} % |")
    if a.what == "strain-rate":
        out["strain_rate"] = rows = strain_rate_table()
        print("| arm | case | k | rayleigh (m/s²) | strain-rate | reference | rayleigh vs reference | strain-rate vs "
              "reference |")
        print("|---|---|---:|---:|---:|---:|---:|---:|")
        for r in rows:
            print(f"| {r['arm']} | {r['case']} | {r['k']:g} | {r['rayleigh']:.5f} | {r['strain_rate']:.5f} | "
                  f"{r['reference']:.5f} | {100 * r['rel_diff_rayleigh']:+.3f} % | "
                  f"{100 * r['rel_diff_strain_rate']:+.3f} % |")
    if a.what == "second-order":
        out["second_order"] = rows = second_order_table(arms=tuple(a.arms.split(",")))
        print("| arm | case | k | default (m/s²) | strain-rate | second-order | reference | default vs reference | "
              "strain-rate vs reference | second-order vs reference |")
        print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
        for r in rows:
            print(f"| {r['arm']} | {r['case']} | {r['k']:g} | {r['default']:.5f} | {r['strain_rate']:.5f} | "
                  f"{r['second_order']:.5f} | {r['reference']:.5f} | {100 * r['rel_diff_default']:+.3f} % | "
                  f"{100 * r['rel_diff_strain_rate']:+.3f} % | {100 * r['rel_diff_second_order']:+.3f} % |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1, default=float)


if __name__ == "__main__":
    main()
