"""Natural frequencies and damping ratios from the free vibration in one accelerometer channel.

After the stop the joints are at rest, the pose is fixed and the arm rings freely: with Rayleigh damping the
sensor's acceleration is exactly a sum of damped sinusoids (:mod:`taperarm.transient.free_vibration`) plus the
sensor's bias and noise::

    a(t) = c + sum_j exp(-sigma_j s) (A_j cos(w_j s) + B_j sin(w_j s)),   s = t - t0,
    f_j = sqrt(w_j^2 + sigma_j^2) / 2 pi,   zeta_j = sigma_j / sqrt(w_j^2 + sigma_j^2).

:func:`identify_modes` fits that model by nonlinear least squares (:func:`scipy.optimize.least_squares`,
analytic Jacobian, polished by Gauss-Newton steps to the minimum itself: :func:`_polished`), one mode at a time:
the strongest peak of the Welch spectrum (:func:`scipy.signal.welch`) of what the fitted modes leave unexplained
starts a new mode, then all modes are refitted together, until no peak stands above the residual's noise floor.
Each estimate's standard deviation is the linearised one: the covariance s^2 (J^T J)^-1 of the fitted
parameters (s^2 the residual variance), carried to f and zeta; it is computed from the singular values of J
with an explicit rank tolerance, so a parameter the data do not determine gets an infinite variance (and its
mode is dropped), never a zero one.  The signal is divided by its largest magnitude before the fit (the results
do not depend on its units or scale) and evaluated at the uniform times i/rate from the window's start
(absolute, e.g. Unix-epoch, times carry only their float rounding).

A record is only accepted as a free vibration when the fitted modes explain at least
:data:`MIN_EXPLAINED` of the window's variance about its mean: a ringing arm is mostly its decaying modes,
while a damped sinusoid fitted to coloured noise (whose spectrum has peaks high above its median) explains
a small part of it (measured: docs/identify.md).

Why this and not a modal-analysis library: pyOMA2 (SSI-cov/SSI-dat) and koma (cov-SSI) are operational
modal analysis for ambient (random-input) multi-channel data; on one free-decay channel their
covariance-driven SSI is less accurate than the least-squares fit of the exact model (measured: docs/identify.md)
and they pull in heavy dependencies; sdypy-EMA's LSCF needs FRFs (input and output).  The exact model of a
free decay is small enough to fit directly.

:func:`find_free_vibration` locates the free vibration after the stop when the record does not say where it is.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.optimize
import scipy.signal

from taperarm.core.errors import TaperarmError, counted
from taperarm.core.grid_counts import floor_count
from taperarm.core.limits import finite_number, positive_number
from taperarm.measured.records import MIN_SAMPLES, check_samples, check_uniform, short_repr as _short, \
    window_samples


#: a spectral peak counts as a mode when it stands this many times above the noise floor (the median PSD)
PEAK_FACTOR = 30.0
#: most modes one record is fitted with
MAX_MODES = 8
#: the window must hold this many periods of the lowest mode
MIN_PERIODS = 3.0
#: a fitted mode is kept when its amplitude is this many standard deviations above zero
MIN_AMPLITUDE_SIGMAS = 5.0
#: float precision of a signal divided by its largest magnitude (rms of the rounding of its numbers, generous)
PRECISION = 4 * np.finfo(float).eps
#: least fraction of the window's variance (about its mean) the fitted modes must explain
MIN_EXPLAINED = 0.5
#: singular values of the column-scaled Jacobian below this fraction of the largest are directions the data do
#: not determine (numpy's default rank tolerance for a matrix of up to 10^4 rows)
RANK_RCOND = 1e4 * np.finfo(float).eps


@dataclass(frozen=True)
class Mode:
    frequency_hz: float  #: undamped natural frequency
    damping_ratio: float
    frequency_std_hz: float
    damping_std: float
    amplitude: float  #: m/s^2 at the window's start

    def as_json(self) -> dict:
        return {"frequency_hz": self.frequency_hz, "damping_ratio": self.damping_ratio,
                "frequency_std_hz": self.frequency_std_hz, "damping_std": self.damping_std}


@dataclass(frozen=True)
class Identification:
    modes: list[Mode]  #: ascending frequency
    bias: float  #: m/s^2
    noise_rms: float  #: RMS of the fit residual (m/s^2)
    window: tuple[float, float]  #: s
    sample_rate: float  #: Hz
    fitted: np.ndarray = field(repr=False)  #: the model over the window's samples
    warnings: tuple[str, ...] = ()


def welch_spectrum(signal: np.ndarray, sample_rate: float) -> tuple[np.ndarray, np.ndarray]:
    """Welch PSD ((m/s^2)^2/Hz) with segments of about a quarter of the record (a power of two); ``signal`` a 1-D
    array of at least 2 finite numbers, ``sample_rate`` (Hz) finite and > 0."""
    rate = positive_number(sample_rate)
    if rate is None:
        raise TaperarmError(f"sample_rate must be a finite number > 0 Hz, got {_short(sample_rate)}")
    signal = _signal_array(signal)
    n = signal.size
    nperseg = int(min(n, max(256, 2 ** int(np.floor(np.log2(max(n // 4, 1)))))))
    return scipy.signal.welch(signal - np.mean(signal), fs=rate, nperseg=nperseg)


def _signal_array(signal) -> np.ndarray:
    """``signal`` as a 1-D float array of at least 2 finite numbers, refused in one line otherwise."""
    if isinstance(signal, (str, bytes)) or np.iscomplexobj(signal):
        signal = None
    else:
        try:
            signal = np.asarray(signal, float)
        except (TypeError, ValueError):
            signal = None
    if signal is None or signal.ndim != 1 or signal.size < 2 or not np.all(np.isfinite(signal)):
        raise TaperarmError("signal must be a 1-D array of at least 2 finite numbers")
    return signal


def _basis(s: np.ndarray, omega: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Columns [1, e cos, e sin per mode] at the times ``s``."""
    e = np.exp(-np.outer(s, sigma))
    cols = [np.ones_like(s)]
    for j in range(omega.size):
        cols += [e[:, j] * np.cos(omega[j] * s), e[:, j] * np.sin(omega[j] * s)]
    return np.column_stack(cols)


def _model(p: np.ndarray, s: np.ndarray) -> np.ndarray:
    m = (p.size - 1) // 4
    w, sig, ab = p[1:1 + m], p[1 + m:1 + 2 * m], p[1 + 2 * m:]
    return _basis(s, w, sig) @ np.concatenate([[p[0]], ab])


def _jacobian(p: np.ndarray, s: np.ndarray) -> np.ndarray:
    m = (p.size - 1) // 4
    w, sig, ab = p[1:1 + m], p[1 + m:1 + 2 * m], p[1 + 2 * m:].reshape(m, 2)
    J = np.empty((s.size, p.size))
    J[:, 0] = 1.0
    for j in range(m):
        e = np.exp(-sig[j] * s)
        c, sn = e * np.cos(w[j] * s), e * np.sin(w[j] * s)
        a, b = ab[j]
        J[:, 1 + j] = s * (-a * sn + b * c)
        J[:, 1 + m + j] = -s * (a * c + b * sn)
        J[:, 1 + 2 * m + 2 * j] = c
        J[:, 2 + 2 * m + 2 * j] = sn
    return J


def _fit(s: np.ndarray, y: np.ndarray, omega: np.ndarray, sigma: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """Least-squares parameters [c, w.., sigma.., (A, B)..] from the starting ``omega``, ``sigma`` (the linear
    ones solved for them first); ``keep`` masks out samples (clipped ones)."""
    B = _basis(s[keep], omega, sigma)
    lin = np.linalg.lstsq(B, y[keep], rcond=None)[0]
    p0 = np.concatenate([[lin[0]], omega, sigma, lin[1:]])
    res = scipy.optimize.least_squares(lambda p: _model(p, s[keep]) - y[keep], p0,
                                       jac=lambda p: _jacobian(p, s[keep]), method="lm", x_scale="jac")
    return _polished(res.x, s[keep], y[keep])


#: Gauss-Newton steps after the Levenberg-Marquardt solve (:func:`_polished`), at most
POLISH_STEPS = 12
#: ... the first at most this fraction of the parameters (of 1 for those below 1): a larger one means the solve
#: had not converged, and the polish is not tried
POLISH_LIMIT = 1e-4


def _polished(p: np.ndarray, s: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The least-squares parameters ``p`` refined by Gauss-Newton steps J d = -r while the steps contract, until
    one is below 1e-14 of p.

    Levenberg-Marquardt stops when a step changes the sum of squares or the parameters by less than 1e-8
    relative, so where it stops depends on the path: started from another zeta the same record's damping ratios
    came out 2e-7 apart, and a change of 1e-12 of the record that ends the iterations one step earlier or later
    moves them by that much.  The Gauss-Newton equations J^T r = 0 are met to round-off instead, whatever the
    path (the same fit from those starts agrees to ~1e-15).  A step that does not contract, or a first step
    above :data:`POLISH_LIMIT`, ends the polish (the last point stands)."""
    largest = POLISH_LIMIT
    for _ in range(POLISH_STEPS):
        J = _jacobian(p, s)
        norms = np.sqrt(np.sum(J**2, axis=0))
        norms = np.where(norms > 0, norms, 1.0)
        step = -np.linalg.lstsq(J / norms, _model(p, s) - y, rcond=None)[0] / norms
        size = float(np.max(np.abs(step) / np.maximum(1.0, np.abs(p))))
        if not (np.isfinite(size) and size <= largest):
            break
        p, largest = p + step, size
        if size <= 1e-14:
            break
    return p


def _mode_estimates(p: np.ndarray, s: np.ndarray, y: np.ndarray, keep: np.ndarray):
    """(f, zeta, f_std, zeta_std, amplitude, amplitude_std) per mode, and the residual RMS."""
    m = (p.size - 1) // 4
    r = _model(p, s[keep]) - y[keep]
    dof = max(r.size - p.size, 1)
    var = float(r @ r) / dof
    cov = var * _parameter_covariance(_jacobian(p, s[keep]))
    out = []
    for j in range(m):
        w, sig = p[1 + j], p[1 + m + j]
        a, b = p[1 + 2 * m + 2 * j], p[2 + 2 * m + 2 * j]
        wn = np.hypot(w, sig)
        iw, isg = 1 + j, 1 + m + j
        C = cov[np.ix_([iw, isg], [iw, isg])]
        g_f = np.array([w, sig]) / wn / (2 * np.pi)
        g_z = np.array([-sig * w, w * w]) / wn**3
        amp = np.hypot(a, b)
        ia, ib = 1 + 2 * m + 2 * j, 2 + 2 * m + 2 * j
        Ca = cov[np.ix_([ia, ib], [ia, ib])]
        g_a = np.array([a, b]) / max(amp, 1e-300)
        out.append((wn / (2 * np.pi), sig / wn, _std(g_f, C), _std(g_z, C), amp, _std(g_a, Ca)))
    return out, float(np.sqrt(np.mean(r**2)))


def _parameter_covariance(J: np.ndarray) -> np.ndarray:
    """(J^T J)^-1 from the SVD of J with its columns scaled to unit norm (the rank decision then does not depend
    on the parameters' units), with +inf on the diagonal of every parameter the data do not determine: a zero
    column, or a component along a singular direction below :data:`RANK_RCOND` (a pseudo-inverse would give
    such a parameter a variance of 0, i.e. report it as exactly known)."""
    norms = np.sqrt(np.sum(J**2, axis=0))
    _, S, Vt = np.linalg.svd(J / np.where(norms > 0, norms, 1.0), full_matrices=False)
    determined = S > RANK_RCOND * S[0]
    V = Vt.T
    cov = (V[:, determined] / S[determined] ** 2) @ V[:, determined].T / np.outer(
        np.where(norms > 0, norms, 1.0), np.where(norms > 0, norms, 1.0))
    in_null = np.sqrt(np.sum(V[:, ~determined] ** 2, axis=1)) > np.sqrt(np.finfo(float).eps)
    undetermined = in_null | (norms == 0)
    cov[undetermined, :] = 0.0
    cov[:, undetermined] = 0.0
    cov[undetermined, undetermined] = np.inf
    return cov


def _std(g: np.ndarray, C: np.ndarray) -> float:
    """sqrt(g^T C g); +inf when g involves a parameter of infinite variance."""
    inf = np.isinf(np.diag(C))
    if np.any(inf & (g != 0)):
        return float("inf")
    ok = ~inf
    return float(np.sqrt(max(g[ok] @ C[np.ix_(ok, ok)] @ g[ok], 0.0)))


def _band(f: np.ndarray, fmax: float) -> np.ndarray:
    """Mask of the Welch frequencies ``f`` (k times the resolution f[1]) in 0 < f <= ``fmax``.  The last bin
    is a count, ``floor(fmax / f[1])`` of :mod:`taperarm.core.grid_counts`: an fmax typed on a bin (62.5 Hz at
    1 kHz, 1024 samples a segment) keeps that bin under round-off, and the band's median (the noise floor)
    with it."""
    k = np.arange(f.size)
    return (k > 0) & (k <= floor_count(fmax / f[1])) if f.size > 1 else np.zeros(f.size, bool)


def _strongest_peak(residual: np.ndarray, rate: float, fmax: float, taken: np.ndarray, spacing: float):
    """Frequency (Hz) of the strongest Welch peak above the noise floor, away from ``taken``; or None.

    ``residual`` is in units of the signal's largest magnitude; the floor is the median PSD, or the PSD of
    white noise at the float precision of such a signal (:data:`PRECISION`) when that is higher: a residual at
    the rounding of the numbers holds no mode."""
    f, P = welch_spectrum(residual, rate)
    band = _band(f, fmax)
    floor = max(float(np.median(P[band])), 2 * PRECISION**2 / rate)
    peaks, _ = scipy.signal.find_peaks(np.where(band, P, 0.0))
    peaks = [i for i in peaks if P[i] > PEAK_FACTOR * floor and np.all(np.abs(taken - f[i]) > spacing)]
    if not peaks:
        return None
    i = max(peaks, key=lambda i: P[i])
    if 0 < i < f.size - 1:  # parabolic interpolation of the log peak
        la, lb, lc = np.log(P[i - 1:i + 2])
        d = 0.5 * (la - lc) / (la - 2 * lb + lc) if la - 2 * lb + lc < 0 else 0.0
        return float(f[i] + d * (f[1] - f[0]))
    return float(f[i])


def identify_modes(t: np.ndarray, signal: np.ndarray, max_modes: int = MAX_MODES, fmax: float | None = None,
                   keep: np.ndarray | None = None, initial_zeta: float = 0.01) -> Identification:
    """Modes in the free vibration ``signal`` sampled at the uniform times ``t`` (the window after the stop).

    ``fmax``: the highest frequency searched (default 0.45 x the sampling rate); ``keep``: the samples that
    enter the fit (default all; the clipped ones are left out).  Refuses (TaperarmError) samples that are not
    finite, uniform and at least :data:`~taperarm.measured.records.MIN_SAMPLES`, a constant signal, and a
    window whose fitted modes do not explain :data:`MIN_EXPLAINED` of its variance."""
    t, y = check_samples(t, signal)
    max_modes = _check_max_modes(max_modes)
    fmax = _check_positive(fmax, "fmax")
    zeta = positive_number(initial_zeta)
    if zeta is None or not zeta < 1:
        raise TaperarmError(f"initial_zeta must be a damping ratio, a number in (0, 1), got {_short(initial_zeta)}")
    rate = sample_rate(t)
    s = np.arange(t.size) / rate  # the uniform times (t is checked uniform); t - t[0] keeps t's float rounding
    keep = np.ones(t.size, bool) if keep is None else np.asarray(keep)
    if keep.dtype != bool or keep.shape != t.shape:  # indices or 0/1 weights would be read as another mask
        raise TaperarmError(f"keep must be a mask of {counted(t.size, 'boolean')}, one per sample, got "
                            f"{'shape ' + str(keep.shape) if keep.dtype == bool else 'dtype ' + str(keep.dtype)}")
    if keep.sum() < MIN_SAMPLES:
        raise TaperarmError(f"{int(keep.sum())} of {keep.size} samples enter the fit: at least {MIN_SAMPLES} needed")
    if np.ptp(y[keep]) == 0:
        raise TaperarmError(f"the signal is constant ({y[keep][0]:.6g} m/s^2) over its {int(keep.sum())} samples: "
                            "no vibration to identify")
    scale = float(np.max(np.abs(y[keep])))
    y = y / scale  # every step below is then free of the signal's units and scale (no overflow of y^2)
    fmax = 0.45 * rate if fmax is None else min(fmax, 0.5 * rate)
    freqs = welch_spectrum(y, rate)[0]
    if not np.any(_band(freqs, fmax)):
        raise TaperarmError(f"fmax {fmax:.4g} Hz is below the window's frequency resolution ({freqs[1]:.4g} Hz, "
                            f"{t[-1] - t[0]:.4g} s): no frequency to search; a longer window or a higher fmax")
    spacing = 2.0 * rate / max(freqs.size * 2 - 2, 1)  # two Welch bins
    omega, sigma = np.empty(0), np.empty(0)
    p = np.array([np.mean(y[keep])])
    while omega.size < max_modes:
        resid = np.where(keep, y - _model(p, s), 0.0)
        f0 = _strongest_peak(resid, rate, fmax, omega / (2 * np.pi), spacing)
        if f0 is None:
            break
        w0 = 2 * np.pi * f0
        omega, sigma = np.append(omega, w0), np.append(sigma, zeta * w0)
        p = _fit(s, y, omega, sigma, keep)
        m = omega.size
        omega, sigma = p[1:1 + m], p[1 + m:1 + 2 * m]
    if omega.size == 0:
        raise TaperarmError("no free vibration found in the window: no spectral peak stands above the noise "
                            f"floor below {fmax:.4g} Hz")
    # drop modes the data do not support (amplitude within noise or undetermined, growing or not oscillating),
    # refit the rest
    while True:
        est, rms = _mode_estimates(p, s, y, keep)
        m = len(est)
        good = [j for j, e in enumerate(est) if e[4] > MIN_AMPLITUDE_SIGMAS * e[5] and 0 < e[1] < 1
                and np.isfinite(e[2]) and np.isfinite(e[3]) and 0 < p[1 + j] < np.pi * rate]
        if len(good) == m or not good:
            break
        p = _fit(s, y, p[1:1 + m][good], p[1 + m:1 + 2 * m][good], keep)
    if not good:
        raise TaperarmError("no free vibration found in the window: no fitted mode stands above the noise")
    order = np.argsort([e[0] for e in est])
    r = (_model(p, s) - y)[keep]
    centred = y[keep] - np.mean(y[keep])
    explained = 1.0 - float(r @ r) / float(centred @ centred)
    if explained < MIN_EXPLAINED:
        found = ", ".join(f"{est[j][0]:.4g}" for j in order)
        raise TaperarmError(f"no free vibration found in the window: the damped sinusoids fitted ({found} Hz) "
                            f"explain {100 * explained:.3g} % of its variance, a free vibration at least "
                            f"{100 * MIN_EXPLAINED:g} %: noise, not an arm ringing after a stop")
    modes = [Mode(est[j][0], est[j][1], est[j][2], est[j][3], est[j][4] * scale) for j in order]
    return Identification(modes, float(p[0]) * scale, rms * scale, (float(t[0]), float(t[-1])), rate,
                          _model(p, s) * scale)


def sample_rate(t: np.ndarray) -> float:
    """Hz: 1 / the slope of the least-squares line through the uniform times ``t``, which averages out their
    rounding (on absolute times it is most of the end-to-end step's error).  ``t``: at least 2 finite times,
    strictly increasing and uniform (:func:`~taperarm.measured.records.check_uniform`)."""
    try:
        t = None if isinstance(t, (str, bytes)) or np.iscomplexobj(t) else np.asarray(t, float)
    except (TypeError, ValueError):
        t = None
    if t is None or t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)):
        raise TaperarmError("a sampling rate needs at least 2 sample times, finite numbers in a 1-D array")
    check_uniform(None, t)
    i = np.arange(t.size) - 0.5 * (t.size - 1)
    return float((i @ i) / (i @ (t - t[0])))


def _check_positive(value, name: str) -> float | None:
    """None, or ``value`` as a finite float > 0 (the test of :func:`taperarm.core.limits.check_positive`), refused
    in one line naming ``name``."""
    if value is None:
        return None
    v = positive_number(value)
    if v is None:
        raise TaperarmError(f"{name} must be a finite number > 0, got {_short(value)}")
    return v


def _check_max_modes(value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 1 <= value <= MAX_MODES:
        raise TaperarmError(f"max_modes must be an integer 1 to {MAX_MODES}, got {_short(value)}")
    return int(value)


def dominant_frequency(signal: np.ndarray, sample_rate: float) -> float:
    """Frequency (Hz) of the largest Welch peak of ``signal``."""
    f, P = welch_spectrum(signal, sample_rate)
    return float(f[1 + int(np.argmax(P[1:]))])


def find_free_vibration(t: np.ndarray, signal: np.ndarray) -> float:
    """Start (s) of the free vibration after the stop, from the record alone.

    After the stop the vibration only decays; while the joints move it is driven.  The envelope (the RMS over
    one period of the dominant mode of the record's second half) therefore peaks about half a period after the
    stop; the free vibration is taken from one period after the stop on (the envelope's peak plus half a
    period), which leaves the settling of the fast modes out.  The signal is scaled by its largest magnitude
    first, so that its squares neither overflow nor underflow.  ``t`` and ``signal`` are checked as by
    :func:`check_samples`; a constant signal has no free vibration."""
    t, signal = check_samples(t, signal)
    if np.ptp(signal) == 0:
        raise TaperarmError(f"the record is constant ({signal[0]:.6g} m/s^2): no vibration to identify")
    rate = (t.size - 1) / (t[-1] - t[0])
    signal = signal / max(float(np.max(np.abs(signal))), np.finfo(float).tiny)
    half = signal[signal.size // 2:]
    period = max(3, int(round(rate / dominant_frequency(half, rate))))
    centred = signal - np.median(half)
    envelope = np.sqrt(np.convolve(centred**2, np.ones(period) / period, mode="same"))
    start = min(int(np.argmax(envelope)) + period // 2, t.size - 1)
    return float(t[start])


def clipped_samples(signal: np.ndarray) -> np.ndarray:
    """Mask of the samples at a flat top: the record's extreme value held in runs at two or more peaks, or in
    one run of :data:`CLIP_RUN` samples (a sensor at the end of its range); all False when there is none.
    ``signal``: a 1-D array of numbers (NaN is no extreme value: refused)."""
    try:
        signal = None if isinstance(signal, (str, bytes)) or np.iscomplexobj(signal) else np.asarray(signal, float)
    except (TypeError, ValueError):
        signal = None
    if signal is None or signal.ndim != 1 or np.any(np.isnan(signal)):
        raise TaperarmError("signal must be a 1-D array of numbers, none of them NaN")
    mask = np.zeros(signal.size, bool)
    if signal.size == 0:
        return mask
    for extreme in (signal.max(), signal.min()):
        at = signal == extreme
        edges = np.diff(np.concatenate([[0], at.astype(np.int8), [0]]))
        starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        lengths = ends - starts
        runs = lengths >= 2
        if (runs.sum() >= 2 and at.sum() >= 4) or lengths.max() >= CLIP_RUN:
            mask |= at
    return mask


#: one flat run of this many samples at the extreme value is clipping
CLIP_RUN = 8


def check_window_length(window: tuple[float, float], lowest_hz: float) -> None:
    """Refuse a window shorter than :data:`MIN_PERIODS` periods of the lowest mode (``lowest_hz`` finite and > 0)."""
    lowest_hz = _check_positive(lowest_hz, "lowest_hz")
    window = _check_window(window)
    if window is None or lowest_hz is None:
        raise TaperarmError(f"a window (A, B) and the lowest mode's frequency are needed, got {window!r} and "
                            f"{lowest_hz!r}")
    length = window[1] - window[0]
    if length * lowest_hz < MIN_PERIODS:
        raise TaperarmError(f"window {_time(window[0])}:{_time(window[1])} s ({length:.4g} s) is shorter than "
                            f"{MIN_PERIODS:g} periods of the lowest mode ({lowest_hz:.4g} Hz: "
                            f"{MIN_PERIODS / lowest_hz:.4g} s): record longer after the stop")


def check_sample_rate(sample_rate: float, highest_hz: float, what: str) -> None:
    """Refuse a sampling rate below twice the highest frequency requested (``what`` names it); both finite
    and > 0."""
    if positive_number(sample_rate) is None:
        raise TaperarmError(f"sampling rate must be a finite number > 0 Hz, got {_short(sample_rate)}")
    if positive_number(highest_hz) is None:
        raise TaperarmError(f"{what} must be a finite number > 0 Hz, got {_short(highest_hz)}")
    if sample_rate < 2 * highest_hz:
        raise TaperarmError(f"sampling rate {sample_rate:.6g} Hz is below twice the highest mode requested "
                            f"({what} = {highest_hz:.6g} Hz): it aliases; record at least {2 * highest_hz:.6g} Hz")


def check_lowest_mode(sample_rate: float, lowest_hz: float, what: str) -> None:
    """Refuse a lowest expected mode ``lowest_hz`` (``what`` names it) at or above the Nyquist frequency of a
    record sampled at ``sample_rate``: the record cannot show that mode, and what it does show is another one
    or an alias.  Both finite and > 0."""
    if positive_number(sample_rate) is None:
        raise TaperarmError(f"sampling rate must be a finite number > 0 Hz, got {_short(sample_rate)}")
    if positive_number(lowest_hz) is None:
        raise TaperarmError(f"{what} must be a finite number > 0 Hz, got {_short(lowest_hz)}")
    nyquist = 0.5 * float(sample_rate)
    if not lowest_hz < nyquist:
        raise TaperarmError(f"{what} = {lowest_hz:.6g} Hz is not below the record's Nyquist frequency {nyquist:.6g} Hz "
                            f"(sampled at {float(sample_rate):.6g} Hz): the record cannot show that mode")


def parse_window(text: str | None, what: str = "--window") -> tuple[float, float] | None:
    """``"A:B"`` (s) -> (A, B), two finite times A < B; None stays None (no window given)."""
    if text is None:
        return None
    try:
        a, b = (float(x) for x in str(text).split(":"))
    except ValueError:
        raise TaperarmError(f"{what} must be 'A:B' in seconds, got {text!r}") from None
    if not (a < b and np.isfinite(a) and np.isfinite(b)):
        raise TaperarmError(f"{what} must be two finite times A < B (s), got {text!r}")
    return (a, b)


def identify_record(t: np.ndarray, signal: np.ndarray, window: tuple[float, float] | None = None,
                    after: float | None = None, max_modes: int = MAX_MODES, fmax: float | None = None,
                    lowest_hz: float | None = None) -> Identification:
    """:func:`identify_modes` on the free vibration of a whole record: the samples in ``window`` (s, both
    ends included, a sample within round-off of an end on it: :func:`~taperarm.measured.records.window_samples`),
    or from ``after`` on, or from :func:`find_free_vibration` on.  ``lowest_hz``: the lowest
    mode expected (from a model), for the window-length check before the fit; refused at or above the record's
    Nyquist frequency (:func:`check_lowest_mode`).  Clipped samples are left out of
    the fit and reported in the warnings.  Bad arguments (see :func:`check_samples`; ``window`` not two finite
    times A < B, ``after`` not finite, ``fmax`` or ``lowest_hz`` not finite and > 0, ``max_modes`` not 1 to
    :data:`MAX_MODES`) are one-line TaperarmErrors naming the value."""
    t, signal = check_samples(t, signal)
    max_modes = _check_max_modes(max_modes)
    fmax = _check_positive(fmax, "fmax")
    lowest_hz = _check_positive(lowest_hz, "lowest_hz")
    window = _check_window(window)
    if after is not None:
        value, after = after, finite_number(after)
        if after is None:
            raise TaperarmError(f"after must be a finite time (s), got {_short(value)}")
    if np.ptp(signal) == 0:
        raise TaperarmError(f"the record is constant ({signal[0]:.6g} m/s^2): no vibration to identify")
    rate = sample_rate(t)
    if fmax is not None:
        check_sample_rate(rate, fmax, "--fmax")
    if lowest_hz is not None:
        check_lowest_mode(rate, lowest_hz, "lowest_hz")
    if window is None:
        start = find_free_vibration(t, signal) if after is None else after
        if after is None and start >= t[-1]:
            raise TaperarmError("no free vibration found in the record: its vibration envelope peaks at its end "
                                f"(t = {_time(t[-1])} s); give the window after the stop with --window/--after")
        window = (start, float(t[-1]))
    a, b = window
    # within half a step of the record at either end (a window typed to the record's first or last time, or
    # 1e-12 beyond it, is inside); its samples by window_samples: an end on a sample keeps it under round-off
    half = 0.5 * float(t[-1] - t[0]) / (t.size - 1)
    if not (t[0] - half <= a < b <= t[-1] + half):
        raise TaperarmError(f"window {_time(a)}:{_time(b)} s is not inside the record ({_time(t[0])} to "
                            f"{_time(t[-1])} s)")
    first, last = window_samples(t, a, b)
    tw, yw = t[first:last + 1], signal[first:last + 1]
    if tw.size < 16:
        raise TaperarmError(f"window {_time(a)}:{_time(b)} s holds {counted(tw.size, 'sample')}: no free vibration "
                            "after the stop to identify")
    span = (float(tw[0]), float(tw[-1]))
    if lowest_hz is not None:
        check_window_length(span, lowest_hz)
    if np.ptp(yw) == 0:
        raise TaperarmError(f"the signal is constant ({yw[0]:.6g} m/s^2) over the window {_time(span[0])}:"
                            f"{_time(span[1])} s: no vibration to identify")
    keep = ~clipped_samples(yw)
    warnings = []
    if not keep.all():
        warnings.append(f"{int((~keep).sum())} samples clipped at the sensor's range ({yw[~keep].max():.6g} or "
                        f"{yw[~keep].min():.6g} m/s^2) were left out of the fit")
        if keep.sum() < 0.5 * keep.size:
            raise TaperarmError(f"{int((~keep).sum())} of {keep.size} samples in the window are clipped at the "
                                "sensor's range: too few left to identify")
    result = identify_modes(tw, yw, max_modes, fmax, keep)
    check_window_length(span, result.modes[0].frequency_hz)
    return Identification(result.modes, result.bias, result.noise_rms, span, rate, result.fitted,
                          tuple(warnings))


def _check_window(window) -> tuple[float, float] | None:
    """None, or ``window`` as two finite times A < B (s); text 'A:B' is :func:`parse_window`'s."""
    if window is None:
        return None
    if isinstance(window, str):
        raise TaperarmError(f"window must be two times (A, B) in s, got the text {window!r} "
                            "(parse_window turns 'A:B' into them)")
    try:
        a, b = (finite_number(x) for x in window)
    except (TypeError, ValueError):
        raise TaperarmError(f"window must be two times (A, B) in s, got {_short(window)}") from None
    if not (a is not None and b is not None and a < b):
        raise TaperarmError(f"window must be two finite times A < B (s), got {_short(window)}")
    return (a, b)


def _time(x: float) -> str:
    """A time (s) with enough digits to tell samples apart also on absolute (e.g. Unix-epoch) times."""
    return f"{float(x):.13g}"
