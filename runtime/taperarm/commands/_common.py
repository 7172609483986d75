"""Arguments shared by the modal sub-commands."""
from __future__ import annotations

from pathlib import Path

from ..errors import TaperarmError
from ..model import MODELS


def add_model_arguments(p, default_model: str = "stepped") -> None:
    p.add_argument("--system", default="sy1", help="packaged system name (sy1, sy2, sy3) or path to a .toml file")
    p.add_argument("--model", default=default_model, choices=MODELS,
                   help="stepped = Model-I (mid-length sections), exact = Model-II (exact tapered element)")
    p.add_argument("--thesis", action="store_true", help="reproduce the appendix code, quirks included")
    p.add_argument("--elements", default=None, metavar="NE2,NE3",
                   help="elements on link 1 and link 2 (default: the system file's)")


def plot_path(text: str | None) -> Path | None:
    if text is None:
        return None
    path = Path(text)
    if path.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise TaperarmError(f"plot file must end in .png, .pdf or .svg, got {text!r}")
    return path
