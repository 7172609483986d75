"""``taperarm table``: the Table 5.10-style grid of residual RMS (cases x k)."""
from __future__ import annotations

import json

from taperarm.core.limits import check_finite, check_transient_size
from taperarm.model.poses import CASE_NAMES
from taperarm.transient.simulation import residual_results

from ._common import add_transient_arguments, mode_flags, model_of, plot_path, scheme_options, terminal_progress


NAME = "table"
HELP = f"residual RMS for the cases {', '.join(CASE_NAMES)} and tdec = k*T1h, k = 1..4 (Table 5.10)"


def add_arguments(p):
    add_transient_arguments(p)
    p.add_argument("--json", action="store_true", help='print {"cases": {"FF": [k=1..4], ...}}')
    p.add_argument("--plot", default=None, help="RMS against k (PNG, like Figs. 5.21-5.22)")


def run(args) -> int:
    plot_path(args.plot, args, (".png",))
    arm = model_of(args)
    check_transient_size(args.tm, args.tres, arm.system.dt, arm.n_dofs)

    with terminal_progress(16, "table") as bar:
        runs = residual_results(arm.system, model=args.model, thesis=args.thesis, tm=args.tm, tres=args.tres,
                                elements=args.elements, backend=args.backend, triangular=args.triangular,
                                progress=bar, **scheme_options(args))
    table = {case: [r.rms_residual for r in row] for case, row in runs.items()}
    errors = {case: [r.time_error_estimate for r in row] for case, row in runs.items()}
    first = next(iter(runs.values()))[0]
    scheme, engine = first.scheme, first.engine
    reduction = {case: [r.reduction_error_estimate for r in row] for case, row in runs.items()}
    stiffening, damping = first.stiffening, first.damping
    mode = f"{args.system} {args.model}{mode_flags(first)}"
    check_finite("the residual RMS table", list(table.values()))
    if args.plot:
        # imported here: keeps matplotlib off the CLI start-up path
        from taperarm.plots.figures import plot_table

        plot_table(table, args.plot, title=mode)
    if args.json:
        print(json.dumps({"cases": table, "system": args.system, "model": args.model, "thesis": args.thesis,
                          "tm": args.tm, "tres": args.tres, "k": [1, 2, 3, 4], "scheme": scheme,
                          "stiffening": stiffening, "engine": engine, "damping": damping,
                          "time_error_estimate": errors if scheme == "converged" else None,
                          "reduction_error_estimate": reduction if engine == "reduced" else None}, sort_keys=True))
    else:
        print(f"RMS residual (m/s^2), {mode}, "
              f"tm = {args.tm:g} s, tres = {args.tres:g} s, {scheme} scheme"
              f"{', reduced engine' if engine == 'reduced' else ''}")
        print("case " + "".join(f"{'k=' + str(k):>10}" for k in (1, 2, 3, 4)))
        for name, row in table.items():
            print(f"{name:<5}" + "".join(f"{v:10.4f}" for v in row))
        if engine == "reduced":
            worst = max(e for row in reduction.values() for e in row)
            print(f"largest reduction-error estimate {worst:.1e} m/s^2 (against the full model: basis and step "
                  f"halving)")
        elif scheme == "converged":
            worst = max(e for row in errors.values() for e in row)
            print(f"largest time-error estimate {worst:.1e} m/s^2 (against a run at 1.25 dt)")
    return 0
