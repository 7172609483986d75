"""Undamped natural frequencies and mode shapes at a pose (thesis §2.8: det(K - w^2 M) = 0).

Only the modes asked for are computed, on the banded M and K (:mod:`taperarm.modal.banded_eig`).  Angles in
radians; frequencies in Hz.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from taperarm.core.errors import TaperarmError
from taperarm.model.arm import ArmModel
from taperarm.model.axes import link_axes_to_global
from .banded_eig import banded_generalized_eigh

if TYPE_CHECKING:
    from numpy.typing import ArrayLike


if TYPE_CHECKING:
    from taperarm.core.progress import Progress


@dataclass(frozen=True, eq=False)
class ModalResult:
    theta2: float  #: rad
    theta3: float  #: rad
    frequencies_hz: np.ndarray  #: (n_modes,) ascending
    shapes: np.ndarray | None  #: (n_dofs, n_modes), M-orthonormal (phi^T M phi = I), or None

    @property
    def angular_frequencies(self) -> np.ndarray:
        return 2.0 * np.pi * self.frequencies_hz


def _check_count(model: ArmModel, n_modes) -> int:
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or not 1 <= n_modes <= model.n_dofs:
        raise TaperarmError(f"number of modes must be an integer in 1..{model.n_dofs}, got {n_modes!r}")
    return int(n_modes)


def _to_hz(eigenvalues: np.ndarray) -> np.ndarray:
    return np.sqrt(eigenvalues) / (2.0 * np.pi)


def natural_modes(model: ArmModel, theta2: float, theta3: float, n_modes: int = 5, shapes: bool = True,
                  method: str = "auto", start: np.ndarray | None = None) -> ModalResult:
    """The ``n_modes`` lowest natural frequencies (and M-orthonormal mode shapes) at pose (theta2, theta3).

    ``start`` optionally seeds the iterative solver with modes of a nearby pose (same model).
    """
    n_modes = _check_count(model, n_modes)
    Mb, Kb = model.banded_mk(theta2, theta3)
    if start is None and method == "auto":
        start = reference_start(model, theta2, theta3, n_modes)
    w, X = banded_generalized_eigh(Kb, Mb, n_modes, vectors=shapes, method=method, start=start)
    return ModalResult(float(theta2), float(theta3), _to_hz(w), X)


def link_axes_rotation(model: ArmModel, X: np.ndarray, theta2: float, theta3: float) -> np.ndarray:
    """Vectors (n_dofs, k) given in link axes (each node's (u, v) along/across its link) expressed in global
    axes at the pose (theta3 relative); rotation DOFs unchanged.  The elbow (u, v) belongs to link 1."""
    return link_axes_to_global(model.layout, np.asarray(X, float).T, *model.link_angles(theta2, theta3)).T


def reference_start(model: ArmModel, theta2: float, theta3: float, n_modes: int) -> np.ndarray | None:
    """A starting block for the iterative solver: the modes of the stretched pose (0, 0), where global and
    link axes coincide, computed once per model and block size, rotated into the link axes of the pose.
    The shapes in link axes change little over the workspace, so this halves the iterations of a cold start."""
    block = n_modes + max(n_modes, 5)
    if block >= model.n_dofs // 2:
        return None
    stretched = model.derived(("modal_reference_start", block), lambda: _stretched_modes(model, block))
    return link_axes_rotation(model, stretched, theta2, theta3)


def _stretched_modes(model: ArmModel, block: int) -> np.ndarray:
    Mb, Kb = model.banded_mk(0.0, 0.0)
    return banded_generalized_eigh(Kb, Mb, block, vectors=True, method="subspace")[1]


def natural_frequencies(model: ArmModel, theta2: float, theta3: float, n_modes: int = 5) -> np.ndarray:
    """The ``n_modes`` lowest natural frequencies (Hz) at the pose."""
    return natural_modes(model, theta2, theta3, n_modes, shapes=False).frequencies_hz


def first_natural_frequency(model: ArmModel, theta2: float, theta3: float) -> float:
    """f1 (Hz) at the pose."""
    return float(natural_frequencies(model, theta2, theta3, 1)[0])


def natural_frequencies_dense(model: ArmModel, theta2: float, theta3: float, n_modes: int = 5) -> np.ndarray:
    """Reference: all eigenvalues of the dense pencil by ``scipy.linalg.eigh``, the lowest ``n_modes`` (Hz).

    Solved as the inverse pencil (M x = mu K x) like the banded path, so both agree to round-off.
    """
    n_modes = _check_count(model, n_modes)
    M = model.mass(theta2, theta3)
    K = model.stiffness(theta2, theta3)
    mu = scipy.linalg.eigh(M, K, eigvals_only=True)
    return _to_hz(1.0 / mu[::-1][:n_modes])


def frequency_map(model: ArmModel, theta3_values: ArrayLike, theta2: float = 0.0, n_modes: int = 2,
                  progress: "Progress | None" = None) -> np.ndarray:
    """Lowest ``n_modes`` frequencies (Hz) at each theta3 (rad) of ``theta3_values``: (n_poses, n_modes).

    Each pose warm-starts the solver with the previous pose's modes; ``progress`` (a
    :class:`taperarm.core.progress.Progress`, optional) advances once per pose.
    """
    n_modes = _check_count(model, n_modes)
    values = np.asarray(theta3_values, float).ravel()
    out = np.empty((values.size, n_modes))
    start = None
    for i, t3 in enumerate(values):
        result = natural_modes(model, theta2, t3, n_modes, shapes=True, start=start)
        out[i] = result.frequencies_hz
        start = result.shapes
        if progress is not None:
            progress.advance()
    return out
