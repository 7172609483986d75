"""Size caps and sanity checks, applied where the values are born, before any work: a request that would run
for hours or exhaust the memory is refused in one line naming the value, the cap and how to raise it, and a
result that is not a finite number is an error, never printed.

Every cap is a named constant below and can be raised for one run with the environment variable
``TAPERARM_MAX_<NAME>`` (e.g. ``TAPERARM_MAX_STEPS=5000000 taperarm simulate ...``); the caps, what they
protect and the measured costs behind them are in docs/limits-and-errors.md.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from .errors import TaperarmError


#: elements on one link: the round-off of the short elements' stiffness (EI / L^3) grows with the count, and
#: measured on sy1 (exact model, converged to 1e-9 at 50 per link) f1 is off by 1.5e-8 at 200, 1.9e-6 at 500,
#: 8.7e-6 at 1200 and 1.1e-4 at 2000 per link; the stepped model converges as h^2, within 7e-7 at 500
MAX_ELEMENTS = 500
#: links of one arm: each adds a joint and its elements to one banded model
MAX_LINKS = 50
#: time samples of one transient run, (tm + tres) / dt: the recorded history grows with it
MAX_STEPS = 1_000_000
#: time samples x DOFs of one transient run: its run time (~0.5 s per 1e6 on one core)
MAX_STEP_DOFS = 200_000_000
#: samples during the move x DOFs: the inertia loads are held in memory (~120 bytes each)
MAX_LOAD_STEP_DOFS = 10_000_000
#: DOFs of an arm reduced to a Ritz basis (the reduced engine, the optimal-control problem): the basis comes from
#: dense eigen solves in relative coordinates, O(n³) in time and O(n²) in memory (sy1 exact, one reduced move:
#: 902 DOFs 6 s, 1,802 DOFs 37 s and 0.49 GB, 2,402 DOFs 98 s and 0.66 GB); the cap holds sy1 at 500 elements
#: per link (3,002 DOFs)
MAX_REDUCED_DOFS = 3_100
#: poses of one frequency map (one eigen solve each)
MAX_POSES = 10_000
#: poses x DOFs of one frequency map (its run time)
MAX_POSE_DOFS = 20_000_000
#: element counts of one convergence study
MAX_COUNTS = 100
#: Radau intervals of one optimal-control problem (the NLP grows with them; the default is 80)
MAX_INTERVALS = 2_000
#: rows of one saved motion profile
MAX_PROFILE_SAMPLES = 1_000_000
#: bytes of one profile file (read whole before its rows are counted)
MAX_PROFILE_BYTES = 200_000_000
#: rows of one accelerometer record (taperarm identify)
MAX_RECORD_SAMPLES = 10_000_000
#: bytes of one record file (read whole before its rows are counted)
MAX_RECORD_BYTES = 500_000_000
#: rows of one sweep grid
MAX_SWEEP_ROWS = 1_000_000
#: local worker processes (reproduce, sweep --workers): each holds its own models
MAX_WORKERS = 64
#: joint angles and rotations (degrees): ten turns; beyond, a move is no longer a motion of an arm
MAX_ANGLE_DEG = 3600.0
#: time steps per half period of the first mode (T1h / dt), at least: fewer resolve no vibration
MIN_STEPS_PER_T1H = 10
#: time steps per phase of a trapezoid (acceleration, constant speed, deceleration), at least
MIN_STEPS_PER_PHASE = 2


def cap(name: str) -> float:
    """The cap ``MAX_<name>`` of this module, or the value of ``TAPERARM_MAX_<name>`` when it is set."""
    default = globals()[f"MAX_{name}"]
    text = os.environ.get(f"TAPERARM_MAX_{name}")
    if text is None:
        return default
    try:
        value = float(text)
    except ValueError:
        raise TaperarmError(f"TAPERARM_MAX_{name} must be a number, got {text!r}") from None
    if not value > 0:
        raise TaperarmError(f"TAPERARM_MAX_{name} must be > 0, got {text!r}")
    return value


def _number(v: float) -> str:
    return str(int(v)) if float(v).is_integer() and abs(v) < 1e15 else f"{v:.4g}"


def check_cap(name: str, value: float, what: str) -> None:
    """Refuse ``value`` (described by ``what``) above the cap ``name``: one line, value, cap, how to raise it."""
    limit = cap(name)
    if not value <= limit:
        raise TaperarmError(f"{what} = {_number(value)} exceeds the cap of {_number(limit)} "
                            f"(set TAPERARM_MAX_{name} to raise it; see docs/limits-and-errors.md)")


def check_workers(workers: int | None) -> None:
    """Refuse a worker count that is not an integer from 1 to :data:`MAX_WORKERS` (None: all cores)."""
    if workers is None:
        return
    check_integer("workers", workers)
    check_cap("WORKERS", workers, "--workers")


def check_elements(*counts: int, where: str = "") -> None:
    """Refuse element counts (one per link, the shoulder's first) above :data:`MAX_ELEMENTS` (``where``: a prefix
    naming the file, if any)."""
    for i, n in enumerate(counts, start=1):
        check_cap("ELEMENTS", n, f"{where}link{i}.elements")


class OutOfDomain(TaperarmError):
    """A value outside its domain, named by its symbol (``tm``, ``tres``, ``dt``, ``k``); the CLI words the symbol
    as the option that gave the value (``--tm``), see :meth:`named`."""

    def __init__(self, symbol: str, template: str):
        super().__init__(symbol, template)  # both in args: the error survives a worker process (pickle)
        self.symbol, self.template = symbol, template

    def __str__(self) -> str:
        return self.named(self.symbol)

    def named(self, name: str) -> str:
        """The message with the value called ``name``."""
        return self.template.format(name)


#: the values that must be finite and > 0 (:func:`check_positive`): symbol -> (what it is, unit)
POSITIVE = {"tm": ("motion time", " s"), "tres": ("residual window", " s"), "dt": ("time step", " s"),
            "k": ("deceleration multiple", ""), "rate": ("collocation rate", " intervals/s"),
            "sample_rate": ("sample rate", " Hz"), "f1": ("first natural frequency", " Hz")}


def positive_number(value) -> float | None:
    """``value`` as a float when it is a finite number > 0 (or converts to one; not a bool, read as 0 or 1, nor a
    text), else None: the test of :func:`check_positive`, for a check that words its own message."""
    if isinstance(value, (bool, np.bool_, str, bytes)):
        return None
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        return None
    return v if math.isfinite(v) and v > 0 else None


def check_positive(symbol: str, value) -> float:
    """``value`` as a float, refused unless finite and > 0: the one check of the motion time ``tm``, the residual
    window ``tres``, the time step ``dt``, the deceleration multiple ``k``, the collocation ``rate`` and the ``sample_rate``, called where
    each is received."""
    what, unit = POSITIVE[symbol]
    v = positive_number(value)
    if v is None:
        raise OutOfDomain(symbol, f"{what} {{}} must be > 0{unit}, got {value!r}")
    return v


def check_transient_size(tm: float, tres: float, dt: float, n_dofs: int) -> int:
    """Refuse a transient run too long or too large before it allocates: returns its number of samples."""
    tm, tres, dt = check_positive("tm", tm), check_positive("tres", tres), check_positive("dt", dt)
    steps = (tm + tres) / dt
    check_cap("STEPS", steps, f"time samples (tm + tres) / dt = ({tm:g} + {tres:g}) / {dt:g}")
    check_cap("STEP_DOFS", steps * n_dofs, f"time samples x DOFs = {steps:.4g} x {n_dofs}")
    check_cap("LOAD_STEP_DOFS", tm / dt * n_dofs, f"samples during the move x DOFs = {tm / dt:.4g} x {n_dofs}")
    return int(steps) + 1


def check_sample_rate(rate, default: float, tres: float, f1: float, n_dofs: int) -> float:
    """The residual window's sampling rate (Hz): ``rate``, or ``default`` (the system's 1/dt) when it is None.
    A rate given is refused unless finite and > 0 and at least twice the first natural frequency ``f1`` at the
    target pose (fewer samples per period do not resolve the mode the RMS measures: a rate of 1e-3 Hz gave one
    sample); either is refused beyond the caps of the samples it makes over the window ``tres`` (``STEPS``,
    and ``STEP_DOFS`` with the model's ``n_dofs``)."""
    given = rate is not None
    rate = check_positive("sample_rate", rate if given else default)
    if given and not rate >= 2.0 * f1:
        raise OutOfDomain("sample_rate", f"sample rate {{}} must be at least twice f1 = {f1:.4g} Hz (the first mode "
                                         f"at the target pose, which the residual RMS measures), got {rate:g} Hz")
    samples = tres * rate + 1
    check_cap("STEPS", samples, f"residual samples tres x sample rate = {tres:g} x {rate:g}")
    check_cap("STEP_DOFS", samples * n_dofs, f"residual samples x DOFs = {samples:.4g} x {n_dofs}")
    return rate


def check_residual_window(tres: float, t1h: float) -> None:
    """Refuse a residual window shorter than T1h (half a period of the first mode at the target pose): its RMS
    would be the value of one instant of an oscillation (tres = 1e-9 s gave |a(tm)|), not the residual
    vibration."""
    if not tres >= t1h:
        raise OutOfDomain("tres", f"residual window {{}} = {tres:g} s is shorter than T1h = {t1h:.4g} s, half a period "
                                  "of the first mode at the target pose: its RMS would not measure the vibration")


def check_time_step(dt: float, t1h: float, profile=None, scheme: str = "newmark") -> None:
    """Refuse a time step that cannot resolve the first mode (T1h = half its period) or, in the thesis's
    fixed-step ``scheme`` "newmark", a phase of the trapezoid ``profile`` (its ``tacc``, ``tcon``, ``tdec``;
    None for a sampled profile); the converged scheme steps onto every phase boundary by itself."""
    if not (math.isfinite(t1h) and t1h > 0):
        raise TaperarmError(f"half period T1h of the first mode must be > 0 s, got {t1h!r}")
    if dt > t1h / MIN_STEPS_PER_T1H:
        raise TaperarmError(f"time step dt = {dt:g} s is too long for the first mode (T1h = {t1h:.4g} s): "
                            f"at most T1h / {MIN_STEPS_PER_T1H} = {t1h / MIN_STEPS_PER_T1H:.4g} s")
    phases = () if profile is None or scheme != "newmark" else (("acceleration", profile.tacc), ("constant-speed", profile.tcon),
                                         ("deceleration", profile.tdec))
    for name, length in phases:
        if length > 0 and dt > length / MIN_STEPS_PER_PHASE:
            raise TaperarmError(f"time step dt = {dt:g} s is too long for the {name} phase ({length:.4g} s): "
                                f"at most {length / MIN_STEPS_PER_PHASE:.4g} s")


def check_angles(what: str, values_deg) -> None:
    """Refuse joint angles or rotations beyond :data:`MAX_ANGLE_DEG` (or not finite)."""
    for v in values_deg:
        v = float(v)
        if not math.isfinite(v):
            raise TaperarmError(f"{what} must be finite, got {v!r}")
        check_cap("ANGLE_DEG", abs(v), f"{what}: |angle| in degrees")


def check_finite(what: str, *values) -> None:
    """Refuse a result that is not a finite number: garbage is an error, never printed."""

    for v in values:
        if not np.all(np.isfinite(np.asarray(v, float))):
            raise TaperarmError(f"{what} is not a finite number: the input is outside what the model can "
                                "integrate (see docs/limits-and-errors.md)")


def check_integer(what: str, value, minimum: int = 1) -> int:
    """``value`` as an int, refused in one line naming ``what`` unless it is an integer (Python or numpy, not a
    bool) >= ``minimum``: a count (workers, rows per chunk, links) that a float or a text would only break later."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise TaperarmError(f"{what} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def check_flag(what: str, value) -> bool:
    """``value`` as a bool, refused in one line naming ``what`` unless it is True or False (``"no"`` is truthy:
    taken as a flag it would silently mean yes)."""
    if not isinstance(value, (bool, np.bool_)):
        raise TaperarmError(f"{what} must be True or False, got {value!r}")
    return bool(value)


def file_path(what: str, value):
    """``value`` as a :class:`pathlib.Path`, refused in one line naming ``what`` unless it is a text or an
    ``os.PathLike`` (a number or None is no file name)."""
    if not isinstance(value, (str, os.PathLike)) or not str(value):
        raise TaperarmError(f"{what} must be a file path, got {value!r}")
    return Path(value)


def is_real_number(value) -> bool:
    """Whether ``value`` is a real number: a Python or numpy int or float, not a bool (which would be read as 0
    or 1) nor a text."""
    return not isinstance(value, (bool, np.bool_)) and isinstance(value, (int, float, np.integer, np.floating))


def check_real(what: str, value) -> float:
    """``value`` as a float, refused in one line naming ``what`` unless :func:`is_real_number` (inf and NaN pass:
    the caller's range check words them)."""
    if not is_real_number(value):
        raise TaperarmError(f"{what} must be a number, got {value!r}")
    return float(value)


def finite_number(value) -> float | None:
    """``value`` as a float when it is a finite real number (:func:`is_real_number`), else None: the test of a
    check that words its own message."""
    if not is_real_number(value):
        return None
    v = float(value)
    return v if math.isfinite(v) else None
