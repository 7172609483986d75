"""Figures of the transient analysis (thesis Figs. 5.x): the sensor signal and RMS against k."""
from __future__ import annotations

import numpy as np

from taperarm.core.errors import TaperarmError
from taperarm.core.files import atomic_path, check_output_path
from taperarm.core.limits import check_finite, file_path, positive_number
from taperarm.measured.compare import Comparison
from taperarm.measured.identify import Identification, welch_spectrum
from taperarm.measured.records import Record, short_repr
from taperarm.transient.simulation import TransientResult

#: the figure formats, from the path's suffix
SUFFIXES = (".png", ".pdf", ".svg")


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    # imported on first use: keeps matplotlib off the start-up path of every command that draws nothing
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path, dpi: int = 100, rect=None) -> None:
    """Lay out ``fig``, write it to ``path`` atomically (the format from the suffix: png, pdf or svg, refused
    otherwise; not over a file taperarm did not write, :func:`taperarm.core.files.check_output_path`) and close
    it."""
    import matplotlib.pyplot as plt  # already loaded by pyplot(); the name only

    try:
        path = check_output_path(file_path("plot file", path), "plot file", suffixes=SUFFIXES)
        fig.tight_layout(**({} if rect is None else {"rect": rect}))
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=path.suffix[1:].lower(), dpi=dpi)
    finally:
        plt.close(fig)


def plot_signal(result, path) -> None:
    """Above: the whole sensor acceleration with the stop marked; below: the residual window; RMS in the
    caption (as the listings' figure 1)."""
    if not isinstance(result, TransientResult):
        raise TaperarmError(f"plot_signal takes a TransientResult, got {type(result).__name__}")
    check_finite("the sensor signal", result.signal)
    plt = pyplot()
    first, last = result.window
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharey=True)
    ax1.plot(result.t, result.signal, color="tab:red", lw=1)
    ax1.axvline(result.tm, color="k", ls="--", lw=1, label=f"stop, tm = {result.tm:g} s")
    ax1.set_ylabel("acceleration (m/s$^2$)")
    ax1.legend(loc="upper right")
    s = result.summary()
    what = (f"case {s['case']}, tdec = {result.profile.tdec / result.t1h:g} T1h" if result.profile is not None
            else f"{s['case']}{'' if s['motion'] == s['case'] else ' (' + s['motion'] + ')'}, tm = {result.tm:g} s")
    ax1.set_title(f"{s['system']} {s['model']}{' --thesis' if s['thesis'] else ''}, {what}")
    ax2.plot(result.t[first:last + 1], result.signal[first:last + 1], color="k", lw=1)
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("acceleration (m/s$^2$)")
    fig.text(0.5, 0.005, f"residual vibration RMS = {result.rms_residual:.4f} m/s$^2$", ha="center")
    save_figure(fig, path, rect=(0, 0.03, 1, 1))


def plot_table(table: dict, path, title: str = "") -> None:
    """RMS residual against k for every case (Figs. 5.21-5.22)."""
    if not isinstance(table, dict) or not table or not all(np.size(row) for row in table.values()):
        raise TaperarmError(f"plot_table takes a non-empty {{case: [RMS for k = 1, 2, ...]}}, got {table!r}")
    check_finite("the RMS residuals of the table", *table.values())
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    for name, row in table.items():
        ax.plot(np.arange(1, len(row) + 1), row, marker="o", label=name)
    ax.set_xlabel("k (tdec = k T1h)")
    ax.set_ylabel("RMS residual (m/s$^2$)")
    ax.set_xticks(range(1, max(len(r) for r in table.values()) + 1))
    ax.set_title(title)
    ax.legend()
    save_figure(fig, path)


def _check_record(record) -> None:
    if not isinstance(record, Record):
        raise TaperarmError(f"record must be a Record (taperarm.measured.records.read_record), got "
                            f"{short_repr(record)}")


def plot_identification(record, result, path, model_hz=None) -> None:
    """Above: the record with the analysed window shaded; below: the window's Welch PSD with the identified
    modes (and, given ``model_hz``, the model's frequencies) marked.  ``record``: a
    :class:`~taperarm.measured.records.Record`, ``result``: its :class:`~taperarm.measured.identify.Identification`,
    ``model_hz``: None or frequencies (Hz), each finite and > 0."""
    _check_record(record)
    if not isinstance(result, Identification):
        raise TaperarmError(f"plot_identification takes an Identification (taperarm.measured.identify."
                            f"identify_record) as result, got {short_repr(result)}")
    if model_hz is not None:
        if isinstance(model_hz, (str, bytes)) or not np.iterable(model_hz):
            raise TaperarmError(f"model_hz must be a list of frequencies (Hz), got {short_repr(model_hz)}")
        model_hz = list(model_hz)
        bad = [f for f in model_hz if positive_number(f) is None]
        if bad:
            raise TaperarmError(f"model_hz must be frequencies, finite numbers > 0 Hz, got {short_repr(bad[0])}")
        model_hz = [float(f) for f in model_hz]
    plt = pyplot()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6.5))
    ax1.plot(record.t, record.acceleration, color="k", lw=0.6)
    ax1.axvspan(*result.window, color="tab:blue", alpha=0.15, label="free vibration analysed")
    ax1.set_xlabel("time (s)")
    ax1.set_ylabel(f"{record.channel} (m/s$^2$)")
    ax1.legend(loc="upper right")
    ax1.set_title(f"{record.path}: {record.t.size} samples at {result.sample_rate:g} Hz")
    sel = (record.t >= result.window[0]) & (record.t <= result.window[1])
    f, P = welch_spectrum(record.acceleration[sel], result.sample_rate)
    ax2.semilogy(f[1:], P[1:], color="k", lw=0.8, label="Welch PSD of the window")
    for j, m in enumerate(result.modes):
        ax2.axvline(m.frequency_hz, color="tab:red", lw=1,
                    label=f"identified {m.frequency_hz:.4f} Hz, $\\zeta$ = {m.damping_ratio:.4f}")
    for j, fm in enumerate(model_hz or []):
        ax2.axvline(fm, color="tab:green", ls="--", lw=1, label="model" if j == 0 else None)
    ax2.legend(loc="upper right", fontsize=8)
    top = max([m.frequency_hz for m in result.modes] + list(model_hz or []), default=result.sample_rate) * 1.5
    ax2.set_xlim(0, min(top, result.sample_rate / 2))
    ax2.set_xlabel("frequency (Hz)")
    ax2.set_ylabel("PSD ((m/s$^2$)$^2$/Hz)")
    save_figure(fig, path)


def plot_comparison(record, comparison, path) -> None:
    """Above: the measured and the simulated residual signals over the comparison window; below: their Welch
    PSDs.  ``record``: a :class:`~taperarm.measured.records.Record`, ``comparison``: its
    :class:`~taperarm.measured.compare.Comparison` (:func:`taperarm.measured.compare.compare_record`)."""
    _check_record(record)
    if not isinstance(comparison, Comparison):
        raise TaperarmError(f"plot_comparison takes a Comparison (taperarm.measured.compare.compare_record) as "
                            f"comparison, got {short_repr(comparison)}")
    plt = pyplot()
    c = comparison
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6.5))
    ax1.plot(c.t, c.measured, color="k", lw=0.6, label=f"measured ({record.channel}, bias removed): RMS {c.rms_measured:.4f}")
    ax1.plot(c.t, c.simulated, color="tab:red", lw=0.8, label=f"simulated: RMS {c.rms_simulated:.4f}")
    ax1.set_xlabel("time (s)")
    ax1.set_ylabel("acceleration (m/s$^2$)")
    ax1.set_title(f"{record.path}: residual vibration, difference RMS {c.rms_difference:.4f} m/s$^2$")
    ax1.legend(loc="upper right", fontsize=8)
    rate = (c.t.size - 1) / (c.t[-1] - c.t[0])
    for signal, colour, label in ((c.measured, "k", "measured"), (c.simulated, "tab:red", "simulated")):
        f, P = welch_spectrum(signal, rate)
        ax2.semilogy(f[1:], P[1:], color=colour, lw=0.8, label=label)
    ax2.set_xlim(0, min(50.0, rate / 2))
    ax2.set_xlabel("frequency (Hz)")
    ax2.set_ylabel("PSD ((m/s$^2$)$^2$/Hz)")
    ax2.legend(loc="upper right", fontsize=8)
    save_figure(fig, path)
