"""The geometric (centrifugal) stiffening in a transient run (the default; ``stiffening=False`` or ``thesis``: none).

With it the equation of motion of :mod:`taperarm.transient.newmark` becomes

    M(θ) ü + C(θ) u̇ + (K(θ) + K_G(t)) u = f(t),

K_G(t) the geometric stiffness of the axial forces the rigid motion induces at each step time
(:mod:`taperarm.model.geometric`: the quasi-static axial force of the distributed centrifugal and tangential
inertia of the outboard part of each link and of the outboard point masses), in global axes.  After the stop
(t >= tm) the arm is at rest and K_G = 0, so the residual phase is unchanged.  At a switching instant the
joint accelerations jump and so does K_G: with u and u̇ continuous, ü jumps by M⁻¹ (Δf - ΔK_G u).

Both backends take it.  The dense reference step (``backend="reference"``) adds K_G(t) to K(θ) and solves;
the compiled link-axes loop of :mod:`taperarm.transient.newmark_fast` keeps its constant factorisation and
solves each step by a fixed-point (defect-correction) iteration (``newmark_step.c``): K_G is ~1e-3 of K, so
``S a = r - K_G ũ - α dt² K_G a`` converges in a few solves with the constant S.  For it this module gives
the inputs in the links' own axes: the per-element axial-force coefficients n0..n3 of every step time
(:func:`step_coefficients`; K_G = Σ_k n_k G_k per element, :func:`taperarm.model.geometric.components`), the
elements' permuted link-axes DOFs (:func:`link_axes_elements`) and a numpy product K_G x in link axes
(:func:`link_axes_product`, the numpy fallback and the acceleration jump at a group's first sample).  The
loop's added stiffness (:class:`StepStiffening`) also carries the strain-rate damping's K_D when that option is
on (:mod:`taperarm.transient.strain_rate`), with or without K_G.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable

import numpy as np

from taperarm.core.errors import TaperarmError
from taperarm.model.axes import link_axes_element_product
from taperarm.model.dofs import FIXED
from taperarm.model.geometric import components, link_axial_forces, local_geometric_stiffness
from .kinematics import RigidMotion
from .strain_rate import LinkAxesDamping, link_axes_damping, step_rates

if TYPE_CHECKING:
    from taperarm.model.arm import ArmModel


def check_options(stiffening: bool | None, thesis: bool, backend: str) -> bool:
    """``stiffening`` resolved to a bool: None (the default) is on, except with ``thesis`` (the thesis
    formulation has none); an explicit True with ``thesis`` is refused.  Both backends take it."""
    if stiffening is None:
        return not thesis
    if not isinstance(stiffening, (bool, np.bool_)):  # "no" is truthy: a flag is a bool or nothing
        raise TaperarmError(f"stiffening must be True, False or None, got {stiffening!r}")
    if not stiffening:
        return False
    if thesis:
        raise TaperarmError("the geometric stiffening is not part of the thesis formulation "
                            "(stiffening cannot be combined with thesis)")
    return True


def at_rest(rigid: RigidMotion, i: int) -> bool:
    return not (np.any(rigid.omegas[:, i]) or np.any(rigid.alphas[:, i]))


def sample_stiffness(model: ArmModel, rigid: RigidMotion, i: int,
                     axial: np.ndarray | None = None) -> np.ndarray | None:
    """K_G (dense, global axes) of the rigid motion's sample ``i``; None at rest (K_G = 0); any number of
    links (:func:`taperarm.model.geometric.link_axial_forces`; ``axial``: those coefficients of the sample when
    the caller has them already)."""
    if at_rest(rigid, i):
        return None
    q = rigid.joint_angles[:, i]
    coef = link_axial_forces(model, q[1:], rigid.omegas[:, i], rigid.alphas[:, i]) if axial is None else axial
    return model.assemble(local_geometric_stiffness(model, coef), tuple(float(x) for x in q))


def stiffness_of(model: ArmModel, rigid: RigidMotion) -> Callable[[int], np.ndarray | None]:
    """i -> K_G of sample i of ``rigid`` (None at rest): the ``extra_stiffness`` of
    :func:`taperarm.transient.newmark.integrate_reference`."""
    return lambda i: sample_stiffness(model, rigid, i)


def jump(before: np.ndarray | None, after: np.ndarray | None, u: np.ndarray) -> np.ndarray:
    """-(K_G after - K_G before) u: the stiffness part of the load jump at a switching instant."""
    out = np.zeros_like(u)
    if after is not None:
        out -= after @ u
    if before is not None:
        out += before @ u
    return out


# ---------------------------------------------------------------------------------------------- link axes
def moving(rigid: RigidMotion) -> np.ndarray:
    """Boolean per sample: not at rest (K_G may be nonzero); :func:`at_rest` vectorised."""
    return np.any((rigid.omegas != 0) | (rigid.alphas != 0), axis=0)


def coefficients(model: ArmModel, rigid: RigidMotion) -> np.ndarray:
    """(n_samples, n_elements, 4): n0..n3 (5, n0..n4, when a link tapers in width) of every element's axial
    force at every sample of ``rigid``, any number of links
    (:func:`taperarm.model.geometric.link_axial_forces`; zero at rest)."""
    return link_axial_forces(model, rigid.joint_angles[1:], rigid.omegas, rigid.alphas)


@dataclass(frozen=True, eq=False)
class LinkAxesElements:
    """The constant data of K_G in the links' own axes (permuted as a :class:`newmark_fast.LinkAxesPlan`):
    every element's matrices are in its link's axes except the joint elements (the first element of links
    2..N), whose root (u, v), their DOFs 0 and 1, are in the previous link's axes (rotated by R(φ_j) into the
    element's, as K is in ``newmark_step.c``)."""

    dofs: np.ndarray  #: (n_elements, 6) permuted link-axes positions, -1 for a fixed DOF
    G: np.ndarray  #: (n_elements, nc, 6, 6) the components G_k (element axes; nc = 4, or 5 for a width taper)
    rotated: np.ndarray  #: (n_elements,) the joint j (0 = joint 2) of a joint element, -1 for the others
    rotated_uv: np.ndarray  #: (n_elements, 2) the permuted positions of a joint element's root (u, v)
    #: K_G has no axial rows or columns (checked): the C loop works on the bending DOFs (v1, θ1, v2, θ2) only
    bending_dofs: np.ndarray  #: (n_elements, 4) their positions (a joint element's v1: from its (u, v))
    bending_G: np.ndarray  #: (n_elements, nc, 4, 4) the components on them


#: an element's bending DOFs (v1, θ1, v2, θ2) among its six (u1, v1, θ1, u2, v2, θ2)
BENDING = np.array([1, 2, 4, 5])


def link_axes_elements(model: ArmModel, pos: np.ndarray) -> LinkAxesElements:
    """The :class:`LinkAxesElements` of ``model`` for the permutation ``pos`` (global -> permuted), once per
    model."""
    def build():
        dofs = model.element_dofs
        out = np.where(dofs == FIXED, -1, pos[np.where(dofs == FIXED, 0, dofs)]).astype(np.int64)
        G = np.ascontiguousarray(components(model))
        axial = np.setdiff1d(np.arange(6), BENDING)
        if np.any(G[:, :, axial, :]) or np.any(G[:, :, :, axial]):
            raise AssertionError("the geometric stiffness has axial entries; the step loop assumes none")
        lay = model.layout
        rotated = np.full(lay.n_elements, -1, np.int64)
        for j, i in enumerate(range(2, lay.n_links + 1)):
            rotated[lay.first_element(i)] = j
        bending = np.ascontiguousarray(out[:, BENDING])
        return LinkAxesElements(out, G, rotated, np.ascontiguousarray(out[:, :2]), bending,
                                np.ascontiguousarray(G[:, :, BENDING][:, :, :, BENDING]))
    return model.derived(("geometric_link_axes_elements", pos.tobytes()), build)


def link_axes_product(elements: LinkAxesElements, coef: np.ndarray, x: np.ndarray, c, s) -> np.ndarray:
    """K_G x in permuted link axes for the coefficients ``coef`` (n_elements, 4) and (c, s) = (cos, sin) of
    the joints' relative angles ((J,), or scalars for two links; numpy: ``newmark_step.c`` computes the same
    on the bending DOFs only)."""
    kg = np.einsum("ek,ekij->eij", coef, elements.G)
    return link_axes_element_product(elements.dofs, elements.rotated, x, c, s,
                                     lambda xe: np.einsum("eij,ej->ei", kg, xe))



@dataclass(frozen=True, eq=False)
class StepStiffening:
    """The stiffness added to K in one run of the compiled step loop: the geometric stiffness K_G(t) and, with
    the strain-rate damping, its K_D(t) (:mod:`taperarm.transient.strain_rate`).  Step i (sample i) uses the
    row ``row[i]`` of ``coef`` and ``rates`` (``row[i] = -1``: at rest, K_G = K_D = 0, the plain step); after
    the sample ``jumps[k]`` of the run's acceleration jumps the coefficients jump by ``jump_coef[k]`` (right
    limit - left limit; K_D is continuous)."""

    elements: LinkAxesElements
    row: np.ndarray  #: (nt,) int64
    coef: np.ndarray | None  #: (rows, n_elements, nc), nc = 4 or 5 (:func:`coefficients`); None: no K_G
    jump_coef: np.ndarray | None  #: (n_jumps, n_elements, nc) or None (no jumps, or no K_G)
    #: written by the step loop: total solves, most solves in one step, stiffened steps (and a failing step)
    stats: np.ndarray = field(default_factory=lambda: np.zeros(4, np.int64))
    damping: LinkAxesDamping | None = None  #: K_D's element data; None: the thesis's damping (no K_D)
    rates: np.ndarray | None = None  #: (rows, N) β ω_l of every link (:func:`strain_rate.step_rates`)


def step_stiffening(model: ArmModel, pos: np.ndarray, rigid: RigidMotion,
                    right: RigidMotion | None = None, at: np.ndarray | None = None, geometric: bool = True,
                    strain_rate: bool = False) -> StepStiffening:
    """The :class:`StepStiffening` of the samples of ``rigid`` (the step times; at a switching instant the
    limit from the left), with the right limits ``right`` at the samples ``at`` (the acceleration jumps):
    K_G unless ``geometric`` is False, K_D with ``strain_rate``."""
    live = moving(rigid)
    row = np.full(live.size, -1, np.int64)
    row[live] = np.arange(int(live.sum()))
    coef = jump_coef = None
    if geometric:
        coef = np.ascontiguousarray(coefficients(model, rigid.at(live)))
        if right is not None and at is not None and at.size:
            jump_coef = np.ascontiguousarray(coefficients(model, right) - coefficients(model, rigid.at(at)))
    damping = rates = None
    if strain_rate:
        damping, rates = link_axes_damping(model), step_rates(model, rigid.at(live))
    return StepStiffening(link_axes_elements(model, pos), row, coef, jump_coef, damping=damping, rates=rates)
