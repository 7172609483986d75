"""Report section: the mesh convergence of Table 5.10's default columns — the residual RMS of every cell for
both models at the system file's elements per link and at multiples of them.

The exact element (Model-II) is exact in statics for the linear taper but its consistent mass is not, so its RMS
still moves with the mesh, by little; the stepped model (Model-I: uniform elements of the section at their
middles) converges to the same limit at second order in the element size.  The section shows both, so that the
default columns of the tables above are read with their mesh error beside their time error."""
from __future__ import annotations

import math

from taperarm.model.arm import build_model
from taperarm.model.poses import CASE_NAMES
from taperarm.model.system import load_system
from taperarm.transient.simulation import residual_table

K = (1, 2, 3, 4)
MODELS = ("stepped", "exact")


def compute(cfg: dict) -> dict:
    """{"counts": [elements per link at each factor], "rms": {model: [{case: [RMS, k = 1..4]} per factor]}, ...} of
    Table 5.10 (tm = 3 s, the default scheme) on ``cfg["system"]`` with its element counts times each of
    ``cfg["factors"]`` (increasing, the first 1)."""
    system = load_system(cfg["system"])
    counts = [tuple(f * n for n in system.element_counts) for f in cfg["factors"]]
    rms = {model: [residual_table(system, model=model, arm=build_model(system, model=model, elements=c),
                                  stiffening=cfg.get("stiffening", True)) for c in counts] for model in MODELS}
    return {"system": system.name, "counts": counts, "rms": rms, "stiffening": cfg.get("stiffening", True)}


def observed_order(coarse: float, middle: float, fine: float, ratio: float = 2.0) -> float | None:
    """The convergence order of three values on meshes refined by ``ratio``: log(|c - m| / |m - f|) / log(ratio),
    None where the differences are too small to tell (below 1e-9 of the value) or change sign."""
    d1, d2 = coarse - middle, middle - fine
    if abs(d2) <= 1e-9 * abs(fine) or d1 * d2 <= 0:
        return None
    return math.log(abs(d1) / abs(d2)) / math.log(ratio)


def render(report, data: dict) -> None:
    """Write the section into ``report`` from :func:`compute`'s data."""
    counts, rms = data["counts"], data["rms"]
    names = ["+".join(str(n) for n in c) for c in counts]
    ordered = len(counts) >= 3  # an observed order needs three meshes
    finest = {m: rms[m][-1] for m in MODELS}
    rows, change = [], {m: [] for m in MODELS}
    for case in CASE_NAMES:
        for i, k in enumerate(K):
            row = [case, k]
            for model in MODELS:
                values = [level[case][i] for level in rms[model]]
                change[model].append(abs(values[0] / values[-1] - 1))
                row += [*values, 100 * (values[0] / finest["exact"][case][i] - 1)]
                if model == "stepped" and ordered:
                    row.append(observed_order(*values[-3:]))
            rows.append(row)
    header, formats = ["case", "k"], ["", "g"]
    for model in MODELS:
        header += [f"{model} {n}" for n in names] + [f"{model} {names[0]} − exact {names[-1]} (%)"]
        formats += [".6f"] * len(names) + ["+.4f" if model == "stepped" else "+.1e"]
        if model == "stepped" and ordered:
            header.append("stepped observed order")
            formats.append(".2f")
    cells = [(case, k) for case in CASE_NAMES for k in K]
    worst = cells[max(range(len(cells)), key=lambda j: change["stepped"][j])]
    verdict = ("below the time scheme's promise (0.1 %): its columns are mesh-converged" if max(change["exact"]) < 1e-3
               else "above the time scheme's promise (0.1 %): its columns are not mesh-converged")
    physics = "the geometric stiffening" if data.get("stiffening", True) else "no geometric stiffening"
    order = ("at second order (the observed order from the three finest meshes; a dash where the differences are at "
             "round-off)" if ordered else "(an observed order needs three meshes)")
    report.heading(f"Table 5.10, default models: mesh convergence ({data['system']}, tm = 3 s)")
    report.text(f"The default columns of Table 5.10 at the system file's elements per link ({names[0]}) and on "
                f"the meshes {', '.join(names[1:])}, every other setting the same (the converged time scheme, "
                f"{physics}, the profiles timed by each mesh's own f1).  The exact model's RMS moves by at most "
                f"{100 * max(change['exact']):.1e} % of its value from {names[0]} to {names[-1]}, "
                f"{verdict}.  The stepped model (uniform elements, "
                f"Model-I) converges to the same limit {order}; at {names[0]} it is up to "
                f"{100 * max(change['stepped']):.2f} % from its own {names[-1]} value ({worst[0]} k = {worst[1]}).")
    report.table("table_5_10_mesh", header, rows, formats=formats)
