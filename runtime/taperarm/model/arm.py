"""The finite-element model of a two-link arm: M, K and C at any pose (stable API).

Build one with :func:`build_model` (or :class:`ArmModel` directly)::

    from taperarm import load_system, build_model
    model = build_model("sy1", model="exact", thesis=False, elements=(20, 40))
    M, K, C = model.matrices(theta2, theta3)                 # dense (n, n) ndarrays
    Mb, Kb, Cb = model.matrices(theta2, theta3, "banded")    # upper banded (kd+1, n), LAPACK uplo='U'
    Ms = model.mass(theta2, theta3, "sparse")                # scipy.sparse CSR

Pose: ``theta2`` is the absolute angle of link 1, ``theta3`` the angle of link 2 relative to link 1, both in
radians (thesis convention; degrees only at the CLI and in files).  Link 2's absolute angle is
``theta2 + theta3``.

Attributes a transient or load computation needs:

* ``model.system`` — the :class:`taperarm.model.system.System`;
* ``model.layout`` — the :class:`taperarm.model.dofs.DofLayout` (DOF indices of shoulder, elbow, tip, nodes);
* ``model.elements`` — :class:`taperarm.model.discretize.ElementSet`: per element ``link`` (1 or 2), ``length``,
  ``x_start`` (from the link's proximal joint), ``A1``, ``I1``, ``alpha``, ``n``, ``beta`` (the width taper, None for
  constant-width links), and ``E``, ``rho`` — exactly
  the inputs given to :mod:`taperarm.model.element` (so ``element.inertia_load(rho, A1[e], length[e], alpha[e], a0, a1)``
  matches the mass matrix used here);
* ``model.element_dofs`` — (n_elements, 6) global DOF of each local DOF, ``taperarm.model.dofs.FIXED`` (-1) if fixed;
* ``model.k_local``, ``model.m_local`` — (n_elements, 6, 6) element matrices in element axes;
* ``model.bandwidth`` — half-bandwidth kd of M, K, C; ``model.n_dofs``;
* ``model.link_angles(theta2, theta3)`` — absolute angles (phi1, phi2) of the element axes;
* ``model.node_positions(theta2, theta3)`` — undeformed (x, y) of every node of each link;
* ``model.derived(key, build)`` — data derived from the model, built once and kept with it (models are
  immutable, so it never goes stale).

``model="stepped"`` is Model-I (uniform elements with mid-length sections), ``"exact"`` Model-II (exact
tapered elements); ``thesis=True`` takes the element data as the appendix code does (:mod:`taperarm.thesis.quirks`).
C is Rayleigh damping ``alpha M + beta K`` with the system's coefficients (K including the joint springs,
as the appendix ``cs = alphad*ms + betad*ks``).
"""
from __future__ import annotations

from typing import Callable, Hashable, TypeVar

import numpy as np
import scipy.sparse as sp

from taperarm.core.errors import TaperarmError
from taperarm.core.limits import check_elements
from taperarm.thesis.quirks import appendix_a2_sections
from . import assembly
from .discretize import ElementSet, element_grid, exact_elements, stepped_elements
from .dofs import DofLayout
from .system import System, load_system


MODELS = ("stepped", "exact")
T = TypeVar("T")
Matrix = np.ndarray | sp.csr_array  #: a matrix in one of :data:`FORMS` (banded and dense: ndarray)
FORMS = ("dense", "banded", "sparse")


def element_set(system: System, model: str, thesis: bool, ne2: int, ne3: int) -> ElementSet:
    """Element data for ``model`` — the clean physics, or the appendix code's reading when ``thesis``."""
    if model not in MODELS:
        raise TaperarmError(f"unknown model {model!r} (choose from {', '.join(MODELS)})")
    if thesis:
        tapered = [i for i, link in enumerate(system.links, start=1) if link.tapers_in_width]
        if tapered:
            link = system.links[tapered[0] - 1]
            raise TaperarmError(f"{system.name}: --thesis reads the appendix code, whose links have one width; "
                                f"link{tapered[0]} tapers in width ({link.width!r} to {link.width_tip!r} m)")
    if thesis and model == "exact":  # appendix A1 (stepped) computes the clean Model-I
        links, owners, L, x0 = element_grid(system, ne2, ne3)
        A, I, ccc = appendix_a2_sections(system, owners, x0, ne3)
        return ElementSet(links, L, x0, A, I, ccc, system.E, system.rho)
    return stepped_elements(system, ne2, ne3) if model == "stepped" else exact_elements(system, ne2, ne3)


def parse_element_counts(elements: tuple[int, int] | str | None) -> tuple[int, int] | None:
    """``None``, ``(ne2, ne3)`` or the CLI text ``"ne2,ne3"`` -> validated pair (or None)."""
    if elements is None:
        return None
    if isinstance(elements, str):
        parts = elements.split(",")
        try:
            if len(parts) != 2:
                raise ValueError
            elements = tuple(int(p) for p in parts)
        except ValueError:
            raise TaperarmError(f"elements must be two integers 'ne2,ne3', got {elements!r}") from None
    try:
        ne2, ne3 = elements
    except (TypeError, ValueError):
        raise TaperarmError(f"elements must be a pair (ne2, ne3), got {elements!r}") from None
    for name, v in (("ne2", ne2), ("ne3", ne3)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise TaperarmError(f"element count {name} must be an integer >= 1, got {v!r}")
    check_elements(int(ne2), int(ne3))
    return int(ne2), int(ne3)


def _read_only(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


def _element_masses(m_local, shape) -> np.ndarray:
    m = np.asarray(m_local, dtype=float)
    if m.shape != shape or not np.all(np.isfinite(m)):
        raise TaperarmError(f"element masses must be finite, of shape {shape}, got {m.shape}")
    return m


class ArmModel:
    """Finite-element model of ``system`` (see the module docstring for the API).

    Immutable: every attribute is set by the constructor and the element matrices are read-only, so data
    derived from a model stays valid for its lifetime.  Such data (the link-axes equations, load bases, step
    plans, f1 at a pose ...) is kept by :meth:`derived` in the model itself: built on first use, and dropped
    with the model.

    ``m_local`` replaces the kernels' element masses (n_elements, 6, 6) in element axes (a what-if of other
    closed forms); None: the kernels'.
    """

    def __init__(self, system: System, model: str = "stepped", thesis: bool = False,
                 elements: tuple[int, int] | str | None = None,
                 m_local: np.ndarray | None = None):
        if not isinstance(system, System):
            raise TaperarmError(f"system must be a System (use load_system), got {type(system).__name__}")
        counts = parse_element_counts(elements) or system.element_counts
        init = object.__setattr__
        init(self, "system", system)
        init(self, "model", model)
        init(self, "thesis", bool(thesis))
        init(self, "layout", DofLayout(*counts))
        init(self, "elements", element_set(system, model, self.thesis, *counts))
        init(self, "element_dofs", self.layout.element_dof_table())
        k_local, kernel_mass = assembly.element_matrices(self.elements)
        init(self, "k_local", _read_only(k_local))
        init(self, "m_local", _read_only(kernel_mass if m_local is None else _element_masses(m_local, k_local.shape)))
        init(self, "_assembler", assembly.BandedAssembler(self.layout, self.elements.link))
        init(self, "bandwidth", self._assembler.kd)
        init(self, "_K_joints", self._assembler.entries_banded(assembly.joint_springs(self.layout, system)))
        init(self, "_M_points", self._assembler.entries_banded(assembly.point_masses(self.layout, system)))
        init(self, "_derived", {})

    def __setattr__(self, name, value):
        raise AttributeError(f"ArmModel is immutable (cannot set {name!r}); build a new model")

    def __delattr__(self, name):
        raise AttributeError(f"ArmModel is immutable (cannot delete {name!r})")

    def derived(self, key: Hashable, build: Callable[[], T]) -> T:
        """The data ``key`` (hashable) derived from this model: ``build()`` on first use, then the same object.

        The one per-model cache of taperarm: every module deriving data from a model keeps it here, under a
        key naming the data (a string, or a tuple starting with one).  The data lives and dies with the model:
        no cache outside it keeps a model alive."""
        cache = self._derived
        if key not in cache:
            cache[key] = build()
        return cache[key]

    def forget(self, name: str) -> None:
        """Drop the derived data named ``name`` (the key ``name`` and every key ``(name, ...)``): for a
        benchmark of a cold start."""
        for key in [k for k in self._derived if k == name or (isinstance(k, tuple) and k[:1] == (name,))]:
            del self._derived[key]

    @staticmethod
    def link_angles(theta2: float, theta3: float) -> tuple[float, float]:
        """Absolute angles of link 1 and link 2 (rad)."""
        return float(theta2), float(theta2) + float(theta3)

    def checked_link_angles(self, theta2: float, theta3: float) -> tuple[float, float]:
        """:meth:`link_angles` of a pose whose angles are checked: finite numbers (rad), else a one-line error."""
        for name, v in (("theta2", theta2), ("theta3", theta3)):
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) or not np.isfinite(v):
                raise TaperarmError(f"pose angle {name} must be a finite number (rad), got {v!r}")
        return self.link_angles(theta2, theta3)

    def _K_banded(self, angles):
        return self._assembler.banded(self.k_local, angles, self._K_joints)

    def _M_banded(self, angles):
        return self._assembler.banded(self.m_local, angles, self._M_points)

    # ------------------------------------------------------------------------------------------ API
    @property
    def n_dofs(self) -> int:
        return self.layout.n_dofs

    def _form(self, ab: np.ndarray, form: str) -> Matrix:
        if form == "banded":
            return ab
        if form == "dense":
            return assembly.banded_to_dense(ab)
        if form == "sparse":
            return assembly.banded_to_sparse(ab)
        raise TaperarmError(f"unknown matrix form {form!r} (choose from {', '.join(FORMS)})")

    def stiffness(self, theta2: float, theta3: float, form: str = "dense") -> Matrix:
        """Global K at the pose, joint springs included."""
        return self._form(self._K_banded(self.checked_link_angles(theta2, theta3)), form)

    def mass(self, theta2: float, theta3: float, form: str = "dense") -> Matrix:
        """Global consistent M at the pose, point masses included."""
        return self._form(self._M_banded(self.checked_link_angles(theta2, theta3)), form)

    def damping(self, theta2: float, theta3: float, form: str = "dense") -> Matrix:
        """Rayleigh C = alpha M + beta K."""
        return self.matrices(theta2, theta3, form)[2]

    def matrices(self, theta2: float, theta3: float, form: str = "dense") -> tuple[Matrix, Matrix, Matrix]:
        """(M, K, C) at the pose in the requested form."""
        angles = self.checked_link_angles(theta2, theta3)
        Mb, Kb = self._M_banded(angles), self._K_banded(angles)
        Cb = self.system.rayleigh_alpha * Mb + self.system.rayleigh_beta * Kb
        return tuple(self._form(a, form) for a in (Mb, Kb, Cb))

    def assemble(self, local: np.ndarray, theta2: float, theta3: float, form: str = "dense") -> Matrix:
        """The global matrix of element matrices ``local`` (n_elements, 6, 6) given in element axes, rotated and
        scattered at the pose exactly as K is (no joint springs or point masses): e.g. the geometric stiffness
        of :mod:`taperarm.model.geometric`."""
        local = np.asarray(local, dtype=float)
        if local.shape != self.k_local.shape:
            raise TaperarmError(f"element matrices must be of shape {self.k_local.shape}, got {local.shape}")
        return self._form(self._assembler.banded(local, self.checked_link_angles(theta2, theta3)), form)

    def banded_mk(self, theta2: float, theta3: float) -> tuple[np.ndarray, np.ndarray]:
        """(M, K) in upper banded storage, global axes (modal analysis solves the same pencil in link axes:
        :func:`taperarm.model.link_axes.banded_pencil`)."""
        angles = self.checked_link_angles(theta2, theta3)
        return self._M_banded(angles), self._K_banded(angles)

    def node_positions(self, theta2: float, theta3: float) -> tuple[np.ndarray, np.ndarray]:
        """Undeformed node coordinates (x, y) of link 1 (ne2+1 nodes, O..A) and link 2 (ne3+1 nodes, A..B)."""
        p1, p2 = self.link_angles(theta2, theta3)
        s1 = np.linspace(0.0, self.system.link1.length, self.layout.ne2 + 1)
        s2 = np.linspace(0.0, self.system.link2.length, self.layout.ne3 + 1)
        n1 = np.column_stack([s1 * np.cos(p1), s1 * np.sin(p1)])
        n2 = n1[-1] + np.column_stack([s2 * np.cos(p2), s2 * np.sin(p2)])
        return n1, n2

    def describe(self) -> str:
        """One line naming the system, model and element counts."""
        return (f"{self.system.name} {self.model}{' --thesis' if self.thesis else ''} "
                f"({self.layout.ne2}+{self.layout.ne3} elements)")


def build_model(system: System | str, model: str = "stepped", thesis: bool = False,
                elements: tuple[int, int] | str | None = None) -> ArmModel:
    """:class:`ArmModel` from a :class:`System` or a system name/path; ``elements`` = (ne2, ne3) or None."""
    if not isinstance(system, System):
        system = load_system(system)
    return ArmModel(system, model=model, thesis=thesis, elements=elements)
