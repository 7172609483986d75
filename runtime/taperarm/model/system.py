"""Arm systems: the physical data of a two-link flexible manipulator, read from a TOML file.

A system file holds the material, the joint-to-joint length of each link with its section height at the
root and at the tip (linear in between: the links are linearly tapered, thesis §3.1, Fig. 3.1), the section
width (the thin dimension, bending is in the motion plane across it; constant, or linear from ``width`` to
``width_tip``), the element counts, the torsional
joint stiffnesses ``kmot2`` (shoulder to ground) and ``kmot3`` (between the two link rotations at the elbow),
the point masses and rotary inertias at the elbow (motor 2) and at the tip (payload/sensor), the sensor
distance from the tip, Rayleigh damping and the Newmark parameters (thesis §2.9).  Every value is SI; angles
never appear in a system file.

Packaged systems (``runtime/taperarm/data/systems/*.toml``): ``sy1`` (tapered, Table 4.1 with the appendix
A1/A2 values), ``sy2`` (equivalent uniform, Table 4.2), ``sy3`` (Table 4.3, nominal lengths, no payload).

``load_system("sy1")`` or ``load_system("path/to/arm.toml")``; every bad value raises
:class:`~taperarm.core.errors.TaperarmError` with a one-line message naming the key and the value.
"""
from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING
from pathlib import Path

from taperarm.core.data import data_file, system_file_names
from taperarm.core.errors import TaperarmError
from taperarm.core.limits import check_cap

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import ArrayLike


@dataclass(frozen=True)
class Link:
    """One flexible link: height h(x) = height_root + (height_tip - height_root) x / length, and width w(x) the
    same way from ``width`` at the root to ``width_tip`` (None: a constant width, the thesis arms)."""

    length: float  #: joint-to-joint length (m)
    height_root: float  #: section height at the proximal joint (m)
    height_tip: float  #: section height at the distal joint (m)
    width: float  #: section width, the thin dimension across which the link bends (m); at the root if it tapers
    elements: int  #: default number of finite elements
    width_tip: float | None = None  #: section width at the distal joint (m); None (or = width): constant

    def __post_init__(self):
        if self.width_tip is not None and self.width_tip == self.width:
            object.__setattr__(self, "width_tip", None)  # one width: the same link as without width_tip

    @property
    def tapers_in_width(self) -> bool:
        return self.width_tip is not None

    def height(self, x: ArrayLike) -> np.ndarray | float:
        """Section height at distance ``x`` (m) from the proximal joint."""
        return self.height_root + (self.height_tip - self.height_root) * (x / self.length)

    def width_at(self, x: ArrayLike) -> np.ndarray | float:
        """Section width at distance ``x`` (m) from the proximal joint."""
        if self.width_tip is None:
            return self.width + 0.0 * x
        return self.width + (self.width_tip - self.width) * (x / self.length)

    def area(self, x: ArrayLike) -> np.ndarray | float:
        """A(x) = h(x) w(x)."""
        if self.width_tip is None:
            return self.height(x) * self.width
        return self.height(x) * self.width_at(x)

    def second_moment(self, x: ArrayLike) -> np.ndarray | float:
        """I(x) = h(x) w(x)^3 / 12: in-plane bending across the thin width, so I is linear in h (n = 1) and cubic
        in w."""
        if self.width_tip is None:
            return self.height(x) * self.width**3 / 12.0
        return self.height(x) * self.width_at(x) ** 3 / 12.0


@dataclass(frozen=True)
class PointMass:
    mass: float  #: kg
    inertia: float  #: rotary inertia about the out-of-plane axis (kg m^2)


@dataclass(frozen=True)
class System:
    name: str
    description: str
    E: float  #: Young's modulus (Pa)
    rho: float  #: density (kg/m^3)
    poisson: float  #: Poisson's ratio (informational: Euler-Bernoulli links)
    link1: Link  #: member 2 of the thesis, shoulder O to elbow A
    link2: Link  #: member 3 of the thesis, elbow A to tip B
    kmot2: float  #: shoulder joint torsional stiffness to ground (N m/rad)
    kmot3: float  #: elbow joint torsional stiffness between the links (N m/rad)
    elbow: PointMass  #: motor 2 at the elbow A
    tip: PointMass  #: payload / sensor at the tip B
    sensor_distance: float  #: accelerometer distance inboard of the tip (m)
    rayleigh_alpha: float  #: C = alpha M + beta K (1/s)
    rayleigh_beta: float  #: (s)
    newmark_gamma: float  #: Newmark alpha = (1+gamma)^2/4, delta = 1/2 + gamma (§2.9)
    dt: float  #: time step (s)
    source: str = ""  #: file the system was read from

    @property
    def links(self) -> tuple[Link, Link]:
        return (self.link1, self.link2)

    @property
    def element_counts(self) -> tuple[int, int]:
        return (self.link1.elements, self.link2.elements)


# ---------------------------------------------------------------------------------------------- parsing

_SCHEMA: dict[str, dict[str, str]] = {
    # table -> key -> rule; rules: "pos" > 0, "nonneg" >= 0, "int1" integer >= 1, "str", "poisson"
    "material": {"E": "pos", "rho": "pos", "poisson": "poisson"},
    "link1": {"length": "pos", "height_root": "pos", "height_tip": "pos", "width": "pos", "elements": "int1",
              "width_tip": "pos"},
    "link2": {"length": "pos", "height_root": "pos", "height_tip": "pos", "width": "pos", "elements": "int1",
              "width_tip": "pos"},
    "joints": {"kmot2": "pos", "kmot3": "pos"},
    "elbow": {"mass": "nonneg", "inertia": "nonneg"},
    "tip": {"mass": "nonneg", "inertia": "nonneg"},
    "sensor": {"distance": "nonneg"},
    "damping": {"rayleigh_alpha": "nonneg", "rayleigh_beta": "nonneg"},
    "newmark": {"gamma": "nonneg", "dt": "pos"},
}
_TOP = {"name": "str", "description": "str"}
#: keys a table may leave out, and their value then (``width_tip``: the link's width is constant)
_OPTIONAL = {"link1": {"width_tip": None}, "link2": {"width_tip": None}}

#: physical ranges (beyond the sign rules) of the values whose absurd settings give numbers without meaning:
#: moduli and densities far outside any structural material end in singular matrices, a Newmark gamma above
#: 0.5 or Rayleigh coefficients beyond these damp every mode to nothing, a time step above 0.1 s resolves no
#: vibration of an arm (docs/limits-and-errors.md)
PHYSICAL_RANGES: dict[str, tuple[float, float]] = {
    "material.E": (1e6, 1e13),  # Pa: soft polymers to beyond diamond
    "material.rho": (10.0, 1e5),  # kg/m^3: foams to beyond osmium
    "damping.rayleigh_alpha": (0.0, 100.0),  # 1/s
    "damping.rayleigh_beta": (0.0, 0.1),  # s
    "newmark.gamma": (0.0, 0.5),
    "newmark.dt": (1e-7, 0.1),  # s
}


def _fail(where: str, message: str):
    raise TaperarmError(f"{where}: {message}")


def _value(where: str, key: str, value, rule: str, label: str | None = None):
    """``value`` of the file key ``key`` checked by its rule and physical range; messages name ``label``
    (default: the key)."""
    name = key if label is None else label
    if rule == "str":
        if not isinstance(value, str):
            _fail(where, f"{name} must be a string, got {value!r}")
        return value
    if rule == "int1":
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            _fail(where, f"{name} must be an integer >= 1, got {value!r}")
        return int(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        _fail(where, f"{name} must be a finite number, got {value!r}")
    value = float(value)
    if rule == "pos" and not value > 0:
        _fail(where, f"{name} must be > 0, got {value!r}")
    if rule == "nonneg" and not value >= 0:
        _fail(where, f"{name} must be >= 0, got {value!r}")
    if rule == "poisson" and not 0 <= value < 0.5:
        _fail(where, f"{name} must be in [0, 0.5), got {value!r}")
    lo, hi = PHYSICAL_RANGES.get(key, (-math.inf, math.inf))
    if not lo <= value <= hi:
        _fail(where, f"{name} must be in [{lo:g}, {hi:g}] (its physical range), got {value!r}")
    return value


def check_parameter(where: str, table: str, key: str, value, label: str | None = None):
    """``value`` for the system-file key ``table.key`` validated exactly as the file loader validates it
    (type, sign, integer, physical range); the message names ``label`` (e.g. ``axes.link1.elements``)."""
    return _value(where, f"{table}.{key}", value, _SCHEMA[table][key], label)


def system_from_dict(data: dict, where: str = "system") -> System:
    """Validate a parsed system file and build a :class:`System`.

    Two layouts load: the two-link tables of the shipped files (``[link1]``, ``[link2]``, ``[joints]``,
    ``[elbow]``, see ``data/systems/sy1.toml``) and the per-link list ``[[links]]`` (:func:`_links_layout`),
    which names each link's joint spring and motor with the link.  Both give the same :class:`System`."""
    if not isinstance(data, dict):
        _fail(where, f"expected a table, got {type(data).__name__}")
    if "links" in data:
        v, labels = _links_layout(data, where)
    else:
        v, labels = _tables_layout(data, where), _TABLE_LABELS
    top = {k: _value(where, k, data.get(k, ""), r) for k, r in _TOP.items()}
    link1, link2 = (Link(**v[t]) for t in ("link1", "link2"))
    for link, n in (("link1", link1.elements), ("link2", link2.elements)):
        check_cap("ELEMENTS", n, f"{where}: {labels[link]}.elements")
    if not v["sensor"]["distance"] < link2.length:
        _fail(where, f"sensor.distance must be < {labels['link2']}.length = {link2.length!r}, "
                     f"got {v['sensor']['distance']!r}")
    return System(
        name=top["name"] or Path(where).stem,
        description=top["description"],
        E=v["material"]["E"],
        rho=v["material"]["rho"],
        poisson=v["material"]["poisson"],
        link1=link1,
        link2=link2,
        kmot2=v["joints"]["kmot2"],
        kmot3=v["joints"]["kmot3"],
        elbow=PointMass(**v["elbow"]),
        tip=PointMass(**v["tip"]),
        sensor_distance=v["sensor"]["distance"],
        rayleigh_alpha=v["damping"]["rayleigh_alpha"],
        rayleigh_beta=v["damping"]["rayleigh_beta"],
        newmark_gamma=v["newmark"]["gamma"],
        dt=v["newmark"]["dt"],
        source=where,
    )


_TABLE_LABELS = {"link1": "link1", "link2": "link2"}


def _table(where: str, data: dict, table: str, keys: dict[str, str], label: str | None = None,
           optional: dict | None = None) -> dict:
    """The validated keys of ``data[table]`` (each by its :data:`_SCHEMA` rule; messages name ``label``)."""
    label = label or table
    if table not in data:
        _fail(where, f"missing table [{label}]")
    section = data[table]
    if not isinstance(section, dict):
        _fail(where, f"{label} must be a table, got {section!r}")
    extra = sorted(set(section) - set(keys))
    if extra:
        _fail(where, f"unknown key {label}.{extra[0]} (allowed: {', '.join(keys)})")
    out = {}
    for key, rule in keys.items():
        if key not in section:
            if optional is not None and key in optional:
                out[key] = optional[key]
                continue
            _fail(where, f"missing key {label}.{key}")
        out[key] = _value(where, f"{table}.{key}", section[key], rule, f"{label}.{key}")
    return out


def _tables_layout(data: dict, where: str) -> dict[str, dict]:
    """The two-link tables layout, validated: {table: {key: value}} as :data:`_SCHEMA`."""
    unknown = sorted(set(data) - set(_SCHEMA) - set(_TOP))
    if unknown:
        _fail(where, f"unknown key {unknown[0]!r} (allowed: {', '.join(sorted([*_TOP, *_SCHEMA]))})")
    return {table: _table(where, data, table, keys, optional=_OPTIONAL.get(table)) for table, keys in _SCHEMA.items()}


#: the keys of one entry of ``[[links]]``: the section (``width``, or ``width_root`` and ``width_tip``), the
#: element count, the spring of the joint at the link's root and the motor of that joint (carried at the end of
#: the previous link, so only from the second link on)
_LINK_KEYS = {"length": "pos", "height_root": "pos", "height_tip": "pos", "width": "pos", "width_root": "pos",
              "width_tip": "pos", "elements": "int1", "joint_stiffness": "pos", "motor_mass": "nonneg",
              "motor_inertia": "nonneg"}
_LINKS_TOP = {"material", "links", "tip", "sensor", "damping", "newmark"}
#: a link's key -> the rule's home in :data:`_SCHEMA` (for the physical ranges)
_LINK_RULE_HOME = {"joint_stiffness": "joints.kmot2", "motor_mass": "elbow.mass", "motor_inertia": "elbow.inertia"}


def _links_layout(data: dict, where: str) -> tuple[dict[str, dict], dict[str, str]]:
    """The per-link layout, validated and mapped onto the two-link tables::

        [[links]]   length, height_root, height_tip, width (or width_root and width_tip), elements,
                    joint_stiffness (the joint at this link's root; link 1: to the ground),
                    motor_mass, motor_inertia (link 2 on: the motor of its joint, on the previous link's end)
        [tip] mass, inertia      [sensor] distance      [material] E, rho (poisson optional)
        [damping] rayleigh_alpha, rayleigh_beta         [newmark] gamma, dt

    Link 1's joint_stiffness is kmot2, link 2's is kmot3, link 2's motor is the elbow mass and inertia
    (thesis Fig. 2.3).  Messages name the keys as written: ``links[2].height_tip must be > 0, got -0.04``."""
    unknown = sorted(set(data) - _LINKS_TOP - set(_TOP))
    if unknown:
        _fail(where, f"unknown key {unknown[0]!r} (allowed: {', '.join(sorted([*_TOP, *_LINKS_TOP]))})")
    links = data["links"]
    if not isinstance(links, list) or not all(isinstance(x, dict) for x in links):
        _fail(where, f"links must be a list of tables ([[links]]), got {links!r}")
    if len(links) != 2:
        _fail(where, f"taperarm models two-link arms: the file has {len(links)} [[links]] entries")
    v: dict[str, dict] = {}
    labels = {}
    joints, motors = [], []
    for i, raw in enumerate(links, start=1):
        label = f"links[{i}]"
        labels[f"link{i}"] = label
        extra = sorted(set(raw) - set(_LINK_KEYS))
        if extra:
            _fail(where, f"unknown key {label}.{extra[0]} (allowed: {', '.join(_LINK_KEYS)})")
        val = {k: _value(where, _LINK_RULE_HOME.get(k, f"link{i}.{k}"), x, _LINK_KEYS[k], f"{label}.{k}")
               for k, x in raw.items()}
        for key in ("length", "height_root", "height_tip", "elements", "joint_stiffness"):
            if key not in val:
                _fail(where, f"missing key {label}.{key}")
        val["width"], val["width_tip"] = _link_width(where, label, val)
        if i == 1 and ({"motor_mass", "motor_inertia"} & set(val)):
            _fail(where, f"{label}.motor_mass/motor_inertia: the first joint's motor sits on the ground; "
                         "give a link's motor with the link it drives from the second link on")
        joints.append(val.pop("joint_stiffness"))
        motors.append((val.pop("motor_mass", 0.0), val.pop("motor_inertia", 0.0)))
        v[f"link{i}"] = {k: val[k] for k in ("length", "height_root", "height_tip", "width", "elements", "width_tip")}
    v["joints"] = {"kmot2": joints[0], "kmot3": joints[1]}
    v["elbow"] = {"mass": motors[1][0], "inertia": motors[1][1]}
    v["material"] = _table(where, data, "material", _SCHEMA["material"], optional={"poisson": POISSON_DEFAULT})
    for table in ("tip", "sensor", "damping", "newmark"):
        v[table] = _table(where, data, table, _SCHEMA[table])
    return v, labels


#: Poisson's ratio when a per-link file leaves it out: informational only (the links are Euler-Bernoulli beams)
POISSON_DEFAULT = 0.33


def _link_width(where: str, label: str, val: dict) -> tuple[float, float | None]:
    """The link's (root width, tip width): ``width`` alone is a constant width (tip None), ``width_root`` and
    ``width_tip`` a linear taper (equal: a constant width)."""
    given = [k for k in ("width", "width_root", "width_tip") if k in val]
    if given == ["width"]:
        return val["width"], None
    if given == ["width_root", "width_tip"]:
        if val["width_root"] == val["width_tip"]:
            return val["width_root"], None
        return val["width_root"], val["width_tip"]
    _fail(where, f"{label}: give width, or width_root and width_tip (got {', '.join(given) or 'neither'})")


def packaged_systems() -> list[str]:
    """Names of the systems shipped with taperarm."""
    return system_file_names()


def is_system_path(text: str) -> bool:
    """True if ``text`` names a system file (it has a ``/`` or ends in ``.toml``), False for a packaged name."""
    text = str(text)
    return "/" in text or text.endswith(".toml") or (os.sep != "/" and os.sep in text)


def load_system(name_or_path: str | Path) -> System:
    """Read and validate a system: a packaged name (``sy1``, ``sy2``, ``sy3``) or a path to a TOML file.

    A bare name (no ``/``, not ending in ``.toml``) always means the packaged system, whatever the current
    directory holds (a file named ``sy1`` there cannot change the results); a path (``./sy1.toml``) means a file."""
    text_name = str(name_or_path)
    path = Path(text_name)
    if is_system_path(text_name):
        if not path.is_file():
            raise TaperarmError(f"system file not found: {text_name}")
        where = str(path)
        try:
            raw = path.read_bytes()
        except OSError as exc:
            raise TaperarmError(f"cannot read system file {text_name!r}: {exc.strerror or exc}") from None
    else:
        if text_name not in packaged_systems():
            raise TaperarmError(
                f"unknown system {text_name!r} (packaged: {', '.join(packaged_systems())}; or pass a .toml path)"
            )
        where = f"{text_name}.toml"
        raw = data_file(f"systems/{where}").read_bytes()
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise TaperarmError(f"{where}: invalid TOML: {str(exc).splitlines()[0]}") from None
    return system_from_dict(data, where)


def with_frequencies_scaled(system: System, factor: float) -> System:
    """The system with every natural frequency x ``factor``: Young's modulus and both joint stiffnesses x
    factor², masses and geometry unchanged (a model whose frequencies are off by a known ratio, for checking
    how robust a motion profile is)."""
    if not (math.isfinite(factor) and factor > 0):
        raise TaperarmError(f"frequency scale factor must be > 0, got {factor!r}")
    f2 = factor * factor
    return replace(system, name=f"{system.name}@f x{factor:g}", E=system.E * f2, kmot2=system.kmot2 * f2,
                   kmot3=system.kmot3 * f2)
