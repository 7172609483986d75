"""``taperarm map``: f1 and f2 over the workspace, theta3 from -180 to 180 degrees."""
from __future__ import annotations

import json
import math
import sys

import numpy as np

from taperarm.core.errors import TaperarmError
from taperarm.core.files import write_text_atomic
from taperarm.core.limits import check_angles, check_cap, check_finite
from taperarm.core.progress import Progress
from taperarm.modal.analysis import frequency_map

from ._common import add_model_arguments, model_of, output_path, plot_path

NAME = "map"
HELP = "first two natural frequencies over theta3 in [-180, 180] deg (theta2 does not change them)"


def add_arguments(p):
    add_model_arguments(p, default_model="exact")
    p.add_argument("--step", type=float, default=5.0, help="theta3 step in degrees, dividing 360 (default 5)")
    p.add_argument("--theta2", type=float, default=0.0, help="link-1 angle in degrees (default 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--csv", default=None, metavar="FILE.csv", help="write theta3_deg,f1_hz,f2_hz")
    p.add_argument("--plot", default=None, metavar="FILE.png", help="write a plot of f1 and f2 against theta3")


def theta3_grid_deg(step: float):
    if not (math.isfinite(step) and 0 < step <= 360):
        raise TaperarmError(f"step must be in (0, 360] degrees, got {step!r}")
    count = 360.0 / step
    check_cap("POSES", count + 1, f"poses of the map (360 / step + 1, step = {step:g} deg)")
    if abs(count - round(count)) > 1e-9:
        raise TaperarmError(f"step must divide 360 degrees, got {step!r}")
    return np.linspace(-180.0, 180.0, int(round(count)) + 1)


def run(args) -> int:
    grid = theta3_grid_deg(args.step)
    check_angles("--theta2", [args.theta2])
    plot = plot_path(args.plot, args)
    output_path(args, args.csv, "csv file", (".csv",))
    model = model_of(args)
    check_cap("POSE_DOFS", len(grid) * model.n_dofs, f"poses x DOFs = {len(grid)} x {model.n_dofs}")
    theta2 = math.radians(args.theta2)
    with Progress(len(grid), "map", quiet=not sys.stderr.isatty(), every=max(1, len(grid) // 50)) as bar:
        freqs = frequency_map(model, np.radians(grid), theta2=theta2, n_modes=2, progress=bar)
    check_finite("the natural frequencies of the map", freqs)
    if args.csv is not None:
        lines = ["theta3_deg,f1_hz,f2_hz"] + [f"{t:g},{a:.9g},{b:.9g}" for t, (a, b) in zip(grid, freqs)]
        write_text_atomic(args.csv, "\n".join(lines) + "\n")
    if plot is not None:
        # imported here: keeps matplotlib off the CLI start-up path
        from taperarm.plots.modal import plot_frequency_map

        plot_frequency_map(model, theta2, grid, freqs, plot)
    if args.json:
        print(json.dumps({"system": model.system.name, "model": model.model, "thesis": model.thesis,
                          "elements": [model.layout.ne2, model.layout.ne3], "theta2_deg": args.theta2,
                          "theta3_deg": grid.tolist(), "f1_hz": freqs[:, 0].tolist(),
                          "f2_hz": freqs[:, 1].tolist()}))
    else:
        print(f"{model.describe()}, theta2 = {args.theta2:g} deg")
        print(f"{'theta3 (deg)':>12}  {'f1 (Hz)':>10}  {'f2 (Hz)':>10}")
        for t, (a, b) in zip(grid, freqs):
            print(f"{t:12g}  {a:10.5f}  {b:10.5f}")
    return 0
