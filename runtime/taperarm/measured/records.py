"""Accelerometer records: the CSV file ``taperarm identify`` reads, checked before any analysis.

Format (one header line, then one row per sample)::

    t,a
    0,0.0123
    0.001,0.0131

* ``t`` in s, uniformly sampled at any rate and strictly increasing (the sample step may vary by
  :data:`UNIFORM_TOLERANCE` of itself: the rounding of a printed time, not a dropped sample).
* One acceleration column in m/s^2: ``a``, or several named channels of which ``--channel NAME`` picks one
  (a record with a single non-``t`` column needs no ``--channel``).
* At most ``limits.MAX_RECORD_SAMPLES`` rows and ``limits.MAX_RECORD_BYTES`` bytes (:mod:`taperarm.core.limits`).

A UTF-8 byte-order mark before the header is ignored.  Every problem (empty file, one column, text or NaN in a
number field, uneven sampling) is one TaperarmError naming the file, line and column.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from taperarm.core.errors import TaperarmError, counted
from taperarm.core.files import read_capped_text, read_csv_columns
from taperarm.core.grid_counts import COUNT_SNAP
from taperarm.core.limits import check_cap, file_path


#: relative spread of the sample step that still counts as uniform sampling
UNIFORM_TOLERANCE = 1e-3
#: fewest samples of a record
MIN_SAMPLES = 16


@dataclass(frozen=True)
class Record:
    """One channel of an accelerometer record."""

    path: str
    channel: str
    t: np.ndarray  #: (N,) s, uniform
    acceleration: np.ndarray  #: (N,) m/s^2

    def __post_init__(self):
        """``t`` and ``acceleration`` as :func:`check_samples` takes them (float arrays of one length, finite, ``t``
        uniform), so that a record built in Python is one the reader would return; copies of them (changing the
        caller's arrays later changes nothing); ``path`` a text or path (kept as text), ``channel`` a column name."""
        if not isinstance(self.path, (str, os.PathLike)):
            raise TaperarmError(f"a record's path must be a text or a path (it names the record), got "
                                f"{short_repr(self.path)}")
        if not isinstance(self.channel, str) or not self.channel.strip():
            raise TaperarmError(f"a record's channel must be a column name, got {short_repr(self.channel)}")
        object.__setattr__(self, "path", str(self.path))
        t, a = check_samples(self.t, self.acceleration)
        object.__setattr__(self, "t", np.array(t))
        object.__setattr__(self, "acceleration", np.array(a))

    @property
    def sample_rate(self) -> float:
        """Hz, from the mean step (uniformity is checked on reading)."""
        return (self.t.size - 1) / float(self.t[-1] - self.t[0])


def _column_index(path: Path, header: list[str], channel: str | None) -> tuple[int, str]:
    if "t" not in header:
        other = [d for d in ";\t" if len(header) == 1 and d in header[0]]
        hint = f": a record's values are separated by commas, this header by {other[0]!r}" if other else ""
        raise TaperarmError(f"{path}: no column 't' (s) in the header {','.join(header)!r}{hint}")
    for name in set(header):
        if header.count(name) > 1:
            raise TaperarmError(f"{path}: duplicate column {name!r} in the header")
    channels = [c for c in header if c != "t"]
    if not channels:
        raise TaperarmError(f"{path}: only one column: a record needs 't' and an acceleration column (m/s^2)")
    if channel is None:
        if "a" in channels:
            channel = "a"
        elif len(channels) == 1:
            channel = channels[0]
        else:
            raise TaperarmError(f"{path}: several channels ({', '.join(channels)}): choose one with --channel")
    if channel not in channels:
        raise TaperarmError(f"{path}: no channel {channel!r} (the record has {', '.join(channels)})")
    return header.index(channel), channel


def _columns(path: Path, text: str, channel: str | None) -> tuple[str, np.ndarray]:
    """The chosen channel's name and the (N, 2) array of its rows' ``t`` and value
    (:func:`taperarm.core.files.read_csv_columns`: only the two columns are kept, row by row)."""
    chosen = []

    def choose(header):
        index, name = _column_index(path, header, channel)
        chosen.append(name)
        return ("t", name), [header.index("t"), index]

    read = read_csv_columns(path, text, choose, " (remove or repair the row: the record must stay uniformly "
                                                "sampled)")
    if read is None:
        raise TaperarmError(f"{path}: empty record (expected a header 't,a' and one row per sample)")
    return chosen[0], read[2]


def check_uniform(path, t: np.ndarray) -> None:
    """Refuse a time column that is not strictly increasing or not uniformly sampled.

    ``path`` names the file in the message (its rows are then CSV lines, the header being line 1); None for
    arrays (the rows are then sample indices).  The step may vary by :data:`UNIFORM_TOLERANCE` of itself, or
    by the float rounding of times as large as the record's (absolute, e.g. Unix-epoch, times carry only about
    16 significant digits), whichever is larger."""
    t = np.asarray(t, float)
    where = (lambda i: f"line {i + 2}") if path is not None else (lambda i: f"sample {i}")
    prefix = f"{path}: " if path is not None else ""
    dt = np.diff(t)
    bad = np.flatnonzero(~(dt > 0))
    if bad.size:
        i = int(bad[0]) + 1
        raise TaperarmError(f"{prefix}t must increase strictly: {where(i)} has t = {float(t[i])!r} s after "
                            f"t = {float(t[i - 1])!r} s")
    step = float(np.median(dt))  # the typical step: a gap or a drift then shows where it is
    rounding = 8 * np.finfo(float).eps * float(np.max(np.abs(t)))
    off = np.flatnonzero(np.abs(dt - step) > max(UNIFORM_TOLERANCE * step, rounding))
    if off.size:
        i = int(off[0]) + 1
        raise TaperarmError(f"{prefix}non-uniform sampling: {where(i)} is {dt[i - 1]:.6g} s after the previous "
                            f"{'row' if path is not None else 'sample'}, the typical (median) step is {step:.6g} s "
                            "(resample the record to a uniform rate)")


def check_samples(t, signal) -> tuple[np.ndarray, np.ndarray]:
    """``t`` (s) and ``signal`` as float arrays, refused in one line unless they are two 1-D arrays of the same
    length, of at least :data:`MIN_SAMPLES` finite values, ``t`` uniformly sampled
    (:func:`check_uniform`, the check of the record reader)."""
    arrays = []
    for name, x in (("t", t), ("signal", signal)):
        if np.iscomplexobj(x):  # its imaginary part would be dropped
            raise TaperarmError(f"{name} must be real numbers, got complex values {short_repr(x)}")
        try:
            a = np.asarray(x, float)
        except (TypeError, ValueError):
            raise TaperarmError(f"{name} must be an array of numbers, got {short_repr(x)}") from None
        if a.ndim != 1:
            raise TaperarmError(f"{name} must be a 1-D array, got shape {a.shape}")
        check_cap("RECORD_SAMPLES", a.size, f"samples of {name}")
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise TaperarmError(f"{name}[{int(bad[0])}] = {a[bad[0]]} is not a finite number "
                                f"({bad.size} such samples)")
        arrays.append(a)
    t, y = arrays
    if t.size != y.size:
        raise TaperarmError(f"t has {counted(t.size, 'sample')} and signal {y.size}: they must be the same length")
    if t.size < MIN_SAMPLES:
        raise TaperarmError(f"{counted(t.size, 'sample')}: a record needs at least {MIN_SAMPLES}")
    check_uniform(None, t)
    return t, y


def time_snap(t: np.ndarray, x: float) -> float:
    """How near (s) a time ``x`` must be to a sample of ``t`` (increasing, at least 2) to be on it: the snap of
    :mod:`taperarm.core.grid_counts` (:data:`~taperarm.core.grid_counts.COUNT_SNAP` relative) applied to the time
    itself, at least that of one step, and at most :data:`UNIFORM_TOLERANCE` of a step (on absolute, e.g.
    Unix-epoch, times 1e-9 relative is more than a sample, and a relative change of them is a real one).

    A count of samples from the record's first one would not do: a record cut at the stop starts at 3 s, and its
    window 3:7 is sample 0 there, where a relative snap has no magnitude to be relative to."""
    step = float(t[-1] - t[0]) / (t.size - 1)
    return min(COUNT_SNAP * max(abs(float(x)), step), UNIFORM_TOLERANCE * step)


def window_samples(t: np.ndarray, a: float, b: float) -> tuple[int, int]:
    """(first, last): the indices of the first and the last sample of ``t`` (increasing, at least 2) in
    a <= t <= b, both ends included; first > last when none is.

    A window typed in decimals often has its ends on samples (3.5 s on a 1 kHz record is sample 3500), and a
    plain ``t >= a`` then decides by the last bits of a and of t whether that sample is in: a change of 1e-12 of
    the window, of the stop it is computed from or of the time column dropped it (and moved an identified damping
    ratio by 1e-3).  A sample within :func:`time_snap` of an end is on it, and in."""
    first = int(np.searchsorted(t, a - time_snap(t, a), side="left"))
    last = int(np.searchsorted(t, b + time_snap(t, b), side="right")) - 1
    return first, last


def short_repr(x) -> str:
    """``repr(x)``, cut to 40 characters: a value named in a one-line message."""
    text = repr(x)
    return text if len(text) <= 40 else text[:37] + "..."


def read_record(path, channel: str | None = None) -> Record:
    """Read and check one channel of a record (see the module docstring)."""
    path = file_path("record", path)
    if channel is not None and not isinstance(channel, str):
        raise TaperarmError(f"channel must be a column name, got {channel!r}")
    text = read_capped_text(path, "record", "RECORD")
    if not text.replace(",", "").strip():
        raise TaperarmError(f"{path}: empty record (expected a header 't,a' and one row per sample)")
    channel, data = _columns(path, text, channel)
    if data.shape[0] < MIN_SAMPLES:
        raise TaperarmError(f"{path}: {counted(data.shape[0], 'sample')}: a record needs at least {MIN_SAMPLES}")
    check_uniform(path, data[:, 0])
    return Record(str(path), channel, data[:, 0], data[:, 1])
