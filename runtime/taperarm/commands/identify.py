"""``taperarm identify``: natural frequencies and damping ratios from an accelerometer record's free vibration
after the stop (:mod:`taperarm.measured.records`, :mod:`taperarm.measured.identify`)."""
from __future__ import annotations

import json
import math
import sys

from taperarm.core.errors import TaperarmError
from taperarm.core.limits import finite_number, positive_number
from taperarm.measured.records import read_record
from taperarm.modal.analysis import natural_modes
from taperarm.model.arm import MODELS
from taperarm.model.poses import parse_joint_angles_deg

from ._common import MODEL_HELP, add_system_argument, model_of, plot_path

NAME = "identify"
HELP = "identify natural frequencies and damping ratios from a recorded free vibration after a stop"


def add_arguments(p):
    p.add_argument("record", metavar="RECORD.csv", help="CSV with a header: t (s) and a (m/s^2) or named channels")
    p.add_argument("--channel", default=None, metavar="NAME", help="the acceleration column (default a, or the only one)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--after", type=float, default=None, metavar="T",
                       help="the free vibration starts at T s (default: found from the record)")
    where.add_argument("--window", default=None, metavar="A:B", help="analyse A <= t <= B s only")
    p.add_argument("--modes", type=int, default=None, metavar="N",
                   help="identify at most N modes (with --system: the model's first N must be below Nyquist)")
    p.add_argument("--fmax", type=float, default=None, metavar="HZ",
                   help="highest frequency searched (default 0.45 x the sampling rate)")
    add_system_argument(p, default=None, help="overlay this model's frequencies (packaged name or TOML path)")
    p.add_argument("--model", default="stepped", choices=MODELS, help=MODEL_HELP)
    p.add_argument("--pose", default=None, help="the final pose 'theta2,theta3' (degrees) or F, S, R, with --system; on an arm of N links "
                        "q1,...,qN")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", default=None, metavar="OUT.png", help="record with the window, and its spectrum")


def _model_frequencies(args, n: int):
    """The model's first ``n`` natural frequencies (Hz) at ``--pose``, or None without ``--system``."""
    if args.system is None:
        if args.pose is not None:
            raise TaperarmError("--pose needs --system (the model whose frequencies are overlaid)")
        return None
    if args.pose is None:
        raise TaperarmError("--system needs --pose (the final pose of the recorded move)")
    model = model_of(args)
    pose = parse_joint_angles_deg(args.pose, model.layout.n_links)
    return list(natural_modes(model, tuple(math.radians(q) for q in pose), n_modes=n).frequencies_hz)


def run(args) -> int:
    # imported here: keeps scipy.optimize and scipy.signal off the CLI start-up path (they double it)
    from taperarm.measured.identify import MAX_MODES, check_lowest_mode, check_sample_rate, identify_record, \
        parse_window

    plot = plot_path(args.plot, args, (".png",))
    window = parse_window(args.window)
    for name, v in (("--after", args.after), ("--fmax", args.fmax)):
        if v is not None and (finite_number(v) if name == "--after" else positive_number(v)) is None:
            raise TaperarmError(f"{name} must be a finite number{' > 0' if name == '--fmax' else ''}, got {v!r}")
    if args.modes is not None and not 1 <= args.modes <= MAX_MODES:
        raise TaperarmError(f"--modes must be 1 to {MAX_MODES}, got {args.modes}")
    record = read_record(args.record, args.channel)
    model_hz = _model_frequencies(args, args.modes or 4)
    if model_hz is not None:
        check_lowest_mode(record.sample_rate, model_hz[0], f"the model's first natural frequency at --pose {args.pose}")
    if model_hz is not None and args.modes is not None:
        check_sample_rate(record.sample_rate, model_hz[args.modes - 1], f"the model's mode {args.modes}")
    r = identify_record(record.t, record.acceleration, window=window, after=args.after,
                        max_modes=args.modes or MAX_MODES, fmax=args.fmax,
                        lowest_hz=model_hz[0] if model_hz else None)
    warnings = list(r.warnings)
    if args.modes is not None and len(r.modes) < args.modes:
        warnings.append(f"{args.modes} modes requested, {len(r.modes)} found above the noise")
    if plot is not None:
        # imported here: keeps matplotlib off the CLI start-up path
        from taperarm.plots.figures import plot_identification

        plot_identification(record, r, plot, model_hz)
    for line in warnings:
        print(f"taperarm: warning: {line}", file=sys.stderr)
    if args.json:
        out = {"record": record.path, "channel": record.channel, "window_s": list(r.window),
               "sample_rate_hz": r.sample_rate, "modes": [m.as_json() for m in r.modes], "noise_rms": r.noise_rms,
               "bias": r.bias, "warnings": warnings}
        if model_hz is not None:
            out["model_frequencies_hz"] = model_hz
        print(json.dumps(out))
        return 0
    print(f"{record.path} ({record.channel}): {record.t.size} samples at {r.sample_rate:g} Hz; free vibration "
          f"{r.window[0]:.13g} to {r.window[1]:.13g} s; noise RMS {r.noise_rms:.4g} m/s^2, bias {r.bias:.4g} m/s^2")
    print(f"{'mode':>4} {'f (Hz)':>12} {'+-':>10} {'zeta':>10} {'+-':>10}" + ("  model f (Hz)" if model_hz else ""))
    for j, m in enumerate(r.modes):
        extra = ""
        if model_hz:
            near = min(model_hz, key=lambda f: abs(f - m.frequency_hz))
            extra = f"  {near:12.4f}"
        print(f"{j + 1:>4} {m.frequency_hz:12.5f} {m.frequency_std_hz:10.2g} {m.damping_ratio:10.5f} "
              f"{m.damping_std:10.2g}{extra}")
    return 0
