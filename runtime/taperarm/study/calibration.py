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
generalised eigenproblem, never finite differences).  Default bounds: ``calibration.toml``.

Identifiability of parameter j (reported at the fitted point): with the log-sensitivity matrix
S_ij = (df_i/dp_j) p_j / f_i (p_j replaced by its scale when the fit puts it at 0), the norm of the part of
column j orthogonal to the columns of the other fitted parameters, ||(I - P_others) S_j||_2: the relative change
of the measured frequencies (2-norm over the measurements) per relative change of p_j that no change of the other
fitted parameters can compensate (identifiability 0.1: a 1 % change of p_j moves the frequencies by 0.1 % in a way
the others cannot undo).  0 means the data cannot tell p_j apart from the others (always the case when more
parameters than measurements are fitted); compare it with the measurement precision (four digits of a ~3 Hz
frequency: ~3e-5 relative).
"""
from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize
import decimal

from taperarm.core.data import read_toml
from taperarm.core.errors import TaperarmError
from taperarm.core.limits import check_angles
from taperarm.modal.sensitivity import frequency_sensitivities, sensitivity_parameter, supported_parameters
from taperarm.model.arm import build_model
from taperarm.model.poses import named_pose_deg
from taperarm.model.system import System
from taperarm.model.system_edit import parameter_value, parse_parameter, resolve, with_parameters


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
                            f"pose must be {n_links} angles 'q1:...:q{n_links}' in degrees (one per joint), got "
                            f"{text!r}")
    pose_deg = tuple(_number(p, "pose angle") for p in parts)
    check_angles(f"pose {text!r}", pose_deg)
    return pose_deg


def parse_measurements(text: str, n_links: int = 2) -> list[Measurement]:
    """``"F=2.9374,S=3.6152,R{m3=0.4}=3.088,45:90/2=9.1"`` -> measurements (see the module docstring) of an arm
    of ``n_links`` links."""
    out = []
    for item in (s.strip() for s in str(text).split(",")):
        m = _ITEM.match(item)
        if not m:
            raise TaperarmError(f"measurement must be POSE[/MODE][{{name=value;...}}]=FREQUENCY_HZ, got {item!r}")
        pose_deg = _pose(m["pose"].strip(), n_links)
        mode = int(m["mode"]) if m["mode"] else 1
        if mode < 1:
            raise TaperarmError(f"mode number must be >= 1, got {mode}")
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
    """``"m2=0:5,l3=0.5:0.8"`` -> {name: (low, high)} (SI)."""
    out: dict[str, tuple[float, float]] = {}
    for item in filter(None, (s.strip() for s in (text or "").split(","))):
        name, eq, rng = item.partition("=")
        lo, colon, hi = rng.partition(":")
        if not eq or not colon:
            raise TaperarmError(f"bounds must be name=low:high, got {item!r}")
        lo, hi = _number(lo, f"lower bound of {name}"), _number(hi, f"upper bound of {name}")
        if not lo < hi:
            raise TaperarmError(f"bounds of {name} must have low < high, got {lo!r}:{hi!r}")
        out[name.strip()] = (lo, hi)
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

    @property
    def measured_hz(self) -> np.ndarray:
        return np.array([m.frequency_hz for m in self.measurements])

    @property
    def residuals_hz(self) -> np.ndarray:
        """model - measured (Hz)."""
        return self.model_hz - self.measured_hz

    @property
    def at_bound(self) -> dict[str, str]:
        return bounds_hit(self.names, self.fitted, self.bounds)

    def as_json(self) -> dict:
        return {"fitted": dict(self.fitted), "residuals_hz": self.residuals_hz.tolist(),
                "identifiability": dict(self.identifiability)}


def bounds_hit(names, fitted: dict, bounds: dict) -> dict[str, str]:
    """{name: "lower" or "upper"} for the fitted values at one of their bounds (within 1e-6 of the larger
    finite bound's magnitude)."""
    out = {}
    for n in names:
        lo, hi = bounds[n]
        v = fitted[n]
        tol = 1e-6 * max(abs(x) for x in (lo, hi) if math.isfinite(x))
        if v - lo <= tol:
            out[n] = "lower"
        elif hi - v <= tol:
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


def calibrate(system: System, measurements, fit, model: str = "exact", thesis: bool = False, elements=None,
              bounds: dict | None = None) -> CalibrationResult:
    """Fit the parameters ``fit`` (names of :mod:`taperarm.model.system_edit`) of ``system`` to ``measurements``."""
    names = tuple(fit)
    if not names:
        raise TaperarmError("nothing to fit: give --fit name[,name...]")
    if len(set(names)) != len(names):
        raise TaperarmError(f"each parameter may be fitted once, got {','.join(names)}")
    params = []
    for n in names:
        cannot = TaperarmError(f"cannot fit {n!r} (fittable: {', '.join(supported_parameters(system))})")
        try:
            parse_parameter(n)
        except TaperarmError:
            raise cannot from None
        resolve(system, n)  # a name of another arm, or of a link it does not have: that one line
        try:
            params.append(sensitivity_parameter(system, n))
        except TaperarmError:
            raise cannot from None
    paths = {}
    for n, p in zip(names, params):
        if p.path in paths:
            raise TaperarmError(f"{paths[p.path]} and {n} are the same parameter ({p.path}): fit it once")
        paths[p.path] = n
    measurements = tuple(measurements)
    for m in measurements:
        if len(m.pose_deg) != system.n_links:
            raise TaperarmError(f"{m.label}: a pose of {system.name} has {system.n_links} joint angles, got "
                                f"{len(m.pose_deg)}")
        for n, _ in m.overrides:
            if resolve(system, n).path in paths:
                raise TaperarmError(f"{m.label}: {n} is fitted, it cannot also be a test condition")
    bounds = dict(bounds or {})
    given = {}
    for n in bounds:
        path = resolve(system, n).path
        if path not in paths:
            raise TaperarmError(f"bounds given for {n!r}, which is not fitted")
        given[paths[path]] = bounds[n]
    p0 = np.array([parameter_value(system, n) for n in names], float)
    lo, hi = np.empty(len(names)), np.empty(len(names))
    for j, (n, p) in enumerate(zip(names, params)):
        if n in given:
            lo[j], hi[j] = given[n]
        elif p0[j] == 0:
            raise TaperarmError(f"{n} is 0 in the system file: give absolute bounds, e.g. --bounds {n}=0:1")
        else:
            a, b = default_factors(p)
            lo[j], hi[j] = a * p0[j], b * p0[j]

    for n, p, a, b in zip(names, params, lo, hi):
        for value, end in ((a, "lower"), (b, "upper")):
            p.check(float(value), "--bounds", f"{end} bound of {n}")
    scale = np.where(p0 != 0, np.abs(p0), np.maximum(np.abs(lo), np.abs(hi)))
    x0 = np.clip(p0, lo, hi) / scale
    f_meas = np.array([m.frequency_hz for m in measurements])
    groups: dict[tuple, list[int]] = {}
    for i, m in enumerate(measurements):
        groups.setdefault(m.overrides, []).append(i)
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
                fi, Ji = frequency_sensitivities(arm, names, [m.pose_rad for m in sub], [m.mode for m in sub])
                f[idx], J[idx] = fi, Ji
            cache.clear()  # the solver asks for fun and jac at the same point, one point at a time
            cache[key] = (f, J)
        return cache[key]

    f_init = evaluate(x0)[0].copy()
    sol = scipy.optimize.least_squares(
        lambda x: evaluate(x)[0] / f_meas - 1.0, x0,
        jac=lambda x: evaluate(x)[1] * scale[None, :] / f_meas[:, None],
        bounds=(lo / scale, hi / scale), method="trf", xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=200)
    p = sol.x * scale
    f, J = evaluate(sol.x)
    s_log = np.where(p > 0, p, scale)
    S = J * s_log[None, :] / f[:, None]
    fitted_system = with_parameters(system, dict(zip(names, p)), name=f"{system.name}-calibrated")
    return CalibrationResult(fitted_system, names, dict(zip(names, p0.tolist())), dict(zip(names, p.tolist())),
                             {n: (float(a), float(b)) for n, a, b in zip(names, lo, hi)}, measurements,
                             f.copy(), f_init, identifiability(S, names), S, str(sol.message), int(sol.nfev))
