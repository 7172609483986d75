"""Named physical parameters of a system: read, replace, and write the system back as a TOML file.

The names are the appendix code's (thesis Table 4.1 / listings A1-A2), so a calibration or a sweep can say
``m2`` or ``l3`` instead of a table path:

============== ====================== ====================================================
name           system file key        meaning
============== ====================== ====================================================
kmot2          joints.kmot2           shoulder joint stiffness to ground (N m/rad)
kmot3          joints.kmot3           elbow joint stiffness between the links (N m/rad)
m2, ig2        elbow.mass, .inertia   motor 2 at the elbow A (kg, kg m^2)
m3, ig3        tip.mass, .inertia     payload / sensor at the tip B (kg, kg m^2)
l2, l3         link1/link2.length     joint-to-joint lengths (m)
E, rho         material.E, .rho       Young's modulus (Pa), density (kg/m^3)
rayleigh_alpha damping.rayleigh_alpha Rayleigh damping C = alpha M + beta K (1/s, s): no
rayleigh_beta  damping.rayleigh_beta  effect on the frequencies, fitted to damping ratios
============== ====================== ====================================================

Any other value can be addressed by its dotted file key (``link2.height_tip``, ``link1.width``, and
``link2.width_tip`` for a link tapering in width).  Every
replacement goes through :func:`taperarm.model.system.system_from_dict`, so a modified system is validated exactly
like a file (one-line :class:`~taperarm.core.errors.TaperarmError` naming the key).
"""
from __future__ import annotations

import math

from taperarm.core.errors import TaperarmError
from .system import _SCHEMA, System, system_from_dict


#: appendix names -> dotted system-file keys
PARAMETERS: dict[str, str] = {
    "kmot2": "joints.kmot2",
    "kmot3": "joints.kmot3",
    "m2": "elbow.mass",
    "ig2": "elbow.inertia",
    "m3": "tip.mass",
    "ig3": "tip.inertia",
    "l2": "link1.length",
    "l3": "link2.length",
    "E": "material.E",
    "rho": "material.rho",
    "rayleigh_alpha": "damping.rayleigh_alpha",
    "rayleigh_beta": "damping.rayleigh_beta",
}

_TABLE_ORDER = ("material", "link1", "link2", "joints", "elbow", "tip", "sensor", "damping", "newmark")


def system_to_dict(system: System) -> dict:
    """A two-link system in the layout of a thesis system file (inverse of :func:`system_from_dict`)."""
    system.require_two_links("the named parameters and the two-link file layout")
    return {
        "name": system.name,
        "description": system.description,
        "material": {"E": system.E, "rho": system.rho, "poisson": system.poisson},
        "link1": system.link1.geometry,  # width_tip only for a link tapering in width (None is no value of a file)
        "link2": system.link2.geometry,
        "joints": {"kmot2": system.kmot2, "kmot3": system.kmot3},
        "elbow": {"mass": system.elbow.mass, "inertia": system.elbow.inertia},
        "tip": {"mass": system.tip.mass, "inertia": system.tip.inertia},
        "sensor": {"distance": system.sensor_distance},
        "damping": {"rayleigh_alpha": system.rayleigh_alpha, "rayleigh_beta": system.rayleigh_beta},
        "newmark": {"gamma": system.newmark_gamma, "dt": system.dt},
    }


def file_key(name: str) -> tuple[str, str]:
    """(table, key) of a parameter given by its appendix name or dotted file key."""
    dotted = PARAMETERS.get(name, name)
    table, _, key = dotted.partition(".")
    if not key or table not in _SCHEMA or key not in _SCHEMA[table]:
        raise TaperarmError(f"unknown parameter {name!r} (names: {', '.join(PARAMETERS)}; "
                            f"or a file key such as link2.height_tip)")
    return table, key


def parameter_value(system: System, name: str) -> float:
    table, key = file_key(name)
    section = system_to_dict(system)[table]
    if key == "width_tip" and key not in section:
        return section["width"]  # a constant width: the tip's is the root's
    return section[key]


def with_parameters(system: System, values: dict, name: str | None = None) -> System:
    """A copy of ``system`` with the named parameters replaced (validated like a system file)."""
    data = system_to_dict(system)
    for pname, value in values.items():
        table, key = file_key(pname)
        data[table][key] = int(value) if isinstance(data[table].get(key), int) else float(value)
    if name is not None:
        data["name"] = name
    return system_from_dict(data, where=system.source or system.name)


def _toml_value(value) -> str:
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if not math.isfinite(value):
        raise TaperarmError(f"cannot write a non-finite value {value!r}")
    return repr(float(value))


def system_to_toml(system: System, header: str = "") -> str:
    """A system file for ``system`` (full precision: ``repr`` of every float); ``header`` becomes comments."""
    data = system_to_dict(system)
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    lines += [f"name = {_toml_value(data['name'])}", f"description = {_toml_value(data['description'])}"]
    for table in _TABLE_ORDER:
        lines += ["", f"[{table}]"] + [f"{k} = {_toml_value(v)}" for k, v in data[table].items()]
    return "\n".join(lines) + "\n"
