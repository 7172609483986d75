"""One row of a sweep: the design applied to the system, f1 at the target pose, the arm's mass and (optionally)
the residual RMS of the move (:func:`taperarm.transient.simulation.simulate`).  Runs in a worker process (local pool or
Dask worker); models are cached per worker and design."""
from __future__ import annotations

import functools
import json
import math

from taperarm.core.errors import TaperarmError
from taperarm.core.limits import check_finite, check_time_step, check_transient_size
from taperarm.modal.analysis import first_natural_frequency
from taperarm.model.arm import build_model
from taperarm.model.system import load_system
from taperarm.model.system_edit import with_parameters
from taperarm.model.poses import load_case
from taperarm.transient.simulation import simulate


_MODEL_CACHE_SIZE = 8


@functools.lru_cache(maxsize=4)
def _base_system(name: str):

    return load_system(name)


def design_system(system, design: dict):
    """``system`` with the design values of a row (taperarm.study.sweep.grid names) applied."""

    values = {}
    for name, v in design.items():
        if name in ("taper1", "taper2"):
            link = system.link1 if name == "taper1" else system.link2
            values[f"link{name[-1]}.height_tip"] = v * link.height_root
        elif name == "thickness":
            values["link1.width"] = values["link2.width"] = v
        else:
            values[name] = v
    if not values:
        return system
    # a new name: the listings' typed f1 (--thesis) belongs to the unmodified sy1 only
    return with_parameters(system, values, name=f"{system.name}+design")


@functools.lru_cache(maxsize=_MODEL_CACHE_SIZE)
def _model(settings_json: str, design_json: str):

    s = json.loads(settings_json)
    system = design_system(_base_system(s["system"]), json.loads(design_json))
    return build_model(system, s["model"], s["thesis"], s["elements"])


def arm_mass(arm) -> float:
    """Links (from the element kernels' A(x)) plus the point masses (kg)."""
    s = arm.system
    return float(arm.elements.element_mass.sum() + s.elbow.mass + s.tip.mass)


def evaluate_row(settings: dict, row: dict, design_names) -> dict:
    """Results of one grid row (the columns of :meth:`taperarm.study.sweep.grid.Grid.columns`)."""

    out = {"row": row["row"]}
    if "case" in row:
        c = load_case(row["case"])
        out["case"] = row["case"]
        start, target = list(c.start_deg), list(c.target_deg)
    else:
        start, target = row["start"], row["target"]
    out.update(start_theta2_deg=start[0], start_theta3_deg=start[1],
               target_theta2_deg=target[0], target_theta3_deg=target[1])
    rms = "rms" in settings["outputs"]
    if rms:
        out.update(k=row["k"], tm=row["tm"])
    design = {n: row[n] for n in design_names}
    out.update(design)
    nan = float("nan")
    out.update(f1_target_hz=nan, mass_kg=nan)
    if rms:
        out.update(rms_residual=nan, time_error_estimate=nan, peak_speed_2=nan, peak_speed_3=nan)
        if settings.get("engine", "full") == "reduced":
            out["reduction_error_estimate"] = nan
    try:
        arm = _model(json.dumps(settings, sort_keys=True), json.dumps(design, sort_keys=True))
        f1 = first_natural_frequency(arm, math.radians(target[0]), math.radians(target[1]))
        out.update(f1_target_hz=f1, mass_kg=arm_mass(arm))
        if rms:
            move = [target[0] - start[0], target[1] - start[1]]
            check_transient_size(row["tm"], settings["tres"], arm.system.dt, arm.n_dofs)
            r = simulate(arm.system, settings["model"], None, row["k"], settings["thesis"], row["tm"],
                         settings["tres"], start=start, move=move, arm=arm, scheme=settings["scheme"],
                         stiffening=settings.get("stiffening", not settings["thesis"]),
                         engine=settings.get("engine", "full"))
            check_time_step(arm.system.dt, r.t1h, r.profile, r.scheme)
            check_finite("the residual RMS", r.rms_residual)
            error = nan if r.time_error_estimate is None else r.time_error_estimate
            out.update(rms_residual=r.rms_residual, time_error_estimate=error, peak_speed_2=r.peak_speeds[0],
                       peak_speed_3=r.peak_speeds[1])
            if r.engine == "reduced":
                out["reduction_error_estimate"] = r.reduction_error_estimate
        out["status"] = "ok"
    except TaperarmError as exc:
        out["status"] = str(exc).replace("\n", " ")
    return out


def evaluate_rows(settings: dict, rows: list, design_names) -> list:
    """A chunk of rows (one task)."""
    return [evaluate_row(settings, r, design_names) for r in rows]
