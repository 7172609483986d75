"""``taperarm calibrate``: fit system parameters to measured natural frequencies (model updating)."""
from __future__ import annotations

import json
import sys

NAME = "calibrate"
HELP = "fit joint stiffnesses, masses, lengths, ... to measured natural frequencies at poses"


def add_arguments(p):
    from ._common import add_model_arguments

    add_model_arguments(p, default_model="exact")
    p.add_argument("--measured", required=True, metavar="POSE=HZ,...",
                   help="measured frequencies: F=2.9374,S=3.6152,R=4.7450; a pose may be 'theta2:theta3' "
                        "(degrees), '/2' selects mode 2, '{m3=0.4}' a test with a parameter changed")
    p.add_argument("--fit", required=True, metavar="NAME,...",
                   help="parameters to fit: kmot2, kmot3, m2, ig2, m3, ig3, l2, l3, E, rho")
    p.add_argument("--bounds", default=None, metavar="NAME=LO:HI,...",
                   help="absolute SI bounds (default: factors of calibration.toml times the file's value)")
    p.add_argument("--out", default=None, metavar="FITTED.toml", help="write the fitted system file")
    p.add_argument("--json", action="store_true",
                   help='print {"fitted": {...}, "residuals_hz": [...], "identifiability": {...}}')


def run(args) -> int:
    from ..calibration import calibrate, far_residuals, parse_bounds, parse_measurements
    from ._common import output_path
    from ..io import write_text_atomic
    from ..system import load_system
    from ..system_edit import system_to_toml

    output_path(args, args.out, "output system file", (".toml",))
    measurements = parse_measurements(args.measured)
    fit = [s.strip() for s in args.fit.split(",") if s.strip()]
    system = load_system(args.system)
    r = calibrate(system, measurements, fit, model=args.model, thesis=args.thesis, elements=args.elements,
                  bounds=parse_bounds(args.bounds))
    if args.out is not None:
        header = (f"{r.system.name}: {system.name} ({system.source}) calibrated by `taperarm calibrate` "
                  f"({args.model}{' --thesis' if args.thesis else ''})\n"
                  f"measured: {args.measured}\nfitted: "
                  + ", ".join(f"{n} = {r.fitted[n]:.9g} (was {r.initial[n]:.9g})" for n in r.names)
                  + "\nresiduals (model - measured, Hz): " + ", ".join(f"{x:+.5f}" for x in r.residuals_hz)
                  + "\nSI units throughout.")
        write_text_atomic(args.out, system_to_toml(r.system, header))
    for line in far_residuals(r):
        print(f"taperarm: warning: {line}", file=sys.stderr)
    if args.json:
        print(json.dumps(r.as_json()))
        return 0
    print(f"{system.name} {args.model}{' --thesis' if args.thesis else ''}: fitted {', '.join(r.names)} "
          f"to {len(r.measurements)} frequencies ({r.evaluations} model evaluations; {r.message})")
    bounds = r.at_bound
    print(f"{'parameter':<10} {'start':>14} {'fitted':>14} {'bounds':>27} {'identifiability':>16}")
    for n in r.names:
        lo, hi = r.bounds[n]
        note = f"  at {bounds[n]} bound" if n in bounds else ""
        print(f"{n:<10} {r.initial[n]:14.7g} {r.fitted[n]:14.7g} {f'[{lo:.4g}, {hi:.4g}]':>27} "
              f"{r.identifiability[n]:16.3g}{note}")
    print(f"{'measurement':<16} {'measured':>10} {'start':>10} {'fitted':>10} {'residual':>10}  (Hz)")
    for m, f0, f, res in zip(r.measurements, r.initial_hz, r.model_hz, r.residuals_hz):
        label = m.label + (f"/{m.mode}" if m.mode != 1 and "/" not in m.label else "")
        print(f"{label:<16} {m.frequency_hz:10.4f} {f0:10.4f} {f:10.4f} {res:+10.5f}")
    print("identifiability: relative change of the measured frequencies per relative change of the "
          "parameter that the other fitted parameters cannot compensate (0 = not identifiable)")
    return 0
