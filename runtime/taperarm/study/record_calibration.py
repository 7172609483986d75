"""Model updating from accelerometer records (``taperarm calibrate --records records.toml``).

The records file lists free-vibration records and the pose each one rang at::

    [[records]]
    file = "rec_F.csv"     # relative to the records file, or absolute
    pose = "F"             # F, S, R or "theta2,theta3" in degrees ("q1,...,qN" for N links): the pose after the stop
    channel = "a"          # optional, as identify --channel
    after = 3.2            # optional, as identify --after; or window = "3.5:8" (identify --window)

Each record is identified by :func:`taperarm.measured.identify.identify_record`.  Its modes are matched to the starting
model's first two natural modes at the record's pose (the identified mode nearest each model frequency, kept
when it is nearer that model mode than the other one and within :data:`MATCH_TOLERANCE` of it); a matched
second mode is kept only when its frequency's standard deviation is below :data:`RELIABLE_STD` of it.  The kept
frequencies become the measurements of :func:`taperarm.study.calibration.calibrate`, which fits the
frequency-changing parameters.

Rayleigh damping C = alpha M + beta K gives every mode the damping ratio zeta_i = alpha / (2 w_i) + beta w_i / 2,
linear in (alpha, beta) at the fitted model's natural frequencies w_i, so the damping parameters named in
``--fit`` are a bounded linear least-squares fit (``scipy.optimize.lsq_linear``, within the physical ranges of
the system file, alpha in [0, 100] 1/s and beta in [0, 0.1] s, unless ``--bounds`` narrows them) to the
identified ratios, each weighted by 1 / its standard deviation; the damping parameters not fitted keep the system
file's values.  Their identifiability is the frequency fit's measure
(:func:`taperarm.study.calibration.identifiability`) on the log-sensitivities d ln zeta_i / d ln p_j (a parameter at 0
scaled by the value that alone would explain the identified ratios); below the ratios' relative precision (the
2-norm of std_i / zeta_i) it is reported undetermined, as in the frequency fit.

All bounds are checked before any record is read; fewer modes at distinct poses than fitted damping parameters
is refused like an underdetermined frequency fit.  Two records at one pose are two measurements of the same
frequency: accepted, counting once towards the independent measurements.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.optimize

from taperarm.core.errors import TaperarmError
from taperarm.core.files import load_toml_file
from taperarm.core.limits import check_integer, file_path, finite_number, positive_number
from taperarm.measured.identify import Identification, Mode, check_lowest_mode, identify_record, parse_window
from taperarm.measured.records import read_record, short_repr as _short
from taperarm.modal.analysis import natural_modes
from taperarm.modal.sensitivity import frequency_sensitivities
from taperarm.model.arm import build_model
from taperarm.model.poses import parse_joint_angles_deg
from taperarm.model.system import System, load_system
from taperarm.model.system_edit import parameter_value, resolve, with_parameters
from .calibration import CalibrationResult, Measurement, _bound_pair, bounds_hit, calibrate, checked_bounds, \
    fit_names, fit_parameters, identifiability, identifiability_floor, physical_range, undetermined


#: the Rayleigh damping parameters (system_edit names): fitted to damping ratios, not to frequencies
DAMPING = ("rayleigh_alpha", "rayleigh_beta")
#: an identified mode matches a model mode within this relative frequency difference
MATCH_TOLERANCE = 0.25
#: a second mode enters the fit when its frequency's standard deviation is below this fraction of it
RELIABLE_STD = 2e-3
#: the keys of one record
RECORD_KEYS = ("file", "pose", "channel", "after", "window")
#: keys of a time-domain fit of the move (start pose, motion, profile, stop), which calibrate does not do
TIME_DOMAIN_KEYS = ("from", "move", "k", "tm")


@dataclass(frozen=True)
class RecordSpec:
    """One entry of the records file."""

    label: str  #: "record N (file)", for messages
    path: Path
    pose: str  #: as written
    pose_deg: tuple[float, ...]
    channel: str | None = None
    after: float | None = None
    window: tuple[float, float] | None = None


def _finite(value, what: str) -> float:
    v = finite_number(value)
    if v is None:
        raise TaperarmError(f"{what} must be a finite number, got {value!r}")
    return v


def record_spec(entry, index: int, base: Path, where: str, n_links: int = 2) -> RecordSpec:
    """One ``[[records]]`` table checked (keys, pose of an arm of ``n_links`` links, channel, after/window);
    ``base``: the records file's folder."""
    label = f"{where}: record {index}"
    if not isinstance(entry, dict):
        raise TaperarmError(f"{label}: must be a table ([[records]]), got {entry!r}")
    if "file" in entry and isinstance(entry["file"], str):
        label += f" ({entry['file']})"
    for key in entry:
        if key in TIME_DOMAIN_KEYS:
            raise TaperarmError(f"{label}: {key!r} belongs to a time-domain fit of the move, which calibrate does "
                                f"not do (it fits the identified free vibration): remove {', '.join(TIME_DOMAIN_KEYS)}")
        if key not in RECORD_KEYS:
            raise TaperarmError(f"{label}: unknown key {key!r} (keys: {', '.join(RECORD_KEYS)})")
    for key in ("file", "pose"):
        if key not in entry:
            raise TaperarmError(f"{label}: missing key {key!r}")
        if not isinstance(entry[key], str) or not entry[key].strip():
            raise TaperarmError(f"{label}: {key} must be a non-empty string, got {entry[key]!r}")
    if "after" in entry and "window" in entry:
        raise TaperarmError(f"{label}: give after or window, not both")
    try:
        pose_deg = parse_joint_angles_deg(entry["pose"], n_links)
        after = _finite(entry["after"], "after") if "after" in entry else None
        window = entry.get("window")
        if window is not None and not isinstance(window, str):
            raise TaperarmError(f"window must be 'A:B' in seconds, got {window!r}")
        window = parse_window(window, "window")
    except TaperarmError as exc:
        raise TaperarmError(f"{label}: {exc}") from None
    channel = entry.get("channel")
    if channel is not None and (not isinstance(channel, str) or not channel.strip()):
        raise TaperarmError(f"{label}: channel must be a column name, got {channel!r}")
    path = Path(entry["file"]).expanduser()
    return RecordSpec(label, path if path.is_absolute() else base / path, entry["pose"], pose_deg, channel, after,
                      window)


def load_records_file(path, n_links: int = 2) -> list[RecordSpec]:
    """The records of a records file (see the module docstring) of an arm of ``n_links`` links, each checked;
    the CSVs are read later."""
    path = file_path("records file", path)
    check_integer("n_links", n_links)
    data = load_toml_file(path, "records file")
    unknown = sorted(set(data) - {"records"})
    if unknown:
        raise TaperarmError(f"{path}: unknown key {unknown[0]!r} (a records file holds [[records]] tables)")
    entries = data.get("records")
    if not isinstance(entries, list) or not entries:
        raise TaperarmError(f"{path}: no records: list them as [[records]] tables with file and pose")
    return [record_spec(e, i + 1, path.resolve().parent, str(path), n_links) for i, e in enumerate(entries)]


@dataclass(frozen=True)
class IdentifiedRecord:
    spec: RecordSpec
    identification: Identification
    model_hz: tuple[float, ...]  #: the starting model's first two natural frequencies at the pose
    matched: tuple[tuple[int, Mode], ...]  #: (model mode number, identified mode) that enter the fit


def match_modes(modes, model_hz) -> list[tuple[int, Mode]]:
    """The identified modes matched to the model's first two (see the module docstring), mode 1 first.
    ``modes``: :class:`~taperarm.measured.identify.Mode` objects; ``model_hz``: the model's frequencies (Hz), each
    finite and > 0 (a relative difference from 0 Hz or NaN Hz matches nothing meaningfully)."""
    if isinstance(modes, (str, bytes)) or not np.iterable(modes) or not all(isinstance(m, Mode) for m in modes):
        raise TaperarmError(f"modes must be a list of identified Mode objects (Identification.modes), got "
                            f"{_short(modes)}")
    if isinstance(model_hz, (str, bytes)) or not np.iterable(model_hz) \
            or not all(positive_number(f) is not None for f in model_hz):
        raise TaperarmError(f"model_hz must be the model's natural frequencies, finite numbers > 0 Hz, got "
                            f"{_short(model_hz)}")
    modes, model_hz = list(modes), [float(f) for f in model_hz]
    out = []
    for j, f_model in enumerate(model_hz):
        if not modes:
            break
        near = min(modes, key=lambda m: abs(m.frequency_hz - f_model))
        others = [f for i, f in enumerate(model_hz) if i != j]
        if abs(near.frequency_hz / f_model - 1) > MATCH_TOLERANCE or any(
                abs(near.frequency_hz - f) < abs(near.frequency_hz - f_model) for f in others):
            continue
        if j > 0 and near.frequency_std_hz > RELIABLE_STD * near.frequency_hz:
            continue
        out.append((j + 1, near))
    return out


def identify_records(specs, system: System, model: str = "exact", thesis: bool = False,
                     elements=None) -> list[IdentifiedRecord]:
    """Each record read, identified and matched to the starting model's modes at its pose; a record that
    cannot be read or identified, or shows no mode near the model's first, is refused naming it.  ``specs``:
    :class:`RecordSpec` objects (:func:`load_records_file`)."""
    if isinstance(specs, (str, bytes)) or not np.iterable(specs) or not all(isinstance(x, RecordSpec) for x in specs):
        raise TaperarmError(f"specs must be a list of RecordSpec (load_records_file), got {_short(specs)}")

    arm = build_model(system, model, thesis, elements)
    out = []
    for spec in specs:
        pose = tuple(math.radians(q) for q in spec.pose_deg)
        modes = natural_modes(arm, pose, n_modes=2, shapes=False)
        model_hz = tuple(float(f) for f in modes.frequencies_hz[:2])
        try:
            record = read_record(spec.path, spec.channel)
            check_lowest_mode(record.sample_rate, model_hz[0],
                              f"the model's first natural frequency at pose {spec.pose}")
            ident = identify_record(record.t, record.acceleration, window=spec.window, after=spec.after,
                                    lowest_hz=model_hz[0])
        except TaperarmError as exc:
            raise TaperarmError(f"{spec.label}: {exc}") from None
        matched = match_modes(ident.modes, model_hz)
        if not matched or matched[0][0] != 1:
            found = ", ".join(f"{m.frequency_hz:.4g}" for m in ident.modes)
            raise TaperarmError(f"{spec.label}: no identified mode ({found} Hz) matches the model's first natural "
                                f"frequency at pose {spec.pose} ({model_hz[0]:.4g} Hz): wrong pose or system?")
        out.append(IdentifiedRecord(spec, ident, model_hz, tuple(matched)))
    return out


def measurements_of(records) -> list[Measurement]:
    """The matched frequencies as calibration measurements, labelled FILE@POSE[/MODE] (their precision: the
    identified std).  ``records``: :class:`IdentifiedRecord` objects (:func:`identify_records`)."""
    if isinstance(records, (str, bytes)) or not np.iterable(records) \
            or not all(isinstance(r, IdentifiedRecord) for r in records):
        raise TaperarmError(f"records must be a list of IdentifiedRecord (identify_records), got {_short(records)}")
    return [Measurement(f"{r.spec.path.name}@{r.spec.pose}" + (f"/{mode}" if mode > 1 else ""), r.spec.pose_deg, float(m.frequency_hz), mode, (),
                        float(m.frequency_std_hz)) for r in records for mode, m in r.matched]


def _damping_columns(omega: np.ndarray, names) -> np.ndarray:
    """d zeta / d p for the Rayleigh parameters ``names`` at the circular frequencies ``omega``."""
    cols = {"rayleigh_alpha": 0.5 / omega, "rayleigh_beta": 0.5 * omega}
    return np.column_stack([cols[n] for n in names]) if names else np.empty((omega.size, 0))


@dataclass(frozen=True)
class DampingFit:
    names: tuple[str, ...]
    initial: dict[str, float]
    fitted: dict[str, float]  #: alpha (1/s) and beta (s), the fitted ones
    bounds: dict[str, tuple[float, float]]
    measured: np.ndarray  #: identified zeta
    std: np.ndarray  #: their standard deviations
    model: np.ndarray  #: zeta of the fitted model
    identifiability: dict[str, float]
    #: per parameter, the identifiability below which the damping ratios do not determine it
    identifiability_floor: dict[str, float]

    @property
    def undetermined(self) -> tuple[str, ...]:
        return undetermined(self.names, self.identifiability, self.identifiability_floor)


def fit_rayleigh(system: System, omega: np.ndarray, zeta: np.ndarray, std: np.ndarray, names,
                 bounds: dict | None = None) -> DampingFit:
    """The Rayleigh parameters ``names`` fitted to the damping ratios ``zeta`` (+- ``std``) of modes at the
    circular natural frequencies ``omega`` (rad/s); the others stay at ``system``'s values.  ``bounds``
    ({name: (low, high)}) default to the physical ranges of the system file.  Refused in one line: arrays that
    are not 1-D of one length (or hold true or false, read as 1 or 0), ``omega`` not finite and > 0, ``zeta``
    not finite and > 0, ``std`` not finite and >= 0, a name that is not a Rayleigh parameter, bounds not a finite
    pair low < high."""
    names = fit_names(names) if names else ()
    for n in names:
        if n not in DAMPING:
            raise TaperarmError(f"{n!r} is not a Rayleigh damping parameter ({', '.join(DAMPING)})")
    arrays = []
    for what, x in (("omega", omega), ("zeta", zeta), ("std", std)):
        try:
            if isinstance(x, (str, bytes)) or any(isinstance(v, (bool, np.bool_)) for v in np.ravel(
                    np.asarray(x, dtype=object))):
                raise ValueError
            a = np.asarray(x, float)
        except (TypeError, ValueError):
            raise TaperarmError(f"{what} must be an array of numbers, got {_short(x)}") from None
        if a.ndim != 1 or a.size == 0 or a.size != np.size(omega) or not np.all(np.isfinite(a)):
            raise TaperarmError(f"{what} must be a 1-D array of finite numbers, one per mode (omega has "
                                f"{np.size(omega)}), got {x!r}")
        arrays.append(a)
    omega, zeta, std = arrays
    if np.any(omega <= 0) or np.any(std < 0):
        raise TaperarmError(f"omega must be > 0 rad/s and std >= 0, got omega = {omega!r}, std = {std!r}")
    if not np.all(zeta > 0):  # a ratio of 0 or below leaves the fit at 0 and its identifiability 0 / 0
        raise TaperarmError(f"zeta must be damping ratios > 0, got {_short(zeta)}")
    if bounds is not None and not isinstance(bounds, dict):
        raise TaperarmError(f"bounds must be a dict {{name: (low, high)}}, got {bounds!r}")
    bounds = {n: physical_range(resolve(system, n)) for n in names} | {n: _bound_pair(n, b) for n, b in
                                                                         (bounds or {}).items()}
    initial = {n: float(parameter_value(system, n)) for n in DAMPING}
    fixed = [n for n in DAMPING if n not in names]
    rest = zeta - _damping_columns(omega, fixed) @ np.array([initial[n] for n in fixed])
    A = _damping_columns(omega, names)
    w = 1.0 / np.maximum(std, np.maximum(1e-6 * np.abs(zeta), 1e-12))  # a std of 0: the ratio's rounding
    lo = np.array([bounds[n][0] for n in names], float)
    hi = np.array([bounds[n][1] for n in names], float)
    if names:
        p = scipy.optimize.lsq_linear(A * w[:, None], rest * w, bounds=(lo, hi), method="bvls").x
    else:
        p = np.empty(0)
    values = {**initial, **dict(zip(names, p.tolist()))}
    model = _damping_columns(omega, DAMPING) @ np.array([values[n] for n in DAMPING])
    alone = np.array([(A[:, j] @ zeta) / (A[:, j] @ A[:, j]) for j in range(len(names))])
    scale = np.where(p > 0, p, alone)
    S = A * scale[None, :] / model[:, None] if names else A
    return DampingFit(names, {n: initial[n] for n in names}, dict(zip(names, p.tolist())),
                      {n: (float(a), float(b)) for n, a, b in zip(names, lo, hi)}, zeta, std, model,
                      identifiability(S, names), {n: identifiability_floor(zeta, std) for n in names})


@dataclass(frozen=True, eq=False)
class RecordCalibration:
    system: System  #: the fitted system (frequency and damping parameters)
    names: tuple[str, ...]  #: as given to --fit
    records: tuple[IdentifiedRecord, ...]
    measurements: tuple[Measurement, ...]  #: the identified frequencies that entered the fit
    frequency: CalibrationResult | None  #: None when only damping is fitted
    model_hz: np.ndarray  #: the fitted model's frequencies of the measurements
    damping: DampingFit

    @property
    def initial(self) -> dict[str, float]:
        merged = {**(self.frequency.initial if self.frequency else {}), **self.damping.initial}
        return {n: merged[n] for n in self.names}

    @property
    def fitted(self) -> dict[str, float]:
        merged = {**(self.frequency.fitted if self.frequency else {}), **self.damping.fitted}
        return {n: merged[n] for n in self.names}

    @property
    def identifiability(self) -> dict[str, float]:
        merged = {**(self.frequency.identifiability if self.frequency else {}), **self.damping.identifiability}
        return {n: merged[n] for n in self.names}

    @property
    def identifiability_floor(self) -> dict[str, float]:
        merged = {**(self.frequency.identifiability_floor if self.frequency else {}),
                  **self.damping.identifiability_floor}
        return {n: merged[n] for n in self.names}

    @property
    def undetermined(self) -> tuple[str, ...]:
        """The fitted parameters the identified frequencies or damping ratios do not determine."""
        return undetermined(self.names, self.identifiability, self.identifiability_floor)

    @property
    def bounds(self) -> dict[str, tuple[float, float]]:
        merged = {**(self.frequency.bounds if self.frequency else {}), **self.damping.bounds}
        return {n: merged[n] for n in self.names}

    @property
    def at_bound(self) -> dict[str, str]:
        return bounds_hit(self.names, self.fitted, self.bounds, self.initial)

    @property
    def initial_hz(self) -> np.ndarray:
        """The starting model's frequencies of the measurements."""
        return self.frequency.initial_hz if self.frequency else self.model_hz

    @property
    def residuals_hz(self) -> np.ndarray:
        """model - identified (Hz)."""
        return self.model_hz - np.array([m.frequency_hz for m in self.measurements])

    @property
    def residuals_damping(self) -> np.ndarray:
        """model - identified damping ratio."""
        return self.damping.model - self.damping.measured

    def as_json(self) -> dict:
        return {"fitted": self.fitted, "residuals_hz": self.residuals_hz.tolist(),
                "residuals_damping": self.residuals_damping.tolist(), "identifiability": self.identifiability,
                "undetermined": list(self.undetermined),
                "records": [{"file": str(r.spec.path), "pose": r.spec.pose,
                             "modes": [m.as_json() for m in r.identification.modes],
                             "fitted_modes": [mode for mode, _ in r.matched]} for r in self.records]}


def check_fit(system: System, fit, damping: bool = True) -> tuple[str, ...]:
    """The parameter names ``fit`` checked against ``system`` as the fit would check them, but before any work:
    each a parameter of the arm with an exact frequency sensitivity or, with ``damping``, a Rayleigh damping
    parameter (:data:`DAMPING`, fitted by :func:`calibrate_from_records` to the damping ratios), each parameter
    once (:func:`taperarm.study.calibration.fit_parameters`); refused in one line naming the name and the
    fittable ones."""
    if not isinstance(system, System):
        system = load_system(system)
    return fit_parameters(system, fit, DAMPING if damping else ())[0]


def calibrate_from_records(system: System, records_file, fit, model: str = "exact", thesis: bool = False,
                           elements=None, bounds: dict | None = None) -> RecordCalibration:
    """Identify the records of ``records_file`` and fit the parameters ``fit`` to their frequencies and
    damping ratios (see the module docstring).  ``system``: a :class:`System` or a system name or path."""
    if not isinstance(system, System):
        system = load_system(system)
    names = check_fit(system, fit)  # before any record is read
    bounds = checked_bounds(system, bounds, names)
    frequency_names = [n for n in names if n not in DAMPING]
    damping_names = [n for n in names if n in DAMPING]
    specs = load_records_file(records_file, system.n_links)
    records = identify_records(specs, system, model, thesis, elements)
    measurements = measurements_of(records)
    distinct = {(m.pose_deg, m.mode) for m in measurements}
    if len(distinct) < len(damping_names):
        raise TaperarmError(f"{len(distinct)} identified mode{'s' if len(distinct) != 1 else ''} at distinct poses "
                            f"for {len(damping_names)} fitted damping parameters ({', '.join(damping_names)}): the "
                            f"fit has no unique answer; fit one of them or add records at other poses")
    if frequency_names:
        result = calibrate(system, measurements, frequency_names, model, thesis, elements,
                           {n: b for n, b in bounds.items() if n not in DAMPING}, repeated=True)
        fitted_system, model_hz = result.system, result.model_hz
    else:

        arm = build_model(system, model, thesis, elements)
        model_hz = frequency_sensitivities(arm, [], [m.pose_rad for m in measurements],
                                           [m.mode for m in measurements])[0]
        result, fitted_system = None, system
    matched = [m for r in records for _, m in r.matched]
    damping = fit_rayleigh(fitted_system, 2 * np.pi * np.asarray(model_hz),
                           np.array([m.damping_ratio for m in matched], float),
                           np.array([m.damping_std for m in matched], float), damping_names,
                           {n: b for n, b in bounds.items() if n in DAMPING})
    final = with_parameters(fitted_system, damping.fitted, name=f"{system.name}-calibrated")
    return RecordCalibration(final, names, tuple(records), tuple(measurements), result, np.asarray(model_hz),
                             damping)
