"""Strain-rate damping: the frame-indifferent form of the stiffness-proportional damping, an option of the
full-order transient (``damping="strain-rate"``; the default ``"rayleigh"`` is the thesis's C u̇).

The thesis's damping force is C(θ) u̇ with C = αM + βK (§2.3, Rayleigh) and u̇ the rate of the elastic
displacements in global axes.  An element of link l sits in axes turning at the link's absolute rate ω_l, so
in its own axes that rate is the strain rate plus the rotation of the deformed shape with the link: with the
element's local displacements q_e = T(ψ_l) u_e (Eq. 2.12) and dT/dψ = -J T,

    q̇_e = T (u̇_e - ω_l J u_e),        J = [[0, -1], [1, 0]] on every node's (u, v), 0 on its rotation.

βK u̇ therefore also damps a deformed shape that turns rigidly with the links (a motion without strain).  The
frame-indifferent form acts on the element's own rate,

    β Σ_e K_e (u̇ - ω_l(e) J u)_e  =  βK u̇ + K_D(t) u,        K_D(t) = -β Σ_l ω_l K_l J,              (1)

K_l the stiffness of link l's elements (a joint element, the first element of links 2..N, belongs to its link:
its root node, the previous link's end, turns with it in the element's strain rate).  The joint springs act
on rotations, which the links' turning leaves unchanged: their damping β k_i Δθ̇ is already a strain rate.
This is what the independent reference of ``validation/`` has (the beams' strain-rate damping).

K_D is a stiffness in form: non-symmetric, of first order in the link rates, continuous in time (the rates
are; it adds nothing to the acceleration jumps at the switching instants) and zero at rest, so the residual
phase after tm (the closed form of :mod:`taperarm.transient.free_vibration`) is unchanged.  In the links' own
axes (:mod:`taperarm.model.axes`) J commutes with every node's rotation, so K_D has the same form there with the
link-axes element matrices; the compiled step loop takes it beside the geometric stiffness K_G in its
fixed-point iteration (:mod:`taperarm.transient.newmark_fast`, ``newmark_step.c``).

The mass-proportional part αM u̇ is not a strain rate (it damps the elastic velocity itself); the option leaves
it as the thesis's, and changes the βK part only.  Every shipped system has α = 0.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import numpy as np

from taperarm.core.errors import TaperarmError
from taperarm.model.axes import link_axes_element_product, spin
from .kinematics import RigidMotion

if TYPE_CHECKING:
    from taperarm.model.arm import ArmModel


#: the damping forms of a transient run: the thesis's C u̇ (default) and the strain-rate form of (1)
DAMPINGS = ("rayleigh", "strain-rate")

#: the 90° rotation of an element's node translations, on its six DOFs (u1, v1, θ1, u2, v2, θ2)
ELEMENT_J = np.zeros((6, 6))
ELEMENT_J[0, 1], ELEMENT_J[1, 0], ELEMENT_J[3, 4], ELEMENT_J[4, 3] = -1.0, 1.0, -1.0, 1.0


def check_damping(damping: str, thesis: bool = False, scheme: str = "converged") -> bool:
    """Whether ``damping`` is the strain-rate form; a one-line error for an unknown name, and for the strain-rate
    form where it is not built: with ``thesis`` (the thesis formulation is C u̇), the newmark scheme.  Both
    engines have it (the reduced one projected: :mod:`taperarm.model.reduced`)."""
    if damping not in DAMPINGS:
        raise TaperarmError(f"unknown damping {damping!r} (choose from {', '.join(DAMPINGS)})")
    if damping == "rayleigh":
        return False
    if thesis:
        raise TaperarmError("the strain-rate damping is not part of the thesis formulation (damping "
                            "'strain-rate' cannot be combined with thesis)")
    if scheme != "converged":
        raise TaperarmError(f"the strain-rate damping is built in the converged scheme, not the {scheme!r} scheme")
    return True


def dense_correction(model: ArmModel, rigid: RigidMotion, i: int) -> np.ndarray | None:
    """K_D of (1) (dense, global axes) at the rigid motion's sample ``i``, any number of links; None at rest.
    One assembly: K_D = -β assemble(ω_l(e) k_e) J."""
    omegas = rigid.omegas[:, i]
    if not np.any(omegas):
        return None
    rate = np.asarray(omegas, float)[model.elements.link - 1]
    pose = tuple(float(q) for q in rigid.joint_angles[:, i])
    weighted = model.assemble(rate[:, None, None] * model.k_local, pose)
    return -model.system.rayleigh_beta * times_node_rotation(model, weighted)


def times_node_rotation(model: ArmModel, A: np.ndarray) -> np.ndarray:
    """A J, J (n, n) the 90° rotation of every node's translations on the global DOFs ((J x)_u = -x_v,
    (J x)_v = x_u, 0 on the rotations): a signed permutation of the translation columns, so column v of every
    node's pair is -A[:, u], column u is A[:, v] and the rotation columns are zero — the product without its
    O(n³) sums of zeros (the same numbers): :func:`taperarm.model.axes.spin` of the rows of A at the rate -1."""
    return spin(A, tuple((pairs, -1.0) for pairs in model.layout.node_pairs()))


def correction_of(model: ArmModel, rigid: RigidMotion) -> Callable[[int], np.ndarray | None]:
    """i -> K_D of sample i of ``rigid`` (None at rest), for the dense reference."""
    return lambda i: dense_correction(model, rigid, i)


# ---------------------------------------------------------------------------------------------- link axes
@dataclass(frozen=True, eq=False)
class LinkAxesDamping:
    """The constant data of K_D in the links' own axes (permuted as a :class:`newmark_fast.LinkAxesPlan`)."""

    kj: np.ndarray  #: (n_elements, 6, 6) k_e J_e, element axes
    link: np.ndarray  #: (n_elements,) the element's link, 0-based (the row of its rate)


def link_axes_damping(model: ArmModel) -> LinkAxesDamping:
    """The :class:`LinkAxesDamping` of ``model``, once per model."""
    def build():
        kj = np.ascontiguousarray(model.k_local @ ELEMENT_J)
        return LinkAxesDamping(kj, np.ascontiguousarray(model.elements.link - 1, dtype=np.int64))
    return model.derived("strain_rate_link_axes", build)


def step_rates(model: ArmModel, rigid: RigidMotion) -> np.ndarray:
    """(n_samples, N) β ω_l of every link at every sample of ``rigid``: K_D = -Σ_l (β ω_l) K_l J."""
    return np.ascontiguousarray(model.system.rayleigh_beta * np.asarray(rigid.omegas, float).T)


def link_axes_product(elements, damping: LinkAxesDamping, rate: np.ndarray, x: np.ndarray, c, s) -> np.ndarray:
    """K_D x in permuted link axes (numpy; ``newmark_step.c`` computes the same): ``elements`` the
    :class:`taperarm.transient.stiffening.LinkAxesElements` (the permuted DOFs and the joint elements, whose root
    (u, v) are in the previous link's axes, rotated by R(φ_j) into the element's), ``rate`` (N,) the β ω_l of
    the step, (c, s) = (cos, sin) of the joints' relative angles ((J,), or scalars for two links)."""
    rates = np.asarray(rate, float)[damping.link][:, None]
    return link_axes_element_product(elements.dofs, elements.rotated, x, c, s,
                                     lambda xe: -rates * np.einsum("eij,ej->ei", damping.kj, xe))

