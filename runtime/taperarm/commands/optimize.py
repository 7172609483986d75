"""``taperarm optimize``: the optimal rest-to-rest profile of one move (:mod:`taperarm.optimal.problem`) against the
trapezoids k = 1..4, the 7th-order polynomial and the ZV / ZVD / EI shapers, each verified with the
full model; or, with ``--min-time --rms B``, the shortest motion time whose optimal profile leaves RMS <= B.

Units at the command line are degrees: ``--limits speed=V,accel=A[,jerk=J]`` in deg/s, deg/s², deg/s³ (one
value for every joint, or ``V2:V3`` per joint; ``V1:...:VN`` on an arm of N links), converted to rad at this
boundary; peak speeds, accelerations and jerks are printed (and written in ``--json``) in deg/s, deg/s² and
deg/s³ (a jerk is unbounded, "inf" and JSON null, where the acceleration jumps, as a trapezoid's does).  ``--save``
writes the optimal profile in the :mod:`taperarm.transient.motion_file` format sampled at dt/8 (dt the system's
time step), so that ``taperarm simulate --profile`` replays it (N joint columns on an arm of N links).

An arm of N != 2 links takes its move as ``--from q1,...,qN --move d1,...,dN`` (no named cases).

The geometric stiffening of the rigid motion is on by default: in the OCP's reduced model
(:mod:`taperarm.model.reduced`) and in the full model that verifies every candidate; ``--no-stiffening`` leaves it
out of both (for comparison).  ``--damping strain-rate`` (default rayleigh, the thesis's) likewise takes the
frame-indifferent damping (:mod:`taperarm.transient.strain_rate`) into both."""
from __future__ import annotations

import dataclasses
import json
import math
import sys

import numpy as np

from taperarm.core.errors import TaperarmError
from taperarm.core.limits import check_cap, check_finite, check_transient_size
from taperarm.modal.analysis import first_natural_frequency
from taperarm.model.joint_names import joint_numbers
from taperarm.model.poses import make_case
from taperarm.model.system import load_system
from taperarm.transient.export import SUFFIXES, add_export_arguments, export_rate, write_export
from taperarm.transient.motion_file import save_motion
from taperarm.transient.simulation import BACKENDS, simulate_motion
from taperarm.transient.strain_rate import DAMPINGS

from ._common import (CASES_TEXT, STIFFENING_HELP, add_model_arguments, add_stiffening_argument, model_of, output_path,
                      plot_path, refuse_named_case, refuse_unused_case, stiffening_of)

NAME = "optimize"
HELP = ("optimal rest-to-rest motion profile of a move (CasADi/IPOPT) against trapezoids and input shapers, "
        "or the minimum motion time for an RMS bound")

LIMIT_KEYS = ("speed", "accel", "jerk")
LIMIT_UNITS = {"speed": "deg/s", "accel": "deg/s^2", "jerk": "deg/s^3"}
#: the saved profile's sample step, as a fraction of the system's dt (see motion_file / README: save finer than dt)
SAVE_SUBSTEPS = 8


def _control_every() -> int:
    """The OCP's Radau intervals per constant-jerk control interval (--intervals must be a multiple)."""
    # imported here: keeps casadi off the CLI start-up path
    from taperarm.optimal.problem import OcpSettings

    return OcpSettings().control_every


def _min_intervals() -> int:
    """The fewest OCP intervals --intervals accepts (:data:`taperarm.optimal.problem.MIN_INTERVALS`)."""
    # imported here: keeps casadi off the CLI start-up path
    from taperarm.optimal.problem import MIN_INTERVALS

    return MIN_INTERVALS


def result_settings(args):
    """The OCP settings of the command's --robust and --robust-amplitude (the solver's default where not given)."""
    # imported here: keeps casadi off the CLI start-up path
    from taperarm.optimal.problem import OcpSettings

    amp = {} if args.robust_amplitude is None else {"robust_amplitude": args.robust_amplitude}
    return OcpSettings(robust=args.robust, damping=args.damping, **amp)


def add_arguments(p):
    add_model_arguments(p, thesis_help="not supported: the appendix code has no optimiser; refused with an error")
    p.add_argument("--case", default=None, help=f"{CASES_TEXT} (default FF; with --from/--move the base move)")
    p.add_argument("--from", dest="start", default=None,
                   help="start pose 'theta2,theta3' (degrees; 'q1,...,qN' on an arm of N links, default all 0)")
    p.add_argument("--move", default=None,
                   help="motor rotations 'phi2,phi3' (degrees; 'd1,...,dN' on an arm of N links)")
    p.add_argument("--tm", type=float, default=3.0,
                   help="motion time (s, default 3); with --min-time the upper end of the search")
    p.add_argument("--tres", type=float, default=5.0, help="residual window after the stop (s, default 5)")
    p.add_argument("--limits", default=None, metavar="speed=V,accel=A[,jerk=J]",
                   help="joint limits in deg/s, deg/s^2, deg/s^3; one value for every joint or V2:V3 per joint "
                        "(V1:...:VN on an arm of N links); "
                        "keys left out (and the whole option) default to the largest trapezoid peaks at --tm "
                        "(no jerk limit)")
    p.add_argument("--min-time", action="store_true",
                   help="find the shortest tm (to 0.02 s, between the rigid-body bound and --tm) whose optimal "
                        "profile leaves RMS <= --rms")
    p.add_argument("--rms", type=float, default=None, help="RMS bound for --min-time (m/s^2)")
    p.add_argument("--robust", type=float, default=0.0, metavar="DELTA",
                   help="relative frequency error the profile must tolerate: minimise the mean residual energy of "
                        "the model with every frequency x (1-DELTA, 1, 1+DELTA), e.g. 0.1 (default 0: nominal)")
    p.add_argument("--robust-amplitude", type=float, default=None, metavar="DELTA",
                   help="the mean residual energy also takes the move scaled by 1-DELTA and 1+DELTA (each divided "
                        "by the amplitude squared): a profile whose residual is stationary in the amplitude leaves "
                        "less of what the linear model leaves out on a real arm (default: the solver's "
                        "OcpSettings.robust_amplitude, 0.03; 0: the nominal move alone)")
    p.add_argument("--intervals", type=int, default=None,
                   help="OCP Radau intervals (a multiple of the solver's intervals per constant-jerk control "
                        "interval, 4, and at least 20; default the solver's, 80)")
    p.add_argument("--backend", default=None, choices=BACKENDS,
                   help="verification simulator (default fast)")
    add_stiffening_argument(p, STIFFENING_HELP + "; in the OCP's reduced model and in the verification, which then "
                               "simulates every candidate with the unstiffened full model")
    p.add_argument("--damping", default="rayleigh", choices=DAMPINGS,
                   help="rayleigh (default: the thesis's C u') or strain-rate (its frame-indifferent form, beta K on "
                        "the strain rate): in the OCP's reduced model and in the verification of every candidate")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object (peak_speed in deg/s, peak_accel in deg/s^2, limits in degrees)")
    p.add_argument("--plot", default=None, metavar="OUT.PNG",
                   help="joint speeds and sensor signals of the optimal profile, the best baseline and trapezoid k=1")
    add_export_arguments(p)
    p.add_argument("--save", default=None, metavar="PROFILE.CSV",
                   help="write the optimal profile (t,theta2,theta3,omega2,omega3, or t,theta1..thetaN,omega1..omegaN "
                        "on an arm of N links; s, deg, deg/s; sampled at dt/8) for taperarm simulate --profile")


# ------------------------------------------------------------------------------------------------ parsing
def parse_limits(text: str, joints: int = 2) -> dict[str, tuple[float, ...]]:
    """``speed=V,accel=A[,jerk=J]`` (each V, or one value per joint: V2:V3 for two links, V1:...:VN for N)
    -> {key: (one value per joint)} in the CLI's degree units.

    Only the keys given are returned; every problem is one TaperarmError naming the item."""
    out: dict[str, tuple[float, float]] = {}
    items = [s.strip() for s in text.split(",")]
    if not text.strip() or any(not s for s in items):
        raise TaperarmError(f"--limits must be 'speed=V,accel=A[,jerk=J]' (deg/s, deg/s^2, deg/s^3), got {text!r}")
    for item in items:
        key, sep, value = (s.strip() for s in item.partition("="))
        if not sep:
            raise TaperarmError(f"--limits item {item!r} is not key=value (keys: {', '.join(LIMIT_KEYS)})")
        if key not in LIMIT_KEYS:
            raise TaperarmError(f"--limits: unknown key {key!r} (choose from {', '.join(LIMIT_KEYS)})")
        if key in out:
            raise TaperarmError(f"--limits: {key} given twice")
        parts = [s.strip() for s in value.split(":")]
        if len(parts) not in (1, joints):
            first, last = joint_numbers(joints)[0], joint_numbers(joints)[-1]
            form = f"two 'joint{first}:joint{last}'" if joints == 2 else f"{joints} 'joint{first}:...:joint{last}'"
            raise TaperarmError(f"--limits: {key}={value!r} must be one value or {form}")
        try:
            vals = [float(s) for s in parts]
        except ValueError:
            raise TaperarmError(f"--limits: {key}={value!r} is not a number ({LIMIT_UNITS[key]})") from None
        for v in vals:
            if not math.isfinite(v) or v < 0:
                raise TaperarmError(f"--limits: {key} must be finite and >= 0 {LIMIT_UNITS[key]}, got {v:g}")
        out[key] = tuple(vals) if len(vals) == joints else (vals[0],) * joints
    return out


def _limits_deg(limits) -> dict:
    def deg(v):
        return None if v is None else [float(x) for x in np.rad2deg(v)]

    return {"speed": deg(limits.speed), "accel": deg(limits.accel), "jerk": deg(limits.jerk)}


def _resolve_limits(given, arm, case, tm):
    """Limits (rad) from the parsed ``--limits`` (degrees) with the missing keys from the default (the largest
    trapezoid peaks at ``tm``), and which keys were defaulted."""
    # imported here: keeps casadi off the CLI start-up path
    import taperarm.optimal as optimal

    given = dict(given or {})
    defaulted = [k for k in ("speed", "accel") if k not in given]
    rad = {k: tuple(float(x) for x in np.deg2rad(v)) for k, v in given.items()}
    if defaulted:
        f1 = first_natural_frequency(arm, case.target)
        default = optimal.default_limits(optimal.baseline_motions(arm, case.start, case.move, tm, f1), tm)
        for k in defaulted:
            rad[k] = tuple(float(x) for x in getattr(default, k))
    return optimal.Limits(rad["speed"], rad["accel"], rad.get("jerk")), defaulted


# ------------------------------------------------------------------------------------------------ output
def summary(args, arm, case, result, limits_source, settings, min_time=None) -> dict:
    """The JSON object of the command: units deg, deg/s, deg/s^2, m/s^2, s."""
    out = {
        "system": arm.system.name, "model": arm.model, "case": case.name,
        "start_deg": list(case.start_deg), "move_deg": list(case.move_deg),
        "tm": float(result.tm), "tres": float(args.tres), "robust": float(settings.robust),
        "robust_amplitude": float(settings.robust_amplitude),
        "solve_time_s": float(result.solution.solve_time_s), "solver_status": str(result.solution.status),
        "limits": {**_limits_deg(result.limits), "units": "deg/s, deg/s^2, deg/s^3", "default": limits_source},
        "candidates": [_candidate(c, result.limits) for c in result.candidates],
        "dropped": dict(result.dropped),
    }
    if min_time is not None:
        out["min_time"] = min_time
    out["stiffening"] = stiffening_of(args)
    out["damping"] = settings.damping
    return out


def _candidate(c, limits) -> dict:
    """A candidate's JSON entry: its peaks in degrees (a jerk that is unbounded, where the acceleration jumps, is
    null) and whether they are within ``limits`` (the jerk counted when a jerk limit is set)."""
    jerk = c.peak_jerk
    return {"name": c.name, "rms_residual": float(c.rms_residual),
            "peak_speed": [float(x) for x in np.rad2deg(c.peak_speed)],
            "peak_accel": [float(x) for x in np.rad2deg(c.peak_accel)],
            "peak_jerk": [float(x) if np.isfinite(x) else None for x in np.rad2deg(jerk)],
            "within_limits": limits.admit(c.peak_speed, c.peak_accel, jerk)}


def _warn_dropped(dropped: dict) -> None:
    """One stderr line per baseline left out (infeasible at the motion time), naming it and why."""
    for name, why in dropped.items():
        print(f"taperarm: warning: baseline {name} dropped: {why}", file=sys.stderr)


def plot_result(path, result, title: str) -> None:
    """Top: joint speeds (deg/s) of the optimal profile, the best baseline and trapezoid k = 1; bottom: their
    sensor signals (m/s²)."""
    # imported here: keeps matplotlib off the CLI start-up path
    from taperarm.plots.figures import pyplot, save_figure

    plt = pyplot()
    names = ["optimal"]
    baselines = [c for c in result.candidates if c.name != "optimal"]
    if baselines:
        names.append(result.best_baseline().name)
    if any(c.name == "trapezoid_k1" for c in baselines) and "trapezoid_k1" not in names:
        names.append("trapezoid_k1")
    colors = {n: col for n, col in zip(names, ("tab:blue", "tab:orange", "tab:red"))}
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 7))
    for rank, name in enumerate(names):
        c = result.candidate(name)
        m = c.verified.joint_motion
        t = np.linspace(0.0, m.tm, 2001)
        _, w, _ = m.sample(t)
        w = np.rad2deg(w)
        for j, label in enumerate(joint_numbers(w.shape[0])):
            ax1.plot(t, w[j], color=colors[name], ls=("-", "--", ":", "-.")[j % 4], lw=1.2,
                     label=f"{name}, joint {label}", zorder=3 - rank)
        ax2.plot(c.t, c.signal, color=colors[name], lw=0.9, label=f"{name} (RMS {c.rms_residual:.4g} m/s$^2$)",
                 zorder=3 - rank)  # the optimal profile drawn on top
    ax1.set_xlabel("time (s)")
    ax1.set_ylabel("joint speed (deg/s)")
    ax1.legend(loc="best", fontsize=8, ncol=2)
    ax1.set_title(title)
    ax2.axvline(result.tm, color="k", ls=":", lw=1)
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("sensor acceleration (m/s$^2$)")
    ax2.legend(loc="best", fontsize=8)
    save_figure(fig, path)


def _print_text(s: dict) -> None:
    def angles(values):
        return ",".join(f"{v:g}" for v in values)

    def per_joint(values, fmt):
        return ", ".join(format(v, fmt) for v in values)

    labels = ", ".join(str(j) for j in joint_numbers(len(s["move_deg"])))
    print(f"{s['system']} {s['model']} case {s['case']} (from {angles(s['start_deg'])} deg, move "
          f"{angles(s['move_deg'])} deg), tm = {s['tm']:.6g} s: IPOPT {s['solver_status']} in "
          f"{s['solve_time_s']:.1f} s")
    if not s.get("stiffening", True):
        print("--no-stiffening: no geometric stiffening in the OCP's reduced model nor in the verification")
    if s.get("damping", "rayleigh") != "rayleigh":
        print(f"--damping {s['damping']}: in the OCP's reduced model and in the verification")
    if "min_time" in s:
        print(f"minimum motion time for RMS <= {s['min_time']['rms_bound']:g} m/s^2: tm = "
              f"{s['min_time']['tm']:.4g} s (to {s['min_time']['tolerance_s']:g} s)")
    lim = s["limits"]
    src = lim["default"]
    text = (f"limits: speed {per_joint(lim['speed'], '.4g')} deg/s; accel {per_joint(lim['accel'], '.4g')} "
            f"deg/s^2; jerk " + ("none" if lim["jerk"] is None else f"{per_joint(lim['jerk'], '.4g')} deg/s^3"))
    if src:
        text += f" ({', '.join(src)}: default, the largest trapezoid peaks)"
    print(text)
    joints = len(s["move_deg"])
    speed_head, accel_head = f"peak speed {labels} (deg/s)", f"peak accel {labels} (deg/s^2)"
    jerk_head = f"peak jerk {labels} (deg/s^3)"
    print(f"{'profile':<14} {'RMS (m/s^2)':>12} {speed_head:>{12 * joints}} {accel_head:>{13 * joints + 1}} "
          f"{jerk_head:>{13 * joints + 1}}")
    for c in s["candidates"]:
        flag = "" if c["within_limits"] else "  exceeds limits"
        speeds = " ".join(f"{v:>11.4g}" for v in c["peak_speed"])
        accels = " ".join(f"{v:>12.4g}" for v in c["peak_accel"])
        jerks = " ".join(f"{'inf' if v is None else format(v, '.4g'):>12}" for v in c["peak_jerk"])
        print(f"{c['name']:<14} {c['rms_residual']:>12.5g} {speeds}  {accels}  {jerks}{flag}")
    for name, why in s.get("dropped", {}).items():
        print(f"{name}: dropped ({why})")


# ------------------------------------------------------------------------------------------------ run
def run(args) -> int:
    # imported here: keeps casadi off the CLI start-up path
    import taperarm.optimal as optimal

    # everything that can be checked without a model first
    stiffening = stiffening_of(args)
    if args.thesis:
        raise TaperarmError("optimize does not support --thesis: the appendix code has no optimiser, and the "
                            "optimal-control problem uses the corrected model only")
    if args.min_time and args.rms is None:
        raise TaperarmError("--min-time needs --rms (the RMS bound in m/s^2)")
    if args.rms is not None and not args.min_time:
        raise TaperarmError("--rms is the bound of --min-time; give --min-time too")
    if args.rms is not None and not (math.isfinite(args.rms) and args.rms > 0):
        raise TaperarmError(f"--rms must be > 0 m/s^2, got {args.rms:g}")
    if args.intervals is not None:
        from taperarm.optimal.problem import check_intervals

        check_intervals(args.intervals, _control_every(), "--intervals")
        check_cap("INTERVALS", args.intervals, "--intervals")
    if not (math.isfinite(args.robust) and 0 <= args.robust < 0.5):
        raise TaperarmError(f"--robust must be in [0, 0.5) (a relative frequency error), got {args.robust:g}")
    if args.robust_amplitude is not None and not (math.isfinite(args.robust_amplitude)
                                                  and 0 <= args.robust_amplitude < 0.5):
        raise TaperarmError(f"--robust-amplitude must be in [0, 0.5) (a relative amplitude), got "
                            f"{args.robust_amplitude:g}")
    n_links = load_system(args.system).n_links
    given = parse_limits(args.limits, n_links) if args.limits is not None else None
    plot = plot_path(args.plot, args, (".png",))
    output_path(args, args.save, "--save profile", (".csv",))
    output_path(args, args.export, "--export trajectory", SUFFIXES)
    rate = export_rate(args)
    refuse_unused_case(args)
    if n_links == 2:
        case = make_case(args.case if args.case is not None else ("FF" if args.start is None and args.move is None
                                                                    else None), args.start, args.move)
    else:
        refuse_named_case(args, n_links)
        case = make_case(None, args.start, args.move, n_links)
    if not any(case.move_deg):
        raise TaperarmError(f"--move must rotate at least one joint, got "
                            f"{','.join(f'{v:g}' for v in case.move_deg)} deg")
    arm = model_of(args)
    from taperarm.optimal.studies import check_verification_size, verification_options

    verify = verification_options(optimal.OcpSettings(stiffening=stiffening, damping=args.damping), stiffening,
                                  args.backend)
    check_transient_size(args.tm, args.tres, arm.system.dt, arm.n_dofs)
    limits, defaulted = _resolve_limits(given, arm, case, args.tm)
    # the library's rigid-motion check (optimize_case and minimum_time make it too), made here before the
    # baselines and the verification-size check below so that it is the first refusal, as in the API
    optimal.check_feasible(limits, case.move, args.tm)
    grid = {"intervals": args.intervals, "control_every": _control_every()} if args.intervals is not None else {}
    settings = dataclasses.replace(result_settings(args), stiffening=stiffening, **grid)
    # the verification runs (at most --tm long, also under --min-time) against the caps, before any solve
    f1 = first_natural_frequency(arm, case.target)
    dropped: dict[str, str] = {}  # the baselines infeasible at --tm, reported with the result
    check_verification_size(arm, args.tm, args.tres, settings,
                            optimal.baseline_motions(arm, case.start, case.move, args.tm, f1, dropped).values())

    min_time = None
    try:
        if args.min_time:
            tolerance = 0.02
            tm, result = optimal.minimum_time(arm, case.start, case.move, args.rms, limits, args.tm,
                                              tolerance=tolerance, tres=args.tres, settings=settings,
                                              backend=verify["backend"], stiffening=verify["stiffening"])
            min_time = {"rms_bound": float(args.rms), "tm": float(tm), "tolerance_s": tolerance}
            # the baselines at the minimum time, for comparison (no solve: simulations only)
            result.dropped = {}
            for name, m in optimal.baseline_motions(arm, case.start, case.move, result.tm, f1,
                                                    result.dropped).items():
                result.candidates.append(optimal.Candidate(name, simulate_motion(arm, m, case.start, args.tres,
                                                                                 **verify)))
        else:
            result = optimal.optimize_case(arm, case.start, case.move, args.tm, limits, args.tres, settings,
                                           backend=verify["backend"], stiffening=verify["stiffening"])
            result.dropped = dropped
    except RuntimeError as exc:  # CasADi/IPOPT errors that are not a solver status
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[-1]
        raise TaperarmError(f"optimal-control solve failed: {first}") from None

    check_finite("the residual RMS of the candidates", [c.rms_residual for c in result.candidates])
    if args.save:
        save_motion(args.save, result.solution.motion, case.start, arm.system.dt / SAVE_SUBSTEPS)
    if args.export:
        write_export(args.export, result.solution.motion, case.start, rate)
    if plot is not None:
        title = (f"system {arm.system.name}, model {arm.model}, case {case.name}, tm = {result.tm:.4g} s"
                 + (f" (minimum time for RMS <= {args.rms:g} m/s$^2$)" if args.min_time else ""))
        plot_result(plot, result, title)
    s = summary(args, arm, case, result, defaulted, settings, min_time)
    _warn_dropped(s["dropped"])
    if args.json:
        print(json.dumps(s, sort_keys=True))
    else:
        _print_text(s)
    return 0
