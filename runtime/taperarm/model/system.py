"""Arm systems: the physical data of a planar serial arm of N >= 1 flexible links, read from a TOML file.

A system file holds the material and, for every link from the base outward, its joint-to-joint length with
its section height at the root and at the tip (linear in between: the links are linearly tapered, thesis
§3.1, Fig. 3.1), the section width (the thin dimension, bending is in the motion plane across it; constant, or
linear from ``width`` to ``width_tip``), its element count, the torsional stiffness of the joint at its root
(link 1: to the ground) and, from the second link on, the mass and rotary inertia of that joint's motor
(carried at the end of the previous link); then the payload at the last link's tip, the sensor distance from
the tip, Rayleigh damping and the Newmark parameters (thesis §2.9).  Every value is SI; angles never appear in
a system file.

The thesis's two-link arm (Fig. 2.3) keeps its names as aliases: ``link1``, ``link2`` (members 2 and 3),
``kmot2`` (link 1's joint stiffness), ``kmot3`` (link 2's), ``elbow`` (link 2's motor, m2 and ig2).  They
exist for two-link arms only: on any other arm they raise a one-line error, so code written for two links
cannot silently read the wrong joint.

Packaged systems (``runtime/taperarm/data/systems/*.toml``): ``sy1`` (tapered, Table 4.1 with the appendix
A1/A2 values), ``sy2`` (equivalent uniform, Table 4.2), ``sy3`` (Table 4.3, nominal lengths, no payload),
``arm3`` (a three-link example).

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
from taperarm.core.errors import TaperarmError, counted
from taperarm.core.limits import check_cap, check_integer, finite_number

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import ArrayLike


#: the keys of a link's section and mesh (the rest of :class:`Link` is its joint)
GEOMETRY_KEYS = ("length", "height_root", "height_tip", "width", "elements", "width_tip")


@dataclass(frozen=True)
class PointMass:
    mass: float  #: kg
    inertia: float  #: rotary inertia about the out-of-plane axis (kg m^2)


@dataclass(frozen=True)
class Link:
    """One flexible link with the joint at its root: height h(x) = height_root + (height_tip - height_root) x /
    length, and width w(x) the same way from ``width`` at the root to ``width_tip`` (None: a constant width, the
    thesis arms); the joint's torsional spring, and the joint's motor, a point mass and rotary inertia on the
    previous link's end (zero on the first link, whose motor sits on the ground)."""

    length: float  #: joint-to-joint length (m)
    height_root: float  #: section height at the proximal joint (m)
    height_tip: float  #: section height at the distal joint (m)
    width: float  #: section width, the thin dimension across which the link bends (m); at the root if it tapers
    elements: int  #: default number of finite elements
    width_tip: float | None = None  #: section width at the distal joint (m); None (or = width): constant
    joint_stiffness: float = 0.0  #: torsional spring of the joint at the root (N m/rad; link 1: to ground)
    motor_mass: float = 0.0  #: kg, the joint's motor on the previous link's end translations
    motor_inertia: float = 0.0  #: kg m^2, on the previous link's end rotation

    @property
    def motor(self) -> PointMass:
        return PointMass(self.motor_mass, self.motor_inertia)

    @property
    def geometry(self) -> dict:
        """The section and mesh keys (a ``[linkN]`` table of the two-link file form)."""
        return {k: getattr(self, k) for k in GEOMETRY_KEYS if getattr(self, k) is not None}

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


@dataclass(frozen=True, init=False)
class System:
    """An arm of ``len(links)`` links (link 1 at the shoulder, each with the joint at its root).

    The thesis's two-link names may be given to the constructor and so to :func:`dataclasses.replace`
    (``replace(system, kmot2=..., elbow=PointMass(...))``) on a two-link arm: ``link1``/``link2`` replace a
    link's section and mesh (its joint is kept), ``kmot2``/``kmot3`` the joint stiffnesses, ``elbow`` link 2's
    motor."""

    name: str
    description: str
    E: float  #: Young's modulus (Pa)
    rho: float  #: density (kg/m^3)
    poisson: float  #: Poisson's ratio (informational: Euler-Bernoulli links)
    links: tuple[Link, ...]  #: from the shoulder outward
    tip: PointMass  #: payload / sensor at the last link's tip
    sensor_distance: float  #: accelerometer distance inboard of the tip (m)
    rayleigh_alpha: float  #: C = alpha M + beta K (1/s)
    rayleigh_beta: float  #: (s)
    newmark_gamma: float  #: Newmark alpha = (1+gamma)^2/4, delta = 1/2 + gamma (§2.9)
    dt: float  #: time step (s)
    source: str = ""  #: file the system was read from

    def __init__(self, name: str, description: str, E: float, rho: float, poisson: float,
                 links: tuple[Link, ...] = (), tip: PointMass = PointMass(0.0, 0.0), sensor_distance: float = 0.0,
                 rayleigh_alpha: float = 0.0, rayleigh_beta: float = 0.0, newmark_gamma: float = 0.0,
                 dt: float = 0.0, source: str = "", *, link1: Link | None = None, link2: Link | None = None,
                 kmot2: float | None = None, kmot3: float | None = None, elbow: PointMass | None = None):
        links = list(links)
        given = {k: v for k, v in (("link1", link1), ("link2", link2), ("kmot2", kmot2), ("kmot3", kmot3),
                                   ("elbow", elbow)) if v is not None}
        if given:
            if not links and link1 is not None and link2 is not None:
                links = [link1, link2]
            if len(links) != 2:
                raise TaperarmError(f"{name}: {', '.join(given)} name the links and joints of a two-link arm; "
                                    f"this arm has {counted(len(links), 'link')}")
            for i, key in enumerate(("link1", "link2")):
                if key in given:
                    joint = {k: getattr(links[i], k) for k in _JOINT_KEYS}
                    links[i] = replace(given[key], **joint)
            if kmot2 is not None:
                links[0] = replace(links[0], joint_stiffness=kmot2)
            if kmot3 is not None:
                links[1] = replace(links[1], joint_stiffness=kmot3)
            if elbow is not None:
                links[1] = replace(links[1], motor_mass=elbow.mass, motor_inertia=elbow.inertia)
        if not links or not all(isinstance(link, Link) for link in links):
            raise TaperarmError(f"{name}: an arm needs one or more links, got {links!r}")
        values = dict(name=name, description=description, E=E, rho=rho, poisson=poisson, links=tuple(links),
                      tip=tip, sensor_distance=sensor_distance, rayleigh_alpha=rayleigh_alpha,
                      rayleigh_beta=rayleigh_beta, newmark_gamma=newmark_gamma, dt=dt, source=source)
        for key, value in values.items():
            object.__setattr__(self, key, value)

    @property
    def n_links(self) -> int:
        return len(self.links)

    @property
    def element_counts(self) -> tuple[int, ...]:
        return tuple(link.elements for link in self.links)

    @property
    def joint_stiffnesses(self) -> tuple[float, ...]:
        """The torsional spring of each joint, the shoulder's first (N m/rad)."""
        return tuple(link.joint_stiffness for link in self.links)

    def require_two_links(self, what: str) -> None:
        """A one-line error unless the arm has two links: ``what`` is built for the thesis's two-link arm only."""
        if self.n_links != 2:
            raise TaperarmError(f"{self.name}: {what} is built for two-link arms only; this arm has "
                                f"{self.n_links} link{'s' if self.n_links != 1 else ''}")

    # the thesis's two-link names (Fig. 2.3, appendix A1/A2)
    @property
    def link1(self) -> Link:
        """Member 2 of the thesis, shoulder O to elbow A."""
        self.require_two_links("link1")
        return self.links[0]

    @property
    def link2(self) -> Link:
        """Member 3 of the thesis, elbow A to tip B."""
        self.require_two_links("link2")
        return self.links[1]

    @property
    def kmot2(self) -> float:
        """Shoulder joint torsional stiffness to ground (N m/rad)."""
        self.require_two_links("kmot2")
        return self.links[0].joint_stiffness

    @property
    def kmot3(self) -> float:
        """Elbow joint torsional stiffness between the links (N m/rad)."""
        self.require_two_links("kmot3")
        return self.links[1].joint_stiffness

    @property
    def elbow(self) -> PointMass:
        """Motor 2 at the elbow A (m2, ig2)."""
        self.require_two_links("elbow")
        return self.links[1].motor


_JOINT_KEYS = ("joint_stiffness", "motor_mass", "motor_inertia")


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
    # m: a micrometre to a kilometre; beyond, the section's h w^3 / 12 leaves the range of floating point
    **{f"link{i}.{key}": (1e-6, 1e3) for i in (1, 2)
       for key in ("length", "height_root", "height_tip", "width", "width_root", "width_tip")},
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
        try:
            return check_integer(name, value)
        except TaperarmError as exc:
            _fail(where, str(exc))
    number = finite_number(value)
    if number is None:
        _fail(where, f"{name} must be a finite number, got {value!r}")
    value = number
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


def check_link_parameter(where: str, key: str, value, label: str):
    """``value`` for the key ``key`` of a ``[[links]]`` entry validated exactly as the file loader validates it;
    the message names ``label`` (e.g. ``axes.links[2].height_tip``)."""
    return _value(where, _LINK_RULE_HOME.get(key, f"link1.{key}"), value, _LINK_KEYS[key], label)


def system_from_dict(data: dict, where: str = "system") -> System:
    """Validate a parsed system file and build a :class:`System`.

    Two layouts load: the per-link list ``[[links]]`` of any number of links (:func:`_links_layout`), which
    names each link's joint spring and motor with the link, and the two-link tables of the thesis files
    (``[link1]``, ``[link2]``, ``[joints]``, ``[elbow]``, see ``data/systems/sy1.toml``).  A two-link arm gives
    the same :class:`System` in both."""
    if not isinstance(data, dict):
        _fail(where, f"expected a table, got {type(data).__name__}")
    if "links" in data:
        v, links, labels = _links_layout(data, where)
    else:
        v, links, labels = _tables_layout(data, where)
    top = {k: _value(where, k, data.get(k, ""), r) for k, r in _TOP.items()}
    if any(not c.isprintable() for c in top["name"]):  # a name is printed on one line, in every report
        _fail(where, f"name must be printable on one line, got {top['name']!r}")
    links = [Link(**link) for link in links]
    for link, label in zip(links, labels):
        check_cap("ELEMENTS", link.elements, f"{where}: {label}.elements")
    last = links[-1]
    if not v["sensor"]["distance"] < last.length:
        _fail(where, f"sensor.distance must be < {labels[-1]}.length = {last.length!r}, "
                     f"got {v['sensor']['distance']!r}")
    return System(
        name=top["name"] or Path(where).stem,
        description=top["description"],
        E=v["material"]["E"],
        rho=v["material"]["rho"],
        poisson=v["material"]["poisson"],
        links=tuple(links),
        tip=PointMass(**v["tip"]),
        sensor_distance=v["sensor"]["distance"],
        rayleigh_alpha=v["damping"]["rayleigh_alpha"],
        rayleigh_beta=v["damping"]["rayleigh_beta"],
        newmark_gamma=v["newmark"]["gamma"],
        dt=v["newmark"]["dt"],
        source=where,
    )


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


def _tables_layout(data: dict, where: str) -> tuple[dict[str, dict], list[dict], list[str]]:
    """The two-link tables layout, validated: ({table: {key: value}} as :data:`_SCHEMA`, the two links' keyword
    arguments of :class:`Link`, their labels): link 1's joint is kmot2, link 2's kmot3 with the elbow motor."""
    unknown = sorted(set(data) - set(_SCHEMA) - set(_TOP))
    if unknown:
        _fail(where, f"unknown key {unknown[0]!r} (allowed: {', '.join(sorted([*_TOP, *_SCHEMA]))})")
    v = {table: _table(where, data, table, keys, optional=_OPTIONAL.get(table)) for table, keys in _SCHEMA.items()}
    links = [dict(v["link1"], joint_stiffness=v["joints"]["kmot2"]),
             dict(v["link2"], joint_stiffness=v["joints"]["kmot3"], motor_mass=v["elbow"]["mass"],
                  motor_inertia=v["elbow"]["inertia"])]
    return v, links, ["link1", "link2"]


#: the keys of one entry of ``[[links]]``: the section (``width``, or ``width_root`` and ``width_tip``), the
#: element count, the spring of the joint at the link's root and the motor of that joint (carried at the end of
#: the previous link, so only from the second link on)
_LINK_KEYS = {"length": "pos", "height_root": "pos", "height_tip": "pos", "width": "pos", "width_root": "pos",
              "width_tip": "pos", "elements": "int1", "joint_stiffness": "pos", "motor_mass": "nonneg",
              "motor_inertia": "nonneg"}
_LINKS_TOP = {"material", "links", "tip", "sensor", "damping", "newmark"}
#: a link's key -> the rule's home in :data:`_SCHEMA` (for the physical ranges)
_LINK_RULE_HOME = {"joint_stiffness": "joints.kmot2", "motor_mass": "elbow.mass", "motor_inertia": "elbow.inertia"}


def _links_layout(data: dict, where: str) -> tuple[dict[str, dict], list[dict], list[str]]:
    """The per-link layout, validated: ({table: {key: value}} of the other tables, each link's keyword
    arguments of :class:`Link`, their labels)::

        [[links]]   length, height_root, height_tip, width (or width_root and width_tip), elements,
                    joint_stiffness (the joint at this link's root; link 1: to the ground),
                    motor_mass, motor_inertia (link 2 on: the motor of its joint, on the previous link's end)
        [tip] mass, inertia      [sensor] distance      [material] E, rho (poisson optional)
        [damping] rayleigh_alpha, rayleigh_beta         [newmark] gamma, dt

    For two links, link 1's joint_stiffness is kmot2, link 2's is kmot3, link 2's motor is the elbow mass and
    inertia (thesis Fig. 2.3).  Messages name the keys as written: ``links[2].height_tip must be > 0, got
    -0.04``."""
    unknown = sorted(set(data) - _LINKS_TOP - set(_TOP))
    if unknown:
        _fail(where, f"unknown key {unknown[0]!r} (allowed: {', '.join(sorted([*_TOP, *_LINKS_TOP]))})")
    entries = data["links"]
    if not isinstance(entries, list) or not entries or not all(isinstance(x, dict) for x in entries):
        _fail(where, f"links must be a list of one or more tables ([[links]]), got {entries!r}")
    check_cap("LINKS", len(entries), f"{where}: the number of [[links]] entries")
    links, labels = [], []
    for i, raw in enumerate(entries, start=1):
        label = f"links[{i}]"
        labels.append(label)
        extra = sorted(set(raw) - set(_LINK_KEYS))
        if extra:
            _fail(where, f"unknown key {label}.{extra[0]} (allowed: {', '.join(_LINK_KEYS)})")
        val = {k: _value(where, _LINK_RULE_HOME.get(k, f"link1.{k}"), x, _LINK_KEYS[k], f"{label}.{k}")
               for k, x in raw.items()}
        for key in ("length", "height_root", "height_tip", "elements", "joint_stiffness"):
            if key not in val:
                _fail(where, f"missing key {label}.{key}")
        val["width"], val["width_tip"] = _link_width(where, label, val)
        val.pop("width_root", None)
        if i == 1 and ({"motor_mass", "motor_inertia"} & set(val)):
            _fail(where, f"{label}.motor_mass/motor_inertia: the first joint's motor sits on the ground; "
                         "give a link's motor with the link it drives from the second link on")
        links.append(val)
    v = {"material": _table(where, data, "material", _SCHEMA["material"], optional={"poisson": POISSON_DEFAULT})}
    for table in ("tip", "sensor", "damping", "newmark"):
        v[table] = _table(where, data, table, _SCHEMA[table])
    return v, links, labels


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


def packaged_system_file(name: str) -> Path:
    """The file of the packaged system ``name`` (it may not exist: an unknown name is refused where it is loaded)."""
    return Path(str(data_file(f"systems/{name}.toml")))


def is_system_path(text: str) -> bool:
    """True if ``text`` names a system file (it has a ``/`` or ends in ``.toml``), False for a packaged name."""
    text = str(text)
    return "/" in text or text.endswith(".toml") or (os.sep != "/" and os.sep in text)


def load_system(name_or_path: str | Path) -> System:
    """Read and validate a system: a packaged name (``sy1``, ``sy2``, ``sy3``, ``arm3``) or a path to a TOML file.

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
        raw = packaged_system_file(text_name).read_bytes()
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise TaperarmError(f"{where}: invalid TOML: {str(exc).splitlines()[0]}") from None
    return system_from_dict(data, where)


def with_frequencies_scaled(system: System, factor: float) -> System:
    """The system with every natural frequency x ``factor``: Young's modulus and every joint stiffness x
    factor², masses and geometry unchanged (a model whose frequencies are off by a known ratio, for checking
    how robust a motion profile is)."""
    try:
        factor = float(factor)
    except (TypeError, ValueError):
        raise TaperarmError(f"frequency scale factor must be a number > 0, got {factor!r}") from None
    if not (math.isfinite(factor) and factor > 0):
        raise TaperarmError(f"frequency scale factor must be > 0, got {factor!r}")
    f2 = factor * factor
    where = f"{system.name} with its frequencies x {factor:g}"
    check_parameter(where, "material", "E", system.E * f2)  # the system file's ranges hold for the scaled one too
    for i, link in enumerate(system.links, start=1):
        check_link_parameter(where, "joint_stiffness", link.joint_stiffness * f2, f"links[{i}].joint_stiffness")
    links = tuple(replace(link, joint_stiffness=link.joint_stiffness * f2) for link in system.links)
    return replace(system, name=f"{system.name}@f x{factor:g}", E=system.E * f2, links=links)
