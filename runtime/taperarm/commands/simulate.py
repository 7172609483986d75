"""``taperarm simulate``: one move, its sensor signal and residual RMS (thesis §2.5-2.9).

The move is a trapezoid (the deceleration-time rule or explicit times) or, with ``--profile``, a saved
profile replayed as it is (:mod:`taperarm.transient.motion_file`: start pose from its first row, tm its last t)."""
from __future__ import annotations

import json

import numpy as np

from taperarm.core.errors import TaperarmError
from taperarm.core.files import atomic_path
from taperarm.core.limits import check_finite, check_positive, check_time_step, check_transient_size
from taperarm.model.joint_names import joint_names
from taperarm.model.poses import MotionCase, make_case
from taperarm.model.system import load_system
from taperarm.transient.export import SUFFIXES, add_export_arguments, export_rate, write_export
from taperarm.transient.motion_file import read_profile
from taperarm.transient.profiles import explicit_profile
from taperarm.transient.simulation import simulate, simulate_motion

from ._common import (CASES_TEXT, add_transient_arguments, mode_flags, model_of, output_path, plot_path,
                      refuse_named_case, refuse_unused_case, scheme_options, terminal_progress)

NAME = "simulate"
HELP = "simulate a trapezoidal move (or replay a saved profile) and report the residual vibration"

#: the options that shape a trapezoid, and their defaults (None in the parser, to see what was given)
TRAPEZOID_OPTIONS = {"case": "FF", "k": 1.0, "tm": 3.0, "start": None, "move": None, "tacc": None, "tcon": None,
                     "tdec": None, "triangular": False}


def add_arguments(p):
    add_transient_arguments(p)
    p.add_argument("--case", default="FF", help=f"{CASES_TEXT} (default FF)")
    p.add_argument("--k", type=float, default=1.0, help="tdec = k * T1h (default 1)")
    p.add_argument("--from", dest="start", default=None,
                   help="start pose 'theta2,theta3', or 'q1,...,qN' on an arm of N links (degrees)")
    p.add_argument("--move", default=None, help="motor rotations 'phi2,phi3', or 'd1,...,dN' (degrees)")
    p.add_argument("--tacc", type=float, default=None, help="explicit acceleration time (s)")
    p.add_argument("--tcon", type=float, default=None, help="explicit constant-speed time (s)")
    p.add_argument("--tdec", type=float, default=None, help="explicit deceleration time (s)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--csv", default=None, help="write t, signal, tip deflection, joint torques (every joint's)")
    p.add_argument("--plot", default=None, help="write the signal plot (PNG)")
    add_export_arguments(p)
    p.add_argument("--second-order", action="store_true",
                   help="also report the residual with the second-order (von Karman) correction: the geometric "
                        "stiffness of the response's own axial force and the foreshortening (needs --damping "
                        "strain-rate; about a second a move, several for a saved profile)")
    p.add_argument("--profile", default=None, metavar="PROFILE.CSV",
                   help="replay a saved profile (CSV t,theta2,theta3,omega2,omega3, or t,theta1..thetaN,"
                        "omega1..omegaN on an arm of N links: s, deg, deg/s) instead of a trapezoid")
    p.set_defaults(case=None, k=None, tm=None)


def _option_name(dest: str) -> str:
    return {"start": "--from"}.get(dest, "--" + dest)


def csv_header(n_links: int) -> str:
    """The --csv columns: t, the sensor signal, the tip deflection and every joint's spring torque (two links:
    shoulder and elbow; N links: joint1 ... jointN)."""
    torques = (f"{j}_torque_Nm" for j in joint_names(n_links))
    return ",".join(["t_s", "sensor_acc_m_s2", "tip_deflection_m", *torques])


def _check_second_order(args) -> None:
    """--second-order is built on the default model with the strain-rate damping
    (:mod:`taperarm.transient.second_order`)."""
    if not args.second_order:
        return
    if args.damping != "strain-rate":
        raise TaperarmError("--second-order needs --damping strain-rate (with the thesis damping the linear "
                            "response's axial force is not the physical one)")
    for flag, bad in (("--thesis", args.thesis), ("--no-stiffening", args.stiffening is False),
                      ("--engine reduced", args.engine == "reduced"),
                      ("--scheme newmark", getattr(args, "scheme", "converged") == "newmark"),
                      ("--sample-rate", args.sample_rate is not None)):
        if bad:
            raise TaperarmError(f"--second-order corrects the default model; it cannot be combined with {flag}")
    for flag, given in (("--csv", args.csv), ("--plot", args.plot)):
        if given:
            raise TaperarmError(f"--second-order reports the corrected RMS only; {flag} writes the linear model's "
                                f"signal (run it without --second-order)")


def run(args) -> int:
    _check_second_order(args)
    output_path(args, args.csv, "csv file", (".csv",))
    plot_path(args.plot, args, (".png",))
    output_path(args, args.export, "--export trajectory", SUFFIXES)
    rate = export_rate(args)
    explicit = any(x is not None for x in (args.tacc, args.tcon, args.tdec))  # the trapezoid's own times
    given = [d for d, default in TRAPEZOID_OPTIONS.items() if getattr(args, d) not in (None, False)]
    n_links = load_system(args.system).n_links
    refuse_named_case(args, n_links)
    refuse_unused_case(args)
    if args.profile is not None:
        if given:
            raise TaperarmError(f"--profile replays a saved move; it cannot be combined with "
                                f"{', '.join(_option_name(d) for d in given)}")
        saved = read_profile(args.profile)
        if saved.joints != n_links:
            raise TaperarmError(f"{args.profile}: a profile of {saved.joints} joints; the arm {args.system} has "
                                f"{n_links} links (columns t,theta1..theta{n_links},omega1..omega{n_links}"
                                f"{', or the thesis names' if n_links == 2 else ''})")
        arm = model_of(args)
        check_transient_size(saved.motion.tm, args.tres, arm.system.dt, arm.n_dofs)
        case = MotionCase(saved.motion.name, saved.start_deg, saved.move_deg)
        with terminal_progress(3 if scheme_options(args)["scheme"] == "converged" else 0, "simulate") as bar:
            r = simulate_motion(arm, saved.motion, saved.start, args.tres, thesis=args.thesis, backend=args.backend,
                                case=case, progress=bar, **scheme_options(args))
    else:
        profile = None
        if explicit:
            for flag, bad in (("--k", args.k is not None), ("--triangular", args.triangular)):
                if bad:
                    raise TaperarmError(f"{flag} shapes the trapezoid of the deceleration-time rule; the explicit "
                                        f"times --tacc, --tcon, --tdec give the trapezoid itself")
            if args.tm is not None:
                check_positive("tm", args.tm)
            profile = explicit_profile(args.tacc, args.tcon, args.tdec, tm=args.tm)
        for d, default in TRAPEZOID_OPTIONS.items():
            if getattr(args, d) is None:
                setattr(args, d, default)
        make_case(args.case, args.start, args.move, n_links)  # a bad move is refused before the model is built
        arm = model_of(args)
        check_transient_size(profile.tm if profile is not None else args.tm, args.tres, arm.system.dt, arm.n_dofs)
        with terminal_progress(3 if scheme_options(args)["scheme"] == "converged" else 0, "simulate") as bar:
            rule = (None, None) if explicit else (args.k, args.tm)  # an explicit profile carries its own
            r = simulate(arm.system, model=args.model, case=args.case, k=rule[0], thesis=args.thesis, tm=rule[1],
                         tres=args.tres, start=args.start, move=args.move, profile=profile,
                         triangular=args.triangular, elements=args.elements, backend=args.backend, arm=arm,
                         progress=bar, **scheme_options(args))
    check_time_step(arm.system.dt, r.t1h, r.profile, r.scheme)  # the system file's step, whatever the scheme
    check_finite("the simulated sensor signal", r.signal, r.rms_residual)
    if args.csv:
        data = np.column_stack([r.t, r.signal, r.tip_deflection, *r.joint_torques])
        with atomic_path(args.csv) as tmp:
            np.savetxt(tmp, data, delimiter=",", header=csv_header(n_links), comments="")
    if args.export:
        write_export(args.export, r.joint_motion, r.case.start, rate)
    if args.plot:
        # imported here: keeps matplotlib off the CLI start-up path
        from taperarm.plots.figures import plot_signal

        plot_signal(r, args.plot)
    s = r.summary()
    if args.second_order:
        from taperarm.transient.second_order import second_order_residual

        so = second_order_residual(arm, r.joint_motion, r.case.start, args.tres, backend=args.backend)
        check_finite("the second-order sensor signal", so.signal, so.rms_residual)
        s.update(rms_second_order=so.rms_residual, rms_second_order_linear=so.rms_linear,
                 second_order_time_error_estimate=so.time_error_estimate)
    if args.json:
        print(json.dumps(s, sort_keys=True))
        return 0
    mode = f"{s['system']} {s['model']}{mode_flags(r)}"
    rule = "explicit times" if explicit or args.k is None else f"k = {args.k:g}"
    if r.engine == "reduced":
        scheme = (f"reduced engine ({r.basis_size} Ritz vectors): RMS to +-{r.reduction_error_estimate:.1e} m/s^2 of "
                  f"the full model (basis and step-halving estimate), residual sampled at {r.sample_rate:g} Hz")
    elif r.time_error_estimate is not None:
        scheme = (f"converged scheme: RMS to +-{r.time_error_estimate:.1e} m/s^2 (estimate against a 1.25x coarser run), "
                  f"residual sampled at {r.sample_rate:g} Hz")
    else:
        scheme = f"newmark scheme: dt = {r.step:g} s, gamma = {r.model.system.newmark_gamma:g}"
    if n_links != 2 and r.profile is None:
        print(f"{mode} profile {s['case']} (from {','.join(f'{x:g}' for x in s['start_deg'])} deg, move "
              f"{','.join(f'{x:g}' for x in s['move_deg'])} deg, tm = {s['tm']:g} s): "
              f"RMS residual = {s['rms_residual']:.4f} m/s^2")
        print(f"f1(target) = {s['f1_target_hz']:.4f} Hz; peak speeds "
              f"{', '.join(f'{w:.4f}' for w in s['peak_speeds'])} rad/s; peak accelerations "
              f"{', '.join(f'{w:.4f}' for w in s['peak_accels'])} rad/s^2")
    elif n_links != 2:
        print(f"{mode} move {','.join(f'{x:g}' for x in s['move_deg'])} deg from "
              f"{','.join(f'{x:g}' for x in s['start_deg'])} {rule}: RMS residual = "
              f"{s['rms_residual']:.4f} m/s^2")
        print(f"f1(target) = {s['f1_target_hz']:.4f} Hz, T1h = {s['t1h']:.5f} s; tacc = {s['tacc']:.5f} s, "
              f"tcon = {s['tcon']:.5f} s, tdec = {s['tdec']:.5f} s; peak speeds "
              f"{', '.join(f'{w:.4f}' for w in s['peak_speeds'])} rad/s")
    elif r.profile is not None:
        print(f"{mode} case {s['case']} {rule}: RMS residual = {s['rms_residual']:.4f} m/s^2")
        print(f"f1(target) = {s['f1_target_hz']:.4f} Hz, T1h = {s['t1h']:.5f} s; tacc = {s['tacc']:.5f} s, "
              f"tcon = {s['tcon']:.5f} s, tdec = {s['tdec']:.5f} s; peak speeds "
              f"{s['peak_speed_2']:.4f}, {s['peak_speed_3']:.4f} rad/s")
    else:
        print(f"{mode} profile {s['case']} (from {s['start_deg'][0]:g},{s['start_deg'][1]:g} deg, move "
              f"{s['move_deg'][0]:g},{s['move_deg'][1]:g} deg, tm = {s['tm']:g} s): "
              f"RMS residual = {s['rms_residual']:.4f} m/s^2")
        print(f"f1(target) = {s['f1_target_hz']:.4f} Hz; peak speeds {s['peak_speed_2']:.4f}, "
              f"{s['peak_speed_3']:.4f} rad/s; peak accelerations {s['peak_accel_2']:.4f}, "
              f"{s['peak_accel_3']:.4f} rad/s^2")
    print(scheme)
    if args.second_order:
        change = s["rms_second_order"] / s["rms_second_order_linear"] - 1
        print(f"second-order correction: RMS residual = {s['rms_second_order']:.4f} m/s^2 ({change:+.2%} on the "
              f"linear {s['rms_second_order_linear']:.4f} of the same run without it; to "
              f"+-{s['second_order_time_error_estimate']:.1e} m/s^2 in the step)")
    return 0
