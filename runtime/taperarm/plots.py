"""Figures of the transient analysis (thesis Figs. 5.x): the sensor signal and RMS against k."""
from __future__ import annotations

import numpy as np

from .io import atomic_path


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_signal(result, path) -> None:
    """Above: the whole sensor acceleration with the stop marked; below: the residual window; RMS in the
    caption (as the listings' figure 1)."""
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
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    plt.close(fig)


def plot_table(table: dict, path, title: str = "") -> None:
    """RMS residual against k for every case (Figs. 5.21-5.22)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    for name, row in table.items():
        ax.plot(np.arange(1, len(row) + 1), row, marker="o", label=name)
    ax.set_xlabel("k (tdec = k T1h)")
    ax.set_ylabel("RMS residual (m/s$^2$)")
    ax.set_xticks(range(1, max(len(r) for r in table.values()) + 1))
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    plt.close(fig)
