"""The standard views of a sweep's results, each drawn when the results vary along its axes:

* ``<prefix>_rms.png`` — residual RMS against k, one line per tm, one panel per move (Figs. 5.21-5.22);
* ``<prefix>_f1map.png`` — f1 at the target pose against its theta3 (the workspace map; on an arm of N links
  against the last joint angle that the targets vary);
* ``<prefix>_f1mass.png`` — f1 against the arm's mass over the design rows (e.g. a taper sweep), per target pose.

The first joint angle (theta2, q1) changes no natural frequency, so the views tell the target poses apart by the
relative angles only.
"""
from __future__ import annotations

import math
import numbers
import re
from collections import defaultdict
from pathlib import Path

import numpy as np

from taperarm.core.errors import TaperarmError
from taperarm.core.files import written_by_taperarm
from taperarm.plots.figures import pyplot, save_figure
from .grid import design_meaning


_FIXED = {"row", "case", "k", "tm", "f1_target_hz", "mass_kg", "rms_residual", "time_error_estimate",
          "reduction_error_estimate", "status"}
#: the pose and joint-speed columns (:func:`taperarm.study.sweep.grid.pose_columns`, ``speed_columns``)
_POSE_OR_SPEED = re.compile(r"^(start|target)_(theta[23]|q[0-9]+)_deg$|^peak_speed_[0-9]+$")


def _pose(r, which: str) -> list:
    return [r[c] for c in r if c.startswith(f"{which}_") and _POSE_OR_SPEED.match(c)]


def _move_label(r) -> str:
    if "case" in r and isinstance(r["case"], str):
        return r["case"]
    start, target = (", ".join(f"{q:g}" for q in _pose(r, w)) for w in ("start", "target"))
    return f"({start}) -> ({target}) deg"


def _relative_targets(row) -> list[str]:
    """The target columns of the relative joint angles (all but the first)."""
    return [c for c in row if c.startswith("target_") and _POSE_OR_SPEED.match(c)][1:]


def _angle(column: str) -> str:
    """θ3 of ``target_theta3_deg``, q3 of ``target_q3_deg``."""
    name = column[len("target_"):-len("_deg")]
    return "θ" + name[len("theta"):] if name.startswith("theta") else name


def _save(fig, path: Path, plt) -> Path:
    save_figure(fig, path)
    return path


#: the views, in the order they are drawn: the file of view v is <prefix>_<v>.png (:func:`view_path`)
VIEWS = ("rms", "f1map", "f1mass")


def view_path(prefix, view: str) -> Path:
    """The file of ``view`` (one of :data:`VIEWS`) for the prefix ``prefix`` (a trailing .png is dropped)."""
    prefix = Path(prefix)
    stem = prefix.with_suffix("") if prefix.suffix == ".png" else prefix
    return stem.with_name(f"{stem.name}_{view}.png")


#: the columns of a finished row that may hold text or NaN (the newmark scheme has no time-error estimate)
_NOT_NUMBERS = {"case", "status", "time_error_estimate"}


def _check_rows(ok: list[dict], source: str) -> None:
    """Refuse, in one line, finished rows the views cannot draw: a column of the views missing (a file of
    another program), a value that is not a finite number (edited by hand: a NaN or a text would be a gap or
    a traceback, not a point)."""
    needed = ["f1_target_hz", "mass_kg"] + (["k", "tm"] if "rms_residual" in ok[0] else [])
    for column in needed:
        if column not in ok[0]:
            raise TaperarmError(f"{source}: no column {column!r}: not a results file of taperarm sweep")
    for r in ok:
        for column, v in r.items():
            if column in _NOT_NUMBERS:
                continue
            if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
                raise TaperarmError(f"{source}: row {r['row']}: {column} = {v!r} is not a finite number (status ok)")


def plot_views(rows: list[dict], prefix, source: str = "the results") -> list[Path]:
    """Write the views the rows (of the results file ``source``, for the messages) support; returns the files
    written.  Once one is written, the other views of ``prefix`` (the rows do not support them, or drawing
    stopped) are removed when taperarm wrote them: they were drawn from other rows, and the prefix holds the
    views of one set of rows only."""
    ok = [r for r in rows if r.get("status") == "ok"]
    if not ok:
        raise TaperarmError(f"{source}: no finished rows with status ok to plot")
    _check_rows(ok, source)
    written: list[Path] = []
    try:
        _draw_views(ok, prefix, written)
    finally:
        for path in (view_path(prefix, view) for view in VIEWS) if written else ():
            if path not in written and path.is_file() and written_by_taperarm(path):
                path.unlink()
    if not written:
        raise TaperarmError("the results vary along no axis of a standard view (k, target theta3, design)")
    return written


def _draw_views(ok: list[dict], prefix, written: list[Path]) -> None:
    """Draw the views that the finished rows ``ok`` support, appending each file to ``written`` once written."""
    plt = pyplot()
    design = [c for c in ok[0] if c not in _FIXED and not _POSE_OR_SPEED.match(c)]
    relative = _relative_targets(ok[0])
    varied = [c for c in relative if len({r[c] for r in ok}) >= 5]  # a map needs more than the thesis's three poses
    if "rms_residual" in ok[0] and len({r["k"] for r in ok}) > 1:
        groups = defaultdict(list)
        for r in ok:
            groups[(_move_label(r), tuple(r[d] for d in design))].append(r)
        keys = sorted(groups)[:6]
        cols = min(3, len(keys))
        nrows = -(-len(keys) // cols)
        fig, axes = plt.subplots(nrows, cols, figsize=(4.2 * cols, 3.4 * nrows), squeeze=False)
        for ax in axes.ravel()[len(keys):]:
            ax.axis("off")
        for ax, key in zip(axes.ravel(), keys):
            by_tm = defaultdict(list)
            for r in groups[key]:
                by_tm[r["tm"]].append((r["k"], r["rms_residual"]))
            for tm, pts in sorted(by_tm.items()):
                pts.sort()
                ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=f"tm = {tm:g} s")
            title = key[0] + "".join(f", {d} = {v:g}" for d, v in zip(design, key[1]))
            ax.set_title(title, fontsize=9)
            ax.set_xlabel("k (tdec = k T1h)")
            ax.set_ylabel("RMS residual (m/s$^2$)")
            ax.legend(fontsize=8)
        written.append(_save(fig, view_path(prefix, "rms"), plt))
    if varied:
        mapped = varied[-1]
        fixed = [c for c in relative if c != mapped]  # the other relative angles tell the lines apart
        fig, ax = plt.subplots(figsize=(7, 4))
        groups = defaultdict(dict)
        for r in ok:
            groups[tuple(r[d] for d in design + fixed)][r[mapped]] = r["f1_target_hz"]
        for key, pts in sorted(groups.items())[:8]:
            th = np.array(sorted(pts))
            label = ", ".join(f"{d if d in design else _angle(d)} = {v:g}" for d, v in zip(design + fixed, key)) \
                or None
            ax.plot(th, [pts[t] for t in th], marker="o", ms=3, label=label)
        ax.set_xlabel(f"{_angle(mapped)} of the target pose (deg)")
        ax.set_ylabel("f1 (Hz)")
        ax.grid(True, alpha=0.3)
        if design or fixed:
            ax.legend(fontsize=8)
        written.append(_save(fig, view_path(prefix, "f1map"), plt))
    if design and len({tuple(r[d] for d in design) for r in ok}) > 1:
        # one line per target pose and combination of the other design values, tracing the first design axis
        fig, ax = plt.subplots(figsize=(7, 4.5))
        lines = defaultdict(dict)
        for r in ok:
            key = (tuple(r[c] for c in relative), tuple(r[d] for d in design[1:]))
            lines[key][r[design[0]]] = (r["mass_kg"], r["f1_target_hz"])
        poses = sorted({k[0] for k in lines})[:6]
        styles = ["-", "--", ":", "-."]
        others = sorted({k[1] for k in lines})
        for (th3, rest), pts in sorted(lines.items()):
            if th3 not in poses:
                continue
            vals = [pts[v] for v in sorted(pts)]
            label = ("target " + ", ".join(f"{_angle(c)} = {q:g}°" for c, q in zip(relative, th3))
                     + "".join(f", {d} = {v:g}" for d, v in zip(design[1:], rest)))
            ax.plot([v[0] for v in vals], [v[1] for v in vals], marker="o", ms=3, color=f"C{poses.index(th3)}",
                    ls=styles[others.index(rest) % len(styles)], label=label)
        ax.set_title(f"design sweep along {design[0]} ({design_meaning(design[0])})",
                     fontsize=9)
        ax.set_xlabel("arm mass, links + point masses (kg)")
        ax.set_ylabel("f1 (Hz)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        written.append(_save(fig, view_path(prefix, "f1mass"), plt))
