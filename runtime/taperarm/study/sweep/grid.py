"""Sweep grids: a TOML file naming a system, a model and the axes of a Cartesian grid.

::

    system = "sy1"              # packaged name, or a path (relative to the grid file)
    model = "exact"             # stepped | exact
    thesis = false
    scheme = "converged"        # time scheme of the rms rows: converged (default) | newmark (the thesis's)
    # stiffening = false        # rms rows without the geometric stiffening (default true; always false with thesis)
    # engine = "reduced"        # rms rows on the Ritz-reduced arm (default "full"; not with thesis)
    # damping = "strain-rate"   # rms rows with the strain-rate damping (default "rayleigh", the thesis's C u')

    # backend = "reference"   # rms rows on the dense reference (default "fast", the compiled step loop)
    outputs = ["f1", "rms"]     # f1: first natural frequency at the target pose; rms: simulate the move
    tres = 5.0                  # s, residual window
    # elements = [20, 40]       # one count per link

    [axes]
    case = ["FF", "FR"]         # thesis moves (cases.toml) ... or explicit poses in degrees:
    # start = [[0.0, 0.0]]      # (theta2, theta3), theta3 relative to link 1; [q1, ..., qN] for N links
    # target = [[90.0, 0.0], [90.0, 170.0]]
    k = [1, 2, 3, 4]            # tdec = k T1h (Table 2.2)
    tm = [2.0, 3.0]             # s
    taper2 = [0.4, 0.5, 0.6]    # design: link 2 tip/root height ratio (root kept)
    # taper1 (taperI: link I's), thickness (every link's width, m), or any system parameter by its
    # taperarm.model.system_edit name: "links[2].height_tip", "tip.mass", E; m3, kmot2, "link2.height_root" on
    # two-link arms (a name with a dot or brackets is quoted in TOML; an unquoted tip.mass = [...] is read too)

Angles in degrees here (SI inside).  The names, poses and element counts are checked against the grid's system
when the grid is read (one line naming the axis).  Each row of the product is one task; its index in the product
(axes in the order of the file, the last varying fastest) is the ``row`` column of the results.

The transient (rms) rows of an arm of N != 2 links take what the transient analysis of N links takes: the
compiled step loop (the default), the dense reference or the reduced engine; the newmark scheme is refused in one
line before the first row, as ``simulate`` refuses it.
"""
from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

from taperarm.core.errors import TaperarmError
from taperarm.core.files import load_toml_file
from taperarm.core.limits import (check_angles, check_cap, check_positive, check_transient_size, file_path,
                                  finite_number, is_real_number)
from taperarm.model.arm import MODELS, parse_element_counts
from taperarm.model.dofs import DofLayout
from taperarm.model.joint_names import joint_numbers, pose_names
from taperarm.model.system import check_parameter, is_system_path, load_system
from taperarm.model.system_edit import parse_parameter, resolve
from taperarm.model.poses import CASE_NAMES
from taperarm.transient.reduced_engine import ENGINES
from taperarm.transient.simulation import BACKENDS, SCHEMES, check_n_link_options, check_scheme
from taperarm.transient.strain_rate import check_damping


OUTPUTS = ("f1", "rms")
POSE_AXES = ("case", "start", "target")
MOTION_AXES = ("k", "tm")
#: derived design parameters (besides the names of taperarm.model.system_edit); ``taperI`` for any link I
DESIGN_DERIVED = {
    "taper1": "link 1 tip/root section height ratio (root height kept)",
    "taper2": "link 2 tip/root section height ratio (root height kept)",
    "thickness": "section width of every link (m)",
}
#: ``taperI``: link I's tip/root section height ratio, on an arm of any number of links
TAPER_AXIS = re.compile(r"^taper(?P<i>[1-9][0-9]*)$")
_TOP = {"system", "model", "thesis", "scheme", "stiffening", "engine", "backend", "damping", "outputs", "tres",
        "elements", "axes"}


@dataclass(frozen=True)
class Grid:
    system: str  #: packaged name or absolute path
    model: str
    thesis: bool
    outputs: tuple[str, ...]
    tres: float
    elements: tuple[int, ...] | None
    axes: dict  #: name -> list of values (as in the file; poses as [q1, ..., qN] lists)
    source: str = ""
    scheme: str = "converged"  #: the time scheme of the rms rows (always newmark with ``thesis``)
    #: the rms rows with the geometric stiffening (the default; always False with ``thesis``)
    stiffening: bool = True
    engine: str = "full"  #: the engine of the rms rows: "full" or "reduced" (:mod:`taperarm.transient.reduced_engine`)
    backend: str = "fast"  #: the backend of the rms rows (:data:`taperarm.transient.simulation.BACKENDS`)
    n_links: int = 2  #: of the grid's system
    #: the damping of the rms rows (:data:`taperarm.transient.strain_rate.DAMPINGS`)
    damping: str = "rayleigh"

    @property
    def design_names(self) -> list[str]:
        return [n for n in self.axes if n not in POSE_AXES + MOTION_AXES]

    def settings(self) -> dict:
        return {"system": self.system, "model": self.model, "thesis": self.thesis, "scheme": self.scheme,
                "stiffening": self.stiffening, "outputs": list(self.outputs), "tres": self.tres,
                "elements": list(self.elements) if self.elements else None,
                **({"engine": self.engine} if self.engine != "full" else {}),
                **({"backend": self.backend} if self.backend != "fast" else {}),
                **({"damping": self.damping} if self.damping != "rayleigh" else {})}

    def checked(self) -> "Grid":
        """This grid validated exactly as a grid file is (:func:`grid_from_dict` on its settings and axes): a
        Grid built in Python with a value the file would refuse is refused in the same line before any row."""
        data = {k: v for k, v in self.settings().items() if v is not None}
        if not isinstance(self.axes, dict):
            raise TaperarmError(f"{self.source or 'grid'}: axes must be a dict {{name: [values]}}, got {self.axes!r}")
        return grid_from_dict({**data, "axes": self.axes}, self.source or "grid")

    def digest(self) -> str:
        """sha256 of the grid's content: a results file belongs to exactly one grid."""
        text = json.dumps({"settings": self.settings(), "axes": self.axes}, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()

    def base_system(self):
        """The system the grid names, loaded and validated (its content is part of :meth:`digest`)."""

        return load_system(self.system)

    def check_size(self, system) -> None:
        """Refuse, before the first row, a grid whose largest model or transient run exceeds the caps of
        :mod:`taperarm.core.limits` (most elements over the axes, whatever the outputs; largest tm, smallest dt)."""

        ne = list(self.elements or system.element_counts)
        dt = [system.dt]
        for name, values in self.axes.items():
            if name in POSE_AXES + MOTION_AXES or TAPER_AXIS.match(name) or name == "thickness":
                continue
            p = resolve(system, name)
            if p.table == "links" and p.key == "elements":
                ne[p.link - 1] = max([ne[p.link - 1], *values])
            elif p.path == "newmark.dt":
                dt += values
        for i, n in enumerate(ne, start=1):
            check_cap("ELEMENTS", n, f"{self.source}: elements on link {i}")
        if "rms" not in self.outputs:
            return
        check_transient_size(max(self.axes["tm"]), self.tres, min(dt), DofLayout(*(int(n) for n in ne)).n_dofs)

    def __len__(self) -> int:
        return math.prod(len(v) for v in self.axes.values())

    def rows(self):
        """Dicts {"row": i, axis: value, ...} in product order."""
        names = list(self.axes)
        for i, combo in enumerate(itertools.product(*(self.axes[n] for n in names))):
            yield {"row": i, **dict(zip(names, combo))}

    def columns(self) -> list[str]:
        cols = ["row"]
        if "case" in self.axes:
            cols.append("case")
        cols += pose_columns("start", self.n_links) + pose_columns("target", self.n_links)
        if "rms" in self.outputs:
            cols += ["k", "tm"]
        cols += self.design_names
        cols += ["f1_target_hz", "mass_kg"]
        if "rms" in self.outputs:
            cols += ["rms_residual", "time_error_estimate", *speed_columns(self.n_links)]
            if self.engine == "reduced":
                cols.append("reduction_error_estimate")
        return cols + ["status"]


def design_meaning(name: str) -> str:
    """What a design axis varies, for the views' titles."""
    taper = TAPER_AXIS.match(name)
    if taper:
        return f"link {taper['i']} tip/root section height ratio (root height kept)"
    return DESIGN_DERIVED.get(name, "system parameter")


def pose_columns(which: str, n_links: int) -> list[str]:
    """The columns of the ``which`` ("start" or "target") pose: ``start_theta2_deg``, ``start_theta3_deg`` for
    two links (the thesis's names), ``start_q1_deg`` ... ``start_qN_deg`` for N."""
    return [f"{which}_{name}_deg" for name in pose_names(n_links)]


def speed_columns(n_links: int) -> list[str]:
    """The peak joint speeds of the rms rows: ``peak_speed_2``, ``peak_speed_3`` for two links (the thesis's
    members), ``peak_speed_1`` ... ``peak_speed_N`` for N."""
    return [f"peak_speed_{i}" for i in joint_numbers(n_links)]


def _fail(where, message):
    raise TaperarmError(f"{where}: {message}")


def _numbers(where, name, values, positive=False):
    if not isinstance(values, list) or not values:
        _fail(where, f"axes.{name} must be a non-empty list, got {values!r}")
    out = []
    for v in values:
        number = finite_number(v)
        if number is None:
            _fail(where, f"axes.{name} values must be finite numbers, got {v!r}")
        if positive and not number > 0:
            _fail(where, f"axes.{name} values must be > 0, got {v!r}")
        out.append(number)
    return out


def _pose_form(n_links: int) -> str:
    """How a pose of the grid is written: ``[theta2, theta3]`` for two links, ``[q1, ..., qN]`` for N."""
    names = pose_names(n_links)
    return f"[{', '.join(names)}]" if n_links <= 2 else f"[{names[0]}, ..., {names[-1]}]"


def _poses(where, name, values, n_links: int):
    form = _pose_form(n_links)
    if not isinstance(values, list) or not values:
        _fail(where, f"axes.{name} must be a non-empty list of {form} {'pairs' if n_links == 2 else 'poses'} "
                     f"(degrees), got {values!r}")
    out = []
    for v in values:
        if not isinstance(v, list) or len(v) != n_links or any(finite_number(x) is None for x in v):
            _fail(where, f"axes.{name} entries must be {form} in degrees" + ("" if n_links == 2 else
                  f" (one angle per joint of the {n_links}-link arm)") + f", got {v!r}")
        out.append([float(x) for x in v])
    return out


def _flat_axes(raw: dict, where: str, prefix: str = "") -> dict:
    """The axes with the tables of unquoted dotted keys (``tip.mass = [...]`` is the TOML table ``tip``) read
    as the dotted names.  One name written both ways (``"tip.mass" = [...]`` and ``tip.mass = [...]``) is
    refused: TOML keeps both, and one of them would silently replace the other."""
    out = {}
    for name, values in raw.items():
        if not isinstance(name, str):
            _fail(where, f"axis names must be text, got {prefix}{name!r}")
        if isinstance(values, dict) and not values:
            _fail(where, f"axes.{prefix}{name} is an empty table, not a list of values")
        flat = _flat_axes(values, where, f"{prefix}{name}.") if isinstance(values, dict) else \
            {f"{prefix}{name}": values}
        for key, axis in flat.items():
            if key in out:
                _fail(where, f"axes.{key} is given twice (quoted and as a dotted key)")
            out[key] = axis
    return out


def _check_distinct(where: str, name: str, values: list, checked: list) -> None:
    """Refuse an axis that gives one value twice (``k = [1, 2, 2]``, or ``2`` and ``2.0``): the product would
    hold every row of it twice, computed twice and written as two rows with the same labels.  ``checked`` are
    the values as read (floats, poses as lists), ``values`` as written (for the message)."""
    seen = set()
    for original, value in zip(values, checked):
        key = tuple(value) if isinstance(value, list) else value
        if key in seen:
            _fail(where, f"axes.{name} gives the value {original!r} twice: each of its rows would be computed "
                         "and written twice")
        seen.add(key)


def design_values(system, design: dict) -> dict:
    """The system parameters (:mod:`taperarm.model.system_edit` names) that the design values of a row set:
    ``taperI`` is link I's tip height, the ratio times its root height; ``thickness`` is every link's width (on
    a two-link arm the file keys ``link1.width``, ``link2.width``: a link tapering in width keeps its tip
    width); any other name is the parameter itself.  Two design names setting one parameter are refused (one
    value would silently replace the other)."""
    values: dict = {}
    owner: dict[str, str] = {}
    for name, v in design.items():
        taper = TAPER_AXIS.match(name)
        if taper:
            i = int(taper["i"])
            named = {f"links[{i}].height_tip": v * system.links[i - 1].height_root}
        elif name == "thickness":
            names = ("link1.width", "link2.width") if system.n_links == 2 else \
                [f"links[{i}].width" for i in range(1, system.n_links + 1)]
            named = dict.fromkeys(names, v)
        else:
            named = {name: v}
        for key in named:
            if key in owner:
                raise TaperarmError(f"{owner[key]} and {name} both set {key}; give one of them")
            owner[key] = name
        values.update(named)
    return values


def _check_design_axes(where: str, arm, axes: dict) -> None:
    """Refuse design axes that set one system parameter twice (``m3`` and ``tip.mass``, ``taper2`` and
    ``link2.height_tip``, ``thickness`` and ``link1.width``) or that the arm cannot take (``thickness`` of an arm
    with a link tapering in width): every row would be infeasible, or labelled with a value it was not
    computed with."""
    owner: dict[str, str] = {}
    for name, values in axes.items():
        if name in POSE_AXES + MOTION_AXES:
            continue
        try:
            paths = [resolve(arm, key).path for key in design_values(arm, {name: values[0]})]
        except TaperarmError as exc:
            _fail(where, f"axes.{name}: {exc}")
        for path in paths:
            if path in owner:
                _fail(where, f"axes.{owner[path]} and axes.{name} both set {path}; give one of them")
            owner[path] = name


def grid_from_dict(data: dict, where: str = "grid", base: Path | None = None) -> Grid:
    """Validate a parsed grid file (see the module docstring); ``where`` names it in the messages (its file
    name: a text), ``base`` is the directory a relative system path is read from (None: the current one)."""
    if not isinstance(where, str) or not where:
        raise TaperarmError(f"where must be a text naming the grid (its file), got {where!r}")
    if not isinstance(data, dict):
        raise TaperarmError(f"{where}: a grid is a table of settings and [axes], got {data!r}")
    base = None if base is None else file_path(f"{where}: base (the directory of the grid file)", base)
    unknown = sorted((key for key in data if key not in _TOP), key=repr)
    if unknown:
        _fail(where, f"unknown key {unknown[0]!r} (allowed: {', '.join(sorted(_TOP))})")
    system = data.get("system", "sy1")
    if not isinstance(system, str):
        _fail(where, f"system must be a string, got {system!r}")
    if is_system_path(system) and base is not None and not Path(system).is_absolute():
        system = str((base / system).resolve())
    model = data.get("model", "exact")
    if model not in MODELS:
        _fail(where, f"model must be one of {', '.join(MODELS)}, got {model!r}")
    thesis = data.get("thesis", False)
    if not isinstance(thesis, bool):
        _fail(where, f"thesis must be true or false, got {thesis!r}")
    scheme = data.get("scheme")
    if scheme is not None and scheme not in SCHEMES:
        _fail(where, f"scheme must be one of {', '.join(SCHEMES)}, got {scheme!r}")
    stiffening = data.get("stiffening")
    if stiffening is not None and not isinstance(stiffening, bool):
        _fail(where, f"stiffening must be true or false, got {stiffening!r}")
    if stiffening and thesis:
        _fail(where, "stiffening is not part of the thesis formulation; it cannot be combined with thesis = true")
    stiffening = not thesis if stiffening is None else stiffening
    engine = data.get("engine", "full")
    if engine not in ENGINES:
        _fail(where, f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if engine == "reduced" and (thesis or scheme not in (None, "converged")):
        _fail(where, "engine = \"reduced\" has the converged scheme's time treatment; it cannot be combined with "
                     f"{'thesis = true' if thesis else 'scheme = ' + repr(scheme)}")
    try:
        scheme = check_scheme(scheme, thesis, ("thesis = true", 'scheme = "converged"'))
    except TaperarmError as exc:
        _fail(where, str(exc))
    outputs = data.get("outputs", ["f1", "rms"])
    if not isinstance(outputs, list) or not outputs or any(o not in OUTPUTS for o in outputs):
        _fail(where, f"outputs must be a non-empty list of {', '.join(OUTPUTS)}, got {outputs!r}")
    tres = data.get("tres", 5.0)
    if not is_real_number(tres):
        _fail(where, f"tres must be a number (s), got {tres!r}")
    try:
        check_positive("tres", tres)
    except TaperarmError as exc:
        _fail(where, str(exc))
    backend = data.get("backend", "fast")
    if backend not in BACKENDS:
        _fail(where, f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    if engine == "reduced" and backend != "fast":
        _fail(where, f"backend = {backend!r} selects the full engine's step loop; it cannot be combined with "
                     f"engine = \"reduced\"")
    damping = data.get("damping", "rayleigh")
    try:
        check_damping(damping, thesis, scheme)
    except TaperarmError as exc:
        _fail(where, str(exc))
    arm = load_system(system)
    n_links = arm.n_links
    if thesis and n_links != 2:
        _fail(where, f"thesis = true reads the appendix code of the two-link arm; {arm.name} has {n_links} links")
    try:
        elements = parse_element_counts(data.get("elements"), n_links)
    except TaperarmError as exc:
        _fail(where, str(exc))
    raw = data.get("axes")
    if not isinstance(raw, dict) or not raw:
        _fail(where, "missing table [axes]")
    axes: dict = {}
    for name, values in _flat_axes(raw, where).items():
        if name == "case":
            if not isinstance(values, list) or not values or any(v not in CASE_NAMES for v in values):
                _fail(where, f"axes.case must be a list of {', '.join(CASE_NAMES)}, got {values!r}")
            if n_links != 2:
                _fail(where, f"axes.case: the cases {', '.join(CASE_NAMES)} are moves of the thesis's two-link arm; "
                             f"{arm.name} has {n_links} links: give axes.start and axes.target as "
                             f"[q1, ..., q{n_links}] (degrees)")
            axes[name] = list(values)
        elif name in ("start", "target"):
            axes[name] = _poses(where, name, values, n_links)
        elif name in MOTION_AXES:
            if "rms" not in outputs:
                _fail(where, f"axes.{name} only matters for the rms output (outputs = {outputs!r})")
            axes[name] = _numbers(where, name, values, positive=True)
        elif TAPER_AXIS.match(name) or name == "thickness":
            if TAPER_AXIS.match(name) and int(TAPER_AXIS.match(name)["i"]) > n_links:
                _fail(where, f"axes.{name}: {arm.name} has {n_links} link{'s' if n_links != 1 else ''}")
            axes[name] = _numbers(where, name, values, positive=True)
            if name == "thickness":  # a width: the system loader's check of one
                for v in axes[name]:
                    check_parameter(where, "link1", "width", v, f"axes.{name}")
        else:
            try:
                p = parse_parameter(name)
            except TaperarmError as exc:
                _fail(where, f"axes.{name}: {exc}")
            if not isinstance(values, list) or not values:
                _fail(where, f"axes.{name} must be a non-empty list, got {values!r}")
            # exactly the system loader's check of the same key (an integer count stays an integer)
            axes[name] = [p.check(v, where, f"axes.{name}") for v in values]
            try:
                resolve(arm, name)
            except TaperarmError as exc:
                _fail(where, f"axes.{exc}")
        _check_distinct(where, name, values, axes[name])
    _check_design_axes(where, arm, axes)
    if "case" in axes and ("start" in axes or "target" in axes):
        _fail(where, "give either axes.case or axes.start/axes.target, not both")
    if "case" not in axes and "target" not in axes:
        _fail(where, f"axes need case = [...] or target = [{_pose_form(n_links)}, ...] (degrees)")
    if "target" in axes and "start" not in axes:
        axes = {"start": [[0.0] * n_links], **axes}
    if "rms" in outputs:
        axes.setdefault("k", [1.0])
        axes.setdefault("tm", [3.0])
        if n_links != 2:
            try:  # the transient analysis's own check of what it runs on N links
                check_n_link_options(arm.name, n_links, scheme)
            except TaperarmError as exc:
                _fail(where, f"the rms output: {exc}")
    rows = math.prod(len(v) for v in axes.values())
    check_cap("SWEEP_ROWS", rows, f"{where}: rows of the grid ({' x '.join(str(len(v)) for v in axes.values())})")
    for name in POSE_AXES[1:]:
        for pose in axes.get(name, []):
            check_angles(f"{where}: axes.{name}", pose)
    return Grid(system, model, thesis, tuple(outputs), float(tres), elements, axes, where, scheme, stiffening,
                engine, backend, n_links, damping)


def load_grid(path: str | Path) -> Grid:
    """The grid of the file ``path`` (see the module docstring), validated."""
    path = file_path("grid file", path)
    data = load_toml_file(path, "grid file")
    return grid_from_dict(data, str(path), path.resolve().parent)
