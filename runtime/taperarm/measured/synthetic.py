"""Synthetic accelerometer records with a known truth: a perturbed arm simulated by taperarm itself, then
measured as a real sensor would (white noise at a stated SNR, a constant bias, quantisation to the sensor's
range).  They exercise :mod:`taperarm.measured.identify` against the modal truth of the perturbed model
(:func:`taperarm.transient.free_vibration.modal_basis` at the final pose: omega, and the Rayleigh zeta of each mode).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from taperarm.core.files import write_text_atomic
from taperarm.model.system import PointMass, System, load_system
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
        """The record as the CSV ``taperarm identify`` reads: a header ``t,<column>``, 17 digits."""

        lines = [f"t,{column}"] + [f"{t:.17g},{a:.17g}" for t, a in zip(self.t, self.acceleration)]
        write_text_atomic(path, "\n".join(lines) + "\n")


def perturbed_system(system: System, tip_mass: float = 1.0, elbow_mass: float = 1.0, kmot2: float = 1.0,
                     kmot3: float = 1.0, rayleigh_beta: float = 1.0, rayleigh_alpha: float = 0.0) -> System:
    """``system`` with its masses and joint stiffnesses scaled by the factors and the damping changed
    (``rayleigh_alpha`` is added in 1/s, the others multiply)."""
    return dataclasses.replace(
        system, name=f"{system.name}-perturbed",
        tip=PointMass(system.tip.mass * tip_mass, system.tip.inertia * tip_mass),
        elbow=PointMass(system.elbow.mass * elbow_mass, system.elbow.inertia * elbow_mass),
        kmot2=system.kmot2 * kmot2, kmot3=system.kmot3 * kmot3,
        rayleigh_beta=system.rayleigh_beta * rayleigh_beta, rayleigh_alpha=system.rayleigh_alpha + rayleigh_alpha)


def synthetic_record(system="sy1", case: str = "FF", k: float = 1.0, tm: float = 3.0, tres: float = 5.0,
                     sample_rate: float = 1000.0, snr_db: float = 40.0, bias: float = 0.05, bits: int = 12,
                     headroom: float = 1.25, perturbation: dict | None = None, seed: int = 15,
                     model: str = "stepped", stiffening: bool | None = None) -> SyntheticRecord:
    """Simulate ``case`` on the perturbed ``system`` sampled at ``sample_rate`` and measure it.

    The noise is white, its RMS the residual window's RMS / 10^(snr_db / 20); the quantiser has ``bits``
    over +-``headroom`` x the largest |signal| (no sample clips).  The record covers the whole run (the move
    is sampled at the system's dt: resampled onto the same uniform grid by linear interpolation).  ``stiffening``:
    of the simulation (:func:`taperarm.transient.simulation.simulate_motion`; default on)."""

    base = load_system(system) if isinstance(system, str) else system
    arm_system = perturbed_system(base, **(PERTURBATION if perturbation is None else perturbation))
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
    clips).  Returns (reading, noise RMS, the quantiser's range)."""
    rng = np.random.default_rng(seed)
    noise_rms = window_rms / 10 ** (snr_db / 20)
    measured = clean + bias + noise_rms * rng.standard_normal(clean.size)
    full = headroom * float(np.max(np.abs(clean)))
    step = 2 * full / 2**bits
    return np.clip(np.round(measured / step) * step, -full, full - step), noise_rms, full
