"""taperarm: dynamics of planar two-link manipulators with flexible joints and linearly tapered links.

The layers, each a sub-package that imports only the ones below it (checked by ``lint-imports``):
``cli``/``commands`` > ``bench`` > ``study`` > ``plots`` > ``optimal`` | ``measured`` > ``transient`` > ``modal``
> ``model`` > ``thesis`` > ``core``.  The stable API is :data:`__all__`, loaded on first use so that
``import taperarm`` stays light.

SI units throughout the API; degrees only at the CLI and in system/config files.

BLAS runs single-threaded unless the environment says otherwise: the matrices are small (182 x 182 for sy1),
where threads only cost, two of them per process thrash a 2-core machine under a process pool (a sweep ran
10x slower), and the low modes of the dense eigensolver move by 1e-8 with the thread count.  The variables must
be set before numpy is first imported, hence here, before any other import.
"""
import importlib as _importlib
import os as _os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_name, "1")

__version__ = "0.1.0"  # the one place the version is written: pyproject.toml reads it from here

_API = {
    "TaperarmError": "taperarm.core.errors",
    "System": "taperarm.model.system",
    "load_system": "taperarm.model.system",
    "ArmModel": "taperarm.model.arm",
    "build_model": "taperarm.model.arm",
    "natural_modes": "taperarm.modal",
    "natural_frequencies": "taperarm.modal",
    "frequency_map": "taperarm.modal",
    "simulate": "taperarm.transient",
    "simulate_motion": "taperarm.transient",
    "residual_table": "taperarm.transient",
    "optimize_case": "taperarm.optimal",
    "calibrate": "taperarm.study.calibration",
    "read_record": "taperarm.measured.records",
    "identify_record": "taperarm.measured.identify",
}

__all__ = ["__version__", *_API]


def __getattr__(name: str):
    """The stable API, imported on first access (PEP 562)."""
    if name in _API:
        value = getattr(_importlib.import_module(_API[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'taperarm' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
