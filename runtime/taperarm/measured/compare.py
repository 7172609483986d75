"""A measured record against the simulated move: the residual vibration of each and of their difference.

The record's clock is the simulation's shifted by ``offset`` (the record's time of the start of the move; 0 when
the record starts with the move).  The comparison window is the residual window of the simulation, tm <= t <=
tm + tres, cut to the record's span; the simulated signal there is its closed-form free response, sampled
finer than the record (:data:`OVERSAMPLING`) and interpolated onto the record's sample times.  Reported: the RMS
of the measured signal (less its bias against the simulation, the mean of their difference: a sensor's offset is
not vibration), of the simulated one, and of their difference.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from taperarm.core.errors import TaperarmError, counted
from taperarm.core.limits import finite_number
from taperarm.measured.records import Record, short_repr, time_snap, window_samples
from taperarm.transient.simulation import TransientResult


#: the simulated residual is sampled this many times finer than the record before interpolation onto its times
#: (linear interpolation of a 5 Hz vibration at 8 kHz: 1e-5 relative)
OVERSAMPLING = 8


@dataclass(frozen=True, eq=False)
class Comparison:
    window_s: tuple[float, float]  #: in the record's clock
    t: np.ndarray  #: the record's sample times in the window
    measured: np.ndarray  #: the record there, less ``bias``
    simulated: np.ndarray  #: the simulated signal at the same times
    bias: float  #: the mean of record - simulation in the window (m/s^2): the sensor's offset

    @staticmethod
    def _rms(x: np.ndarray) -> float:
        return float(np.sqrt(np.mean(x * x)))

    @property
    def rms_measured(self) -> float:
        return self._rms(self.measured)

    @property
    def rms_simulated(self) -> float:
        return self._rms(self.simulated)

    @property
    def rms_difference(self) -> float:
        return self._rms(self.measured - self.simulated)

    def as_json(self) -> dict:
        return {"window_s": list(self.window_s), "samples": int(self.t.size), "bias": self.bias,
                "rms_measured": self.rms_measured, "rms_simulated": self.rms_simulated,
                "rms_difference": self.rms_difference,
                "rms_ratio": self.rms_measured / self.rms_simulated if self.rms_simulated > 0 else None}


def compare_record(record, result, offset: float = 0.0) -> Comparison:
    """The :class:`Comparison` of ``record`` (:class:`taperarm.measured.records.Record`) with the simulated run
    ``result`` (:class:`taperarm.transient.simulation.TransientResult`, its residual window sampled finer than the record).
    ``offset`` (s): a finite number."""
    if not isinstance(record, Record):
        raise TaperarmError(f"record must be a Record (taperarm.measured.records.read_record), got {short_repr(record)}")
    if not isinstance(result, TransientResult):
        raise TaperarmError(f"result must be a TransientResult (taperarm.transient.simulate), got {short_repr(result)}")
    if finite_number(offset) is None:
        raise TaperarmError(f"--offset must be a finite time (s), got {offset!r}")
    offset = float(offset)
    w0, w1 = result.window
    a, b = result.t[w0] + offset, result.t[w1] + offset
    # the record's samples in a <= t <= b, and whether it starts after the stop, with a sample within round-off of
    # the stop on it (a record from the stop on, a stop typed in decimals): records.window_samples
    first, last = window_samples(record.t, a, b)
    if first >= record.t.size - 1:
        raise TaperarmError(f"{record.path}: the record ends at {record.t[-1]:g} s, before the stop at "
                            f"{a:g} s (tm = {result.tm:g} s, offset {offset:g} s)")
    if record.t[0] > a + time_snap(record.t, a):
        raise TaperarmError(f"{record.path}: the record starts at {record.t[0]:g} s, after the stop at {a:g} s")
    t = record.t[first:last + 1]
    if t.size < 16:
        raise TaperarmError(f"{record.path}: only {counted(t.size, 'sample')} between the stop and the window's end")
    y = record.acceleration[first:last + 1]
    simulated = np.interp(t - offset, result.t[w0:w1 + 1], result.signal[w0:w1 + 1])
    bias = float(np.mean(y - simulated))
    return Comparison((float(t[0]), float(t[-1])), t, y - bias, simulated, bias)
