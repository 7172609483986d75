"""``taperarm simulate``: one move, its sensor signal and residual RMS (thesis §2.5-2.9).

The move is a trapezoid (the deceleration-time rule or explicit times) or, with ``--profile``, a saved
profile replayed as it is (:mod:`taperarm.transient.motion_file`: start pose from its first row, tm its last t)."""
from __future__ import annotations

import json

NAME = "simulate"
HELP = "simulate a trapezoidal move (or replay a saved profile) and report the residual vibration"

#: the options that shape a trapezoid, and their defaults (None in the parser, to see what was given)
TRAPEZOID_OPTIONS = {"case": "FF", "k": 1.0, "tm": 3.0, "start": None, "move": None, "tacc": None, "tcon": None,
                     "tdec": None, "triangular": False}


def add_common(p):
    p.add_argument("--system", default="sy1", help="packaged system name or TOML path (default sy1)")
    p.add_argument("--model", default="stepped", choices=("stepped", "exact"))
    p.add_argument("--thesis", action="store_true", help="the appendix code's reading, quirks included")
    p.add_argument("--tm", type=float, default=3.0, help="motion time (s, default 3)")
    p.add_argument("--tres", type=float, default=5.0, help="residual window after the stop (s, default 5)")
    p.add_argument("--elements", default=None, help="element counts 'ne2,ne3'")
    p.add_argument("--triangular", action="store_true", help="triangular profile (tcon = 0)")
    p.add_argument("--backend", default="fast", choices=("fast", "reference"))
    p.add_argument("--scheme", default="converged", choices=("converged", "newmark"),
                   help="time scheme: converged (default: the dt -> 0 answer, with an error estimate) or newmark "
                        "(the thesis's fixed-step scheme; always with --thesis)")
    p.add_argument("--sample-rate", type=float, default=None, metavar="HZ",
                   help="sampling rate of the residual window (converged scheme; default 1/dt of the system)")


def scheme_options(args) -> dict:
    """The time-scheme keywords of :func:`taperarm.transient.simulation.simulate` from the parsed options."""
    from taperarm.core.errors import TaperarmError

    if args.sample_rate is not None and (args.thesis or args.scheme == "newmark"):
        raise TaperarmError("--sample-rate belongs to the converged scheme (the newmark scheme samples every dt)")
    return {"scheme": "newmark" if args.thesis else args.scheme, "sample_rate": args.sample_rate}


def terminal_progress(total: int, label: str):
    """A :class:`taperarm.core.progress.Progress` shown only on a terminal (a long run's steps on stderr)."""
    import sys

    from taperarm.core.progress import Progress

    return Progress(total, label, quiet=total == 0 or not sys.stderr.isatty())


def add_arguments(p):
    add_common(p)
    p.add_argument("--case", default="FF", help="FF, FS, FR or SR (default FF)")
    p.add_argument("--k", type=float, default=1.0, help="tdec = k * T1h (default 1)")
    p.add_argument("--from", dest="start", default=None, help="start pose 'theta2,theta3' (degrees)")
    p.add_argument("--move", default=None, help="motor rotations 'phi2,phi3' (degrees)")
    p.add_argument("--tacc", type=float, default=None, help="explicit acceleration time (s)")
    p.add_argument("--tcon", type=float, default=None, help="explicit constant-speed time (s)")
    p.add_argument("--tdec", type=float, default=None, help="explicit deceleration time (s)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--csv", default=None, help="write t, signal, tip deflection, joint torques")
    p.add_argument("--plot", default=None, help="write the signal plot (PNG)")
    from taperarm.transient.export import add_export_arguments

    add_export_arguments(p)
    p.add_argument("--profile", default=None, metavar="PROFILE.CSV",
                   help="replay a saved profile (CSV t,theta2,theta3,omega2,omega3: s, deg, deg/s) instead of a "
                        "trapezoid")
    p.set_defaults(case=None, k=None, tm=None)


def _option_name(dest: str) -> str:
    return {"start": "--from"}.get(dest, "--" + dest)


def run(args) -> int:
    import numpy as np

    from taperarm.core.errors import TaperarmError
    from taperarm.core.files import atomic_path
    from taperarm.core.limits import check_angles, check_finite, check_time_step, check_transient_size
    from taperarm.model.arm import build_model
    from taperarm.transient.profiles import explicit_profile
    from taperarm.transient.simulation import make_case, simulate, simulate_motion

    from ._common import output_path, plot_path

    output_path(args, args.csv, "csv file", (".csv",))
    plot_path(args.plot, args, (".png",))
    from taperarm.transient.export import SUFFIXES, check_rate

    output_path(args, args.export, "--export trajectory", SUFFIXES)
    check_rate(args.rate)
    given = [d for d, default in TRAPEZOID_OPTIONS.items() if getattr(args, d) not in (None, False)]
    if args.profile is not None:
        if given:
            raise TaperarmError(f"--profile replays a saved move; it cannot be combined with "
                                f"{', '.join(_option_name(d) for d in given)}")
        from taperarm.transient.motion_file import read_profile
        from taperarm.transient.simulation import MotionCase

        saved = read_profile(args.profile)
        arm = build_model(args.system, model=args.model, thesis=args.thesis, elements=args.elements)
        check_transient_size(saved.motion.tm, args.tres, arm.system.dt, arm.n_dofs)
        case = MotionCase(saved.motion.name, saved.start_deg, saved.move_deg)
        with terminal_progress(3 if scheme_options(args)["scheme"] == "converged" else 0, "simulate") as bar:
            r = simulate_motion(arm, saved.motion, saved.start, args.tres, thesis=args.thesis, backend=args.backend,
                                case=case, progress=bar, **scheme_options(args))
    else:
        for d, default in TRAPEZOID_OPTIONS.items():
            if getattr(args, d) is None:
                setattr(args, d, default)
        profile = None
        if any(x is not None for x in (args.tacc, args.tcon, args.tdec)):
            profile = explicit_profile(args.tacc, args.tcon, args.tdec, tm=args.tm)
        mcase = make_case(args.case, args.start, args.move)
        check_angles("--from", mcase.start_deg)
        check_angles("--move", mcase.move_deg)
        arm = build_model(args.system, model=args.model, thesis=args.thesis, elements=args.elements)
        check_transient_size(profile.tm if profile is not None else args.tm, args.tres, arm.system.dt, arm.n_dofs)
        with terminal_progress(3 if scheme_options(args)["scheme"] == "converged" else 0, "simulate") as bar:
            r = simulate(arm.system, model=args.model, case=args.case, k=args.k, thesis=args.thesis, tm=args.tm,
                         tres=args.tres, start=args.start, move=args.move, profile=profile,
                         triangular=args.triangular, elements=args.elements, backend=args.backend, arm=arm,
                         progress=bar, **scheme_options(args))
    check_time_step(arm.system.dt, r.t1h, r.profile, r.scheme)
    check_finite("the simulated sensor signal", r.signal, r.rms_residual)
    if args.csv:
        shoulder, elbow = r.joint_torques
        data = np.column_stack([r.t, r.signal, r.tip_deflection, shoulder, elbow])
        with atomic_path(args.csv) as tmp:
            np.savetxt(tmp, data, delimiter=",", header="t_s,sensor_acc_m_s2,tip_deflection_m,"
                       "shoulder_torque_Nm,elbow_torque_Nm", comments="")
    if args.export:
        from taperarm.transient.export import write_export

        write_export(args.export, r.joint_motion, r.case.start, args.rate)
    if args.plot:
        from taperarm.plots.figures import plot_signal

        plot_signal(r, args.plot)
    s = r.summary()
    if args.json:
        print(json.dumps(s, sort_keys=True))
        return 0
    mode = f"{s['system']} {s['model']}{' --thesis' if s['thesis'] else ''}"
    if r.time_error_estimate is not None:
        scheme = (f"converged scheme: RMS to +-{r.time_error_estimate:.1e} m/s^2 (step-halving estimate), "
                  f"residual sampled at {r.sample_rate:g} Hz")
    else:
        scheme = f"newmark scheme: dt = {r.step:g} s, gamma = {r.model.system.newmark_gamma:g}"
    if r.profile is not None:
        print(f"{mode} case {s['case']} k = {args.k:g}: RMS residual = {s['rms_residual']:.4f} m/s^2")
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
    return 0
