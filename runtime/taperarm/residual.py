"""Residual-vibration measures (thesis §2.7, §5): the sensor signal and its RMS after the stop.

* Sensor point: the accelerometer sits ``dsensor`` inboard of the tip B; like the listings
  (``v1 = round(dsensor/he3); nf2 = nb - 3*v1 - 2``) the model uses the node ``round(dsensor/he3)`` link-2
  elements inboard of the tip.
* Signal: the sensor node's acceleration projected on the normal to link 2's *final* direction
  (``fi = fis2 + thm2 + fis3 + thm3 + pi/2``; ``ud2 = ux2*cos(fi) + uy2*sin(fi)``).
* Residual window: the clean one is every sample with tm <= t <= tm + tres; the listings' variant is in
  :func:`taperarm.thesis.thesis_residual_indices`.  RMS = sqrt(mean(signal^2)) over the window.
"""
from __future__ import annotations

import numpy as np

from .dofs import DofLayout
from .errors import TaperarmError


def round_half_away(x: float) -> int:
    """MATLAB's ``round`` (halves away from zero)."""
    return int(np.sign(x) * np.floor(abs(x) + 0.5))


def sensor_offset_elements(layout: DofLayout, sensor_distance: float, link2_length: float) -> int:
    """round(dsensor / he3): how many link-2 elements the sensor node lies inboard of the tip."""
    return round_half_away(sensor_distance / (link2_length / layout.ne3))


def sensor_dofs(layout: DofLayout, sensor_distance: float, link2_length: float) -> tuple[int, int]:
    """Global (u, v) DOFs of the sensor node (the elbow's if the offset reaches it)."""
    off = sensor_offset_elements(layout, sensor_distance, link2_length)
    j = layout.ne3 - off
    if j < 0:
        raise TaperarmError(f"sensor distance {sensor_distance!r} m is longer than link 2 ({link2_length!r} m)")
    if j == 0:
        return layout.elbow
    u, v, _ = layout.link2_node(j)
    return u, v


def final_normal(theta3_final: float) -> tuple[float, float]:
    """(cos fi, sin fi) with fi = theta3_final + pi/2: the normal to link 2's final direction."""
    fi = theta3_final + np.pi / 2
    return float(np.cos(fi)), float(np.sin(fi))


def sensor_signal(ax: np.ndarray, ay: np.ndarray, theta3_final: float) -> np.ndarray:
    """Acceleration (or any vector history) projected on the final normal of link 2."""
    c, s = final_normal(theta3_final)
    return ax * c + ay * s


def residual_indices(tm: float, tres: float, dt: float) -> tuple[int, int]:
    """0-based [first, last] sample indices of the clean window tm <= t = i dt <= tm + tres."""
    first = int(np.ceil(tm / dt - 1e-9))
    last = int(np.floor((tm + tres) / dt + 1e-9))
    return first, last


def residual_rms(signal: np.ndarray, window: tuple[int, int]) -> float:
    """sqrt(mean(signal[first..last]^2))."""
    first, last = window
    if not 0 <= first <= last < signal.size:
        raise TaperarmError(f"residual window [{first}, {last}] outside the {signal.size} samples")
    y = signal[first:last + 1]
    return float(np.sqrt(np.mean(y * y)))
