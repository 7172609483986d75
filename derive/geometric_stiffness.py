"""Consistent geometric stiffness of the frame element under an axial force that varies along it.

Local DOF order (u1, v1, th1, u2, v2, th2) and s = x/L as in :mod:`derive.tapered_element`.

An axial force N(x) (tension positive) in a bent element stores the second-order energy

    U_G = 1/2 int_0^L N(x) v'(x)**2 dx,

and with the transverse field interpolated by the shape functions of the consistent mass,
v(x) = sum_i phi_i(x) q_i (the cubic Hermite functions H1..H4 of Eqs. 2.5, 2.6, 3.37, which do not
depend on the taper), U_G = 1/2 q^T K_G q with the *consistent geometric stiffness*

    K_G[i, j] = int_0^L N(x) phi_i'(x) phi_j'(x) dx          (i, j transverse DOFs v1, th1, v2, th2).

The axial displacement does not enter U_G: the axial rows and columns of K_G are zero.

Axial force in a rigidly moving link.  A point of a link in rigid plane motion has an acceleration
linear in its distance from the joint (Eq. 2.17); over one element its axial component is
a_x(s) = a0x + a1x s (the field of :func:`derive.tapered_element.inertia_load_consistent`).  The
outboard part [x, L] of the element, with the axial force N2 at node 2 (everything beyond the
element: the rest of the link and its point masses), is in equilibrium with its d'Alembert load:

    N(s) = N2 - rho A1 L int_s^1 (1 + alpha t) (a0x + a1x t) dt,                            (1)

a *cubic* in s on a tapered element (the area is linear and so is the acceleration) and a
quadratic only when alpha = 0 or a1x = 0.  K_G is linear in N, so with

    N(s) = n0 + n1 s + n2 s**2 + n3 s**3                                                     (2)

it is K_G = sum_k n_k G_k, G_k = int_0^1 s**k phi_i' phi_j' L ds with ' = d/dx = (1/L) d/ds:      (3)

    G_k[i, j] = (1/L) int_0^1 s**k (d phi_i/ds)(d phi_j/ds) ds,

exact rational numbers times powers of L: the generated code has no cancellation to guard against.
"""
from __future__ import annotations

from functools import lru_cache

import sympy as sp

from . import tapered_element as te

#: the coefficients n0..n3 of the axial force (2) along the element, in N
n = sp.symbols("n0 n1 n2 n3", real=True)
#: the axial force at node 2 (tension positive), in N
N2 = sp.Symbol("N2", real=True)


def axial_force_polynomial() -> sp.Expr:
    """N(s) of Eq. (2)."""
    return sum(nk * te.s**k for k, nk in enumerate(n))


def axial_force_from_motion() -> sp.Expr:
    """N(s) of Eq. (1): the axial force of a rigidly accelerating element, a cubic in s."""
    t = sp.Symbol("t", real=True)
    load = te.rho * te.area(t) * te.L * (te.a0x + te.a1x * t)
    return sp.expand(N2 - sp.integrate(sp.expand(load), (t, te.s, 1)))


def axial_force_coefficients() -> tuple[sp.Expr, ...]:
    """(n0, n1, n2, n3) of Eq. (1) written as Eq. (2), in rho, A1, L, alpha, a0x, a1x, N2."""
    poly = sp.Poly(axial_force_from_motion(), te.s)
    return tuple(sp.factor(poly.coeff_monomial(te.s**k)) for k in range(len(n)))


@lru_cache(maxsize=None)
def geometric_stiffness_components() -> tuple[sp.Matrix, ...]:
    """G0..G3 of Eq. (3): 6x6, zero on the axial DOFs, built from the shape functions of the mass."""
    dphi = te.shape_functions()[1, :].diff(te.s)  # d(transverse row)/ds, 1x6
    outer = dphi.T * dphi
    return tuple(outer.applyfunc(lambda e: sp.integrate(sp.expand(te.s**k * e), (te.s, 0, 1)) / te.L)
                 for k in range(len(n)))


@lru_cache(maxsize=None)
def geometric_stiffness() -> sp.Matrix:
    """K_G = n0 G0 + n1 G1 + n2 G2 + n3 G3 (Eqs. 2, 3), in L and n0..n3."""
    out = sp.zeros(6, 6)
    for nk, Gk in zip(n, geometric_stiffness_components()):
        out += nk * Gk
    return out.applyfunc(sp.factor)


def geometric_stiffness_uniform_force() -> sp.Matrix:
    """The classic beam-column geometric stiffness of a constant axial force N = n0:
    n0/(30 L) [[36, 3L, -36, 3L], [3L, 4L^2, -3L, -L^2], [-36, -3L, 36, -3L], [3L, -L^2, -3L, 4L^2]]
    on (v1, th1, v2, th2), i.e. 6/5, L/10, 2L^2/15, -L^2/30 in units of n0/L."""
    L = te.L
    kb = n[0] / (30 * L) * sp.Matrix([[36, 3 * L, -36, 3 * L], [3 * L, 4 * L**2, -3 * L, -(L**2)],
                                      [-36, -3 * L, 36, -3 * L], [3 * L, -(L**2), -3 * L, 4 * L**2]])
    out = sp.zeros(6, 6)
    for i, I in enumerate(te.BENDING):
        for j, J in enumerate(te.BENDING):
            out[I, J] = kb[i, j]
    return out
