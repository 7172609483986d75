"""``taperarm modal``: natural frequencies (and mode shapes) of an arm at one pose."""
from __future__ import annotations

import json

from taperarm.core.limits import check_finite
from taperarm.modal.analysis import natural_modes
from taperarm.model.poses import parse_pose_deg, pose_rad

from ._common import add_model_arguments, model_of, plot_path

NAME = "modal"
HELP = "natural frequencies and mode shapes at a pose"


def add_arguments(p):
    add_model_arguments(p)
    p.add_argument("--pose", default="0,0", help="theta2,theta3 in degrees (theta3 relative to link 1), or F, S, R")
    p.add_argument("--modes", type=int, default=5, help="number of modes (default 5)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", default=None, metavar="FILE.png", help="write a mode-shape plot")


def run(args) -> int:
    pose_deg = parse_pose_deg(args.pose)
    plot = plot_path(args.plot, args)
    model = model_of(args)
    result = natural_modes(model, *pose_rad(pose_deg), n_modes=args.modes, shapes=plot is not None)
    if plot is not None:
        # imported here: keeps matplotlib off the CLI start-up path
        from taperarm.plots.modal import plot_mode_shapes

        plot_mode_shapes(model, result, plot)
    check_finite("the natural frequencies", result.frequencies_hz)
    freqs = [float(f) for f in result.frequencies_hz]
    if args.json:
        print(json.dumps({"system": model.system.name, "model": model.model, "thesis": model.thesis,
                          "pose_deg": list(pose_deg), "elements": [model.layout.ne2, model.layout.ne3],
                          "frequencies_hz": freqs}))
    else:
        print(f"{model.describe()} at theta2 = {pose_deg[0]:g} deg, theta3 = {pose_deg[1]:g} deg")
        for k, f in enumerate(freqs, start=1):
            print(f"  f{k} = {f:.6f} Hz")
    return 0
