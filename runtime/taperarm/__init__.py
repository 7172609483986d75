"""taperarm: dynamics of planar two-link manipulators with flexible joints and linearly tapered links.

SI units throughout the API; degrees only at the CLI and in system/config files.
"""
from .errors import TaperarmError

__version__ = "0.1.0"

__all__ = ["TaperarmError", "__version__"]
