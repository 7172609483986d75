"""Synthetic accelerometer records with a known truth: a perturbed arm simulated by taperarm itself, then
measured as a real sensor would (white noise at a stated SNR, a constant bias, quantisation to the sensor's
range).  They exercise :mod:`taperarm.measured.identify` against the modal truth of the perturbed model
(:func:`taperarm.transient.free_vibration.modal_basis` at the final pose: omega, and the Rayleigh zeta of each mode).
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from taperarm.core.errors import TaperarmError
from taperarm.core.files import write_text_atomic
from taperarm.core.limits import check_integer, file_path, finite_number
from taperarm.model.system import System, load_system
from taperarm.model.system_edit import parameter_value, with_parameters
from taperarm.transient.free_vibration import modal_basis
from taperarm.transient.simulation import simulate


#: the default perturbation: payload and elbow motor heavier, joints softer, damping higher than sy1's
PERTURBATION = {"tip_mass": 1.15, "elbow_mass": 0.95, "kmot2": 0.9, "kmot3": 1.1, "rayleigh_beta": 1.3,
                "rayleigh_alpha": 0.05}


@dataclass(frozen=True)
class SyntheticRecord:
    """A record and the truth it was made from."""

    t: np.ndarray  #: s, from 0 (the start of the move)
    acceleration: np.ndarray  #: m/s^2, what the sensor reported (noise, bias and quantisation included)
    clean: np.ndarray  #: m/s^2, the simulated signal
    tm: float  #: the stop (s)
    frequencies_hz: np.ndarray  #: natural frequencies of the perturbed arm at the final pose (ascending)
    damping_ratios: np.ndarray  #: their damping ratios
    noise_rms: float  #: of the added white noise (m/s^2)
    bias: float  #: m/s^2
    sensor_range: float  #: +-range of the quantiser (m/s^2)

    def write_csv(self, path, column: str = "a") -> None:
        """The record as the CSV ``taperarm identify`` reads: a header ``t,<column>``, 17 digits; ``path`` a file
        path, ``column`` a name other than ``t`` that the header can hold (no comma, quote or line break)."""
        path = file_path("record file", path)
        if not isinstance(column, str) or not column.strip() or column.strip() == "t" \
                or any(c in column for c in ',"\r\n'):
            raise TaperarmError(f"column must be a channel name other than 't', without a comma, quote or line "
                                f"break, got {column!r}")
        lines = [f"t,{column}"] + [f"{t:.17g},{a:.17g}" for t, a in zip(self.t, self.acceleration)]
        write_text_atomic(path, "\n".join(lines) + "\n")


#: the parameters (:mod:`taperarm.model.system_edit` names) each factor of :func:`perturbed_system` multiplies
_FACTORS = {"tip_mass": ("m3", "ig3"), "elbow_mass": ("m2", "ig2"), "kmot2": ("kmot2",), "kmot3": ("kmot3",),
            "rayleigh_beta": ("rayleigh_beta",)}


def perturbed_system(system: System, tip_mass: float = 1.0, elbow_mass: float = 1.0, kmot2: float = 1.0,
                     kmot3: float = 1.0, rayleigh_beta: float = 1.0, rayleigh_alpha: float = 0.0) -> System:
    """``system`` (the thesis's two-link arm) with its masses and joint stiffnesses scaled by the factors (finite,
    > 0) and the damping changed (``rayleigh_alpha`` is added in 1/s, the others multiply); the result is
    validated like a system file (:func:`taperarm.model.system_edit.with_parameters`)."""
    if not isinstance(system, System):
        system = load_system(system)
    system.require_two_links("a perturbed system (tip_mass, elbow_mass, kmot2, kmot3)")
    values = {}
    for key, factor in (("tip_mass", tip_mass), ("elbow_mass", elbow_mass), ("kmot2", kmot2), ("kmot3", kmot3),
                        ("rayleigh_beta", rayleigh_beta)):
        if finite_number(factor) is None or not factor > 0:
            raise TaperarmError(f"perturbation {key} must be a factor, a finite number > 0, got {factor!r}")
        for name in _FACTORS[key]:
            values[name] = parameter_value(system, name) * float(factor)
    if finite_number(rayleigh_alpha) is None:
        raise TaperarmError(f"perturbation rayleigh_alpha must be a finite number (1/s, added), got {rayleigh_alpha!r}")
    values["rayleigh_alpha"] = system.rayleigh_alpha + float(rayleigh_alpha)
    return with_parameters(system, values, name=f"{system.name}-perturbed")



def synthetic_record(system="sy1", case: str = "FF", k: float = 1.0, tm: float = 3.0, tres: float = 5.0,
                     sample_rate: float = 1000.0, snr_db: float = 40.0, bias: float = 0.05, bits: int = 12,
                     headroom: float = 1.25, perturbation: dict | None = None, seed: int = 15,
                     model: str = "stepped", stiffening: bool | None = None) -> SyntheticRecord:
    """Simulate ``case`` on the perturbed ``system`` sampled at ``sample_rate`` and measure it.

    The noise is white, its RMS the residual window's RMS / 10^(snr_db / 20); the quantiser has ``bits``
    over +-``headroom`` x the largest |signal| (no sample clips).  The record covers the whole run (the move
    is sampled at the system's dt: resampled onto the same uniform grid by linear interpolation).  ``stiffening``:
    of the simulation (:func:`taperarm.transient.simulation.simulate_motion`; default on).  ``perturbation``:
    keyword arguments of :func:`perturbed_system` (default :data:`PERTURBATION`)."""

    base = system if isinstance(system, System) else load_system(system)
    perturbation = PERTURBATION if perturbation is None else perturbation
    if not isinstance(perturbation, Mapping):
        raise TaperarmError(f"perturbation must be a dict of {', '.join(PERTURBATION)}, got {perturbation!r}")
    unknown = [k for k in perturbation if k not in PERTURBATION]
    if unknown:
        raise TaperarmError(f"unknown perturbation {unknown[0]!r} (keys: {', '.join(PERTURBATION)})")
    check_sensor(snr_db, bias, bits, headroom, seed)
    arm_system = perturbed_system(base, **perturbation)
    r = simulate(arm_system, model=model, case=case, k=k, tm=tm, tres=tres, sample_rate=sample_rate,
                 stiffening=stiffening)
    t = np.arange(int(np.floor((tm + tres) * sample_rate + 1e-9)) + 1) / sample_rate
    clean = np.interp(t, r.t, r.signal)
    w0, w1 = r.window
    window_rms = float(np.sqrt(np.mean(r.signal[w0:w1 + 1] ** 2)))
    measured, noise_rms, full = sensor_reading(clean, window_rms, snr_db, bias, bits, headroom, seed)
    basis = modal_basis(r.model, *r.case.target)
    return SyntheticRecord(t, measured, clean, tm, basis.omega / (2 * np.pi), basis.zeta.copy(), noise_rms, bias,
                           full)


def sensor_reading(clean: np.ndarray, window_rms: float, snr_db: float = 40.0, bias: float = 0.05, bits: int = 12,
                   headroom: float = 1.25, seed: int = 15) -> tuple[np.ndarray, float, float]:
    """What a sensor reports for the acceleration ``clean``: plus white noise of RMS ``window_rms`` /
    10^(snr_db / 20) and a constant ``bias``, quantised with ``bits`` over +-``headroom`` x max|clean| (no sample
    clips).  Returns (reading, noise RMS, the quantiser's range).  Refused in one line: a setting of
    :func:`check_sensor`, ``clean`` not a 1-D array of finite numbers (not all 0) whose range x ``headroom`` is a
    finite number, a noise RMS that is not (an SNR of -1e6 dB), and a reading that would clip at the range
    (a bias or noise beyond the headroom): the reading would not be the signal's."""
    check_sensor(snr_db, bias, bits, headroom, seed)
    try:
        clean = None if isinstance(clean, (str, bytes)) or np.iscomplexobj(clean) else np.asarray(clean, float)
    except (TypeError, ValueError):
        clean = None
    if clean is None or clean.ndim != 1 or not np.all(np.isfinite(clean)) or not np.any(clean):
        raise TaperarmError("clean must be a 1-D array of finite accelerations, not all 0 (the quantiser's range "
                            "is headroom x their largest magnitude)")
    if finite_number(window_rms) is None or window_rms < 0:
        raise TaperarmError(f"window_rms must be a finite number >= 0 (m/s^2), got {window_rms!r}")
    with np.errstate(over="ignore"):
        noise_rms = float(window_rms * np.power(10.0, -float(snr_db) / 20))
        full = float(headroom) * float(np.max(np.abs(clean)))
    if not np.isfinite(noise_rms):
        raise TaperarmError(f"snr_db = {snr_db!r} dB gives a noise RMS of {noise_rms!r} m/s^2 for the window RMS "
                            f"{window_rms:g} m/s^2: not a finite noise")
    if not np.isfinite(full):
        raise TaperarmError(f"the quantiser's range headroom x max|clean| = {headroom!r} x "
                            f"{float(np.max(np.abs(clean))):g} m/s^2 is not a finite number")
    rng = np.random.default_rng(seed)
    step = full / 2 ** (bits - 1)  # 2 full / 2^bits, without overflowing 2 full
    with np.errstate(over="ignore", invalid="ignore"):  # a reading beyond the floats clips: refused below
        measured = clean + bias + noise_rms * rng.standard_normal(clean.size)
        levels = np.round(measured / step) * step
    clipped = int(np.count_nonzero(~((levels >= -full) & (levels <= full - step))))
    if clipped:
        raise TaperarmError(f"{clipped} of {clean.size} samples would clip at the quantiser's range +-{full:.6g} m/s^2 "
                            f"(bias {bias:g} m/s^2, noise RMS {noise_rms:.4g} m/s^2, headroom {headroom:g}): raise "
                            "the headroom or lower the bias or the noise")
    return levels, noise_rms, full


#: most bits of a quantiser (a double holds 53)
MAX_BITS = 52


def check_sensor(snr_db, bias, bits, headroom, seed) -> None:
    """Refuse, in one line naming it, a sensor setting that would give NaN or a meaningless reading: ``snr_db``
    and ``bias`` not finite, ``bits`` not an integer 1 to :data:`MAX_BITS`, ``headroom`` below 1 (the signal
    would clip, which the record is made not to), ``seed`` not an integer >= 0."""
    for name, value in (("snr_db", snr_db), ("bias", bias)):
        if finite_number(value) is None:
            raise TaperarmError(f"{name} must be a finite number, got {value!r}")
    if check_integer("bits", bits) > MAX_BITS:
        raise TaperarmError(f"bits must be an integer 1 to {MAX_BITS}, got {bits!r}")
    if finite_number(headroom) is None or headroom < 1:
        raise TaperarmError(f"headroom must be a finite number >= 1 (the quantiser's range over the largest "
                            f"|signal|: below 1 the signal clips), got {headroom!r}")
    check_integer("seed", seed, 0)
