"""Arguments shared by the sub-commands, and the checks of their input and output paths."""
from __future__ import annotations

from pathlib import Path

from taperarm.core.errors import TaperarmError
from taperarm.core.files import check_output_path
from taperarm.model.arm import MODELS


PLOT_SUFFIXES = (".png", ".pdf", ".svg")


def add_model_arguments(p, default_model: str = "stepped") -> None:
    p.add_argument("--system", default="sy1",
                   help="packaged system name (sy1, sy2, sy3) or a path to a .toml file (with a / or ending in .toml)")
    p.add_argument("--model", default=default_model, choices=MODELS,
                   help="stepped = Model-I (mid-length sections), exact = Model-II (exact tapered element)")
    p.add_argument("--thesis", action="store_true", help="reproduce the appendix code, quirks included")
    p.add_argument("--elements", default=None, metavar="NE2,NE3",
                   help="elements on link 1 and link 2 (default: the system file's)")


def input_files(args) -> list[str]:
    """The files a command reads (its system file, profile, grid, settings): an output must never be one."""
    from taperarm.model.system import is_system_path

    found = []
    system = getattr(args, "system", None)
    if isinstance(system, str) and is_system_path(system):
        found.append(system)
    for name in ("profile", "grid", "config", "records"):
        value = getattr(args, name, None)
        if isinstance(value, str):
            found.append(value)
    return found


def output_path(args, text: str | None, what: str, suffixes=None) -> Path | None:
    """``text`` checked as an output of the command ``args`` (:func:`taperarm.core.files.check_output_path`), or None."""
    if text is None:
        return None
    return check_output_path(text, what, inputs=input_files(args), suffixes=suffixes)


def plot_path(text: str | None, args=None, suffixes=PLOT_SUFFIXES) -> Path | None:
    """A plot file: .png, .pdf or .svg (or ``suffixes``), checked as an output before any work."""
    if text is None:
        return None
    if Path(text).suffix.lower() not in suffixes:
        raise TaperarmError(f"plot file must end in {', '.join(suffixes)}, got {text!r}")
    return output_path(args, text, "plot file", suffixes)
