"""taperarm: dynamics of planar two-link manipulators with flexible joints and linearly tapered links.

SI units throughout the API; degrees only at the CLI and in system/config files.

BLAS runs single-threaded unless the environment says otherwise: the matrices are small (182 x 182 for sy1),
where threads only cost, two of them per process thrash a 2-core machine under a process pool (a sweep ran
10x slower), and the low modes of the dense eigensolver move by 1e-8 with the thread count.  The variables must
be set before numpy is first imported, hence here, before any other import.
"""
import os as _os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_name, "1")

from .errors import TaperarmError  # noqa: E402
from .system import System, load_system  # noqa: E402
from .model import ArmModel, build_model  # noqa: E402

__version__ = "0.1.0"  # the one place the version is written: pyproject.toml reads it from here

__all__ = ["TaperarmError", "__version__", "System", "load_system", "ArmModel", "build_model"]
