"""What taperarm's default model still leaves out at FR, tm = 1.5 s: the difference to the nonlinear reference.

    PYTHONPATH=runtime:. python -m validation.gap trapezoid     # FR k = 4 with the move x 1, 1/2, 1/4, 1/8 (~15 s)
    PYTHONPATH=runtime:. python -m validation.gap optimum       # the nominal stiffened optimum of the move x a (~1 min)
    PYTHONPATH=runtime:. python -m validation.gap factor        # is it a stiffening-factor error? (~20 s)
    PYTHONPATH=runtime:. python -m validation.gap damping       # the objective (strain-rate) damping (~2 min)
    PYTHONPATH=runtime:. python -m validation.gap arm3          # the three-link example, k = 2, move x 1 and 1/4 (~1 min)
    PYTHONPATH=runtime:. python -m validation.gap second-order  # FR k = 4: the second-order correction (~30 s)
    PYTHONPATH=runtime:. python -m validation.gap axial-force   # the linear response's axial force EA p' (~5 s)

The measure is the RMS of the *difference signal* e(t) = reference − taperarm over the residual window (both at
the system's 400 Hz from tm on), not the difference of the two RMS values: it separates the orders in the move's
amplitude a.  A term the linear model lacks at first order in the joint rates times the elastic response gives
e ∝ a²; the centrifugal stiffening (rates² times the response) gives e ∝ a³.  The reference is Exudyn at its
default mesh and step (``validation.exudyn_arm``: 32 + 40 elements, 0.625 ms, converged to about 2 % on this
case, README).

``damping`` replaces the thesis's damping force C(θ) u̇ (global axes: it also damps the rigid rotation of the
deformed shape with the links) by the frame-indifferent strain-rate damping of the reference,
C u̇ − Σ_l ω_l C_l J u (C_l: link l's elements, J: the 90° rotation of every node's translation): taperarm's
``damping="strain-rate"`` (:mod:`taperarm.transient.strain_rate`).
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

import taperarm.optimal as optimal
import taperarm.transient.stiffening as stiffening
from taperarm import build_model, load_system
from taperarm.model.geometric import link_axial_forces
from taperarm.model.poses import load_case
from taperarm.transient.simulation import simulate, simulate_motion

from . import exudyn_arm as ea

SYSTEM, CASE, TM, K = "sy1", "FR", 1.5, 4.0


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def _window(result) -> np.ndarray:
    first, last = result.window
    return result.signal[first:last + 1]


def difference(result, reference) -> float:
    """RMS of reference − taperarm over the residual window (same sample times)."""
    s = _window(result)
    if not np.allclose(reference.t[:s.size], result.t[result.window[0]:result.window[1] + 1], atol=1e-9):
        raise RuntimeError("the two residual windows are not sampled at the same times")
    return _rms(reference.signal[:s.size] - s)


def trapezoid(scales=(1.0, 0.5, 0.25, 0.125)) -> list[dict]:
    system, case = load_system(SYSTEM), load_case(CASE)
    rows = []
    for a in scales:
        move_deg = tuple(a * m for m in case.move_deg)
        res = {st: simulate(SYSTEM, model="exact", case=CASE, k=K, tm=TM, move=move_deg, stiffening=st)
               for st in (True, False)}
        ref = ea.simulate(system, case.start, tuple(a * m for m in case.move), tm=TM, k=K, tres=5.0,
                          f1=res[True].f1_target_hz)
        e, e_plain = difference(res[True], ref), difference(res[False], ref)
        rows.append({"a": a, "taperarm": res[True].rms_residual, "exudyn": ref.rms, "e": e, "e/a2": e / a**2,
                     "e_plain": e_plain, "e_plain/a2": e_plain / a**2})
    return rows


def _optimum(arm, case, move, tm=TM):
    # the nominal optimum (robust_amplitude = 0): the one whose gap to the reference is analysed
    settings = optimal.OcpSettings(stiffening=True, robust_amplitude=0.0)
    res = optimal.optimize_case(arm, case.start, move, tm, settings=settings, baselines=False, stiffening=True)
    return res.solution.motion


def optimum(scales=(1.0, 0.7, 0.5, 0.35)) -> list[dict]:
    system, case = load_system(SYSTEM), load_case(CASE)
    arm = build_model(system, model="exact")
    rows = []
    for a in scales:
        motion = _optimum(arm, case, tuple(a * m for m in case.move))
        r = simulate_motion(arm, motion, case.start, tres=5.0, stiffening=True)
        ref = ea.simulate_joint_motion(system, motion, case.start, tres=5.0)
        e = difference(r, ref)
        rows.append({"a": a, "taperarm": r.rms_residual, "exudyn": ref.rms, "e": e, "e/a2": e / a**2})
    return rows


def factor(trial: float = 1.5) -> dict:
    """The best scale of the stiffening's axial forces for the optimum (least squares on e(t)) and the part of e
    it explains."""
    system, case = load_system(SYSTEM), load_case(CASE)
    arm = build_model(system, model="exact")
    motion = _optimum(arm, case, case.move)
    ref = ea.simulate_joint_motion(system, motion, case.start, tres=5.0)
    base = simulate_motion(arm, motion, case.start, tres=5.0, stiffening=True)
    original = stiffening.axial_forces
    try:
        stiffening.axial_forces = lambda *args: trial * original(*args)
        scaled = simulate_motion(arm, motion, case.start, tres=5.0, stiffening=True)
    finally:
        stiffening.axial_forces = original
    s0 = _window(base)
    e = ref.signal[:s0.size] - s0
    d = (_window(scaled) - s0) / (trial - 1.0)
    c = float(e @ d / (d @ d))
    return {"best_factor": 1.0 + c, "e": _rms(e), "e_after_best_factor": _rms(e - c * d)}


def damping() -> list[dict]:
    """FR k = 4 and the nominal stiffened optimum at tm = 1.5 s with the thesis's damping and the strain-rate one
    (``damping="strain-rate"``, :mod:`taperarm.transient.strain_rate`), against the reference."""
    system, case = load_system(SYSTEM), load_case(CASE)
    arm = build_model(system, model="exact")
    thesis_k4 = simulate(SYSTEM, model="exact", case=CASE, k=K, tm=TM)
    motion = _optimum(arm, case, case.move)
    motions = {f"trapezoid k{K:g}": (thesis_k4.joint_motion,
                                     ea.simulate(system, case.start, case.move, tm=TM, k=K, tres=5.0,
                                                 f1=thesis_k4.f1_target_hz)),
               "stiffened optimum": (motion, ea.simulate_joint_motion(system, motion, case.start, tres=5.0))}
    rows = []
    for name, (m, ref) in motions.items():
        for label in ("rayleigh", "strain-rate"):
            r = simulate_motion(arm, m, case.start, tres=5.0, stiffening=True, damping=label)
            rows.append({"motion": name, "damping": label, "taperarm": r.rms_residual, "exudyn": ref.rms,
                         "e": difference(r, ref)})
    return rows


def arm3(k: float = 2.0, scales=(1.0, 0.25), f1: float = 3.4909053) -> list[dict]:
    """The three-link example (arm3, exact, 6 elements per link, the dense reference backend) against the N-link
    reference (``validation.exudyn_nlink``, 12 elements per link): the move 60, 90, 45 deg from 0, 0, 0 in 3 s,
    scaled by a, with and without the stiffening, and stiffened with the strain-rate damping; ``e_rel``: RMS of
    the difference signal over the reference's."""
    from pathlib import Path

    from taperarm.transient.motions import trapezoid_motion
    from taperarm.transient.profiles import deceleration_time_profile

    from . import exudyn_nlink as en

    path = Path(__file__).resolve().parents[1] / "runtime" / "taperarm" / "data" / "systems" / "arm3.toml"
    arm = build_model("arm3", model="exact", elements=(6, 6, 6))
    rows = []
    for a in scales:
        move_deg = (60.0 * a, 90.0 * a, 45.0 * a)
        motion = trapezoid_motion(deceleration_time_profile(3.0, f1, k), np.deg2rad(move_deg))
        ref = en.simulate(str(path), (0, 0, 0), move_deg, tm=3.0, k=k, f1=f1, elements=12)
        row = {"a": a, "exudyn": ref.rms}
        for label, st, d in (("stiffened", True, "rayleigh"), ("plain", False, "rayleigh"),
                             ("strain_rate", True, "strain-rate")):
            r = simulate_motion(arm, motion, (0.0, 0.0, 0.0), tres=5.0, backend="reference", stiffening=st, f1=f1,
                                damping=d)
            s = _window(r)
            row[label] = r.rms_residual
            row[f"{label}_rel"] = r.rms_residual / ref.rms - 1
            row[f"{label}_e_rel"] = _rms(ref.signal[:s.size] - s) / ref.rms
        rows.append(row)
    return rows


def second_order() -> list[dict]:
    """FR k = 4 at tm = 1.5 s with the strain-rate damping, linear and with the second-order correction
    (:mod:`taperarm.transient.second_order`), against the reference at its default mesh and step."""
    from taperarm.transient.second_order import TERMS, second_order_residual
    system, case = load_system(SYSTEM), load_case(CASE)
    arm = build_model(SYSTEM, model="exact")
    linear = simulate(SYSTEM, model="exact", case=CASE, k=K, tm=TM, arm=arm, damping="strain-rate")
    ref = ea.simulate(system, case.start, case.move, tm=TM, k=K, tres=5.0, f1=linear.f1_target_hz)
    rows = [{"model": "strain-rate", "taperarm": linear.rms_residual, "exudyn": ref.rms,
             "rel": linear.rms_residual / ref.rms - 1, "e": difference(linear, ref)}]
    for label, terms in (("second-order", TERMS), ("its stiffness term alone", ("stiffness",)),
                         ("its foreshortening alone", ("foreshortening",))):
        so = second_order_residual(arm, linear.joint_motion, linear.case.start, 5.0, terms)
        if not np.allclose(ref.t[:so.t.size], so.t, atol=1e-9):
            raise RuntimeError("the two residual windows are not sampled at the same times")
        rows.append({"model": label, "taperarm": so.rms_residual, "exudyn": ref.rms,
                     "rel": so.rms_residual / ref.rms - 1, "e": _rms(ref.signal[:so.signal.size] - so.signal)})
    return rows


def axial_force() -> list[dict]:
    """The largest axial force N = E A1 p' (per element, A1 its root section, p' = (p2 - p1) / L of the
    element-axes axial displacements) of the linear response over the motion phase of FR k = 4 at tm = 1.5 s,
    per link, with the thesis's damping and with the strain-rate damping (the fast path, every DOF recorded):
    the force the second-order correction builds on (:mod:`taperarm.transient.second_order`)."""
    arm = build_model(SYSTEM, model="exact")
    els, layout = arm.elements, arm.layout
    dofs = layout.element_dof_table()
    rows = []
    for label in ("rayleigh", "strain-rate"):
        r = simulate(SYSTEM, model="exact", case=CASE, k=K, tm=TM, arm=arm, damping=label, full_history=True)
        moving = r.t < r.joint_motion.tm
        u = r.run.history.u[moving]
        angle = r.run.rigid.angles[:, moving][els.link - 1]  # (n_elements, samples)
        c, s_ = np.cos(angle), np.sin(angle)
        def axial(node):
            ux = np.where(dofs[:, node, None] >= 0, u[:, np.maximum(dofs[:, node], 0)].T, 0.0)
            uy = np.where(dofs[:, node + 1, None] >= 0, u[:, np.maximum(dofs[:, node + 1], 0)].T, 0.0)
            return c * ux + s_ * uy
        N = (els.E * els.A1)[:, None] * (axial(3) - axial(0)) / els.length[:, None]
        row = {"damping": label}
        for link in range(1, layout.n_links + 1):
            row[f"max |N| link {link} (N)"] = float(np.abs(N[els.link == link]).max())
        rows.append(row)
    # the rigid motion's own axial force (each element's mean), for scale
    rigid = r.run.rigid.at(np.flatnonzero(moving))
    coef = link_axial_forces(arm, rigid.joint_angles[1:], rigid.omegas, rigid.alphas)
    N0 = coef @ (1.0 / np.arange(1, coef.shape[-1] + 1))  # (samples, elements)
    row = {"damping": "the rigid motion's"}
    for link in range(1, layout.n_links + 1):
        row[f"max |N| link {link} (N)"] = float(np.abs(N0[:, els.link == link]).max())
    rows.append(row)
    return rows


def _print(rows) -> None:
    keys = list(rows[0])
    print("| " + " | ".join(keys) + " |")
    print("|" + "---|" * len(keys))
    for row in rows:
        print("| " + " | ".join(f"{v:.5g}" if isinstance(v, float) else str(v) for v in row.values()) + " |")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m validation.gap")
    p.add_argument("what", choices=["trapezoid", "optimum", "factor", "damping", "arm3", "second-order",
                                    "axial-force"])
    a = p.parse_args(argv)
    out = {"trapezoid": trapezoid, "optimum": optimum, "factor": factor, "damping": damping, "arm3": arm3,
           "second-order": second_order, "axial-force": axial_force}[a.what]()
    _print(out if isinstance(out, list) else [out])
    return 0


if __name__ == "__main__":
    sys.exit(main())
