"""taperarm: dynamics of planar two-link manipulators with flexible joints and linearly tapered links.

SI units throughout the API; degrees only at the CLI and in system/config files.
"""
from .errors import TaperarmError
from .system import System, load_system
from .model import ArmModel, build_model

__version__ = "0.1.0"  # the one place the version is written: pyproject.toml reads it from here

__all__ = ["TaperarmError", "__version__", "System", "load_system", "ArmModel", "build_model"]
