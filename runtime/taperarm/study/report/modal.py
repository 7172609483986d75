"""Report section: Tables 5.1-5.3 side by side (thesis, stepped, exact --thesis, exact, continuum, experiment)
and the f1 workspace map (thesis §5.2)."""
from __future__ import annotations

import math

import numpy as np

from taperarm.modal.analysis import first_natural_frequency, frequency_map, map_grid_deg
from taperarm.model.arm import build_model
from taperarm.model.poses import THESIS_POSES_DEG
from taperarm.model.system import load_system
from taperarm.plots.modal import plot_frequency_map
from taperarm.thesis.published import modal_f1


HEADER = ["system", "pose", "thesis Sim-M1", "stepped", "thesis Sim-M2", "exact --thesis", "exact",
          "continuum", "experiment"]


def compute(cfg: dict) -> dict:
    rows = []
    for name in cfg["systems"]:
        system = load_system(name)
        published = modal_f1(name)
        arms = {"stepped": build_model(system, "stepped"), "exact --thesis": build_model(system, "exact", True),
                "exact": build_model(system, "exact"),
                "continuum": build_model(system, "exact", elements=tuple(cfg["continuum_elements"]))}
        for pose, deg in THESIS_POSES_DEG.items():
            t2, t3 = map(math.radians, deg)
            f = {k: first_natural_frequency(a, t2, t3) for k, a in arms.items()}
            rows.append([name, f"{pose} ({deg[0]:g}°, {deg[1]:g}°)", published["M1"].get(pose), f["stepped"],
                         published["M2"].get(pose), f["exact --thesis"], f["exact"], f["continuum"],
                         published["Exp"].get(pose)])
    msys = load_system(cfg["map_system"])
    arm = build_model(msys, "exact")
    grid = map_grid_deg(cfg["map_step_deg"])
    freqs = frequency_map(arm, np.radians(grid), n_modes=2)
    return {"rows": rows, "continuum_elements": list(cfg["continuum_elements"]), "map_system": msys.name,
            "map_deg": grid.tolist(), "map_hz": freqs.tolist()}


def render(report, data: dict) -> None:

    ne = data["continuum_elements"]
    report.heading("Tables 5.1–5.3: first natural frequency (Hz)")
    report.text(
        "thesis Sim-M1/Sim-M2: the published simulations (Model-I, Model-II); for sy2 (uniform links, where the two "
        "models coincide) the thesis's single Sim-2 value is shown in both columns.  stepped = Model-I, exact = "
        "Model-II with the real taper, `exact --thesis` = appendix A2's element data (one positive taper "
        "parameter), all with the system file's 20 + 40 elements; continuum = exact with "
        f"{ne[0]} + {ne[1]} elements (converged to < 1e-5, see the README's convergence table).  sy3's joint-to-joint "
        "lengths and masses are nominal (not stated in the thesis); see the calibration section.")
    report.table("table_5_1_to_5_3", HEADER, data["rows"], digits=4)
    report.heading("The f1 workspace map")
    deg = np.array(data["map_deg"])
    hz = np.array(data["map_hz"])
    path = report.figure("f1_map", f"{data['map_system']} exact: f1 and f2 against θ3 (θ2 changes nothing)")
    plot_frequency_map(build_model(data["map_system"], "exact"), 0.0, deg, hz, path)
    name = report.csv("f1_map", ["theta3_deg", "f1_hz", "f2_hz"], [[d, a, b] for d, (a, b) in zip(deg, hz)])
    report.text(f"f1 rises from {hz[deg == 0, 0][0]:.4f} Hz stretched (θ3 = 0°) to {hz[deg == 180, 0][0]:.4f} Hz "
                f"folded (θ3 = ±180°); f2 falls from {hz[deg == 0, 1][0]:.3f} to {hz[deg == 180, 1][0]:.3f} Hz.  "
                f"(CSV: [{name}]({name}))")
