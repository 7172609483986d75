"""Model updating: fit physical parameters to measured natural frequencies (``taperarm calibrate``).

Measurements are natural frequencies at poses, ``F=2.9374,S=3.6152,R=4.7450`` (pose F, S, R or
``theta2:theta3`` in degrees; on an arm of N links ``q1:q2:...:qN``, each qi relative to the previous link;
``/2`` after the pose for the second mode; ``{m3=0.4}`` after it for a test with a parameter changed, e.g.
Table 5.3's R pose with a 400 g tip mass: ``R{m3=0.4}=3.088``).  Parameters are named as in
:mod:`taperarm.model.system_edit` (``links[2].joint_stiffness``, ``tip.mass``, ``E``; kmot2, m2, l3 ... on
two-link arms).

The fit is a bounded nonlinear least-squares problem (``scipy.optimize.least_squares``, trust-region
reflective) on the relative frequency errors r_i = f_i(p) / f_i,measured - 1 over the parameters scaled by their
starting values, with the exact Jacobian of :mod:`taperarm.modal.sensitivity` (eigenvalue derivatives of the
generalised eigenproblem, never finite differences), then polished by Gauss-Newton steps (:func:`polished`).
Default bounds: ``calibration.toml``.

Identifiability of parameter j (reported at the fitted point): with the log-sensitivity matrix
S_ij = (df_i/dp_j) p_j / f_i (p_j replaced by its scale when the fit puts it at 0), the norm of the part of
column j orthogonal to the columns of the other fitted parameters, ||(I - P_others) S_j||_2: the relative change
of the measured frequencies (2-norm over the measurements) per relative change of p_j that no change of the other
fitted parameters can compensate (identifiability 0.1: a 1 % change of p_j moves the frequencies by 0.1 % in a way
the others cannot undo).  0 means the data cannot tell p_j apart from the others; compare it with the measurement
precision (four digits of a ~3 Hz frequency: ~3e-5 relative).  A parameter whose identifiability is below the
measurements' relative precision (the 2-norm of precision_i / f_i, at least :data:`IDENTIFIABILITY_ROUNDOFF`) is
reported as *undetermined* (``CalibrationResult.undetermined``): even a 100 % change of it moves the
frequencies by less than they are known to, so its fitted value is one of many that fit as well.

A fit with fewer independent measurements (distinct pose, mode and test condition) than fitted parameters has
no unique answer and is refused; so is a measurement or a setting given twice.
"""
from __future__ import annotations

import functools
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize
import decimal

from taperarm.core.data import read_toml
from taperarm.core.errors import TaperarmError, counted, numbered
from taperarm.core.limits import check_angles, check_flag, check_integer, finite_number, is_real_number
from taperarm.modal.sensitivity import frequency_sensitivities, sensitivity_parameter, supported_parameters
from taperarm.model.arm import build_model
from taperarm.model.poses import named_pose_deg
from taperarm.model.system import PHYSICAL_RANGES, System, load_system
from taperarm.model.system_edit import check_once, parameter_value, parse_parameter, resolve, with_parameters


@dataclass(frozen=True)
class Measurement:
    label: str  #: as given, e.g. "R{m3=0.4}"
    pose_deg: tuple[float, ...]  #: the joint angles (degrees): (theta2, theta3), or q1, ..., qN
    frequency_hz: float
    mode: int = 1
    overrides: tuple[tuple[str, float], ...] = ()  #: parameters changed for this test (SI)
    precision_hz: float = 0.0  #: half a unit of the last digit given ("2.9374" -> 5e-5 Hz)

    @property
    def pose_rad(self) -> tuple[float, ...]:
        return tuple(math.radians(q) for q in self.pose_deg)


_ITEM = re.compile(r"^(?P<pose>[^/{=]+)(?:/(?P<mode>[0-9]+))?(?:\{(?P<over>[^}]*)\})?=(?P<f>[^=]+)$")


def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise TaperarmError(f"{what} must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise TaperarmError(f"{what} must be finite, got {text!r}")
    return value


def _precision(text: str) -> float:
    """Half a unit of the last digit of a number as written: the precision the measurement claims."""

    try:
        exponent = decimal.Decimal(text).as_tuple().exponent
    except decimal.InvalidOperation:
        return 0.0
    return 0.5 * 10.0 ** exponent if isinstance(exponent, int) else 0.0


#: an identifiability below this is numerically 0: the sensitivities are exact to ~1e-12 relative and the projection
#: onto the other columns leaves round-off of ~1e-16 x their norm, while no measured frequency is known to better
#: than ~1e-9 relative (a parameter below it cannot be told apart from the others by any measurement)
IDENTIFIABILITY_ROUNDOFF = 1e-9

#: a fitted residual beyond this many times the measurement's precision is reported (``far_residuals``) ...
FAR_RESIDUAL = 100.0
#: ... and so is one beyond this fraction of the measured frequency, whatever precision it is written with
FAR_RELATIVE = 0.1


def far_residuals(result) -> list[str]:
    """Measurements whose fitted residual is beyond :data:`FAR_RESIDUAL` x their precision or
    :data:`FAR_RELATIVE` of the frequency: the fitted parameters cannot explain them (a typo in the frequency,
    the wrong pose or mode, a parameter that should be fitted too)."""
    out = []
    for m, r in zip(result.measurements, result.residuals_hz):
        precision = max(m.precision_hz, 1e-12)
        if abs(r) > FAR_RESIDUAL * precision or abs(r) > FAR_RELATIVE * m.frequency_hz:
            out.append(f"{m.label}: residual {r:+.4g} Hz ({100 * r / m.frequency_hz:+.3g}% of {m.frequency_hz:g} Hz, "
                       f"{abs(r) / precision:.3g} x its precision ±{m.precision_hz:g} Hz): the fit does not explain it")
    return out


def _pose(text: str, n_links: int) -> tuple[float, ...]:
    """A measurement's pose in degrees: F, S, R (two links) or ``theta2:theta3`` / ``q1:...:qN``."""
    named = named_pose_deg(text, n_links, separator=":")
    if named is not None:
        return named
    parts = text.split(":")
    if len(parts) != n_links:
        raise TaperarmError(f"pose must be F, S, R or 'theta2:theta3' in degrees, got {text!r}" if n_links == 2 else
                            f"pose must be {counted(n_links, 'angle')} '{numbered('q', n_links, ':')}' in degrees "
                            f"(one per joint), got {text!r}")
    pose_deg = tuple(_number(p, "pose angle") for p in parts)
    check_angles(f"pose {text!r}", pose_deg)
    return pose_deg


def parse_measurements(text: str, n_links: int = 2) -> list[Measurement]:
    """``"F=2.9374,S=3.6152,R{m3=0.4}=3.088,45:90/2=9.1"`` -> measurements (see the module docstring) of an arm
    of ``n_links`` links."""
    check_integer("n_links", n_links)
    if not isinstance(text, str):
        raise TaperarmError(f"measurements must be a text 'POSE=HZ,...' (e.g. 'F=2.9374,S=3.6152'), got {text!r}")
    out = []
    for item in (s.strip() for s in text.split(",")):
        m = _ITEM.match(item)
        if not m:
            raise TaperarmError(f"measurement must be POSE[/MODE][{{name=value;...}}]=FREQUENCY_HZ, got {item!r}")
        pose_deg = _pose(m["pose"].strip(), n_links)
        mode = int(m["mode"]) if m["mode"] else 1
        if mode < 1:
            raise TaperarmError(f"mode number must be >= 1, got {m['mode']!r} in {item!r}")
        f = _number(m["f"], f"frequency of {item!r}")
        if f <= 0:
            raise TaperarmError(f"measured frequency must be > 0 Hz, got {f!r}")
        overrides = []
        for pair in filter(None, (p.strip() for p in (m["over"] or "").split(";"))):
            name, eq, value = pair.partition("=")
            if not eq:
                raise TaperarmError(f"test condition must be name=value, got {pair!r}")
            overrides.append((name.strip(), _number(value, f"test condition {name.strip()}")))
        out.append(Measurement(item.rpartition("=")[0], pose_deg, f, mode, tuple(overrides),
                               _precision(m["f"].strip())))
    if not out:
        raise TaperarmError("no measurements given")
    return out


@functools.lru_cache(maxsize=1)
def default_bound_factors() -> dict[str, dict[str, tuple[float, float]]]:
    """{table: {key: (low, high)}} of ``calibration.toml``: factors of the file's value, per key of a link
    (``links``) or of a table (``tip``, ``material``)."""
    data = read_toml("calibration.toml")
    return {t: {k: (float(v[0]), float(v[1])) for k, v in keys.items()} for t, keys in data["bounds"].items()}


def default_factors(p) -> tuple[float, float]:
    """The default bound factors of the parameter ``p`` (a :class:`~taperarm.model.system_edit.Parameter`)."""
    return default_bound_factors()[p.table][p.key]


def parse_bounds(text: str | None) -> dict[str, tuple[float, float]]:
    """``"m2=0:5,l3=0.5:0.8"`` -> {name: (low, high)} (SI).  A name given twice is refused (a dict would keep
    the last one); two names of one parameter (``m2``, ``elbow.mass``) are refused by :func:`checked_bounds`."""
    if text is not None and not isinstance(text, str):
        raise TaperarmError(f"bounds must be a text 'name=low:high,...', got {text!r}")
    out: dict[str, tuple[float, float]] = {}
    for item in filter(None, (s.strip() for s in (text or "").split(","))):
        name, eq, rng = item.partition("=")
        lo, colon, hi = rng.partition(":")
        if not eq or not colon:
            raise TaperarmError(f"bounds must be name=low:high, got {item!r}")
        name = name.strip()
        lo, hi = _number(lo, f"lower bound of {name}"), _number(hi, f"upper bound of {name}")
        if not lo < hi:
            raise TaperarmError(f"bounds of {name} must have low < high, got {lo!r}:{hi!r}")
        if name in out:
            raise TaperarmError(f"--bounds {name} given twice ({name}={out[name][0]:g}:{out[name][1]:g} and {item})")
        out[name] = (lo, hi)
    return out


def _bound_pair(name, value) -> tuple[float, float]:
    """``value`` as the (low, high) bounds of ``name``: two finite numbers, low < high."""
    try:
        lo, hi = value
    except (TypeError, ValueError):
        raise TaperarmError(f"bounds of {name} must be a pair (low, high), got {value!r}") from None
    for v in (lo, hi):
        if finite_number(v) is None:
            raise TaperarmError(f"bounds of {name} must be two finite numbers (low, high), got {value!r}")
    if not lo < hi:
        raise TaperarmError(f"bounds of {name} must have low < high, got {value!r}")
    return float(lo), float(hi)


def checked_bounds(system: System, bounds: dict | None, fit) -> dict[str, tuple[float, float]]:
    """The absolute bounds ``bounds`` ({name: (low, high)}, SI) checked before any work and keyed by the name
    of ``fit`` they bound: each a pair low < high, of a fitted parameter, given once (aliases resolved: ``m2``
    and ``elbow.mass`` are one parameter), and both ends valid values of it (sign, physical range), the
    message naming the option ``--bounds NAME=LO:HI``."""
    if bounds is not None and not isinstance(bounds, Mapping):
        raise TaperarmError(f"bounds must be a dict {{name: (low, high)}}, got {bounds!r}")
    fitted = {}
    for n in fit:
        try:
            fitted.setdefault(resolve(system, n).path, n)
        except TaperarmError:
            continue  # not a parameter: refused with the fittable names by the fit itself
    out: dict[str, tuple[float, float]] = {}
    seen: dict[str, str] = {}
    for n, value in (bounds or {}).items():
        lo, hi = _bound_pair(n, value)
        p = resolve(system, n)
        check_once(seen, p, n, "bounds of ")
        if p.path not in fitted:
            raise TaperarmError(f"bounds given for {n!r}, which is not fitted")
        for v, end in ((lo, "lower"), (hi, "upper")):
            p.check(v, f"--bounds {n}={lo:g}:{hi:g}", f"{end} bound of {n}")
        out[fitted[p.path]] = (lo, hi)
    return out


def physical_range(p) -> tuple[float, float]:
    """The values the system file accepts for the parameter ``p`` (a
    :class:`~taperarm.model.system_edit.Parameter`): its physical range, else [0, inf] (every fittable value
    is non-negative)."""
    return PHYSICAL_RANGES.get(p.path, (0.0, math.inf))


def relative_precision(values, precisions) -> float:
    """The 2-norm of precision_i / value_i over the non-zero values: the relative change of the measurements
    within their precision."""
    v, e = np.asarray(values, float), np.asarray(precisions, float)
    if v.shape != e.shape:
        raise TaperarmError(f"{v.size} values and {e.size} precisions: one precision per value")
    keep = (v != 0) & np.isfinite(v) & np.isfinite(e)
    return float(np.linalg.norm(e[keep] / np.abs(v[keep])))


def identifiability_floor(values, precisions) -> float:
    """The identifiability below which a parameter is undetermined by measurements ``values`` +- ``precisions``:
    their relative precision, at least :data:`IDENTIFIABILITY_ROUNDOFF` (see the module docstring)."""
    return max(IDENTIFIABILITY_ROUNDOFF, relative_precision(values, precisions))


def undetermined_warnings(result) -> list[str]:
    """One line per fitted parameter of ``result`` that its measurements do not determine (its identifiability
    below ``result.identifiability_floor``): its fitted value is one of many that fit as well."""
    out = []
    for n in result.undetermined:
        floor = result.identifiability_floor[n]
        why = (f"below the measurements' relative precision {floor:.2g}: even a 100 % change of it moves them by "
               f"less" if floor > IDENTIFIABILITY_ROUNDOFF else f"numerically 0 (below {floor:g})")
        out.append(f"{n}: identifiability {result.identifiability[n]:.2g} is {why}; the measurements do not "
                   f"determine {n} (other values of it fit as well)")
    return out


@dataclass(frozen=True, eq=False)
class CalibrationResult:
    system: System  #: the fitted system
    names: tuple[str, ...]
    initial: dict[str, float]
    fitted: dict[str, float]
    bounds: dict[str, tuple[float, float]]
    measurements: tuple[Measurement, ...]
    model_hz: np.ndarray  #: frequencies of the fitted model
    initial_hz: np.ndarray  #: frequencies of the starting model
    identifiability: dict[str, float]
    log_sensitivity: np.ndarray = field(repr=False)  #: S at the fitted point (n_measurements, n_params)
    message: str = ""
    evaluations: int = 0
    #: per parameter, the identifiability below which the measurements do not determine it
    identifiability_floor: dict[str, float] = field(default_factory=dict)

    @property
    def measured_hz(self) -> np.ndarray:
        return np.array([m.frequency_hz for m in self.measurements])

    @property
    def residuals_hz(self) -> np.ndarray:
        """model - measured (Hz)."""
        return self.model_hz - self.measured_hz

    @property
    def at_bound(self) -> dict[str, str]:
        return bounds_hit(self.names, self.fitted, self.bounds, self.initial)

    @property
    def undetermined(self) -> tuple[str, ...]:
        """The fitted parameters the measurements do not determine (identifiability below its floor)."""
        return undetermined(self.names, self.identifiability, self.identifiability_floor)

    def as_json(self) -> dict:
        return {"fitted": dict(self.fitted), "residuals_hz": self.residuals_hz.tolist(),
                "identifiability": dict(self.identifiability), "undetermined": list(self.undetermined)}


def undetermined(names, identifiability: dict, floor: dict) -> tuple[str, ...]:
    """The ``names`` whose identifiability is below their ``floor`` (or not a number)."""
    return tuple(n for n in names if not identifiability[n] >= floor.get(n, IDENTIFIABILITY_ROUNDOFF))


def bounds_hit(names, fitted: dict, bounds: dict, initial: dict) -> dict[str, str]:
    """{name: "lower" or "upper"} for the fitted values at one of their bounds: within 1e-6 of the larger of
    that bound's magnitude and the parameter's scale, its start value (the unit of the solver's scaled
    coordinates; the larger finite bound's magnitude for a start of 0).  A bound's own magnitude and not the
    wider one's: bounds of 1e-9 and 1e9 N m/rad leave a fitted 21 N m/rad inside them."""
    out = {}
    for n in names:
        lo, hi = bounds[n]
        v = fitted[n]
        scale = abs(initial[n]) or max(abs(x) for x in (lo, hi) if math.isfinite(x))
        if v - lo <= 1e-6 * max(scale, abs(lo)):
            out[n] = "lower"
        elif hi - v <= 1e-6 * max(scale, abs(hi)):
            out[n] = "upper"
    return out


def identifiability(S: np.ndarray, names) -> dict[str, float]:
    """||(I - P_others) S_j|| for each column j of S (see the module docstring)."""
    out = {}
    for j, name in enumerate(names):
        others = np.delete(S, j, axis=1)
        col = S[:, j]
        if others.shape[1]:
            coef, *_ = np.linalg.lstsq(others, col, rcond=None)
            col = col - others @ coef
        out[name] = float(np.linalg.norm(col))
    return out


def _condition(system: System, m, paths: dict) -> tuple:
    """The test condition of the measurement ``m`` checked against ``system`` (one line naming ``m``): its pose
    of one finite angle per joint, its frequency, its mode, and its test conditions (each a valid value of a
    parameter that is not fitted, given once).  Returned as (pose, mode, the parameters changed from the
    file's values): two measurements with equal conditions measure the same frequency."""
    if not isinstance(m, Measurement):
        raise TaperarmError(f"a measurement must be a Measurement (see parse_measurements), got {m!r}")
    if not isinstance(m.pose_deg, (tuple, list)):
        raise TaperarmError(f"{m.label}: the pose must be a sequence of joint angles (degrees), got {m.pose_deg!r}")
    if len(m.pose_deg) != system.n_links:
        raise TaperarmError(f"{m.label}: a pose of {system.name} has {counted(system.n_links, 'joint angle')}, got "
                            f"{len(m.pose_deg)}")
    if not all(is_real_number(q) for q in m.pose_deg):
        raise TaperarmError(f"{m.label}: the pose must be numbers (degrees), got {m.pose_deg!r}")
    check_angles(f"pose of {m.label}", tuple(m.pose_deg))
    f = m.frequency_hz
    if not (finite_number(f) is not None and f > 0):
        raise TaperarmError(f"{m.label}: measured frequency must be a finite number > 0 Hz, got {f!r}")
    if isinstance(m.mode, bool) or not isinstance(m.mode, (int, np.integer)) or m.mode < 1:
        raise TaperarmError(f"{m.label}: mode number must be an integer >= 1, got {m.mode!r}")
    if finite_number(m.precision_hz) is None or m.precision_hz < 0:
        raise TaperarmError(f"{m.label}: precision_hz must be a finite number >= 0 Hz, got {m.precision_hz!r}")
    if not isinstance(m.overrides, (tuple, list)):
        raise TaperarmError(f"{m.label}: the test conditions must be a sequence of (name, value) pairs, got "
                            f"{m.overrides!r}")
    changed = {}
    seen: dict[str, str] = {}
    for pair in m.overrides:
        if not isinstance(pair, tuple) or len(pair) != 2:
            raise TaperarmError(f"{m.label}: a test condition must be a (name, value) pair, got {pair!r}")
        n, value = pair
        try:
            p = resolve(system, n)
        except TaperarmError as exc:
            raise TaperarmError(f"{m.label}: test condition: {exc}") from None
        if p.path in paths:
            raise TaperarmError(f"{m.label}: {n} is fitted, it cannot also be a test condition")
        check_once(seen, p, n, f"{m.label}: test condition ")
        value = p.check(value, m.label, f"test condition {n}")
        if value != parameter_value(system, p.path):
            changed[p.path] = value
    return tuple(float(q) for q in m.pose_deg), int(m.mode), tuple(sorted(changed.items()))


#: Gauss-Newton steps after the trust-region solve (:func:`polished`), at most
POLISH_STEPS = 12
#: ... the first at most this fraction of the (scaled) parameters: a larger step means the solve had not converged
POLISH_LIMIT = 1e-4


def polished(x, free, residual_and_jacobian, lo, hi) -> np.ndarray:
    """The least-squares solution ``x`` refined by Gauss-Newton steps J δ = -r on its ``free`` components (those
    not held at a bound), while they contract, until a step is below 1e-13 of x.

    The trust-region solver accepts a step when the sum of squares falls; the modal frequencies carry a
    round-off of ~1e-10 relative, which the sum of squares compares at its own size, so the solver stops
    anywhere within ~1e-6 of the minimum (the fitted values then move by that with a 1e-12 change of a measured
    frequency).  The Gauss-Newton equations Jᵀ r = 0 are met to the round-off over J's singular values instead.
    With residuals of percents the steps contract linearly (by ~0.1 a step on sy1); a step that does not
    contract, leaves the bounds or starts above :data:`POLISH_LIMIT` ends the polish (the last point stands)."""
    free = np.asarray(free, bool)
    if not free.any():
        return x
    largest = POLISH_LIMIT
    for _ in range(POLISH_STEPS):
        r, J = residual_and_jacobian(x)
        step = np.zeros_like(x)
        step[free] = -np.linalg.lstsq(J[:, free], r, rcond=None)[0]
        size = float(np.max(np.abs(step) / np.maximum(1.0, np.abs(x))))
        trial = x + step
        if not (size <= largest and np.all((trial >= lo) & (trial <= hi))):
            break
        x, largest = trial, size
        if size <= 1e-13:
            break
    return x


def residual_text(value: float, decimals: int = 4, width: int = 0) -> str:
    """A residual (model - measured) with its sign to ``decimals`` decimals, right-aligned in ``width``; one that
    rounds to zero is +0.0000, whatever the sign of the round-off left in it (an exact fit's residuals are
    ±1e-12, which would print as -0.0000 or +0.0000 from run to run)."""
    shown = value if round(value, decimals) != 0 else 0.0
    return f"{shown:+{width}.{decimals}f}"


def fit_names(fit) -> tuple:
    """The parameter names to fit: one name (not its letters) or a sequence of them, at least one, each once;
    refused in one line otherwise."""
    if not isinstance(fit, (str, list, tuple)):  # a dict's values, a set's order: not names to fit
        raise TaperarmError(f"fit must be a parameter name or a list of them, got {fit!r}")
    names = (fit,) if isinstance(fit, str) else tuple(fit)
    if not names:
        raise TaperarmError("nothing to fit: give --fit name[,name...]")
    for n in names:
        if names.count(n) > 1:
            raise TaperarmError(f"each parameter may be fitted once: {n} given twice (got {','.join(map(str, names))})")
    return names


def fit_parameters(system: System, fit, extra: tuple[str, ...] = ()) -> tuple[tuple[str, ...], list]:
    """(names, parameters) of the names ``fit`` (:func:`fit_names`) on ``system``: each a parameter with an exact
    frequency sensitivity (:func:`taperarm.modal.sensitivity.sensitivity_parameter`) or one of ``extra`` (the
    Rayleigh parameters a fit to records adds: their :func:`taperarm.model.system_edit.resolve` path), each
    parameter once; refused in one line naming the name and the fittable ones."""
    names = fit_names(fit)
    fittable = (*supported_parameters(system), *extra)
    params = []
    for n in names:
        if n in extra:
            params.append(resolve(system, n))
            continue
        cannot = TaperarmError(f"cannot fit {n!r} (fittable: {', '.join(fittable)})")
        try:
            parse_parameter(n)
        except TaperarmError:
            raise cannot from None
        resolve(system, n)  # a name of another arm, or of a link it does not have: that one line
        try:
            params.append(sensitivity_parameter(system, n))
        except TaperarmError:
            raise cannot from None
    paths: dict[str, str] = {}
    for n, p in zip(names, params):
        if p.path in paths:
            raise TaperarmError(f"{paths[p.path]} and {n} are the same parameter ({p.path}): fit it once")
        paths[p.path] = n
    return names, params


def calibrate(system: System, measurements, fit, model: str = "exact", thesis: bool = False, elements=None,
              bounds: dict | None = None, *, repeated: bool = False) -> CalibrationResult:
    """Fit the parameters ``fit`` (names of :mod:`taperarm.model.system_edit`) of ``system`` to ``measurements``
    (:class:`Measurement`), within ``bounds`` ({name: (low, high)}, SI; default: ``calibration.toml``'s factors
    of the file's values, within the physical ranges).

    Refused in one line before any fit: no measurements, fewer independent measurements (distinct pose, mode
    and test condition) than fitted parameters (no unique answer), a measurement, test condition or bound
    given twice, a mode the model does not have.  ``repeated=True`` accepts repeated measurements of one
    condition (two records ringing at one pose); they count once towards the independent measurements.
    ``system``: a :class:`System` or a system name or path (:func:`taperarm.model.system.load_system`)."""
    if not isinstance(system, System):
        system = load_system(system)
    check_flag("repeated", repeated)
    names, params = fit_parameters(system, fit)
    paths = {p.path: n for n, p in zip(names, params)}
    if isinstance(measurements, str):
        raise TaperarmError(f"measurements must be Measurement objects, got the text {measurements!r} "
                            "(parse_measurements turns 'POSE=HZ,...' into them)")
    try:
        measurements = tuple(measurements)
    except TypeError:
        raise TaperarmError(f"measurements must be a list of Measurement objects (see parse_measurements), got "
                            f"{measurements!r}") from None
    if not measurements:
        raise TaperarmError(f"no measurements given: fitting {', '.join(names)} needs at least {len(names)} "
                            f"measured frequenc{'ies' if len(names) > 1 else 'y'}")
    conditions: dict[tuple, Measurement] = {}
    for m in measurements:
        key = _condition(system, m, paths)
        if key in conditions and not repeated:
            first = conditions[key]
            what = (f"{m.label} given twice" if first.label == m.label else
                    f"{first.label} and {m.label} are the same measurement (pose {':'.join(f'{q:g}' for q in key[0])}, "
                    f"mode {key[1]}) given twice")
            raise TaperarmError(f"{what}: give each measurement once (the mean of repeated ones)")
        conditions.setdefault(key, m)
    if len(conditions) < len(names):
        raise TaperarmError(
            f"{len(conditions)} independent measurement{'s' if len(conditions) != 1 else ''} "
            f"({', '.join(m.label for m in conditions.values())}) for {len(names)} fitted parameters "
            f"({', '.join(names)}): the fit has no unique answer; fit at most {len(conditions)} of them or measure "
            f"at more poses, modes or test conditions")
    given = checked_bounds(system, bounds, names)
    p0 = np.array([parameter_value(system, n) for n in names], float)
    lo, hi = np.empty(len(names)), np.empty(len(names))
    for j, (n, p) in enumerate(zip(names, params)):
        if n in given:
            lo[j], hi[j] = given[n]
        elif p0[j] == 0:
            raise TaperarmError(f"{n} is 0 in the system file: give absolute bounds, e.g. --bounds {n}=0:1")
        else:
            a, b = default_factors(p)
            low, high = physical_range(p)
            lo[j], hi[j] = max(a * p0[j], low), min(b * p0[j], high)

    scale = np.where(p0 != 0, np.abs(p0), np.maximum(np.abs(lo), np.abs(hi)))
    x0 = np.clip(p0, lo, hi) / scale
    f_meas = np.array([m.frequency_hz for m in measurements], float)
    groups: dict[tuple, list[int]] = {}
    for i, m in enumerate(measurements):
        groups.setdefault(tuple(m.overrides), []).append(i)
    cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}

    def evaluate(x):
        key = np.asarray(x, float).tobytes()
        if key not in cache:
            values = dict(zip(names, np.asarray(x) * scale))
            f = np.empty(len(measurements))
            J = np.empty((len(measurements), len(names)))
            for overrides, idx in groups.items():
                arm = build_model(with_parameters(system, {**values, **dict(overrides)}), model, thesis, elements)
                sub = [measurements[i] for i in idx]
                for m in sub:
                    if m.mode >= arm.n_dofs:  # the sensitivity of mode n compares it with mode n + 1
                        raise TaperarmError(f"{m.label}: mode {m.mode} is beyond the model ({system.name}, {model}: "
                                            f"{arm.n_dofs} degrees of freedom, modes 1..{arm.n_dofs - 1} can be "
                                            f"fitted)")
                fi, Ji = frequency_sensitivities(arm, names, [m.pose_rad for m in sub], [m.mode for m in sub])
                f[idx], J[idx] = fi, Ji
            cache.clear()  # the solver asks for fun and jac at the same point, one point at a time
            cache[key] = (f, J)
        return cache[key]

    f_init = evaluate(x0)[0].copy()
    r0 = f_init / f_meas - 1.0  # the relative errors whose sum of squares the fit minimises
    with np.errstate(over="ignore"):
        finite = np.isfinite(r0 @ r0)
    if not finite:
        m = measurements[int(np.argmax(np.abs(r0)))]
        raise TaperarmError(f"{m.label}: the measured {m.frequency_hz!r} Hz is {abs(r0).max():.3g} times off the "
                            f"model's frequency: not a frequency of this arm in Hz")
    sol = scipy.optimize.least_squares(
        lambda x: evaluate(x)[0] / f_meas - 1.0, x0,
        jac=lambda x: evaluate(x)[1] * scale[None, :] / f_meas[:, None],
        bounds=(lo / scale, hi / scale), method="trf", xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=200)
    x = polished(sol.x, sol.active_mask == 0,
                 lambda x: (evaluate(x)[0] / f_meas - 1.0, evaluate(x)[1] * scale[None, :] / f_meas[:, None]),
                 lo / scale, hi / scale)
    p = x * scale
    f, J = evaluate(x)
    s_log = np.where(p > 0, p, scale)
    S = J * s_log[None, :] / f[:, None]
    fitted_system = with_parameters(system, dict(zip(names, p)), name=f"{system.name}-calibrated")
    floor = identifiability_floor(f_meas, [m.precision_hz for m in measurements])
    return CalibrationResult(fitted_system, names, dict(zip(names, p0.tolist())), dict(zip(names, p.tolist())),
                             {n: (float(a), float(b)) for n, a, b in zip(names, lo, hi)}, measurements,
                             f.copy(), f_init, identifiability(S, names), S, str(sol.message), int(sol.nfev),
                             {n: floor for n in names})
