"""Geometric (centrifugal) stiffening: the axial force the rigid motion induces in the links, and its K_G.

The thesis's model is linear elastodynamics superposed on the rigid motion (§2.3-2.6): the element stiffness is
rotated along with the links, but the axial forces that the rigid motion itself induces are not in it.  That
keeps the spin softening (the centrifugal term of the elastic displacements, which the thesis's equations
contain: :mod:`taperarm.model.link_axes`, ``M_h Ω²``) and leaves the geometric stiffening out (Kane, Ryan &
Banerjee 1987, *Dynamics of a cantilever beam attached to a moving base*, J. Guid. Control Dyn. 10).  This
module adds it back, as an option.

**The axial force (quasi-static, from the rigid motion).**  A point of a link has the rigid acceleration of
Eq. 2.17 (:mod:`taperarm.transient.kinematics`), linear in its distance x from the link's proximal joint.  In
the link's own axes (p along, q across):

* link 1, x from O:   a_p = -ω2² x,            a_q = α2 x;
* link 2, x from A:   a_p = p_A - ω3² x,        a_q = q_A + α3 x,
  with (p_A, q_A) = l2 (-ω2² cos φ + α2 sin φ,  ω2² sin φ + α2 cos φ) the elbow's acceleration in link 2's
  axes, φ = θ3 the relative angle and ω3, α3 link 2's *absolute* rate and acceleration.

The part of a link beyond a section x is in equilibrium with its d'Alembert load, so the axial force there
(tension positive) is

    N(x) = - ∫_x^l ρ A(ξ) a_p(ξ) dξ + N(l),                                                         (1)

* on link 2 with N(l3) = -m3 a_p(l3) (the tip mass);
* on link 1 with N(l2) = -m2 a_p(l2) + (c F_p - s F_q) (c, s = cos φ, sin φ): the elbow mass and the force link 2
  exerts on link 1 at the elbow, the whole inertia resultant of link 2 and the tip mass,
  F = (F_p, F_q) = -∫ ρ A a dξ - m3 a(l3) in link 2's axes (its axial *and* shear force at the root),
  projected on link 1's axis.

Per element (x = x0 + s L, A = A1 (1 + α s), a_p = a0x + a1x s), Eq. (1) is the cubic
N = n0 + n1 s + n2 s² + n3 s³ of ``derive/geometric_stiffness.py`` (its ``axial_force_coefficients``,
reimplemented here in numpy: :func:`axial_force_coefficients`).  A link tapering in width too has
A = A1 (1 + α s)(1 + β s) and N is a quartic (``derive/width_taper.py``, same function with ``beta``).  The rotary inertias ig2, ig3 carry no force.
The force is quasi-static: the axial elastic waves of the links (> 2 kHz for sy1) are not in it.

**The geometric stiffness.**  Each element's consistent K_G = Σ_k n_k G_k, G_k = ∫ s^k φᵢ′ φⱼ′ dx (the
generated kernel ``geometric_stiffness``, :func:`taperarm.model.element.geometric_stiffness`; G_k once per
model), rotated by T of Eq. 2.12 and assembled like K (:meth:`taperarm.model.arm.ArmModel.assemble`).  Tension
stiffens.

The rates are the absolute ones of both links, as in :class:`taperarm.transient.kinematics.RigidMotion`:
``omega2, alpha2`` of link 1, ``link2_omega, link2_alpha`` of link 2 (= ω2 + θ3', α2 + θ3'').  Every function
broadcasts over a leading shape of samples.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from . import element
from .axes import link_axes_matrix

if TYPE_CHECKING:
    from numpy.typing import ArrayLike
    from taperarm.model.arm import ArmModel


def axial_force_coefficients(rho: ArrayLike, A1: ArrayLike, L: ArrayLike, alpha: ArrayLike, a0x: ArrayLike,
                             a1x: ArrayLike, N2: ArrayLike, beta: ArrayLike | None = None) -> np.ndarray:
    """(n0, n1, n2, n3) (last axis) of N(s) = N2 - ρ A1 L ∫_s^1 (1 + α t)(a0x + a1x t) dt, the axial force
    of a rigidly accelerating tapered element with the axial force N2 at its node 2 (Eq. 1 of
    ``derive/geometric_stiffness.py``)::

        n1 = ρA1L a0x,   n2 = ρA1L (a1x + α a0x)/2,   n3 = ρA1L α a1x/3,   n0 = N2 - R,
        R = ρA1L (a0x + (a1x + α a0x)/2 + α a1x/3)  (= ∫ ρ A a_p dx over the element, :func:`element_resultant`).

    With ``beta`` (the width taper, area (1 + α t)(1 + β t)), (n0, .., n4) of the quartic of
    ``derive/width_taper.py``: with σ = α + β, π = α β,
    n2 = ρA1L (a1x + σ a0x)/2, n3 = ρA1L (σ a1x + π a0x)/3, n4 = ρA1L π a1x/4.
    """
    if beta is not None:
        return _axial_force_quartic(rho, A1, L, alpha, beta, a0x, a1x, N2)
    m = np.asarray(rho, float) * np.asarray(A1, float) * np.asarray(L, float)
    alpha, a0x, a1x = (np.asarray(x, float) for x in (alpha, a0x, a1x))
    n1 = m * a0x
    n2 = m * (a1x + alpha * a0x) / 2.0
    n3 = m * alpha * a1x / 3.0
    n0 = np.asarray(N2, float) - element_resultant(rho, A1, L, alpha, a0x, a1x)
    return np.stack(np.broadcast_arrays(n0, n1, n2, n3), axis=-1)


def _axial_force_quartic(rho, A1, L, alpha, beta, a0x, a1x, N2) -> np.ndarray:
    m = np.asarray(rho, float) * np.asarray(A1, float) * np.asarray(L, float)
    alpha, beta, a0x, a1x = (np.asarray(x, float) for x in (alpha, beta, a0x, a1x))
    sigma, pi = alpha + beta, alpha * beta
    n1 = m * a0x
    n2 = m * (a1x + sigma * a0x) / 2.0
    n3 = m * (sigma * a1x + pi * a0x) / 3.0
    n4 = m * pi * a1x / 4.0
    n0 = np.asarray(N2, float) - element_resultant(rho, A1, L, alpha, a0x, a1x, beta)
    return np.stack(np.broadcast_arrays(n0, n1, n2, n3, n4), axis=-1)


def element_resultant(rho: ArrayLike, A1: ArrayLike, L: ArrayLike, alpha: ArrayLike, a0: ArrayLike,
                      a1: ArrayLike, beta: ArrayLike | None = None) -> np.ndarray:
    """∫_0^L ρ A(x) (a0 + a1 x/L) dx = ρ A1 L (a0 + (a1 + α a0)/2 + α a1/3): the mass times acceleration of
    an element in a linear acceleration field (one component).  With ``beta`` (area (1 + α s)(1 + β s)):
    ρ A1 L (a0 + (a1 + σ a0)/2 + (σ a1 + π a0)/3 + π a1/4), σ = α + β, π = α β."""
    m = np.asarray(rho, float) * np.asarray(A1, float) * np.asarray(L, float)
    alpha, a0, a1 = (np.asarray(x, float) for x in (alpha, a0, a1))
    if beta is None:
        return m * (a0 + (a1 + alpha * a0) / 2.0 + alpha * a1 / 3.0)
    beta = np.asarray(beta, float)
    sigma, pi = alpha + beta, alpha * beta
    return m * (a0 + (a1 + sigma * a0) / 2.0 + (sigma * a1 + pi * a0) / 3.0 + pi * a1 / 4.0)


def _suffix_sums(values: np.ndarray) -> np.ndarray:
    """out[..., j] = Σ_{k > j} values[..., k] (the elements beyond element j)."""
    total = np.cumsum(values[..., ::-1], axis=-1)[..., ::-1]
    return total - values


def axial_forces(model: ArmModel, phi: ArrayLike, omega2: ArrayLike, alpha2: ArrayLike, link2_omega: ArrayLike,
                 link2_alpha: ArrayLike) -> np.ndarray:
    """(*shape, n_elements, 4): n0..n3 of the axial force of every element (module docstring, Eq. 1; 5, n0..n4,
    when a link tapers in width) at the
    relative angle ``phi`` = θ3 and the links' absolute rates and accelerations (rad, rad/s, rad/s²): the
    two-link names of :func:`link_axial_forces`."""
    phi, w2, a2, w3, a3 = np.broadcast_arrays(*(np.asarray(x, float) for x in
                                                (phi, omega2, alpha2, link2_omega, link2_alpha)))
    return link_axial_forces(model, phi[None], np.stack([w2, w3]), np.stack([a2, a3]))


def link_root_accelerations(lengths, trig, omega_sq, alphas, shoulder) -> list[tuple]:
    """[(p_i, q_i)]: the rigid acceleration of every link's root joint in that link's own axes (p along, q
    across; Eq. 2.17), outward from the fixed shoulder (``shoulder``: link 1's, zero, of the shape wanted):
    ``(p, q)_{i+1} = R(q_{i+1}) (p_i - ω_i² l_i, q_i + α_i l_i)`` with ``trig[i]`` = (cos, sin) of joint i+2's
    relative angle, ``omega_sq[i]`` = ω², ``alphas[i]`` = α of link i+1 and ``lengths`` the link lengths (for
    two links the elbow's (p_A, q_A) of the module docstring).  Broadcasts over the arrays' shapes."""
    root = [(shoulder, shoulder)]
    for i in range(1, len(omega_sq)):
        (p, q), (c, s), l = root[-1], trig[i - 1], lengths[i - 1]
        w, a = omega_sq[i - 1], alphas[i - 1]
        root.append(((c * p + s * q) + l * (-w * c + a * s), (-s * p + c * q) + l * (w * s + a * c)))
    return root


def link_axial_forces(model: ArmModel, relative: ArrayLike, omegas: ArrayLike, alphas: ArrayLike) -> np.ndarray:
    """(*shape, n_elements, 4 or 5): the axial-force coefficients of every element of an arm of N links
    (module docstring, Eq. 1) at the relative joint angles ``relative`` (N - 1, *shape) = q2 .. qN and the
    links' absolute rates and accelerations ``omegas``, ``alphas`` (N, *shape).

    Outward, each link's root acceleration in its own axes is the previous link's end acceleration rotated by
    the joint angle, ``(p, q)_{i+1} = R(q_{i+1}) (p_i - ω_i² l_i, q_i + α_i l_i)`` (:func:`link_root_accelerations`,
    R of Eq. 2.12 as in :mod:`taperarm.model.axes`).  Inward, from the tip, each link's end carries the force of everything outboard of it: on the last link the tip mass,
    ``-m_tip a(l)``; on link i the mass of the next joint's motor, ``-m a(l_i)``, and the inertia resultant of
    link i+1 and beyond, ``F = E_{i+1} - ∫ ρ A a dξ`` (axial *and* shear), rotated into link i's axes.  The
    axial part at each element's node 2 enters Eq. 1.  For two links this is the arithmetic of the thesis's
    elbow (``p_A``, ``q_A``, ``N_elbow``).

    Eq. 1 is linear in a link's root acceleration along it, p, and ω² (a_p = p - ω² x) and in its end force
    E_p: per element ``n = P p + W ω² + E_p e_0`` with constant P, W (:func:`_axial_force_basis`), and the link's
    resultants are linear in (p, ω²) and (q, α); so only the joints' scalars are computed per sample (the
    elementwise products keep every coefficient independent of the memory layout: the result is the same to
    the bit for any batch of samples)."""
    basis = _axial_force_basis(model)
    sysm = model.system
    n = model.layout.n_links
    relative, omegas, alphas = (np.asarray(x, float) for x in (relative, omegas, alphas))
    shape = omegas.shape[1:]
    lengths = [link.length for link in sysm.links]
    cs = [(np.cos(relative[i - 1]), np.sin(relative[i - 1])) for i in range(1, n)]
    ws = [w * w for w in omegas]
    root = link_root_accelerations(lengths, cs, ws, alphas, np.zeros(shape))
    out = np.empty((*shape, *basis.shape))
    Fp = Fq = None  # the root forces of the link outboard (set by the previous pass, from the tip inward)
    for i in range(n - 1, -1, -1):
        (p, q), w, a, l = root[i], ws[i], alphas[i], lengths[i]
        if i == n - 1:
            m = sysm.tip.mass
            Ep, Eq = -m * (p - w * l), -m * (q + a * l)
        else:
            c, s = cs[i]
            m = sysm.links[i + 1].motor_mass
            Ep, Eq = m * w * l - m * p + c * Fp - s * Fq, -m * (q + a * l) + s * Fp + c * Fq
        sl, P, W = basis.links[i], *basis.unit[i]
        part = out[..., sl, :]
        np.multiply(p[..., None, None], P, out=part)
        part += w[..., None, None] * W
        part[..., 0] += Ep[..., None]
        if i > 0:
            (rp, rw), (rq, ra) = basis.axial[i], basis.shear[i]
            Fp = Ep - (rp * p + rw * w)  # the link's root axial force
            Fq = Eq - (rq * q + ra * a)  # and its root shear force
    return out


@dataclass(frozen=True, eq=False)
class _AxialForceBasis:
    """Eq. 1 per unit root acceleration: link i's elements ``links[i]`` have the coefficients
    ``P p + W ω² + E_p e_0``, ``unit[i] = (P, W)`` (p the root acceleration along the link, ω² the link's, E_p
    its end force); the link's inertia resultant along it, ``axial[i] = (rp, rw)``: ∫ ρ A a_p dx = rp p + rw ω²,
    and across it, ``shear[i] = (rq, ra)``: ∫ ρ A a_q dx = rq q + ra α."""

    shape: tuple[int, int]  #: (n_elements, nc), nc = 4 (5 for links tapering in width)
    links: tuple  #: per link, the slice of its elements (root to end)
    unit: tuple  #: per link, (P, W) (its elements, nc)
    axial: tuple
    shear: tuple


def _axial_force_basis(model: ArmModel) -> _AxialForceBasis:
    """The :class:`_AxialForceBasis` of ``model`` from :func:`axial_force_coefficients` and
    :func:`element_resultant` at unit inputs, once per model."""
    def build():
        el, n = model.elements, model.layout.n_links
        links, unit, axial, shear = [], [], [], []
        for i in range(n):
            idx = np.flatnonzero(el.link == i + 1)  # from the link's root to its end
            sl = slice(int(idx[0]), int(idx[-1]) + 1)
            assert np.array_equal(idx, np.arange(sl.start, sl.stop)), "a link's elements are consecutive"
            A1, L, al, x0 = el.A1[sl], el.length[sl], el.alpha[sl], el.x_start[sl]
            be = None if el.beta is None else el.beta[sl]
            one, zero = np.ones_like(L), np.zeros_like(L)
            PW = []
            for a0x, a1x in ((one, zero), (-x0, -L)):  # unit p, unit ω²
                R = element_resultant(el.rho, A1, L, al, a0x, a1x, be)
                PW.append(axial_force_coefficients(el.rho, A1, L, al, a0x, a1x, -_suffix_sums(R), be))
                PW[-1].flags.writeable = False
            links.append(sl)
            unit.append(tuple(PW))
            axial.append(tuple(float(element_resultant(el.rho, A1, L, al, a0, a1, be).sum())
                               for a0, a1 in ((one, zero), (-x0, -L))))
            shear.append(tuple(float(element_resultant(el.rho, A1, L, al, a0, a1, be).sum())
                               for a0, a1 in ((one, zero), (x0, L))))  # unit q, unit α
        return _AxialForceBasis((el.count, 4 if el.beta is None else 5), tuple(links), tuple(unit), tuple(axial),
                                tuple(shear))
    return model.derived("geometric_axial_force_basis", build)


def components(model: ArmModel) -> np.ndarray:
    """(n_elements, 4, 6, 6): G_k of every element (K_G = Σ_k n_k G_k), from the generated kernel with unit
    coefficients, once per model (5 components, G_0..G_4, when a link tapers in width)."""
    def build():
        L = model.elements.length
        m = 4 if model.elements.beta is None else 5
        unit = np.eye(m)
        G = np.stack([element.geometric_stiffness(L, np.broadcast_to(unit[k], (L.size, m))) for k in range(m)],
                     axis=1)
        G.flags.writeable = False
        return G
    return model.derived("geometric_stiffness_components", build)


def local_geometric_stiffness(model: ArmModel, coefficients: np.ndarray) -> np.ndarray:
    """(*shape, n_elements, 6, 6): each element's K_G in its own axes for the coefficients of
    :func:`axial_forces`."""
    return np.einsum("...ek,ekij->...eij", coefficients, components(model))


def geometric_stiffness(model: ArmModel, theta2: float, theta3: float, omega2: float = 0.0, alpha2: float = 0.0,
                        link2_omega: float = 0.0, link2_alpha: float = 0.0, form: str = "dense"):
    """K_G of the whole arm at the pose (θ2, θ3 relative; rad) in global axes (the axes of
    :meth:`taperarm.model.arm.ArmModel.stiffness`), for the axial forces of the rigid motion with link 1's
    rate and acceleration ``omega2``, ``alpha2`` and link 2's absolute ``link2_omega``, ``link2_alpha``.
    Zero (exactly) at rest."""
    local = local_geometric_stiffness(model, axial_forces(model, theta3, omega2, alpha2, link2_omega, link2_alpha))
    return model.assemble(local, theta2, theta3, form)


def link_axes_geometric_stiffness(model: ArmModel, phi: float, omega2: float = 0.0, alpha2: float = 0.0,
                                  link2_omega: float = 0.0, link2_alpha: float = 0.0) -> np.ndarray:
    """K_G in the links' own axes (:mod:`taperarm.model.link_axes`: P K_G Pᵀ), dense; it depends on the pose
    only through the relative angle φ (and the rates): :func:`link_axes_geometric_stiffness_at` of a two-link arm."""
    return link_axes_geometric_stiffness_at(model, [phi], (omega2, link2_omega), (alpha2, link2_alpha))


def link_axes_geometric_stiffness_at(model: ArmModel, relative: ArrayLike, omegas: ArrayLike,
                                     alphas: ArrayLike) -> np.ndarray:
    """K_G of an arm of N links in the links' own axes (P K_G Pᵀ, dense) at the relative joint angles
    ``relative`` (q2..qN) for the links' absolute rates and accelerations ``omegas``, ``alphas`` (N each): the
    axial forces of :func:`link_axial_forces`, assembled at the pose (0, q2, ..., qN) — q1 enters neither."""
    relative = np.atleast_1d(np.asarray(relative, float))
    local = local_geometric_stiffness(model, link_axial_forces(model, relative, omegas, alphas))
    pose = (0.0, *(float(q) for q in relative))
    K = model.assemble(local, pose)
    P = link_axes_matrix(model.layout, *model.link_angles(pose))
    return P @ K @ P.T
